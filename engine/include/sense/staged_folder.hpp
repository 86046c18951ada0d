#pragma once
// An output folder that several files make up together (the artifacts of `run`):
// written into a stage beside it and swapped in whole, so that a crash, a kill or a
// second writer never leaves files of two runs side by side (docs/cli.md, "Output
// folders").
#include <sense/export.hpp>

#include <filesystem>
#include <set>
#include <string>

namespace sense {

class SENSE_API StagedFolder {
 public:
  // Creates `folder` if it is missing and locks it: a second writer gets a sense::Error
  // at once instead of waiting. Stages that a killed writer left beside it are removed
  // (entries of the folder's own that a kill stranded in one are moved back first).
  // `owned` names the files this writer makes; every other entry of the folder (a
  // simulation folder a user put there, say) is kept across publish().
  StagedFolder(const std::filesystem::path& folder, std::set<std::string> owned);
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  // Not published: the stage is removed and the folder is as it was (gone again if this
  // writer created it).
  ~StagedFolder();

  // Where to write the owned file `name` before publish().
  std::filesystem::path staged(const std::string& name) const;
  // Where the owned file `name` is after publish().
  std::filesystem::path published(const std::string& name) const;

  // Makes the folder hold exactly the staged files plus the entries that are not owned,
  // in one atomic exchange of directories (renameat2), so that an owned file of an
  // earlier writer that this one did not make is gone too.
  void publish();

 private:
  std::filesystem::path folder_;  // absolute, symbolic links resolved
  std::filesystem::path stage_;
  std::set<std::string> owned_;
  int lock_fd_ = -1;
  bool created_ = false;  // the folder did not exist: removed again if nothing is published
  bool published_ = false;
};

}  // namespace sense
