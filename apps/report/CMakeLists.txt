# What the command-line tools share: plain-text tables, set pictures, and the
# trace and picture of closed-loop runs (sense-engine, sense-ns3).
find_package(fmt REQUIRED)
add_library(sense_reports STATIC text.cpp simulation_report.cpp)
target_include_directories(sense_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sense_reports PUBLIC sense::engine fmt::fmt)
