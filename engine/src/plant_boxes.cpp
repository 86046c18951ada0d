#include <sense/error.hpp>
#include <sense/grid.hpp>
#include <sense/plant_boxes.hpp>

#include <fmt/format.h>
#include <zlib.h>

#include <cstring>
#include <memory>

namespace sense {

namespace {

constexpr char box_magic[4] = {'B', 'O', 'X', '1'};
// magic, d, extents, inputs, states, pairs, states per block, blocks
std::size_t header_size(std::size_t d) { return sizeof box_magic + 8 * (d + 6); }
// States per block: about 64 blocks, none tiny.
std::uint64_t states_per_block(std::uint64_t states) { return std::max<std::uint64_t>(4096, (states + 63) / 64); }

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

std::uint64_t zigzag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}
std::int64_t unzigzag(std::uint64_t v) { return static_cast<std::int64_t>(v >> 1) ^ -static_cast<std::int64_t>(v & 1); }

[[noreturn]] void corrupted(std::string_view source, std::string_view what) {
  throw Error(fmt::format("'{}' is corrupted: the boxes section has {}", source, what));
}

std::uint64_t read_u64(std::string_view data, std::size_t& pos, std::string_view source) {
  if (data.size() - pos < 8) corrupted(source, "ended early");
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(data[pos + i])) << (8 * i);
  pos += 8;
  return v;
}

// The raw stream, inflated a chunk at a time into the caller's buffer (kept
// from block to block: a fresh megabyte per block cost as much in page faults
// as the inflating): the whole stream of a large plant (Inver: 52 MB) is
// never in memory.
class Inflater {
 public:
  static constexpr std::size_t chunk = std::size_t{1} << 18;
  using Buffer = std::unique_ptr<unsigned char[]>;
  static Buffer buffer() { return Buffer(new unsigned char[chunk]); }

  Inflater(std::string_view packed, std::uint64_t raw_size, std::string_view source, const Buffer& buffer)
      : buffer_(buffer.get()), left_(raw_size), source_(source) {
    stream_.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
    stream_.avail_in = static_cast<uInt>(packed.size());
    if (inflateInit(&stream_) != Z_OK) throw Error("internal: zlib failed to start", ErrorCategory::internal);
  }
  ~Inflater() { inflateEnd(&stream_); }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;

  std::uint64_t varint() {
    // Most numbers are one byte (small moves and widths).
    if (pos_ != end_ && buffer_[pos_] < 0x80) return buffer_[pos_++];
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ == end_) refill();
      const unsigned char b = buffer_[pos_++];
      v |= static_cast<std::uint64_t>(b & 0x7F) << shift;
      if (!(b & 0x80)) return v;
    }
    corrupted(source_, "an overlong number");
  }
  // After the last record: the stream must end here.
  void finish() {
    if (pos_ != end_ || left_ != 0) corrupted(source_, "bytes after its last pair");
    unsigned char probe;
    stream_.next_out = &probe;
    stream_.avail_out = 1;
    if (inflate(&stream_, Z_FINISH) != Z_STREAM_END || stream_.avail_out != 1)
      corrupted(source_, "bytes after its last pair");
  }

 private:
  void refill() {
    if (left_ == 0) corrupted(source_, "ended early");
    stream_.next_out = buffer_;
    stream_.avail_out = static_cast<uInt>(std::min<std::uint64_t>(chunk, left_));
    const int rc = inflate(&stream_, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END) corrupted(source_, "a damaged compressed stream");
    pos_ = 0;
    end_ = static_cast<std::size_t>(stream_.next_out - buffer_);
    if (end_ == 0) corrupted(source_, "ended early");
    left_ -= end_;
  }
  z_stream stream_{};
  unsigned char* buffer_;
  std::size_t pos_ = 0, end_ = 0;
  std::uint64_t left_;
  std::string_view source_;
};

}  // namespace

std::uint64_t PlantBoxes::states() const noexcept {
  std::uint64_t n = 1;
  for (std::uint64_t e : extent) n *= e;
  return n;
}

