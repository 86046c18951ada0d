#include <sense/error.hpp>

namespace sense {

Error::Error(const std::string& message, ErrorCategory category) : std::runtime_error(message), category_(category) {}
Error::~Error() = default;

BddError::BddError(int code, const std::string& message, ErrorCategory category)
    : Error(message, category), code_(code) {}
BddError::~BddError() = default;

int exit_code_for(ErrorCategory category) noexcept {
  switch (category) {
    case ErrorCategory::input:
    case ErrorCategory::resource: return 1;
    case ErrorCategory::usage: return 2;
    case ErrorCategory::internal: return 3;
  }
  return 3;
}

}  // namespace sense
