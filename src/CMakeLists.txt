# The solver as a library: the experiment and its target cache, LM, Adam, the
# uncertainty, the probe, the final evaluation and the run record.
file(GLOB SOLVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/solve/*.cpp)
add_library(hairceres_solve STATIC ${SOLVE_SOURCES})
target_include_directories(hairceres_solve PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hairceres_solve PUBLIC hairceres_cost hairceres_render Ceres::ceres nlohmann_json::nlohmann_json
                                      PRIVATE TBB::tbb)
target_compile_definitions(hairceres_solve PRIVATE HAIRCERES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hairceres_precompile(hairceres_solve <ceres/ceres.h>)

# The reports: HTML pages, SVG plots, compare and sweep.
file(GLOB REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cpp)
add_library(hairceres_report STATIC ${REPORT_SOURCES})
target_link_libraries(hairceres_report PUBLIC hairceres_solve)
hairceres_precompile(hairceres_report)

# The command line: flags (CLI11) and subcommands, composing the libraries.
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(hairceres ${CLI_SOURCES})
target_link_libraries(hairceres PRIVATE hairceres_report hairceres_solve CLI11::CLI11 PkgConfig::OIIO)
hairceres_precompile(hairceres <CLI/CLI.hpp>)
hairceres_unity(hairceres)
