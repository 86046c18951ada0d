#include "cli.hpp"

#include <sense/huge_pages.hpp>

int main(int argc, char** argv) {
  sense::use_huge_pages(argv);
  return sense::cli::main(argc, argv);
}
