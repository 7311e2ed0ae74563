# Read by ctest after the GoogleTest binaries' discovered tests (tests/CMakeLists.txt appends it to
# TEST_INCLUDE_FILES): gives each the label of its area and of its kind. gtest_discover_tests cannot pass a
# list of labels itself (CMake issue 17812).
foreach(_t IN LISTS andp_tests_TESTS bench_support_tests_TESTS)
  set_tests_properties("${_t}" PROPERTIES LABELS "andp;unit")
endforeach()
foreach(_t IN LISTS sim_tests_TESTS)
  set_tests_properties("${_t}" PROPERTIES LABELS "sim;unit")
endforeach()
# The command line run as a user runs it.
foreach(_t IN LISTS cli_kinds_tests_TESTS)
  set_tests_properties("${_t}" PROPERTIES LABELS "cli;e2e")
endforeach()
