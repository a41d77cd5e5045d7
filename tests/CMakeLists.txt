# One gtest binary from every tests/test_*.cpp; one Google Benchmark binary from bench_*.cpp.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(hairceres_tests ${TEST_SOURCES})
target_link_libraries(hairceres_tests PRIVATE hairceres_report hairceres_solve hairceres_cost hairceres_render GTest::gtest GTest::gtest_main
                                              embree TBB::tbb PkgConfig::OIIO)
target_compile_definitions(hairceres_tests PRIVATE
  HAIRCERES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HAIRCERES_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  HAIRCERES_TEST_CACHE_DIR="${PROJECT_BINARY_DIR}/cache"
  HAIRCERES_CLI="$<TARGET_FILE:hairceres>")
add_dependencies(hairceres_tests hairceres)
include(GoogleTest)
gtest_discover_tests(hairceres_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "HAIRCERES_CACHE_DIR=${PROJECT_BINARY_DIR}/cache")

file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(BENCH_SOURCES)
  add_executable(hairceres_bench ${BENCH_SOURCES})
  target_link_libraries(hairceres_bench PRIVATE hairceres_report hairceres_solve hairceres_cost hairceres_render benchmark::benchmark
                                                embree TBB::tbb)
  target_compile_definitions(hairceres_bench PRIVATE
    HAIRCERES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HAIRCERES_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  # CI runs the benchmarks only as a smoke test.
  add_test(NAME benchmark_smoke COMMAND hairceres_bench --benchmark_min_time=0.01)
  set_tests_properties(benchmark_smoke PROPERTIES
    ENVIRONMENT "HAIRCERES_CACHE_DIR=${PROJECT_BINARY_DIR}/cache")
endif()
