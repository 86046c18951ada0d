#include <sense/atomic_file.hpp>
#include <sense/error.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <ext/stdio_filebuf.h>
#include <ostream>
#include <string>

namespace sense {
namespace {

std::string errno_text(int err) { return std::strerror(err); }

// Only a regular file or a new path may be replaced: never a device (/dev/null), a FIFO, a
// socket or a directory, and not a symbolic link either (the rename would replace the link,
// and writing through it would touch a file the command does not name).
void check_replaceable(const std::filesystem::path& target, const std::filesystem::path& given) {
  struct stat st {};
  if (::lstat(target.c_str(), &st) != 0) return;  // a new path
  const char* what = S_ISREG(st.st_mode) ? nullptr
      : S_ISDIR(st.st_mode)              ? "a directory"
      : S_ISLNK(st.st_mode)              ? "a symbolic link (name its target)"
      : S_ISCHR(st.st_mode)              ? "a character device"
      : S_ISBLK(st.st_mode)              ? "a block device"
      : S_ISFIFO(st.st_mode)             ? "a FIFO"
      : S_ISSOCK(st.st_mode)             ? "a socket"
                                         : "not a regular file";
  if (what)
    throw Error(fmt::format("cannot write '{}': it is {}; only a regular file is replaced", given.string(), what));
}

// Removes the temporary unless released: every failure path cleans up.
struct TemporaryFile {
  std::string path;
  int fd = -1;
  bool keep = false;
  ~TemporaryFile() {
    if (fd >= 0) ::close(fd);
    if (!keep && !path.empty()) ::unlink(path.c_str());
  }
};

// Temporaries that a killed writer left (`.NAME.tmp-XXXXXX`) are removed by the next writer
// of NAME. A live writer holds a lock on its temporary; one that is unlocked and a minute old
// is stale (the age covers the instant between mkstemp and the lock, and the close before the
// rename).
void remove_stale_temporaries(const std::filesystem::path& target) {
  namespace fs = std::filesystem;
  const std::string prefix = "." + target.filename().string() + ".tmp-";
  std::error_code ec;
  const auto now = fs::file_time_type::clock::now();
  for (const fs::directory_entry& e : fs::directory_iterator(target.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (!name.starts_with(prefix) || name.size() != prefix.size() + 6 || !e.is_regular_file(ec)) continue;
    if (now - e.last_write_time(ec) < std::chrono::minutes(1) || ec) continue;
    const int fd = ::open(e.path().c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) ::unlink(e.path().c_str());
    ::close(fd);
  }
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  const std::filesystem::path target = path.empty() ? path : std::filesystem::absolute(path);
  if (target.empty() || target.filename().empty())
    throw Error(fmt::format("cannot write '{}': not a file name", path.string()));
  check_replaceable(target, path);
  remove_stale_temporaries(target);

  TemporaryFile temp;
  temp.path = (target.parent_path() / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  temp.fd = ::mkstemp(temp.path.data());
  if (temp.fd < 0) {
    const int err = errno;
    temp.path.clear();
    throw Error(fmt::format("cannot write '{}': {}", path.string(), errno_text(err)));
  }
  ::fchmod(temp.fd, 0644);
  ::flock(temp.fd, LOCK_EX);  // ours: remove_stale_temporaries of another writer leaves it

  {
    __gnu_cxx::stdio_filebuf<char> buffer(temp.fd, std::ios::out | std::ios::binary, 1 << 16);
    std::ostream out(&buffer);
    out.exceptions(std::ios::badbit | std::ios::failbit);
    try {
      write(out);
      out.flush();
    } catch (const std::ios_base::failure&) {
      const int err = errno;
      temp.fd = -1;  // the filebuf closes it
      throw Error(fmt::format("cannot write '{}': {}", path.string(), errno_text(err != 0 ? err : EIO)));
    } catch (...) {
      temp.fd = -1;
      throw;
    }
    if (::fsync(temp.fd) != 0) {
      const int err = errno;
      temp.fd = -1;
      throw Error(fmt::format("cannot write '{}': {}", path.string(), errno_text(err)));
    }
    temp.fd = -1;  // closed by the filebuf's destructor
  }
  check_replaceable(target, path);  // again: something may have appeared while writing
  if (::rename(temp.path.c_str(), target.c_str()) != 0) {
    const int err = errno;
    throw Error(fmt::format("cannot write '{}': {}", path.string(), errno_text(err)));
  }
  temp.keep = true;
}

}  // namespace sense
