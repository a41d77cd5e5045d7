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

# Precompiled headers (clang: the Sanitize build of scripts/sanitize.sh): the
# third-party headers that most files of a target include (Eigen, Ceres' Jet,
# nlohmann/json, glog; CLI11 in the CLI, gtest in the tests) and the standard
# headers they share are parsed once per target, not once per file. Measured
# as CPU time per file (2026-12-17, Sanitize, clang 14): render 64.2 s -> 33.5
# s for its 16 files plus 5.0 s for the header, cost 13.0 -> 2.7 s (4 files)
# plus 5.1 s. With GCC (Release) they pay nothing back: each target's .gch costs
# 9.8-13.6 s of CPU (136 MB) and saves about that much (libraries 275.6 ->
# 231.3 s for 44 files against 40.7 s of .gch; the CLI, whose time is CLI11's
# code generation, about 1 s a file), so GCC builds without them.
# -DHAIRCERES_PCH=OFF builds without them (each file must still include what it
# uses: the Release build checks that).
option(HAIRCERES_PCH "Precompile the heavy third-party headers of each target (clang)" ON)
set(HAIRCERES_PCH_COMMON <vector> <string> <cmath> <algorithm> <filesystem> <sstream> <fstream> <optional>
                         <Eigen/Core> <Eigen/Geometry> <ceres/jet.h> <nlohmann/json.hpp> <glog/logging.h>)
function(hairceres_precompile target)
  if(HAIRCERES_PCH AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    target_precompile_headers(${target} PRIVATE ${HAIRCERES_PCH_COMMON} ${ARGN})
  endif()
endfunction()

# Unity builds of the CLI and the test binary, whose files each spend most of
# their time parsing CLI11, gtest, Ceres and nlohmann/json: batches of 7 files
# share that work. A fresh Release build with -j2 on the 2-core machine
# (2026-12-17, one run each): 408 s file by file, 295 s with these unity
# builds. -DHAIRCERES_UNITY=OFF builds file by file (quicker to rebuild after
# editing one test).
option(HAIRCERES_UNITY "Unity builds of the CLI and the tests" ON)
function(hairceres_unity target)
  if(HAIRCERES_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)
  endif()
endfunction()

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
