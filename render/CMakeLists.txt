# The render library: grooms, Embree scene, the fur BCSDF, medulla profiles, path tracer.
file(GLOB RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hairceres_render STATIC ${RENDER_SOURCES})
target_include_directories(hairceres_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hairceres_render PUBLIC Eigen3::Eigen Ceres::ceres glog::glog
                                              nlohmann_json::nlohmann_json Threads::Threads
                                       PRIVATE embree TBB::tbb PkgConfig::OIIO)
hairceres_precompile(hairceres_render)
