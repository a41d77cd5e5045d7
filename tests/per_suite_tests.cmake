# Read by ctest (TEST_INCLUDE_FILES) for each PER_SUITE group of
# tests/CMakeLists.txt: lists the gtest tests that the group's filter selects
# and adds one ctest test per gtest suite, which runs exactly those tests of
# the suite in one process. Set by the caller: exe, group, filter, labels,
# timeout, cost, env, all_skipped.
if(NOT EXISTS "${exe}")
  add_test("${group}_NOT_BUILT" "${exe}")
  return()
endif()
execute_process(COMMAND "${exe}" --gtest_list_tests "--gtest_filter=${filter}"
                OUTPUT_VARIABLE listing ERROR_VARIABLE listing_err RESULT_VARIABLE listing_status TIMEOUT 60)
if(NOT listing_status EQUAL 0)
  message(WARNING "${exe} --gtest_list_tests failed (${listing_status}): ${listing_err}")
  add_test("${group}_listing_failed" "${exe}" --gtest_list_tests "--gtest_filter=${filter}")
  return()
endif()
# gtest lists "Suite." (parameterized: "Instance/Suite.", typed: "Suite/0.  #
# TypeParam = ...") and then each test indented by two spaces ("Name" or
# "Name/0  # GetParam() = ...").
string(REPLACE ";" "\\;" listing "${listing}")
string(REPLACE "\n" ";" lines "${listing}")
set(suites "")
set(suite "")
foreach(line IN LISTS lines)
  if(line MATCHES "^([^ ]+)\\.( .*)?$")
    set(suite "${CMAKE_MATCH_1}")
    list(APPEND suites "${suite}")
    set("tests_${suite}" "")
  elseif(suite AND line MATCHES "^  ([^ ]+)")
    list(APPEND "tests_${suite}" "${suite}.${CMAKE_MATCH_1}")
  endif()
endforeach()
if(NOT suites)
  add_test("${group}_matches_no_test" "${CMAKE_COMMAND}" -E false)
  return()
endif()
foreach(suite IN LISTS suites)
  list(JOIN "tests_${suite}" ":" suite_filter)
  add_test("${suite}" "${exe}" --gtest_brief=1 "--gtest_filter=${suite_filter}")
  set_tests_properties("${suite}" PROPERTIES LABELS "${labels}" TIMEOUT "${timeout}" COST "${cost}"
    ENVIRONMENT "${env}" SKIP_REGULAR_EXPRESSION "${all_skipped}"
    FAIL_REGULAR_EXPRESSION " 0 tests from 0 test suites ran")
endforeach()
