# One gtest binary from every tests/test_*.cpp; one Google Benchmark binary from bench_*.cpp.
#
# Test tiers: every ctest test has exactly one of the labels
#   unit  fast tests of the libraries (no CLI): every gtest test that no group
#         below names, so a new test or test file lands here by default;
#   slow  long Monte Carlo and table sweeps (the medulla simulation, the BCSDF's
#         Monte Carlo checks; seconds in Release, minutes under ASan) and the
#         benchmarks' smoke run;
#   e2e   tests that run the hairceres CLI end to end: estimates, reports,
#         Ctrl-C, bad input through the CLI.
# The tests that scripts/sanitize.sh runs by default under ASan+UBSan also carry
# the label `sanitize`: the unit tier and the CLI's quick error paths.
#   ctest --test-dir build -j2            everything (CI)
#   ctest --test-dir build -L unit        one tier (or -L slow, -L e2e; -LE e2e: all but the CLI)
#   ctest --test-dir build -L sanitize    what scripts/sanitize.sh runs by default (there in one ASan process per core)
#   ctest --test-dir build --print-labels
# Each group below is one gtest filter with its labels and its ctest TIMEOUT
# (seconds, per test). The times quoted are Release, as `ctest -j2` ran them on
# the 2-core machine while other builds shared it (load 5; a second run at load
# 8-10 took up to 1.8 times as long); the timeouts are at least 4 times the
# slowest test of the group in that slower run. They are sized for Release:
# the Sanitize build runs through scripts/sanitize.sh, not ctest.

# The libraries the test binaries link (the CLI's libraries go here too).
set(HAIRCERES_TEST_LIBS hairceres_report hairceres_solve hairceres_cost hairceres_render)

# A synthetic photograph from a render (exposure, sensor noise, 8-bit sRGB,
# clutter and its mask), for the photo-fitting test and measurements.
add_executable(hairceres_make_photo make_photo.cpp)
target_link_libraries(hairceres_make_photo PRIVATE hairceres_render)

file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(hairceres_tests ${TEST_SOURCES})
target_link_libraries(hairceres_tests PRIVATE ${HAIRCERES_TEST_LIBS} GTest::gtest GTest::gtest_main
                                              embree TBB::tbb PkgConfig::OIIO)
target_compile_definitions(hairceres_tests PRIVATE
  HAIRCERES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HAIRCERES_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  HAIRCERES_TEST_CACHE_DIR="${PROJECT_BINARY_DIR}/cache"
  HAIRCERES_CLI="$<TARGET_FILE:hairceres>"
  HAIRCERES_MAKE_PHOTO="$<TARGET_FILE:hairceres_make_photo>")
# The e2e tests spawn the CLI (and the photo maker).
add_dependencies(hairceres_tests hairceres hairceres_make_photo)
hairceres_precompile(hairceres_tests <gtest/gtest.h>)
hairceres_unity(hairceres_tests)
include(GoogleTest)