void PlantBoxes::for_each_state(const Visitor& visit, std::uint64_t first, std::uint64_t last) const {
  const std::size_t d = dimension();
  last = std::min(last, states());
  if (first >= last) return;
  if (!is_encoded()) {
    for (std::uint64_t s = first; s < last; ++s) {
      const std::uint64_t begin = offsets[s];
      if (!visit(s, input.data() + begin, bounds.data() + begin * 2 * d, offsets[s + 1] - begin)) return;
    }
    return;
  }
  std::vector<std::uint32_t> in_state, box;
  std::vector<std::int64_t> ref(d);
  const Inflater::Buffer buffer = Inflater::buffer();
  for (std::uint64_t block = first / block_states; block * block_states < last; ++block) {
    const Block& bl = blocks[block];
    Inflater in(std::string_view(encoded).substr(bl.offset, bl.packed), bl.raw, source, buffer);
    const std::uint64_t begin = block * block_states, end = std::min(states(), begin + block_states);
    std::uint64_t seen = 0;
    for (std::uint64_t s = begin; s < end; ++s) {
      const std::uint64_t n = in.varint();
      if (n > inputs || seen + n > bl.pairs) corrupted(source, "more pairs than its header says");
      seen += n;
      std::uint64_t rest = s;
      for (std::size_t i = 0; i < d; ++i) {
        ref[i] = static_cast<std::int64_t>(rest % extent[i]);
        rest /= extent[i];
      }
      in_state.resize(n);
      box.resize(n * 2 * d);
      std::uint64_t next_input = 0;
      for (std::uint64_t k = 0; k < n; ++k) {
        const std::uint64_t u = next_input + in.varint();
        if (u >= inputs) corrupted(source, "an input outside the input grid");
        in_state[k] = static_cast<std::uint32_t>(u);
        next_input = u + 1;
        std::uint32_t* lo = &box[k * 2 * d];
        for (std::size_t i = 0; i < d; ++i) {
          const std::int64_t l = ref[i] + unzigzag(in.varint());
          if (l < 0 || static_cast<std::uint64_t>(l) >= extent[i]) corrupted(source, "a box outside the state grid");
          lo[i] = static_cast<std::uint32_t>(l);
          ref[i] = l;
        }
        for (std::size_t i = 0; i < d; ++i) {
          const std::uint64_t h = lo[i] + in.varint();
          if (h >= extent[i]) corrupted(source, "a box outside the state grid");
          lo[d + i] = static_cast<std::uint32_t>(h);
        }
      }
      if (s >= first && s < last && !visit(s, in_state.data(), box.data(), n)) return;
    }
    if (seen != bl.pairs) corrupted(source, "fewer pairs than its header says");
    in.finish();
  }
}

Count PlantBoxes::transitions() const {
  // 128-bit partial sums: Count's 512-bit additions cost more than the products.
  const std::size_t d = dimension();
  Count total = 0;
  Wide part = 0;
  auto flush = [&] {
    total += count_of(part);
    part = 0;
  };
  for_each_state([&](std::uint64_t, const std::uint32_t*, const std::uint32_t* b, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint64_t cells = box_cells(b + k * 2 * d, d);
      if (part + cells < part) flush();
      part += cells;
    }
    return true;
  });
  flush();
  return total;
}

// Per state its pair count; per pair the gap to the previous input, each lower
// bound relative to the previous pair's (the state's own cell for the first:
// successor boxes lie near their state and move little from input to input),
// and each width. Deflate then squeezes the repetition out.
std::uint64_t box_block_states(std::uint64_t states) noexcept { return states_per_block(states); }

BoxesEncoder::BoxesEncoder(std::vector<std::uint64_t> extent, std::uint64_t inputs)
    : extent_(std::move(extent)), inputs_(inputs), ref_(extent_.size()) {
  states_ = 1;
  for (std::uint64_t e : extent_) states_ *= e;
  per_block_ = states_per_block(states_);
  block_count_ = (states_ + per_block_ - 1) / per_block_;
}

