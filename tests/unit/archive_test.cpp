#include <sense/archive.hpp>
#include <sense/atomic_file.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/explicit_system.hpp>

#include "detail/archive_seal.hpp"
#include "test_util.hpp"

#include <boost/crc.hpp>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>

namespace sense {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  std::shared_ptr<const Layout> layout;
  Archive archive;
};

Fixture make_fixture() {
  Fixture f;
  const Grid x =
      Grid::from_bounds(std::vector<double>{0.6, 0.3}, std::vector<double>{3.4, 3.3}, std::vector<double>{0.2, 0.3});
  const Grid u = Grid::from_bounds(std::vector<double>{0}, std::vector<double>{1}, std::vector<double>{0.3});
  f.layout = test::plant_layout(x, u);
  std::mt19937_64 rng(7);
  const ExplicitSystem sys = test::random_system(rng, x.points(), u.points(), 2);
  const Relation rel = sys.to_relation(f.layout, 0, 1, 0);
  Archive& a = f.archive;
  a.layout = f.layout;
  a.metadata.kind = ArtifactKind::plant;
  a.metadata.tau = 0.3;
  a.metadata.delays = DelayBounds{2, 2, 3, 3};
  a.metadata.rule = "prolonged";
  a.metadata.spec = "reach";
  a.metadata.extra = {{"note", "test"}, {"nint", 5}};
  const std::uint64_t lo[] = {10, 5}, hi[] = {13, 9};
  a.payloads.push_back({"target", Set::box(f.layout, {f.layout->ref("x")}, lo, hi)});
  a.payloads.push_back({"transitions", rel.as_set()});
  a.payloads.push_back({"nothing", Set::empty(f.layout, {f.layout->ref("u")})});
  a.payloads.push_back({"inputs", Set::all(f.layout, {f.layout->ref("u")})});
  return f;
}

using test::message_of;

// Re-seals edited bytes: fixes the total length and the checksum.
std::string reseal(std::string bytes) {
  const std::uint64_t total = bytes.size();
  for (int i = 0; i < 8; ++i) bytes[16 + i] = static_cast<char>(total >> (8 * i));
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size() - 8);
  const std::uint32_t c = crc.checksum();
  for (int i = 0; i < 4; ++i) bytes[bytes.size() - 8 + i] = static_cast<char>(c >> (8 * i));
  return bytes;
}

// Replaces the metadata JSON (an edit of a valid file) and re-seals.
std::string with_metadata(const std::string& bytes, const std::string& metadata) {
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= std::uint64_t{static_cast<unsigned char>(bytes[24 + i])} << (8 * i);
  std::string out = bytes.substr(0, 24);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>(std::uint64_t{metadata.size()} >> (8 * i)));
  out += metadata;
  out += bytes.substr(32 + len);
  return reseal(out);
}

std::string metadata_of(const std::string& bytes) {
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= std::uint64_t{static_cast<unsigned char>(bytes[24 + i])} << (8 * i);
  return bytes.substr(32, len);
}

TEST(Archive, RoundTripKeepsMetadataLayoutAndPayloads) {
  Fixture f = make_fixture();
  const std::string bytes = encode_archive(f.archive);
  const Archive back = decode_archive(bytes, "memory", Context::get());
  EXPECT_EQ(back.metadata.kind, ArtifactKind::plant);
  EXPECT_EQ(back.metadata.tau, 0.3);
  EXPECT_EQ(back.metadata.delays, (DelayBounds{2, 2, 3, 3}));
  EXPECT_EQ(back.metadata.rule, "prolonged");
  EXPECT_EQ(back.metadata.spec, "reach");
  EXPECT_EQ(back.metadata.extra, f.archive.metadata.extra);
  EXPECT_FALSE(back.metadata.created.empty());
  EXPECT_EQ(back.metadata.tool_version.rfind("sense ", 0), 0u);
  EXPECT_TRUE(back.layout->same_structure(*f.layout));
  EXPECT_NE(back.layout->first_variable(), f.layout->first_variable());  // mapped onto fresh variables
  EXPECT_EQ(back.layout->slot(0).grid.axis(0).first, 0.6000000000000001);  // doubles round-trip exactly
  ASSERT_EQ(back.payloads.size(), f.archive.payloads.size());
  for (std::size_t i = 0; i < back.payloads.size(); ++i) {
    const Set& a = f.archive.payloads[i].set;
    const Set& b = back.payloads[i].set;
    EXPECT_EQ(back.payloads[i].name, f.archive.payloads[i].name);
    EXPECT_EQ(b.space(), a.space());
    EXPECT_EQ(b.count(), a.count());
    EXPECT_EQ(b.nodes(), a.nodes());
    EXPECT_EQ(b.elements(), a.elements());
  }
  EXPECT_EQ(back.at("target").set.count(), 20);
  EXPECT_THROW(back.at("absent"), Error);
  // Encoding is deterministic given the creation time.
  Archive again = back;
  again.metadata.created = f.archive.metadata.created = "2026-01-01T00:00:00Z";
  again.metadata.tool_version.clear();
  EXPECT_EQ(encode_archive(again), encode_archive(f.archive));
}

