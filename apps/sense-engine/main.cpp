#include "cli.hpp"

int main(int argc, char** argv) { return sense::cli::main(argc, argv); }