void BoxesEncoder::record(std::uint64_t s, const std::uint32_t* input, const std::uint32_t* bounds, std::size_t n) {
  while (s >= (block_ + 1) * per_block_) flush();
  const std::size_t d = extent_.size();
  put_varint(raw_, n);
  block_pairs_ += n;
  std::uint64_t rest = s;
  for (std::size_t i = 0; i < d; ++i) {
    ref_[i] = static_cast<std::int64_t>(rest % extent_[i]);
    rest /= extent_[i];
  }
  std::uint64_t next_input = 0;
  for (std::size_t k = 0; k < n; ++k) {
    put_varint(raw_, input[k] - next_input);
    next_input = static_cast<std::uint64_t>(input[k]) + 1;
    const std::uint32_t* lo = bounds + k * 2 * d;
    for (std::size_t i = 0; i < d; ++i) {
      put_varint(raw_, zigzag(static_cast<std::int64_t>(lo[i]) - ref_[i]));
      ref_[i] = lo[i];
    }
    for (std::size_t i = 0; i < d; ++i) put_varint(raw_, lo[d + i] - lo[i]);
  }
}

void BoxesEncoder::add(std::uint64_t s, const std::uint32_t* input, const std::uint32_t* bounds, std::size_t n) {
  if (s < next_ || s >= states_) throw Error("internal: boxes encoded out of state order", ErrorCategory::internal);
  for (; next_ < s; ++next_) record(next_, nullptr, nullptr, 0);
  record(s, input, bounds, n);
  ++next_;
}

void BoxesEncoder::flush() {
  uLongf packed = compressBound(static_cast<uLong>(raw_.size()));
  const std::size_t at = data_.size();
  data_.resize(at + packed);
  if (compress2(reinterpret_cast<Bytef*>(data_.data() + at), &packed, reinterpret_cast<const Bytef*>(raw_.data()),
                static_cast<uLong>(raw_.size()), 6) != Z_OK) {
    throw Error("internal: compressing the successor boxes failed", ErrorCategory::internal);
  }
  data_.resize(at + packed);
  put_u64(table_, raw_.size());
  put_u64(table_, packed);
  put_u64(table_, block_pairs_);
  pairs_ += block_pairs_;
  block_pairs_ = 0;
  raw_.clear();
  ++block_;
}

void BoxesEncoder::copy_block(const PlantBoxes& encoded, std::uint64_t block) {
  if (!encoded.is_encoded() || encoded.extent != extent_ || encoded.inputs != inputs_ ||
      encoded.block_states != per_block_ || block >= encoded.blocks.size()) {
    throw Error("internal: a block copied from boxes of another shape", ErrorCategory::internal);
  }
  // Fill up to the block's first state, then the block must be the next one and empty so far.
  for (; next_ < block * per_block_; ++next_) record(next_, nullptr, nullptr, 0);
  while (block_ < block) flush();  // the block before, complete now
  if (block_ != block || !raw_.empty() || block_pairs_ != 0) {
    throw Error("internal: a block copied out of order", ErrorCategory::internal);
  }
  const PlantBoxes::Block& b = encoded.blocks[block];
  data_.append(encoded.encoded, b.offset, b.packed);
  put_u64(table_, b.raw);
  put_u64(table_, b.packed);
  put_u64(table_, b.pairs);
  pairs_ += b.pairs;
  ++block_;
  next_ = std::min(states_, (block + 1) * per_block_);
}

std::string BoxesEncoder::finish() {
  for (; next_ < states_; ++next_) record(next_, nullptr, nullptr, 0);
  while (block_ < block_count_) flush();
  std::string out(box_magic, sizeof box_magic);
  put_u64(out, extent_.size());
  for (std::uint64_t e : extent_) put_u64(out, e);
  put_u64(out, inputs_);
  put_u64(out, states_);
  put_u64(out, pairs_);
  put_u64(out, per_block_);
  put_u64(out, block_count_);
  out += table_;
  out += data_;
  table_.clear();
  data_ = {};
  return out;
}

