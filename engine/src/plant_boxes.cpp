#include <sense/error.hpp>
#include <sense/grid.hpp>
#include <sense/memory.hpp>
#include <sense/plant_boxes.hpp>

#include <fmt/format.h>
#include <zlib.h>

#include <cstring>

namespace sense {

std::uint64_t PlantBoxes::cells(std::uint64_t pair) const noexcept {
  std::uint64_t n = 1;
  const std::uint32_t* l = lo(pair);
  const std::uint32_t* h = hi(pair);
  for (std::size_t i = 0; i < dimension(); ++i) n *= static_cast<std::uint64_t>(h[i] - l[i]) + 1;
  return n;
}

Count PlantBoxes::transitions() const {
  // 128-bit partial sums: Count's 512-bit additions cost more than the products.
  __extension__ typedef unsigned __int128 Wide;
  Count total = 0;
  Wide part = 0;
  for (std::uint64_t p = 0; p < pairs(); ++p) {
    const Wide next = part + cells(p);
    if (next < part) {
      total += Count(static_cast<std::uint64_t>(part >> 64)) << 64;
      total += static_cast<std::uint64_t>(part);
      part = cells(p);
    } else {
      part = next;
    }
  }
  total += Count(static_cast<std::uint64_t>(part >> 64)) << 64;
  total += static_cast<std::uint64_t>(part);
  return total;
}

namespace {

constexpr char box_magic[4] = {'B', 'O', 'X', '1'};

void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>(v >> (8 * i)));
}

void put_varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}

std::uint64_t zigzag(std::int64_t v) { return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63); }
std::int64_t unzigzag(std::uint64_t v) { return static_cast<std::int64_t>(v >> 1) ^ -static_cast<std::int64_t>(v & 1); }

class ByteReader {
 public:
  ByteReader(std::string_view data, std::string_view source) : data_(data), source_(source) {}
  std::uint64_t u64() {
    need(8);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(data_[pos_ + i])) << (8 * i);
    pos_ += 8;
    return v;
  }
  std::uint64_t varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      need(1);
      const auto b = static_cast<unsigned char>(data_[pos_++]);
      v |= static_cast<std::uint64_t>(b & 0x7F) << shift;
      if (!(b & 0x80)) return v;
    }
    fail("an overlong number");
  }
  std::string_view rest() const { return data_.substr(pos_); }
  bool done() const { return pos_ == data_.size(); }
  void skip(std::size_t n) {
    need(n);
    pos_ += n;
  }
  [[noreturn]] void fail(std::string_view what) const {
    throw Error(fmt::format("'{}' is corrupted: the boxes section has {}", source_, what));
  }

 private:
  void need(std::size_t n) const {
    if (data_.size() - pos_ < n) fail("ended early");
  }
  std::string_view data_;
  std::size_t pos_ = 0;
  std::string_view source_;
};

}  // namespace

// Per state its pair count; per pair the gap to the previous input, each lower
// bound relative to the previous pair's (the state's own cell for the first:
// successor boxes lie near their state and move little from input to input),
// and each width. Deflate then squeezes the repetition out.
std::string encode_boxes(const PlantBoxes& b) {
  const std::size_t d = b.dimension();
  std::string raw;
  raw.reserve(static_cast<std::size_t>(b.pairs()) * (1 + 2 * d) + b.states());
  std::vector<std::uint64_t> cell(d);
  for (std::uint64_t s = 0; s < b.states(); ++s) {
    const std::uint64_t begin = b.offsets[s], end = b.offsets[s + 1];
    put_varint(raw, end - begin);
    std::uint64_t rest = s;
    for (std::size_t i = 0; i < d; ++i) {
      cell[i] = rest % b.extent[i];
      rest /= b.extent[i];
    }
    std::vector<std::int64_t> ref(cell.begin(), cell.end());
    std::uint64_t next_input = 0;
    for (std::uint64_t p = begin; p < end; ++p) {
      put_varint(raw, b.input[p] - next_input);
      next_input = static_cast<std::uint64_t>(b.input[p]) + 1;
      const std::uint32_t* lo = b.lo(p);
      const std::uint32_t* hi = b.hi(p);
      for (std::size_t i = 0; i < d; ++i) {
        put_varint(raw, zigzag(static_cast<std::int64_t>(lo[i]) - ref[i]));
        ref[i] = lo[i];
      }
      for (std::size_t i = 0; i < d; ++i) put_varint(raw, hi[i] - lo[i]);
    }
  }
  std::string out(box_magic, sizeof box_magic);
  put_u64(out, d);
  for (std::uint64_t e : b.extent) put_u64(out, e);
  put_u64(out, b.inputs);
  put_u64(out, b.states());
  put_u64(out, b.pairs());
  put_u64(out, raw.size());
  uLongf packed = compressBound(static_cast<uLong>(raw.size()));
  const std::size_t header = out.size();
  out.resize(header + packed);
  if (compress2(reinterpret_cast<Bytef*>(out.data() + header), &packed, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 6) != Z_OK) {
    throw Error("internal: compressing the successor boxes failed", ErrorCategory::internal);
  }
  out.resize(header + packed);
  return out;
}

