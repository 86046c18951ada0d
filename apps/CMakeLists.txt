add_subdirectory(sense-engine)
