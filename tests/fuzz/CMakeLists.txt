# libFuzzer targets, one per parser of user files. The parsers and what they
# call are compiled once more here, with coverage instrumentation
# (-fsanitize=fuzzer-no-link), so that the libraries, the CLI and the test
# suite of the same Sanitize build stay free of it (its hooks live in
# libFuzzer's runtime only).
add_library(hairceres_parsers_fuzz OBJECT
  ${PROJECT_SOURCE_DIR}/render/src/atomic_file.cpp
  ${PROJECT_SOURCE_DIR}/render/src/groom.cpp
  ${PROJECT_SOURCE_DIR}/render/src/groom_io.cpp
  ${PROJECT_SOURCE_DIR}/render/src/groom_procedural.cpp
  ${PROJECT_SOURCE_DIR}/render/src/scene.cpp
  ${PROJECT_SOURCE_DIR}/cost/src/parameter_block.cpp)
target_include_directories(hairceres_parsers_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/render/include
                                                         ${PROJECT_SOURCE_DIR}/cost/include)
target_link_libraries(hairceres_parsers_fuzz PUBLIC Eigen3::Eigen glog::glog nlohmann_json::nlohmann_json)
target_compile_options(hairceres_parsers_fuzz PRIVATE -fsanitize=fuzzer-no-link)

function(add_fuzz_target name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE hairceres_parsers_fuzz)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
add_fuzz_target(fuzz_hair fuzz_groom.cpp)
add_fuzz_target(fuzz_tfx fuzz_groom.cpp)
target_compile_definitions(fuzz_tfx PRIVATE HAIRCERES_FUZZ_TFX)
add_fuzz_target(fuzz_scene fuzz_scene.cpp)
add_fuzz_target(fuzz_params fuzz_params.cpp)
