# Code-generation plugins (DESIGN.md 7; docs/codegen.md), one .so each. The
# helpers in common/ are compiled into each backend: none depends on another.
find_package(fmt REQUIRED)
function(sense_add_backend name)
  sense_add_plugin(backend ${name} ${ARGN})
  target_include_directories(sense-backend-${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(sense-backend-${name} PRIVATE fmt::fmt)
endfunction()
sense_add_backend(c c.cpp)
sense_add_backend(cpp cpp.cpp)
sense_add_backend(verilog verilog.cpp)
sense_add_backend(vhdl vhdl.cpp)
sense_add_backend(c-lut c_lut.cpp)
# The helpers are part of the SDK for out-of-tree backends: <sense/backends/common/...>.
install(DIRECTORY common/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sense/backends/common FILES_MATCHING PATTERN "*.hpp")
