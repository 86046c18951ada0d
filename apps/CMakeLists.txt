add_subdirectory(report)
add_subdirectory(sense-engine)
