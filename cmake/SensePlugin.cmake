# sense_add_plugin(<kind> <name> <sources>...): a plugin shared object
# libsense-<kind>-<name>.so for the plugin directory of the build tree
# (<build>/lib/sense/plugins, found by the engine next to itself) and of the
# installation (<libdir>/sense/plugins).
function(sense_add_plugin kind name)
  set(target sense-${kind}-${name})
  add_library(${target} MODULE ${ARGN})
  target_link_libraries(${target} PRIVATE sense::engine)
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    OUTPUT_NAME sense-${kind}-${name}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib/sense/plugins")
  # Without STB_GNU_UNIQUE symbols the library really unloads when its last
  # user goes, so lifetime bugs show up in tests instead of hiding (a GCC flag:
  # clang emits no such symbols).
  target_compile_options(${target} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fno-gnu-unique>)
  install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/sense/plugins)
endfunction()
