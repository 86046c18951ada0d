#pragma once
// The one exception type that crosses module boundaries. Anything a user or a
// plugin can cause is reported as a sense::Error; its category decides the CLI
// exit code (docs/cli.md).
#include <sense/export.hpp>

#include <stdexcept>
#include <string>

namespace sense {

enum class ErrorCategory {
  input,  // bad input: malformed or foreign file, bad parameters (exit 1)
  usage,  // the command line itself is wrong (exit 2)
  resource,  // memory or BDD node limits (exit 1: the input is too large)
  internal,  // a bug in sense or a plugin (exit 3)
};

class SENSE_API Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, ErrorCategory category = ErrorCategory::input);
  ~Error() override;
  ErrorCategory category() const noexcept { return category_; }

 private:
  ErrorCategory category_;
};

// An error raised by BuDDy through the engine's error hook; code is BuDDy's
// negative error number (BDD_NODENUM, BDD_MEMORY, ...).
class SENSE_API BddError : public Error {
 public:
  BddError(int code, const std::string& message, ErrorCategory category);
  ~BddError() override;
  int code() const noexcept { return code_; }

 private:
  int code_;
};

SENSE_API int exit_code_for(ErrorCategory category) noexcept;

}  // namespace sense
