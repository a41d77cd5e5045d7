# The cost library: parameter block, bounds, Ceres cost functions, pixel sampling.
file(GLOB COST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hairceres_cost STATIC ${COST_SOURCES})
target_include_directories(hairceres_cost PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hairceres_cost PUBLIC hairceres_render Ceres::ceres nlohmann_json::nlohmann_json)
hairceres_precompile(hairceres_cost)