# hairceres_test_group(NAME LABELS label... TIMEOUT seconds FILTER gtest-filter [COST seconds]
#                      [ONE_PROCESS | PER_SUITE])
# registers the gtest tests that FILTER selects, one ctest test each
# (gtest_discover_tests, names without parameter values); with ONE_PROCESS
# a single ctest test NAME that runs them all in one process, for tests that
# share what they build once per process; with PER_SUITE one ctest test per
# gtest suite (named after the suite, e.g. BcsdfSampling or Scene/SceneErrors),
# running the suite's selected tests in one process: the binary's start (0.4 s
# of CPU: it loads 270 shared libraries) is then paid once per suite, not once
# per test. A ONE_PROCESS or PER_SUITE test counts as skipped only when every
# test in it skipped (a partial skip passes; its output names the skipped
# test). A group whose filter selects no test becomes a failing test
# NAME_matches_no_test. COST (a test's typical time) makes ctest start the long
# tests first on a build folder that has not recorded their times yet.
set(HAIRCERES_TEST_LABELS_FILE ${CMAKE_CURRENT_BINARY_DIR}/hairceres_test_labels.cmake)
file(WRITE ${HAIRCERES_TEST_LABELS_FILE} "# Written by tests/CMakeLists.txt: the labels of the discovered tests.\n")
# gtest's brief summary when every test that ran skipped and none failed (a
# failure's list follows the SKIPPED line, so the output would not end there).
set(HAIRCERES_ALL_SKIPPED "\\[  PASSED  \\] 0 tests\\.\n\\[  SKIPPED \\] [0-9]+ tests?\\.\n*$")
function(hairceres_test_group name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "ONE_PROCESS;PER_SUITE" "TIMEOUT;FILTER;COST" "LABELS")
  set(env "HAIRCERES_CACHE_DIR=${PROJECT_BINARY_DIR}/cache")
  if("unit" IN_LIST arg_LABELS AND (arg_ONE_PROCESS OR arg_PER_SUITE))
    # testing::RunCli fails a unit-tier test that runs the CLI (its suite
    # belongs in E2E_SUITES): it would also run under ASan by default.
    list(APPEND env "HAIRCERES_TEST_NO_CLI=1")
  endif()
  if(NOT arg_COST)
    set(arg_COST 0)
  endif()
  if(arg_ONE_PROCESS)
    if(arg_FILTER MATCHES "-")
      # scripts/sanitize.sh joins the groups' filters with ':'.
      message(FATAL_ERROR "hairceres_test_group ${name}: a ONE_PROCESS filter lists tests, it cannot exclude any")
    endif()
    add_test(NAME ${name} COMMAND hairceres_tests --gtest_brief=1 "--gtest_filter=${arg_FILTER}")
    set_tests_properties(${name} PROPERTIES LABELS "${arg_LABELS}" TIMEOUT ${arg_TIMEOUT} COST ${arg_COST}
      ENVIRONMENT "${env}"
      SKIP_REGULAR_EXPRESSION "${HAIRCERES_ALL_SKIPPED}" FAIL_REGULAR_EXPRESSION " 0 tests from 0 test suites ran")
  elseif(arg_PER_SUITE)
    # The suites are known once the binary is built: ctest lists them when it
    # reads the tests (tests/per_suite_tests.cmake).
    set(script ${CMAKE_CURRENT_BINARY_DIR}/hairceres_${name}_suites.cmake)
    string(JOIN "\n" content
      "set(exe [==[$<TARGET_FILE:hairceres_tests>]==])"
      "set(group [==[${name}]==])"
      "set(filter [==[${arg_FILTER}]==])"
      "set(labels [==[${arg_LABELS}]==])"
      "set(timeout ${arg_TIMEOUT})"
      "set(cost ${arg_COST})"
      "set(env [==[${env}]==])"
      "set(all_skipped [==[${HAIRCERES_ALL_SKIPPED}]==])"
      "include([==[${CMAKE_CURRENT_SOURCE_DIR}/per_suite_tests.cmake]==])\n")
    file(GENERATE OUTPUT ${script} CONTENT "${content}")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
  else()
    # gtest_discover_tests' PROPERTIES cannot hold a list (two labels): the
    # labels are set from the file below, once ctest has read the tests.
    gtest_discover_tests(hairceres_tests TEST_FILTER "${arg_FILTER}" TEST_LIST hairceres_${name}_tests
      NO_PRETTY_VALUES DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${arg_TIMEOUT} COST ${arg_COST} ENVIRONMENT "${env}")
    file(APPEND ${HAIRCERES_TEST_LABELS_FILE}
      "if(hairceres_${name}_tests)\n"
      "  set_tests_properties(\${hairceres_${name}_tests} PROPERTIES LABELS \"${arg_LABELS}\")\n"
      "else()\n"
      "  add_test(${name}_matches_no_test \"${CMAKE_COMMAND}\" -E false)\n"
      "endif()\n")
  endif()
endfunction()

# e2e: every gtest suite that runs the CLI.
set(E2E_SUITES
  EstimateTest.*      # estimates, 13-103 s (LmWithoutMedulla... 103 s, AdamStepDecays... 58 s)
  EstimateStart.*     # 25-55 s (AtTheTruthWorks 55 s)
  CompareSeedsReport.* # 25-28 s a run (at load 8-10), three seeds of each solver; shared
  CompareReport.*     # 41-42 s a run, shared by its tests (E2E_SHARED_RUN below)
  SweepReport.*       # 13-19 s a run, shared too
  SuiteReport.*       # suite --quick, run once for both tests
  ReportInterrupt.*   # Ctrl-C during compare and sweep, 5-13 s
  Interrupt.*         # Ctrl-C during render and estimates, 2-7 s
  InterruptPhases.*   # Ctrl-C and SIGTERM at moments of every phase, 4-14 s (85 s in all)
  MemoryCli.*         # refusals, the cap, the estimate against measured peaks: 9-29 s
  ProbeCommand.*      # 2-7 s
  FisherCommand.*     # 1-3 s
  BadInput.*          # 4-16 s
  CliTest.*)          # 2-8 s
