#pragma once
// The terminal's progress line (progress.cpp), erased before any other message
// reaches stderr (log.cpp) so that the two never share a line.
namespace sense::detail {

void erase_progress_line();

}  // namespace sense::detail
