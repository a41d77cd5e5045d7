cmake_minimum_required(VERSION 3.18)
project(hairceres VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter -fno-math-errno)

# Sanitize: the test suite under AddressSanitizer and UndefinedBehaviorSanitizer
# (scripts/sanitize.sh). -O1 and line tables only (-g1: file:line in reports)
# keep it fast enough; any UB report is fatal.
set(HAIRCERES_SANITIZE_FLAGS "-O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all")
set(CMAKE_CXX_FLAGS_SANITIZE "${HAIRCERES_SANITIZE_FLAGS}" CACHE STRING "Flags of the Sanitize build type")
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "${HAIRCERES_SANITIZE_FLAGS}" CACHE STRING "Link flags of the Sanitize build type")
# libFuzzer targets for the file parsers (tests/fuzz, scripts/fuzz.sh): clang only.
option(HAIRCERES_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(HAIRCERES_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HAIRCERES_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(glog REQUIRED)
find_package(Ceres REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
# OpenImageIO's CMake config references a missing opencv4 include dir; use pkg-config.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(Threads REQUIRED)

add_subdirectory(render)
add_subdirectory(cost)
add_subdirectory(src)

option(HAIRCERES_BUILD_TESTS "Build the tests and benchmarks" ON)
if(HAIRCERES_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
endif()
if(HAIRCERES_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