# The CLI's error paths and quick interrupts: at most 58 s each under ASan
# (BadInput.BadTargetImages), where they also run by default. The other e2e
# tests run an estimate or a report, minutes under ASan
# (Interrupt.DuringTheFinalEvaluation... 179 s, ProbeCommand.Measures... 71 s).
set(E2E_QUICK
  BadInput.*
  CliTest.*
  FisherCommand.*
  Interrupt.AdamSavesTheBestEstimateSoFar
  Interrupt.DuringTheTargetRenderNothingIsWritten
  ProbeCommand.ASegmentNeedsTwoFilesAndNothingIsWritten)

# slow. The medulla profiles' tests share tables built once per process (six
# builds for the statistical comparisons, a coarse one for the exactness
# checks): 20-22 s each when ctest runs them one per process, 17.5 s all
# together, so they run as one ctest test.
set(SLOW_MEDULLA MedullaProfiles.* MedullaSampling.*)
# Monte Carlo checks of the BCSDF and a dense ray sweep: seconds in Release,
# minutes under ASan, where a path's first pass finds what its thousandth
# would.
set(SLOW_MONTE_CARLO
  BcsdfEnergy.WhiteFurnaceAlbedoIsSumOfAttenuations                # 6.0 s, ASan 135 s
  BcsdfSampling.ImportanceAndUniformEstimatesAgree                 # 5.9 s, ASan 202 s
  BcsdfSampling.DefensiveShareLetsReplaysReachNewScatteredLobes    # 4.0 s, ASan 147 s
  FiberScene.ThinBentFiberHasExactSilhouette)                      # 1.9 s, ASan 146 s

# unit: everything else, one ctest test per gtest suite (PER_SUITE: 52 suites
# for 307 tests; one process per test spent 0.4 s of CPU on each start, 2 min
# of CPU for the tier); under ASan at most 69 s a test
# (PathTracer.DerivativeImages...; FurProblem.BoundsHold... 64 s).

# The report suites whose tests share one run of the report command, made once
# per process (SharedRunTest in test_reports.cpp): one process each, so that
# the run is made once, not once per test (the page test made its own).
set(E2E_SHARED_RUN CompareReport CompareSeedsReport SweepReport SuiteReport)

string(JOIN ":" e2e_suites ${E2E_SUITES})
string(JOIN ":" e2e_quick ${E2E_QUICK})
list(TRANSFORM E2E_SHARED_RUN APPEND ".*" OUTPUT_VARIABLE e2e_shared_run)
string(JOIN ":" e2e_shared_run ${e2e_shared_run})
string(JOIN ":" slow_medulla ${SLOW_MEDULLA})
string(JOIN ":" slow_monte_carlo ${SLOW_MONTE_CARLO})
hairceres_test_group(e2e_long LABELS e2e TIMEOUT 600 COST 30 FILTER "${e2e_suites}-${e2e_quick}:${e2e_shared_run}")
foreach(suite IN LISTS E2E_SHARED_RUN)
  hairceres_test_group(${suite} LABELS e2e TIMEOUT 600 COST 60 ONE_PROCESS FILTER "${suite}.*")
endforeach()
hairceres_test_group(e2e_quick LABELS e2e sanitize TIMEOUT 120 COST 8 FILTER "${e2e_quick}")
hairceres_test_group(medulla_profiles LABELS slow TIMEOUT 300 COST 20 ONE_PROCESS FILTER "${slow_medulla}")
hairceres_test_group(monte_carlo LABELS slow TIMEOUT 120 COST 5 FILTER "${slow_monte_carlo}")
hairceres_test_group(unit LABELS unit sanitize TIMEOUT 180 PER_SUITE
  FILTER "-${e2e_suites}:${slow_medulla}:${slow_monte_carlo}")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${HAIRCERES_TEST_LABELS_FILE})

file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(BENCH_SOURCES)
  add_executable(hairceres_bench ${BENCH_SOURCES})
  target_link_libraries(hairceres_bench PRIVATE ${HAIRCERES_TEST_LIBS} benchmark::benchmark embree TBB::tbb)
  target_compile_definitions(hairceres_bench PRIVATE
    HAIRCERES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HAIRCERES_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  # CI runs the benchmarks only as a smoke test (38 s).
  add_test(NAME benchmark_smoke COMMAND hairceres_bench --benchmark_min_time=0.01)
  set_tests_properties(benchmark_smoke PROPERTIES LABELS slow TIMEOUT 300 COST 38
    ENVIRONMENT "HAIRCERES_CACHE_DIR=${PROJECT_BINARY_DIR}/cache")
endif()

# Fails if a ctest test has no tier label (a test added without one).
add_test(NAME every_test_has_a_tier COMMAND ${CMAKE_CTEST_COMMAND} --test-dir ${PROJECT_BINARY_DIR} -N
                                            -LE "^(unit|slow|e2e)$")
set_tests_properties(every_test_has_a_tier PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "Total Tests: 0")
