#include <sense/archive.hpp>
#include <sense/atomic_file.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/version.hpp>

#include "detail/archive_seal.hpp"
#include "detail/buddy_internals.hpp"

#include <boost/crc.hpp>
#include <fmt/format.h>

#include <algorithm>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <ostream>
#include <unordered_map>

namespace sense {
namespace {

using nlohmann::json;

// Stable across all format versions (docs/file-format.md): the magic, the
// version, the flags and the total length at fixed offsets, and the CRC-32 in
// the last 8 bytes.
constexpr char magic[8] = {'\x89', 'S', 'N', 'S', '\r', '\n', '\x1a', '\n'};
constexpr char end_marker[4] = {'E', 'N', 'D', '\n'};
constexpr std::size_t header_size = 24;  // magic, version u32, flags u32, total length u64
constexpr std::size_t trailer_size = 8;  // crc32 u32, end marker
constexpr std::size_t node_size = 12;  // var position u32, low u32, high u32

class Writer {
 public:
  void bytes(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(std::string_view data, std::size_t offset, std::string_view source)
      : data_(data), pos_(offset), source_(source) {}
  std::uint32_t u32(const char* what) {
    need(4, what);
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t{static_cast<unsigned char>(data_[pos_ + i])} << (8 * i);
    pos_ += 4;
    return v;
  }
  std::uint64_t u64(const char* what) {
    need(8, what);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t{static_cast<unsigned char>(data_[pos_ + i])} << (8 * i);
    pos_ += 8;
    return v;
  }
  std::string_view bytes(std::uint64_t n, const char* what) {
    need(n, what);
    const std::string_view v = data_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  void need(std::uint64_t n, const char* what) const {
    if (n > data_.size() - pos_) {
      throw Error(fmt::format("'{}' is corrupted: {} runs past the end of the data", source_, what));
    }
  }
  std::size_t position() const noexcept { return pos_; }

 private:
  std::string_view data_;
  std::size_t pos_;
  std::string_view source_;
};

std::uint32_t crc32(std::string_view data) {
  boost::crc_32_type crc;
  crc.process_bytes(data.data(), data.size());
  return crc.checksum();
}

// SOURCE_DATE_EPOCH (reproducible-builds.org) fixes the creation time, so
// that identical runs give identical files.
std::string now_iso8601() {
  std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH")) {
    char* end = nullptr;
    const long long value = std::strtoll(epoch, &end, 10);
    if (end != epoch && *end == '\0' && value >= 0) t = static_cast<std::time_t>(value);
  }
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::string ref_name(const Layout& layout, SlotRef r) { return layout.describe(r); }

SlotRef parse_ref(const Layout& layout, const std::string& name, std::string_view source) {
  const bool next = !name.empty() && name.back() == '\'';
  const std::string base = next ? name.substr(0, name.size() - 1) : name;
  const auto slot = layout.find_slot(base);
  if (!slot || (next && !layout.slot(*slot).primed)) {
    throw Error(fmt::format("'{}' is corrupted: payload space names unknown slot copy '{}'", source, name));
  }
  return {*slot, next ? Copy::next : Copy::current};
}

// Node table of f, children first; variables as positions in the layout's table.
struct NodeTable {
  std::vector<std::uint32_t> var, low, high;
  std::uint32_t root = 0;
};

NodeTable node_table(const Layout& layout, const bdd& f) {
  NodeTable t;
  std::unordered_map<int, std::uint32_t> id;
  const int first = layout.first_variable();
  const int count = static_cast<int>(layout.variables().size());
  std::function<std::uint32_t(int)> visit = [&](int node) -> std::uint32_t {
    if (node <= 1) return static_cast<std::uint32_t>(node);
    if (const auto it = id.find(node); it != id.end()) return it->second;
    const std::uint32_t lo = visit(bdd_low(node));
    const std::uint32_t hi = visit(bdd_high(node));
    const int position = bdd_var(node) - first;
    if (position < 0 || position >= count) {
      throw Error("internal: a payload uses a BDD variable outside its layout", ErrorCategory::internal);
    }
    const auto mine = static_cast<std::uint32_t>(t.var.size() + 2);
    t.var.push_back(static_cast<std::uint32_t>(position));
    t.low.push_back(lo);
    t.high.push_back(hi);
    id.emplace(node, mine);
    return mine;
  };
  t.root = visit(f.id());
  return t;
}

json metadata_to_json(const Metadata& m) {
  json j;
  j["kind"] = to_string(m.kind);
  j["tool"] = m.tool_version;
  j["created"] = m.created;
  j["tau"] = m.tau ? json(*m.tau) : json(nullptr);
  j["delays"] = m.delays ? to_json(*m.delays) : json(nullptr);
  j["rule"] = m.rule;
  j["spec"] = m.spec;
  j["extra"] = m.extra.is_null() ? json::object() : m.extra;
  return j;
}

Grid grid_from_json(const json& j) {
  std::vector<Axis> axes;
  for (const json& a : j.at("axes")) {
    Axis axis;
    axis.first = a.at("first").get<double>();
    axis.eta = a.at("eta").get<double>();
    axis.points = a.at("points").get<std::uint64_t>();
    axis.bits = a.at("bits").get<int>();
    axis.z = a.at("z").get<double>();
    axes.push_back(axis);
  }
  return Grid(std::move(axes));
}

}  // namespace

std::string_view to_string(ArtifactKind kind) {
  switch (kind) {
    case ArtifactKind::plant: return "plant";
    case ArtifactKind::ncs: return "ncs";
    case ArtifactKind::controller: return "controller";
    case ArtifactKind::set: return "set";
    case ArtifactKind::plant_shard: return "plant-shard";
  }
  return "set";
}

ArtifactKind artifact_kind_from(std::string_view name) {
  if (name == "plant") return ArtifactKind::plant;
  if (name == "ncs") return ArtifactKind::ncs;
  if (name == "controller") return ArtifactKind::controller;
  if (name == "set") return ArtifactKind::set;
  if (name == "plant-shard") return ArtifactKind::plant_shard;
  throw Error(fmt::format("unknown artifact kind '{}'", name));
}

const Payload* Archive::find(std::string_view name) const {
  for (const Payload& p : payloads) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

const Section* Archive::section(std::string_view name) const {
  for (const Section& s : sections) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

const Payload& Archive::at(std::string_view name) const {
  if (const Payload* p = find(name)) return *p;
  std::string known;
  for (const Payload& p : payloads) known += (known.empty() ? "" : ", ") + p.name;
  throw Error(fmt::format("no payload named '{}' (payloads: {})", name, known.empty() ? "none" : known));
}

json grid_to_json(const Grid& grid) {
  json axes = json::array();
  for (const Axis& a : grid.axes()) {
    axes.push_back(
        {{"first", a.first}, {"eta", a.eta}, {"points", a.points}, {"bits", a.bits}, {"z", a.z}, {"last", a.last()}});
  }
  return {{"axes", axes}};
}

json layout_to_json(const Layout& layout) {
  json grids = json::array();
  for (const auto& [name, grid] : layout.grids()) {
    json g = grid_to_json(grid);
    g["name"] = name;
    grids.push_back(g);
  }
  json slots = json::array();
  for (const Slot& s : layout.slots()) {
    slots.push_back({{"name", s.name}, {"grid", s.grid_name}, {"group", s.group}, {"primed", s.primed}});
  }
  json variables = json::array();
  for (const Variable& v : layout.variables()) {
    variables.push_back(json::array({layout.slot(v.slot).name, v.axis, v.bit, v.copy == Copy::next ? 1 : 0}));
  }
  json out = {{"grids", grids}, {"slots", slots}, {"variables", variables}};
  if (!layout.interleaved().empty()) {
    json pairs = json::array();
    for (const auto& [host, guest] : layout.interleaved()) pairs.push_back({host, guest});
    out["interleave"] = pairs;  // absent in files of layouts without it
  }
  if (!layout.axis_orders().empty()) {
    json orders = json::array();
    for (const auto& [group, axes] : layout.axis_orders()) orders.push_back({group, axes});
    out["axis_order"] = orders;  // absent in files of layouts without it
  }
  return out;
}

std::string encode_archive(const Archive& archive) {
  if (!archive.layout) throw Error("internal: an archive needs a layout", ErrorCategory::internal);
  const Layout& layout = *archive.layout;
  Metadata meta = archive.metadata;
  if (meta.tool_version.empty()) meta.tool_version = std::string("sense ") + version_string;
  if (meta.created.empty()) meta.created = now_iso8601();

  std::vector<NodeTable> tables;
  json payloads = json::array();
  for (const Payload& p : archive.payloads) {
    if (p.set.layout() != archive.layout) {
      throw Error(fmt::format("internal: payload '{}' belongs to another layout", p.name), ErrorCategory::internal);
    }
    json space = json::array();
    for (const SlotRef& r : p.set.space()) space.push_back(ref_name(layout, r));
    tables.push_back(node_table(layout, p.set.function()));
    payloads.push_back({{"name", p.name}, {"space", space}, {"nodes", tables.back().var.size()}});
    if (p.set.is_raw()) payloads.back()["raw"] = true;
  }
  json j = metadata_to_json(meta);
  j["layout"] = layout_to_json(layout);
  j["payloads"] = payloads;
  if (!archive.sections.empty()) {
    json sections = json::array();
    for (const Section& s : archive.sections) sections.push_back({{"name", s.name}, {"bytes", s.bytes.size()}});
    j["sections"] = sections;
  }
  const std::string metadata = j.dump(1);

  Writer w;
  w.bytes(magic, sizeof magic);
  w.u32(archive.sections.empty() ? 1 : archive_format_version);
  w.u32(0);  // flags
  w.u64(0);  // total length, patched below
  w.u64(metadata.size());
  w.bytes(metadata.data(), metadata.size());
  w.u32(static_cast<std::uint32_t>(tables.size()));
  for (const NodeTable& t : tables) {
    w.u64(t.var.size());
    w.u32(t.root);
    for (std::size_t i = 0; i < t.var.size(); ++i) {
      w.u32(t.var[i]);
      w.u32(t.low[i]);
      w.u32(t.high[i]);
    }
  }
  if (!archive.sections.empty()) {
    w.u32(static_cast<std::uint32_t>(archive.sections.size()));
    for (const Section& s : archive.sections) {
      w.u64(s.bytes.size());
      w.bytes(s.bytes.data(), s.bytes.size());
    }
  }
  std::string& out = w.str();
  out.resize(out.size() + trailer_size);
  detail::seal_archive_bytes(out);
  return std::move(out);
}

void detail::seal_archive_bytes(std::string& bytes) {
  if (bytes.size() < header_size + trailer_size) return;
  const std::uint64_t total = bytes.size();
  for (int i = 0; i < 8; ++i) bytes[16 + i] = static_cast<char>(total >> (8 * i));
  const std::size_t trailer = bytes.size() - trailer_size;
  const std::uint32_t crc = crc32(std::string_view(bytes).substr(0, trailer));
  for (int i = 0; i < 4; ++i) bytes[trailer + i] = static_cast<char>(crc >> (8 * i));
  std::memcpy(bytes.data() + trailer + 4, end_marker, sizeof end_marker);
}

namespace {

// The header and trailer: magic, version, flags, length, checksum. Returns the version.
std::uint32_t check_envelope(std::string_view data, std::string_view source) {
  if (data.size() < sizeof magic || std::memcmp(data.data(), magic, sizeof magic) != 0) {
    if (data.size() < sizeof magic && !data.empty() && std::memcmp(data.data(), magic, data.size()) == 0) {
      throw Error(fmt::format("'{}' is truncated: {} bytes, not even a complete header", source, data.size()));
    }
    throw Error(fmt::format("'{}' is not a sense file (it does not start with the sense magic bytes)", source));
  }
  if (data.size() < header_size + trailer_size) {
    throw Error(fmt::format("'{}' is truncated: {} bytes, not even a complete header", source, data.size()));
  }
  Reader header(data, sizeof magic, source);
  const std::uint32_t version = header.u32("the version");
  const std::uint32_t flags = header.u32("the flags");
  const std::uint64_t total = header.u64("the length");
  if (total != data.size()) {
    if (data.size() < total) {
      throw Error(fmt::format("'{}' is truncated: it has {} of its {} bytes", source, data.size(), total));
    }
    throw Error(fmt::format("'{}' is corrupted: its header says {} bytes but it has {}", source, total, data.size()));
  }
  const std::string_view body = data.substr(0, data.size() - trailer_size);
  Reader trailer(data, data.size() - trailer_size, source);
  const std::uint32_t stored_crc = trailer.u32("the checksum");
  if (trailer.bytes(4, "the end marker") != std::string_view(end_marker, 4) || stored_crc != crc32(body)) {
    throw Error(fmt::format("'{}' is corrupted: checksum mismatch", source));
  }
  if (version > archive_format_version) {
    throw Error(
        fmt::format("'{}' has format version {}, written by a newer sense; this build reads format "
                    "version {} and older",
                    source, version, archive_format_version));
  }
  if (version == 0 || flags != 0) throw Error(fmt::format("'{}' is corrupted: invalid version or flags", source));
  return version;
}

// What the metadata says the binary part holds.
struct PayloadInfo {
  std::string name;
  Space space;
  bool raw = false;
};
struct Contents {
  std::vector<PayloadInfo> payloads;
  std::vector<std::pair<std::string, std::uint64_t>> sections;
};

Metadata metadata_from_json(const json& j) {
  Metadata m;
  m.kind = artifact_kind_from(j.at("kind").get<std::string>());
  m.tool_version = j.at("tool").get<std::string>();
  m.created = j.at("created").get<std::string>();
  if (!j.at("tau").is_null()) m.tau = j.at("tau").get<double>();
  if (const json& d = j.at("delays"); d.is_array()) {
    // Files before the one shape of delays: (N, M); ncs and controller files of time-varying
    // models carry the ranges in their NCS description (ncs_model_from reads them there).
    m.delays = checked_delay_bounds({d.at(0).get<int>(), d.at(0).get<int>()}, {d.at(1).get<int>(), d.at(1).get<int>()},
                                    "delays");
  } else if (!d.is_null()) {
    m.delays = delay_bounds_from_json(d, "delays");
  }
  m.rule = j.at("rule").get<std::string>();
  m.spec = j.at("spec").get<std::string>();
  m.extra = j.at("extra");
  return m;
}

// The layout a file describes; only the variable order the layout policy gives is accepted.
std::shared_ptr<const Layout> layout_from_json(const json& lj, Context& context) {
  LayoutBuilder builder;
  for (const json& g : lj.at("grids")) builder.grid(g.at("name").get<std::string>(), grid_from_json(g));
  for (const json& s : lj.at("slots")) {
    builder.slot(s.at("name").get<std::string>(), s.at("grid").get<std::string>(),
                 {s.at("group").get<std::string>(), s.at("primed").get<bool>()});
  }
  if (lj.contains("interleave")) {
    for (const json& p : lj.at("interleave"))
      builder.interleave(p.at(0).get<std::string>(), p.at(1).get<std::string>());
  }
  if (lj.contains("axis_order")) {
    for (const json& p : lj.at("axis_order")) {
      builder.axis_order(p.at(0).get<std::string>(), p.at(1).get<std::vector<std::size_t>>());
    }
  }
  std::vector<Variable> stored;
  std::map<std::string, std::size_t> slot_ids;
  std::size_t index = 0;
  for (const json& s : lj.at("slots")) slot_ids[s.at("name").get<std::string>()] = index++;
  for (const json& v : lj.at("variables")) {
    const auto it = slot_ids.find(v.at(0).get<std::string>());
    if (it == slot_ids.end()) throw Error("variable of an unknown slot");
    stored.push_back(
        {it->second, v.at(1).get<std::size_t>(), v.at(2).get<int>(), v.at(3).get<int>() ? Copy::next : Copy::current});
  }
  // Files always store the order the layout policy gives; anything else is not ours.
  if (stored != builder.order()) throw Error("the variable table does not match the layout");
  return builder.build(context);
}

// The metadata into `archive` (its metadata and layout); what the binary part holds.
Contents decode_metadata(std::string_view text, std::uint32_t version, std::string_view source, Context& context,
                         const std::shared_ptr<const Layout>& onto, Archive& archive) {
  Contents contents;
  struct AnotherLayout {};  // not a corruption: refused as itself below
  try {
    const json j = json::parse(text);
    archive.metadata = metadata_from_json(j);
    if (onto) {
      if (j.at("layout") != layout_to_json(*onto)) throw AnotherLayout{};
      archive.layout = onto;
    } else {
      archive.layout = layout_from_json(j.at("layout"), context);
    }
    for (const json& p : j.at("payloads")) {
      Space space;
      for (const json& ref : p.at("space")) {
        space.push_back(parse_ref(*archive.layout, ref.get<std::string>(), source));
        if (std::find(space.begin(), space.end() - 1, space.back()) != space.end() - 1) {
          throw Error(fmt::format("payload '{}' lists {} twice in its space", p.at("name").get<std::string>(),
                                  ref.get<std::string>()));
        }
      }
      contents.payloads.push_back({p.at("name").get<std::string>(), std::move(space), p.value("raw", false)});
    }
    if (j.contains("sections")) {
      if (version < 2) throw Error("sections in a version-1 file");
      for (const json& s : j.at("sections"))
        contents.sections.emplace_back(s.at("name").get<std::string>(), s.at("bytes").get<std::uint64_t>());
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("'{}' is corrupted: malformed metadata ({})", source, e.what()));
  } catch (const Error& e) {
    if (e.category() == ErrorCategory::resource) throw;
    throw Error(fmt::format("'{}' is corrupted: invalid metadata ({})", source, e.what()));
  } catch (const AnotherLayout&) {
    throw Error(
        fmt::format("'{}' has another layout (grids, slots or variable order) than the file read before it", source));
  }
  return contents;
}

// The variables' levels in BuDDy's order, and whether they are the file's order (the engine
// never reorders, but check).
struct Levels {
  std::vector<unsigned> of;
  bool in_order = true;
};
Levels levels_of(const Layout& layout) {
  Levels l;
  const std::size_t n = layout.variables().size();
  l.of.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    l.of[v] = static_cast<unsigned>(bdd_var2level(layout.variable(v)));
    l.in_order = l.in_order && (v == 0 || l.of[v] > l.of[v - 1]);
  }
  return l;
}

// One payload's node table, checked node by node, as a BDD.
bdd read_payload(Reader& r, const Layout& layout, const PayloadInfo& info, const Levels& levels,
                 std::string_view source) {
  const std::size_t variable_count = layout.variables().size();
  std::vector<bool> allowed(variable_count, false);
  for (int v : layout.vars(info.space)) allowed[static_cast<std::size_t>(v - layout.first_variable())] = true;
  const std::uint64_t nodes = r.u64("a payload's node count");
  const std::uint32_t root = r.u32("a payload's root");
  // Divided, not multiplied: a count near 2^64 / 12 would wrap around to a few bytes.
  r.need(nodes > UINT64_MAX / node_size ? UINT64_MAX : nodes * node_size, "a payload's node table");
  if (root >= nodes + 2) throw Error(fmt::format("'{}' is corrupted: invalid root of payload '{}'", source, info.name));
  std::vector<std::uint32_t> position_of(static_cast<std::size_t>(nodes) + 2,
                                         static_cast<std::uint32_t>(variable_count));
  struct Node {
    std::uint32_t var, low, high;
  };
  auto read_node = [&](std::uint64_t i) {
    const Node n{r.u32("a node"), r.u32("a node"), r.u32("a node")};
    const std::uint64_t self = i + 2;
    // Children come first and lie strictly below their parent in the order.
    if (n.var >= variable_count || !allowed[n.var] || n.low >= self || n.high >= self || n.low == n.high ||
        position_of[n.low] <= n.var || position_of[n.high] <= n.var) {
      throw Error(fmt::format("'{}' is corrupted: invalid node {} in payload '{}'", source, i, info.name));
    }
    position_of[self] = n.var;
    return n;
  };
  // Room for the nodes first: a collection half-way would find nothing to
  // free. With room, the nodes go straight into BuDDy's table on raw
  // indices, without a handle, a reference or an operator-cache lookup per
  // node (detail/buddy_internals.hpp): the two-robots controller (5.4 M
  // nodes) reads in about half the time.
  Context::get().reserve_nodes(static_cast<std::size_t>(nodes) + 2);
  if (levels.in_order && static_cast<std::uint64_t>(bdd_getallocnum() - bdd_getnodenum()) >= nodes + 2) {
    // The nodes made here are unreferenced until adopt(): a collection in between would free
    // them. With a free node per node none can run; the collection counter proves it.
    const std::size_t collections = Context::get().stats().gc_count;
    std::vector<int> id(static_cast<std::size_t>(nodes) + 2);
    id[1] = 1;
    for (std::uint64_t i = 0; i < nodes; ++i) {
      const Node n = read_node(i);
      id[i + 2] = bdd_makenode(levels.of[n.var], id[n.low], id[n.high]);
    }
    if (Context::get().stats().gc_count != collections) {
      throw Error("internal: a garbage collection ran while a payload's unreferenced nodes were built",
                  ErrorCategory::internal);
    }
    return detail::adopt(id[root]);
  }
  std::vector<bdd> built;
  built.reserve(static_cast<std::size_t>(nodes) + 2);
  built.push_back(bddfalse);
  built.push_back(bddtrue);
  for (std::uint64_t i = 0; i < nodes; ++i) {
    const Node n = read_node(i);
    built.push_back(bdd_ite(bdd_ithvar(layout.variable(n.var)), built[n.high], built[n.low]));
  }
  return built[root];
}

// The opaque sections after the payloads (format version 2).
void read_sections(Reader& r, std::size_t body_size, std::uint32_t version, const Contents& contents,
                   std::string_view source, Archive& archive) {
  if (version >= 2 && r.position() != body_size) {
    const std::uint32_t section_count = r.u32("the section count");
    if (section_count != contents.sections.size()) {
      throw Error(fmt::format("'{}' is corrupted: {} sections stored, {} described", source, section_count,
                              contents.sections.size()));
    }
    for (const auto& [name, size] : contents.sections) {
      if (r.u64("a section's length") != size)
        throw Error(fmt::format("'{}' is corrupted: section '{}' has another length than described", source, name));
      archive.sections.push_back({name, std::string(r.bytes(size, "a section"))});
    }
  } else if (!contents.sections.empty()) {
    throw Error(fmt::format("'{}' is truncated: its sections are missing", source));
  }
}

}  // namespace

Archive decode_archive(std::string_view data, std::string_view source, Context& context,
                       const std::shared_ptr<const Layout>& onto) {
  const std::uint32_t version = check_envelope(data, source);
  const std::string_view body = data.substr(0, data.size() - trailer_size);
  Reader r(body, header_size, source);
  const std::uint64_t metadata_size = r.u64("the metadata length");
  const std::string_view metadata_text = r.bytes(metadata_size, "the metadata");
  Archive archive;
  archive.format_version = version;
  archive.source = std::string(source);
  const Contents contents = decode_metadata(metadata_text, version, source, context, onto, archive);

  const Layout& layout = *archive.layout;
  const std::uint32_t payload_count = r.u32("the payload count");
  if (payload_count != contents.payloads.size()) {
    throw Error(fmt::format("'{}' is corrupted: {} payloads stored, {} described", source, payload_count,
                            contents.payloads.size()));
  }
  const Levels levels = levels_of(layout);
  for (const PayloadInfo& info : contents.payloads) {
    const bdd function = read_payload(r, layout, info, levels, source);
    if (info.raw) {
      archive.payloads.push_back({info.name, Set::raw(archive.layout, info.space, function)});
    } else if (auto set = Set::of_valid_codes(archive.layout, info.space, function)) {
      archive.payloads.push_back({info.name, std::move(*set)});
    } else {
      throw Error(fmt::format("'{}' is corrupted: payload '{}' holds codes beyond its grids", source, info.name));
    }
  }
  read_sections(r, body.size(), version, contents, source, archive);
  if (r.position() != body.size()) {
    throw Error(
        fmt::format("'{}' is corrupted: {} unexpected bytes after the payloads", source, body.size() - r.position()));
  }
  return archive;
}

void write_archive(const std::filesystem::path& path, const Archive& archive) {
  const std::string bytes = encode_archive(archive);
  write_file_atomically(
      path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

Archive read_archive(const std::filesystem::path& path, Context& context, const std::shared_ptr<const Layout>& onto) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(fmt::format("'{}' does not exist", path.string()));
  if (std::filesystem::is_directory(path, ec))
    throw Error(fmt::format("'{}' is a directory, not a sense file", path.string()));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot open '{}': {}", path.string(), std::strerror(errno)));
  std::string data;
  if (std::filesystem::is_regular_file(path, ec)) {
    data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } else {
    // A FIFO, a device or a process substitution may never end (`dump /dev/zero` hung): read
    // the header, then only the length it states.
    data.resize(header_size);
    in.read(data.data(), static_cast<std::streamsize>(header_size));
    data.resize(static_cast<std::size_t>(in.gcount()));
    if (data.size() == header_size && std::memcmp(data.data(), magic, sizeof magic) == 0) {
      std::uint64_t total = 0;
      for (int i = 0; i < 8; ++i) total |= std::uint64_t(static_cast<unsigned char>(data[16 + i])) << (8 * i);
      while (in && data.size() < total) {
        const std::size_t chunk = static_cast<std::size_t>(std::min<std::uint64_t>(total - data.size(), 1 << 20));
        const std::size_t at = data.size();
        data.resize(at + chunk);
        in.read(data.data() + at, static_cast<std::streamsize>(chunk));
        data.resize(at + static_cast<std::size_t>(in.gcount()));
      }
    }
  }
  if (in.bad()) throw Error(fmt::format("cannot read '{}': {}", path.string(), std::strerror(errno)));
  return decode_archive(data, path.string(), context, onto);
}

}  // namespace sense
