#include <sense/error.hpp>
#include <sense/staged_folder.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace sense {
namespace {

namespace fs = std::filesystem;

std::string stage_prefix(const fs::path& folder) { return "." + folder.filename().string() + ".stage-"; }

// A stage is removed whole, but entries that are not the writer's own (moved into it just
// before an exchange that a kill prevented) go back to the folder first: a user's files
// are never removed with a stage.
void restore_and_remove(const fs::path& stage, const fs::path& folder, const std::set<std::string>& owned) {
  std::error_code ec;
  std::vector<fs::path> strays;
  for (const fs::directory_entry& e : fs::directory_iterator(stage, ec))
    if (!owned.contains(e.path().filename().string())) strays.push_back(e.path());
  for (const fs::path& p : strays) {
    const fs::path back = folder / p.filename();
    if (!fs::exists(fs::symlink_status(back, ec))) ::rename(p.c_str(), back.c_str());
  }
  fs::remove_all(stage, ec);  // a concurrent clean-up may remove it first
}

// The lock is on the folder itself: a lock file inside would be swapped away with it. After
// the lock is taken the path must still name the locked directory (a writer that finished
// in between swapped in a new one); otherwise lock again.
int lock_folder(const fs::path& folder, const fs::path& given) {
  for (int attempt = 0; attempt < 8; ++attempt) {
    const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
      throw Error(fmt::format("cannot open the output folder '{}': {}", given.string(), std::strerror(errno)));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(fd);
      if (err == EWOULDBLOCK)
        throw Error(
            fmt::format("the output folder '{}' is being written by another run; wait for it to end or "
                        "choose another folder with -o",
                        given.string()));
      throw Error(fmt::format("cannot lock the output folder '{}': {}", given.string(), std::strerror(err)));
    }
    struct stat locked {
    }, named{};
    if (::fstat(fd, &locked) == 0 && ::stat(folder.c_str(), &named) == 0 && locked.st_dev == named.st_dev &&
        locked.st_ino == named.st_ino)
      return fd;
    ::close(fd);
  }
  throw Error(fmt::format("cannot lock the output folder '{}': other runs keep replacing it", given.string()));
}

}  // namespace

StagedFolder::StagedFolder(const fs::path& folder, std::set<std::string> owned) : owned_(std::move(owned)) {
  std::error_code ec;
  created_ = !fs::exists(fs::symlink_status(folder, ec));
  fs::create_directories(folder, ec);
  if (ec || !fs::is_directory(folder)) {
    throw Error(fmt::format("cannot create the output folder '{}' ({})", folder.string(),
                            ec ? ec.message() : "a file of that name is in the way"));
  }
  folder_ = fs::canonical(folder, ec);
  if (ec) throw Error(fmt::format("cannot use the output folder '{}': {}", folder.string(), ec.message()));
  if (folder_.parent_path() == folder_ || folder_.filename().empty())
    throw Error(fmt::format("cannot use '{}' as an output folder: it has no parent to stage in", folder.string()));
  lock_fd_ = lock_folder(folder_, folder);

  const fs::path parent = folder_.parent_path();
  const std::string prefix = stage_prefix(folder_);
  std::vector<fs::path> stale;
  for (const fs::directory_entry& e : fs::directory_iterator(parent, ec))
    if (e.path().filename().string().starts_with(prefix)) stale.push_back(e.path());
  for (const fs::path& s : stale) restore_and_remove(s, folder_, owned_);

  std::string stage = (parent / (prefix + "XXXXXX")).string();
  if (::mkdtemp(stage.data()) == nullptr) {
    const int err = errno;
    ::close(lock_fd_);
    if (created_) ::rmdir(folder_.c_str());
    throw Error(fmt::format("cannot stage the output folder '{}' in '{}': {}", folder.string(), parent.string(),
                            std::strerror(err)));
  }
  stage_ = stage;
  struct stat st {};
  if (::stat(folder_.c_str(), &st) == 0) ::chmod(stage_.c_str(), st.st_mode & 07777);
}

StagedFolder::~StagedFolder() {
  if (!published_ && !stage_.empty()) restore_and_remove(stage_, folder_, owned_);
  if (!published_ && created_) ::rmdir(folder_.c_str());  // made for this writer, still empty: as it was
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

fs::path StagedFolder::staged(const std::string& name) const { return stage_ / name; }

fs::path StagedFolder::published(const std::string& name) const { return folder_ / name; }

void StagedFolder::publish() {
  std::error_code ec;
  std::vector<fs::path> kept;
  for (const fs::directory_entry& e : fs::directory_iterator(folder_, ec))
    if (!owned_.contains(e.path().filename().string())) kept.push_back(e.path());
  if (ec) throw Error(fmt::format("cannot read the output folder '{}': {}", folder_.string(), ec.message()));
  for (const fs::path& p : kept) {
    const fs::path into = stage_ / p.filename();
    if (::rename(p.c_str(), into.c_str()) != 0)
      throw Error(fmt::format("cannot keep '{}' in the new output: {}", p.string(), std::strerror(errno)));
  }
  if (::renameat2(AT_FDCWD, stage_.c_str(), AT_FDCWD, folder_.c_str(), RENAME_EXCHANGE) != 0) {
    if (errno != EINVAL && errno != ENOSYS)
      throw Error(fmt::format("cannot replace the output folder '{}': {}", folder_.string(), std::strerror(errno)));
    // A file system without the exchange: move the old folder aside, then the stage in. The
    // folder is missing for an instant but never mixed.
    std::string aside = (folder_.parent_path() / (stage_prefix(folder_) + "XXXXXX")).string();
    if (::mkdtemp(aside.data()) == nullptr || ::rename(folder_.c_str(), aside.c_str()) != 0)
      throw Error(fmt::format("cannot replace the output folder '{}': {}", folder_.string(), std::strerror(errno)));
    if (::rename(stage_.c_str(), folder_.c_str()) != 0) {
      const int err = errno;
      ::rename(aside.c_str(), folder_.c_str());
      throw Error(fmt::format("cannot replace the output folder '{}': {}", folder_.string(), std::strerror(err)));
    }
    stage_ = aside;
  }
  published_ = true;
  fs::remove_all(stage_, ec);  // the earlier contents, swapped out
}

}  // namespace sense