TEST(Archive, EveryTruncationIsACleanError) {
  const std::string bytes = encode_archive(make_fixture().archive);
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    try {
      decode_archive(std::string_view(bytes).substr(0, n), "cut", Context::get());
      ADD_FAILURE() << "truncation at " << n << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.category(), ErrorCategory::input) << n;
      if (n >= 8) {
        EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << n << ": " << e.what();
      }
    }
  }
}

TEST(Archive, EveryFlippedByteIsDetected) {
  const std::string bytes = encode_archive(make_fixture().archive);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (unsigned char mask : {0x01, 0x80}) {
      std::string bad = bytes;
      bad[i] = static_cast<char>(bad[i] ^ mask);
      EXPECT_THROW(decode_archive(bad, "flipped", Context::get()), Error) << "byte " << i;
    }
  }
  std::string bad = bytes;
  bad[bytes.size() / 2] ^= 0x10;
  EXPECT_NE(message_of([&] { decode_archive(bad, "flipped", Context::get()); }).find("checksum mismatch"),
            std::string::npos);
}

TEST(Archive, ForeignFilesAreNamedAsSuch) {
  for (const std::string& foreign :
       {std::string(""), std::string("hello, world\n"), std::string("\x89PNG\r\n\x1a\n....."), std::string(100, '\0'),
        std::string("#scots dimension: 2\n")}) {
    const std::string m = message_of([&] { decode_archive(foreign, "foreign.bdd", Context::get()); });
    EXPECT_NE(m.find("is not a sense file"), std::string::npos) << m;
  }
}

TEST(Archive, NewerFormatVersionIsRefused) {
  std::string bytes = encode_archive(make_fixture().archive);
  bytes[8] = static_cast<char>(archive_format_version + 1);
  const std::string m = message_of([&] { decode_archive(reseal(bytes), "new.sense", Context::get()); });
  EXPECT_NE(m.find(fmt::format("format version {}, written by a newer sense", archive_format_version + 1)),
            std::string::npos)
      << m;
}