PlantBoxes decode_boxes(std::string_view bytes, const Grid& xg, const Grid& ug, std::string_view source) {
  ByteReader r(bytes, source);
  if (bytes.substr(0, sizeof box_magic) != std::string_view(box_magic, sizeof box_magic)) r.fail("an unknown header");
  r.skip(sizeof box_magic);
  PlantBoxes b;
  const std::uint64_t d = r.u64();
  if (d != xg.dimension()) r.fail(fmt::format("{} state axes, the state grid {}", d, xg.dimension()));
  for (std::size_t i = 0; i < d; ++i) {
    b.extent.push_back(r.u64());
    if (b.extent[i] != xg.axis(i).points) r.fail(fmt::format("axis {} of {} points, the state grid {}", i, b.extent[i], xg.axis(i).points));
  }
  b.inputs = r.u64();
  if (b.inputs != ug.points()) r.fail(fmt::format("{} inputs, the input grid {}", b.inputs, ug.points()));
  const std::uint64_t states = r.u64(), pairs = r.u64(), raw_size = r.u64();
  if (states != xg.points()) r.fail(fmt::format("{} states, the state grid {}", states, xg.points()));
  if (pairs > states * b.inputs) r.fail(fmt::format("{} pairs, more than states times inputs", pairs));
  if (raw_size > (pairs * (1 + 2 * d) + states) * 10) r.fail("an impossible length");
  require_memory(static_cast<double>(raw_size) + static_cast<double>(pairs) * (4.0 + 8.0 * static_cast<double>(d)),
                 "the successor boxes of the plant file");
  std::string raw(raw_size, '\0');
  uLongf length = static_cast<uLongf>(raw_size);
  const std::string_view packed = r.rest();
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &length, reinterpret_cast<const Bytef*>(packed.data()),
                 static_cast<uLong>(packed.size())) != Z_OK ||
      length != raw_size) {
    r.fail("a damaged compressed stream");
  }
  ByteReader in(raw, source);
  b.offsets.reserve(states + 1);
  b.offsets.push_back(0);
  b.input.reserve(pairs);
  b.bounds.reserve(pairs * 2 * d);
  std::vector<std::int64_t> ref(d);
  std::vector<std::uint32_t> lo(d);
  for (std::uint64_t s = 0; s < states; ++s) {
    const std::uint64_t n = in.varint();
    if (n > b.inputs || b.input.size() + n > pairs) in.fail("more pairs than its header says");
    std::uint64_t rest = s;
    for (std::size_t i = 0; i < d; ++i) {
      ref[i] = static_cast<std::int64_t>(rest % b.extent[i]);
      rest /= b.extent[i];
    }
    std::uint64_t next_input = 0;
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::uint64_t u = next_input + in.varint();
      if (u >= b.inputs) in.fail("an input outside the input grid");
      b.input.push_back(static_cast<std::uint32_t>(u));
      next_input = u + 1;
      for (std::size_t i = 0; i < d; ++i) {
        const std::int64_t l = ref[i] + unzigzag(in.varint());
        if (l < 0 || static_cast<std::uint64_t>(l) >= b.extent[i]) in.fail("a box outside the state grid");
        lo[i] = static_cast<std::uint32_t>(l);
        ref[i] = l;
      }
      b.bounds.insert(b.bounds.end(), lo.begin(), lo.end());
      for (std::size_t i = 0; i < d; ++i) {
        const std::uint64_t h = lo[i] + in.varint();
        if (h >= b.extent[i]) in.fail("a box outside the state grid");
        b.bounds.push_back(static_cast<std::uint32_t>(h));
      }
    }
    b.offsets.push_back(b.input.size());
  }
  if (b.input.size() != pairs) in.fail("fewer pairs than its header says");
  if (!in.done()) in.fail("bytes after its last pair");
  return b;
}

}  // namespace sense
