# tests/ mirrors src/: one GoogleTest binary per library, test files globbed.
file(GLOB ANDP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/andp/*.cpp)
add_executable(andp_tests ${ANDP_TEST_SOURCES})
target_link_libraries(andp_tests PRIVATE andp GTest::gtest_main GTest::gmock)
gtest_discover_tests(andp_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS andp)

if(ANDP_BUILD_SIM)
  file(GLOB SIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
  if(SIM_TEST_SOURCES)
    add_executable(sim_tests ${SIM_TEST_SOURCES})
    target_link_libraries(sim_tests PRIVATE andp_sim GTest::gtest_main)
    # The data-set recorder (src/tools) is tested here: it is simulation output read back by the learner.
    if(TARGET andp_tools)
      target_link_libraries(sim_tests PRIVATE andp_tools)
    endif()
    gtest_discover_tests(sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim)
  endif()
endif()

# The command line is tested as a user runs it: scripts in tests/cli.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh)
  add_test(NAME cli_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:andp_cli>)
endif()