std::string encode_boxes(const PlantBoxes& b) {
  if (b.is_encoded()) return b.encoded;
  BoxesEncoder encoder(b.extent, b.inputs);
  b.for_each_state([&](std::uint64_t s, const std::uint32_t* input, const std::uint32_t* bounds, std::size_t n) {
    encoder.add(s, input, bounds, n);
    return true;
  });
  return encoder.finish();
}

PlantBoxes encoded_boxes(std::string bytes, const Grid& xg, const Grid& ug, std::string source) {
  if (bytes.size() < sizeof box_magic || std::memcmp(bytes.data(), box_magic, sizeof box_magic) != 0) {
    corrupted(source, "an unknown header");
  }
  std::size_t pos = sizeof box_magic;
  PlantBoxes b;
  const std::uint64_t d = read_u64(bytes, pos, source);
  if (d != xg.dimension()) corrupted(source, fmt::format("{} state axes, the state grid {}", d, xg.dimension()));
  if (bytes.size() < header_size(d)) corrupted(source, "ended early");
  for (std::size_t i = 0; i < d; ++i) {
    b.extent.push_back(read_u64(bytes, pos, source));
    if (b.extent[i] != xg.axis(i).points) {
      corrupted(source, fmt::format("axis {} of {} points, the state grid {}", i, b.extent[i], xg.axis(i).points));
    }
  }
  b.inputs = read_u64(bytes, pos, source);
  if (b.inputs != ug.points()) corrupted(source, fmt::format("{} inputs, the input grid {}", b.inputs, ug.points()));
  const std::uint64_t states = read_u64(bytes, pos, source), pairs = read_u64(bytes, pos, source);
  b.block_states = read_u64(bytes, pos, source);
  const std::uint64_t block_count = read_u64(bytes, pos, source);
  if (states != xg.points()) corrupted(source, fmt::format("{} states, the state grid {}", states, xg.points()));
  if (pairs > states * b.inputs) corrupted(source, fmt::format("{} pairs, more than states times inputs", pairs));
  // Divided, not rounded up by adding: a block size near 2^64 would wrap around to no blocks at all.
  if (b.block_states == 0 || block_count != states / b.block_states + (states % b.block_states != 0 ? 1 : 0)) {
    corrupted(source, "an impossible block table");
  }
  if ((bytes.size() - pos) / 24 < block_count) corrupted(source, "ended early");
  std::uint64_t offset = pos + 24 * block_count, total_pairs = 0;
  for (std::uint64_t i = 0; i < block_count; ++i) {
    PlantBoxes::Block bl;
    bl.raw = read_u64(bytes, pos, source);
    bl.packed = read_u64(bytes, pos, source);
    bl.pairs = read_u64(bytes, pos, source);
    bl.offset = offset;
    if (bl.packed > bytes.size() - offset) corrupted(source, "ended early");
    if (bl.pairs > pairs || bl.raw > (bl.pairs * (1 + 2 * d) + b.block_states) * 10)
      corrupted(source, "an impossible block table");
    offset += bl.packed;
    total_pairs += bl.pairs;
    b.blocks.push_back(bl);
  }
  if (total_pairs != pairs) corrupted(source, "an impossible block table");
  if (offset != bytes.size()) corrupted(source, "bytes after its last block");
  b.encoded_pairs = pairs;
  b.encoded = std::move(bytes);
  b.source = std::move(source);
  return b;
}

PlantBoxes materialize(const PlantBoxes& from) {
  if (!from.is_encoded()) return from;
  PlantBoxes b;
  b.extent = from.extent;
  b.inputs = from.inputs;
  b.offsets.reserve(from.states() + 1);
  b.offsets.push_back(0);
  b.input.reserve(from.pairs());
  b.bounds.reserve(from.pairs() * 2 * from.dimension());
  from.for_each_state([&](std::uint64_t, const std::uint32_t* input, const std::uint32_t* bounds, std::size_t n) {
    b.input.insert(b.input.end(), input, input + n);
    b.bounds.insert(b.bounds.end(), bounds, bounds + n * 2 * b.dimension());
    b.offsets.push_back(b.input.size());
    return true;
  });
  return b;
}

}  // namespace sense