TEST(Archive, MalformedMetadataIsACleanError) {
  const std::string bytes = encode_archive(make_fixture().archive);
  const std::string meta = metadata_of(bytes);
  EXPECT_NE(message_of([&] {
              decode_archive(with_metadata(bytes, "{not json"), "m", Context::get());
            }).find("malformed metadata"),
            std::string::npos);
  EXPECT_NE(message_of([&] { decode_archive(with_metadata(bytes, "{}"), "m", Context::get()); }).find("corrupted"),
            std::string::npos);
  nlohmann::json j = nlohmann::json::parse(meta);
  j["layout"]["variables"].erase(0);
  EXPECT_NE(
      message_of([&] { decode_archive(with_metadata(bytes, j.dump()), "m", Context::get()); }).find("variable table"),
      std::string::npos);
  j = nlohmann::json::parse(meta);
  j["layout"]["grids"][0]["axes"][0]["bits"] = 9;
  EXPECT_NE(message_of([&] { decode_archive(with_metadata(bytes, j.dump()), "m", Context::get()); }).find("corrupted"),
            std::string::npos);
  j = nlohmann::json::parse(meta);
  j["kind"] = "spaceship";
  EXPECT_NE(message_of([&] {
              decode_archive(with_metadata(bytes, j.dump()), "m", Context::get());
            }).find("unknown artifact kind"),
            std::string::npos);
  // A payload whose nodes use variables outside its declared space.
  j = nlohmann::json::parse(meta);
  j["payloads"][0]["space"] = nlohmann::json::array({"u"});
  EXPECT_NE(
      message_of([&] { decode_archive(with_metadata(bytes, j.dump()), "m", Context::get()); }).find("invalid node"),
      std::string::npos);
  // Regression (issue 19, finding 6): a space listing a slot twice was an internal error.
  j = nlohmann::json::parse(meta);
  j["payloads"][0]["space"].push_back(j["payloads"][0]["space"][0]);
  try {
    decode_archive(with_metadata(bytes, j.dump()), "m", Context::get());
    FAIL() << "accepted a space that lists a slot twice";
  } catch (const Error& e) {
    EXPECT_EQ(e.category(), ErrorCategory::input) << e.what();
    EXPECT_NE(std::string(e.what()).find("corrupted"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("twice in its space"), std::string::npos) << e.what();
  }
}

TEST(Archive, APayloadWithCodesBeyondItsGridsIsRefused) {
  Fixture f = make_fixture();
  // All codes of x, the ones past the grid points included: only a raw payload may hold them.
  f.archive.payloads.push_back({"all codes", Set::raw(f.layout, {f.layout->ref("x")}, bddtrue)});
  const std::string bytes = encode_archive(f.archive);
  const Archive back = decode_archive(bytes, "raw.sense", Context::get());
  EXPECT_TRUE(back.payloads.back().set.is_raw());
  EXPECT_EQ(back.payloads.back().set.function(), bddtrue);
  nlohmann::json j = nlohmann::json::parse(metadata_of(bytes));
  for (auto& p : j["payloads"]) p.erase("raw");
  const std::string m =
      message_of([&] { decode_archive(with_metadata(bytes, j.dump()), "edited.sense", Context::get()); });
  EXPECT_NE(m.find("'edited.sense' is corrupted: payload 'all codes' holds codes beyond its grids"), std::string::npos)
      << m;
  // The others count as before (the decoded layout has variables of its own).
  for (std::size_t k = 0; k + 1 < f.archive.payloads.size(); ++k) {
    EXPECT_EQ(back.payloads[k].set.count(), f.archive.payloads[k].set.count()) << f.archive.payloads[k].name;
  }
}

class ArchiveFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("sense-archive-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir, fs::perms::owner_all, ec);
    fs::remove_all(dir, ec);
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
  }
  fs::path dir;
};

TEST_F(ArchiveFiles, WriteThenReadFromDisk) {
  const Fixture f = make_fixture();
  write_archive(dir / "plant.sense", f.archive);
  const Archive back = read_archive(dir / "plant.sense", Context::get());
  EXPECT_EQ(back.at("transitions").set.count(), f.archive.at("transitions").set.count());
  EXPECT_EQ(entries(), 1u);  // no temporary left behind
}

TEST_F(ArchiveFiles, MissingFileAndDirectory) {
  EXPECT_NE(message_of([&] { read_archive(dir / "absent.sense", Context::get()); }).find("does not exist"),
            std::string::npos);
  EXPECT_NE(message_of([&] { read_archive(dir, Context::get()); }).find("is a directory"), std::string::npos);
}

TEST_F(ArchiveFiles, FailedWriteLeavesTheOldFileIntact) {
  const fs::path target = dir / "out.sense";
  { std::ofstream(target) << "old contents"; }
  // A writer that fails half way, as a full disk would.
  EXPECT_THROW(write_file_atomically(target,
                                     [](std::ostream& out) {
                                       out << "half of the new ";
                                       throw Error("disk full (simulated)");
                                     }),
               Error);
  EXPECT_EQ(read(target), "old contents");
  EXPECT_EQ(entries(), 1u);
}

// Regression (issue 19, finding 1): `-o` replaced whatever was at the path (as root,
// `abstract p.toml -o /dev/null` replaced the system's /dev/null). Only a regular file or a
// new path is replaced; a FIFO, a directory and a symbolic link are refused and left as they are.
TEST_F(ArchiveFiles, OnlyARegularFileIsReplaced) {
  auto write = [](const fs::path& p) { write_file_atomically(p, [](std::ostream& out) { out << "new"; }); };
  const fs::path fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::string m = message_of([&] { write(fifo); });
  EXPECT_NE(m.find("it is a FIFO; only a regular file is replaced"), std::string::npos) << m;
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  fs::create_directories(dir / "folder");
  m = message_of([&] { write(dir / "folder"); });
  EXPECT_NE(m.find("it is a directory"), std::string::npos) << m;
  { std::ofstream(dir / "target") << "old"; }
  fs::create_symlink(dir / "target", dir / "link");
  m = message_of([&] { write(dir / "link"); });
  EXPECT_NE(m.find("it is a symbolic link"), std::string::npos) << m;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "link")));
  EXPECT_EQ(read(dir / "target"), "old");
  // A character device is refused before anything is written (checked on /dev/null without writing:
  // the check runs first).
  m = message_of([&] { write_file_atomically("/dev/null", [](std::ostream&) { throw Error("reached the writer"); }); });
  EXPECT_NE(m.find("it is a character device"), std::string::npos) << m;
  write(dir / "target");
  EXPECT_EQ(read(dir / "target"), "new");
  EXPECT_EQ(entries(), 4u);  // fifo, folder, target, link: no temporary left
}

