#pragma once
// Transparent huge pages for the process's heap. The BDD node table and the
// explicit tables of the counts are hundreds of megabytes touched once: with
// 4 KiB pages the page faults cost as much as the work (Table 1, Inver: 2.1 to
// 3.1 s a cell with them, 1.1 to 1.7 s without; docs/performance.md). glibc
// reads its malloc tunables only at start-up, so this re-executes the program
// once with GLIBC_TUNABLES=glibc.malloc.hugetlb=1 added.
//
// Nothing happens when SENSE_HUGE_PAGES=0, when the tunable is already set,
// when the kernel has transparent huge pages off, or in sanitizer builds; if
// the re-execution fails the program simply goes on as it is.
#include <sense/export.hpp>

namespace sense {

SENSE_API void use_huge_pages(char** argv) noexcept;

}  // namespace sense
