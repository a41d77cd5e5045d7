file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(hairceres ${CLI_SOURCES})
target_link_libraries(hairceres PRIVATE hairceres_cost hairceres_render CLI11::CLI11 PkgConfig::OIIO)
target_compile_definitions(hairceres PRIVATE HAIRCERES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
