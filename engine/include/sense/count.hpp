#pragma once
// Exact element counts. Models can have far more than 2^64 elements (NCS
// state spaces), so counts are 512-bit integers whose overflow throws.
#include <boost/multiprecision/cpp_int.hpp>

#include <string>

namespace sense {

using Count = boost::multiprecision::number<boost::multiprecision::cpp_int_backend<
    512, 512, boost::multiprecision::unsigned_magnitude, boost::multiprecision::checked, void>>;

inline std::string to_string(const Count& c) { return c.str(); }

}  // namespace sense
