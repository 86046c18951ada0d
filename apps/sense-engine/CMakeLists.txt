# sense-engine: the CLI, thin over the engine (one file per subcommand).
find_package(fmt REQUIRED)
add_executable(sense-engine
  main.cpp
  cli.cpp
  command_dump.cpp
  command_set.cpp
  command_abstract.cpp
  command_merge.cpp
  command_plugins.cpp
  command_expand.cpp
  command_synthesize.cpp
  command_verify.cpp
  command_explore.cpp
  command_coverage.cpp
  command_export.cpp
  command_run.cpp
  command_simulate.cpp
  command_codegen.cpp
  stages.cpp
)
target_link_libraries(sense-engine PRIVATE sense_reports sense::engine Boost::program_options fmt::fmt)
install(TARGETS sense-engine RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
