# libsense-engine.so: the core. The only component that links BuDDy.
find_package(fmt REQUIRED)
find_package(muparser REQUIRED)
find_package(ZLIB REQUIRED)

configure_file(src/version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/generated/sense/version.hpp" @ONLY)

add_library(sense_engine SHARED
  src/abstraction.cpp
  src/acceptance.cpp
  src/automaton_objective.cpp
  src/automaton_product.cpp
  src/progress.cpp
  src/archive.cpp
  src/boolean_netlist.cpp
  src/codegen_model.cpp
  src/codegen_vectors.cpp
  src/artifact_files.cpp
  src/atomic_file.cpp
  src/staged_folder.cpp
  src/context.cpp
  src/error.cpp
  src/controller.cpp
  src/controller_queries.cpp
  src/delay_bounds.cpp
  src/explicit_system.cpp
  src/expression_plant.cpp
  src/game.cpp
  src/graph_export.cpp
  src/graph_source.cpp
  src/graph_writers.cpp
  src/grid.cpp
  src/hoa.cpp
  src/huge_pages.cpp
  src/layout.cpp
  src/log.cpp
  src/ltl_formula.cpp
  src/ltl_translation.cpp
  src/memory.cpp
  src/ncs_builder.cpp
  src/ncs_model.cpp
  src/observability.cpp
  src/omega_automaton.cpp
  src/zielonka_tree.cpp
  src/ncs_state.cpp
  src/ncs_structure.cpp
  src/network.cpp
  src/actuator.cpp
  src/simulation.cpp
  src/options.cpp
  src/parity_game.cpp
  src/pipeline.cpp
  src/simulate_stage.cpp
  src/plant_boxes.cpp
  src/plant_graph.cpp
  src/plant_model.cpp
  src/plant_shards.cpp
  src/plugin_interfaces.cpp
  src/plugin_registry.cpp
  src/problem.cpp
  src/relation.cpp
  src/remote_controller.cpp
  src/set.cpp
  src/synthesis.cpp
  src/text_values.cpp
  src/transfer.cpp
  src/verification.cpp
  src/detail/bdd_walk.cpp
  src/detail/explicit_arena.cpp
  src/detail/truth_table.cpp
  src/detail/box_terms.cpp
  src/detail/slot_pairs.cpp
  src/detail/space_codec.cpp
  src/detail/text_file.cpp
)
add_library(sense::engine ALIAS sense_engine)
set_target_properties(sense_engine PROPERTIES
  OUTPUT_NAME sense-engine
  EXPORT_NAME engine
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(sense_engine
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/plugins/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sense_engine
  PUBLIC buddy::buddy Boost::headers nlohmann_json::nlohmann_json Eigen3::Eigen ${CMAKE_DL_LIBS}
  PRIVATE fmt::fmt muparser::muparser tomlplusplus::tomlplusplus ZLIB::ZLIB)
# Boost.DLL with std::filesystem, the same in every translation unit (host and plugins).
target_compile_definitions(sense_engine PUBLIC BOOST_DLL_USE_STD_FS)

install(TARGETS sense_engine EXPORT senseTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/sense DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/plugins/include/sense DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/generated/sense/version.hpp" DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sense)
