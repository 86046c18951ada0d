#pragma once
// Exact element counts. Models can have far more than 2^64 elements (NCS
// state spaces), so counts are 512-bit integers whose overflow throws.
#include <boost/multiprecision/cpp_int.hpp>

#include <cstdint>
#include <string>

namespace sense {

using Count = boost::multiprecision::number<boost::multiprecision::cpp_int_backend<
    512, 512, boost::multiprecision::unsigned_magnitude, boost::multiprecision::checked, void>>;

inline std::string to_string(const Count& c) { return c.str(); }

// Loops that sum many small numbers do it in 128 bits, far cheaper than
// Count's 512, and convert at the end.
__extension__ typedef unsigned __int128 Wide;
inline Count count_of(Wide v) {
  Count out = static_cast<std::uint64_t>(v >> 64);
  out <<= 64;
  out += static_cast<std::uint64_t>(v);
  return out;
}

// As a JSON value: a number up to 2^64 - 1, beyond that its decimal string.
template <class Json>
Json count_to_json(const Count& c) {
  if (c <= Count(~std::uint64_t{0})) return Json(c.convert_to<std::uint64_t>());
  return Json(c.str());
}

}  // namespace sense