// Found by fuzz_archive_sealed (issue 19, fuzzing): a payload's node count near 2^64 / 12 made the
// size check wrap around to a few bytes, then a vector of 2^63 entries threw std::length_error:
// exit 3 "internal error". Now the file is corrupted (exit 1).
TEST(Archive, AHugeNodeCountIsCorruptionNotAnInternalError) {
  const Fixture f = make_fixture();
  std::string bytes = encode_archive(f.archive);
  std::uint64_t metadata = 0;
  for (int i = 0; i < 8; ++i) metadata |= std::uint64_t(static_cast<unsigned char>(bytes[24 + i])) << (8 * i);
  const std::size_t node_count_at = 32 + static_cast<std::size_t>(metadata) + 4;  // after the payload count
  const std::uint64_t huge = 0x1555555555555556ULL;  // times 12 bytes a node: 8 after wrapping
  for (int i = 0; i < 8; ++i) bytes[node_count_at + i] = static_cast<char>(huge >> (8 * i));
  detail::seal_archive_bytes(bytes);
  try {
    decode_archive(bytes, "sealed.sense", Context::get());
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.category(), ErrorCategory::input) << e.what();
    EXPECT_NE(std::string(e.what()).find("'sealed.sense'"), std::string::npos) << e.what();
  }
}

// Regression (issue 19, finding 10): temporaries that a killed writer left (`.NAME.tmp-XXXXXX`)
// stayed for ever. The next writer of NAME removes those that are stale (unlocked, a minute
// old) and leaves a live writer's (locked) and other names' alone.
TEST_F(ArchiveFiles, AKilledWritersTemporariesAreRemovedByTheNext) {
  auto make = [&](const std::string& name) {
    std::ofstream(dir / name) << "partial";
    const auto old = fs::file_time_type::clock::now() - std::chrono::minutes(5);
    fs::last_write_time(dir / name, old);
  };
  make(".out.sense.tmp-AAAAAA");  // stale
  make(".out.sense.tmp-BBBBBB");  // a live writer's: locked below
  make(".other.sense.tmp-CCCCCC");  // another file's
  { std::ofstream(dir / ".out.sense.tmp-DDDDDD") << "just made"; }  // too young to tell
  const int live = ::open((dir / ".out.sense.tmp-BBBBBB").c_str(), O_RDONLY);
  ASSERT_GE(live, 0);
  ASSERT_EQ(::flock(live, LOCK_EX), 0);
  write_file_atomically(dir / "out.sense", [](std::ostream& out) { out << "new"; });
  ::close(live);
  EXPECT_EQ(read(dir / "out.sense"), "new");
  EXPECT_FALSE(fs::exists(dir / ".out.sense.tmp-AAAAAA"));
  EXPECT_TRUE(fs::exists(dir / ".out.sense.tmp-BBBBBB"));
  EXPECT_TRUE(fs::exists(dir / ".other.sense.tmp-CCCCCC"));
  EXPECT_TRUE(fs::exists(dir / ".out.sense.tmp-DDDDDD"));
  EXPECT_EQ(entries(), 4u);
}

TEST_F(ArchiveFiles, UnwritableOutputDirectoryIsAnErrorAndKeepsTheOldFile) {
  const Fixture f = make_fixture();
  // A path through a regular file cannot be written, even by root.
  { std::ofstream(dir / "plain") << "x"; }
  const std::string m = message_of([&] { write_archive(dir / "plain" / "out.sense", f.archive); });
  EXPECT_NE(m.find("cannot write"), std::string::npos) << m;
  EXPECT_NE(message_of([&] { write_archive(dir / "no" / "such" / "dir.sense", f.archive); }).find("cannot write"),
            std::string::npos);
  // A read-only directory (only meaningful when not running as root).
  const fs::path ro = dir / "ro";
  fs::create_directories(ro);
  { std::ofstream(ro / "out.sense") << "old"; }
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  if (::geteuid() != 0) {
    EXPECT_THROW(write_archive(ro / "out.sense", f.archive), Error);
    EXPECT_EQ(read(ro / "out.sense"), "old");
  }
  fs::permissions(ro, fs::perms::owner_all);
}

}  // namespace
}  // namespace sense
