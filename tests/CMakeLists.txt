# tests/ mirrors src/: one GoogleTest binary per library, test files globbed.
file(GLOB_RECURSE ANDP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/andp/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
add_executable(andp_tests ${ANDP_TEST_SOURCES})
target_include_directories(andp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The LASA loader tests write synthetic MAT files with libmatio.
target_link_libraries(andp_tests PRIVATE andp andp_images andp_plot andp_lasa GTest::gtest_main GTest::gmock
                      PkgConfig::MATIO)
if(ANDP_SANITIZE)
  # A sanitized process takes about 1 s to start and rebuilds the shared fixtures (trained models) each time:
  # two processes (GoogleTest shards, for ctest -j2) instead of one per test (the ctest took 384 s, now 122 s).
  foreach(shard 0 1)
    add_test(NAME andp_tests_shard_${shard} COMMAND andp_tests)
    set_tests_properties(andp_tests_shard_${shard} PROPERTIES LABELS "andp;unit"
                         ENVIRONMENT "GTEST_TOTAL_SHARDS=2;GTEST_SHARD_INDEX=${shard}")
  endforeach()
else()
  gtest_discover_tests(andp_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS andp)
endif()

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

# The experiments' result tables (benchmarks/support), built with the drivers.
if(TARGET andp_bench_support)
  add_executable(bench_support_tests ${CMAKE_CURRENT_SOURCE_DIR}/bench/results_test.cpp
                                     ${CMAKE_CURRENT_SOURCE_DIR}/bench/driver_test.cpp)
  target_link_libraries(bench_support_tests PRIVATE andp_bench_support GTest::gtest_main)
  gtest_discover_tests(bench_support_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS andp)
endif()

# End-to-end tests of drivers, run as a user runs them (scripts in tests/bench). They lived in
# benchmarks/CMakeLists.txt, before enable_testing(), where CMake ignored them.
if(TARGET driver_lasa)
  add_test(NAME driver_lasa_shard_merge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/shard_merge_test.sh
           $<TARGET_FILE:driver_lasa> ${PROJECT_SOURCE_DIR})
  add_test(NAME driver_lasa_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench/lasa_driver_test.sh
                                               $<TARGET_FILE:driver_lasa>)
  add_test(NAME driver_stability_sweep_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench/stability_sweep_test.sh $<TARGET_FILE:driver_stability_sweep>)
  set_tests_properties(driver_lasa_end_to_end driver_lasa_shard_merge driver_stability_sweep_end_to_end PROPERTIES LABELS bench TIMEOUT 300)
endif()

# The command line is tested as a user runs it: scripts in tests/cli.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh)
  add_test(NAME cli_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:andp_cli>)
endif()
# Every command block of the README: run here (the worked example, its shown output, the Python example) or
# by the test its marker names (tests/readme/readme_test.py).
# Label readme: the sanitizer run leaves it out (its -O1 portable build prints other last digits).
if(TARGET andp_python)
  set(ANDP_README_PYTHON_PATH ${PROJECT_BINARY_DIR}/python)
  set(ANDP_README_PYTHON ${Python3_EXECUTABLE})
elseif(EXISTS /usr/bin/python3)
  # Debian's interpreter, which has the packages install_deps.sh installs (pytest): not another python3
  # earlier on PATH (pyenv, a virtualenv), as for the Python package.
  set(ANDP_README_PYTHON /usr/bin/python3)
else()
  find_program(ANDP_README_PYTHON python3 REQUIRED)
endif()
add_test(NAME readme_commands
         COMMAND ${ANDP_README_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readme/readme_test.py --source
                 ${PROJECT_SOURCE_DIR} --andp $<TARGET_FILE:andp_cli> --python-path "${ANDP_README_PYTHON_PATH}")
set_tests_properties(readme_commands PROPERTIES LABELS readme TIMEOUT 900)

# `andp train` for every kind of demo file (image column, orientation columns), run as a user runs it; the
# test writes its PNGs with OpenCV and reads the model files back with the library.
add_executable(cli_kinds_tests ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_kinds_test.cpp)
target_link_libraries(cli_kinds_tests PRIVATE andp GTest::gtest_main ${OpenCV_LIBS})
target_include_directories(cli_kinds_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(cli_kinds_tests PRIVATE ANDP_CLI_PATH="$<TARGET_FILE:andp_cli>")
add_dependencies(cli_kinds_tests andp_cli)
gtest_discover_tests(cli_kinds_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
# The architecture: the learner's folders, the world and common include only what they may.
add_test(NAME layering COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/layering_test.sh)
# The formatter's pre-commit hook (scripts/hooks).
add_test(NAME pre_commit_hook COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/pre_commit_hook_test.sh
                                         ${PROJECT_SOURCE_DIR})
add_test(NAME collect_results_tool COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/collect_results_test.sh
                                          ${PROJECT_SOURCE_DIR} $<TARGET_FILE:collect_results>)
add_test(NAME check_regression_tool COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_regression_test.sh
         $<TARGET_FILE:check_regression>)
# The reproduction check's comparison (scripts/compare_results.py, run by scripts/reproduce.sh).
add_test(NAME compare_results_tool COMMAND ${ANDP_README_PYTHON} -m pytest -q -p no:cacheprovider
                                           ${CMAKE_CURRENT_SOURCE_DIR}/tools/compare_results_test.py)
if(TARGET driver_shapes_2d)
  add_test(NAME reproduce_script COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/reproduce_test.sh
                                         ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  add_test(NAME driver_shard_merge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/shard_merge_test.sh
           $<TARGET_FILE:driver_shapes_2d> ${PROJECT_SOURCE_DIR})
  add_test(NAME bench_may_shard COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/bench_may_shard_test.sh
           ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:driver_shapes_2d>)
endif()
# driver_shapes_2d --quick --save-models once (a fixture): its saved models must work with the CLI (info,
# eval, plot, check) and its results must draw as vector figures (python/andp_figures, with a fixture in
# every input format and the malformed-input checks).
set(ANDP_FIGURES_TEST_DIR ${PROJECT_BINARY_DIR}/test_figures)
if(TARGET driver_shapes_2d)
  add_test(NAME shapes_2d_quick_output
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench/shapes_2d_quick_output.sh
                   $<TARGET_FILE:driver_shapes_2d> ${ANDP_FIGURES_TEST_DIR})
  set_tests_properties(shapes_2d_quick_output PROPERTIES FIXTURES_SETUP shapes_2d_quick TIMEOUT 600)
  add_test(NAME driver_saved_models COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench/saved_models_test.sh
                                            $<TARGET_FILE:andp_cli> ${ANDP_FIGURES_TEST_DIR}/models)
  set_tests_properties(driver_saved_models PROPERTIES FIXTURES_REQUIRED shapes_2d_quick)
  set(ANDP_FIGURES_QUICK ${ANDP_FIGURES_TEST_DIR}/results)
endif()
# Pure Python: runs without the Python package too (Debian's interpreter, which has its matplotlib).
set(ANDP_FIGURES_PYTHON ${Python3_EXECUTABLE})
if(NOT ANDP_FIGURES_PYTHON)
  find_program(ANDP_FIGURES_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  find_program(ANDP_FIGURES_PYTHON NAMES python3)
endif()
add_test(NAME figures_module COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/figures/figures_test.sh
                                     ${ANDP_FIGURES_PYTHON} ${PROJECT_SOURCE_DIR} "${ANDP_FIGURES_QUICK}")
set_tests_properties(figures_module PROPERTIES SKIP_RETURN_CODE 77 LABELS python TIMEOUT 300)
if(TARGET driver_shapes_2d)
  set_tests_properties(figures_module PROPERTIES FIXTURES_REQUIRED shapes_2d_quick)
endif()
# Sweeps on Slurm (scripts/slurm): the submission plan without Slurm, and end to end on a single-node Slurm
# the test brings up itself (as root it installs Debian's packages; it skips where it cannot run).
if(TARGET driver_stability_sweep)
  add_test(NAME slurm_submit_plan COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_submit_plan_test.sh
           ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:driver_stability_sweep>)
  add_test(NAME slurm_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_sweep_test.sh
           ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:driver_stability_sweep>)
  set_tests_properties(slurm_submit_plan PROPERTIES LABELS slurm)
  set_tests_properties(slurm_sweep PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# The pouring experiment end to end in its quick setting (12 spheres, 2 replicates, short training): every
# ANDP rollout must converge (within 10 mm / 2 deg after 15 s: quick training leaves it slower, measured
# 1.3 and 5.4 mm) and put at least 75 % of the spheres into the bowl (measured 100 % and 100 %).
if(ANDP_BUILD_SIM AND ANDP_BUILD_BENCHMARKS)
  add_test(NAME pouring_quick
           COMMAND driver_sim_pouring --quick --no-video --verbose 0 --out ${CMAKE_BINARY_DIR}/test_pouring
                   --require-fraction 0.75 --require-converged --converge-mm 10)
  set_tests_properties(pouring_quick PROPERTIES LABELS sim TIMEOUT 300)
  add_test(NAME pouring_sweep_table COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench/pouring_sweep_table.sh
                                            $<TARGET_FILE:driver_sim_pouring> ${ANDP_README_PYTHON})
  set_tests_properties(pouring_sweep_table PROPERTIES LABELS sim TIMEOUT 300)
  add_test(NAME pouring_demos_option COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench/pouring_demos_option.sh
                                             $<TARGET_FILE:driver_sim_pouring> ${ANDP_README_PYTHON})
  set_tests_properties(pouring_demos_option PROPERTIES LABELS sim TIMEOUT 60)
endif()

# The Python package (python/), as a user imports it from the build tree.
if(TARGET andp_python)
  add_test(NAME python_package COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                                       ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_package PROPERTIES ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
                                                 LABELS python TIMEOUT 600)
endif()
# cmake --install, then a robot controller built out of tree against the installed package (examples/).
add_test(NAME install_and_control_loop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} "${Python3_EXECUTABLE}")
set_tests_properties(install_and_control_loop PROPERTIES LABELS install TIMEOUT 900)

# Labels by kind, beside those by area: unit (GoogleTest in one process, labelled by
# label_discovered_tests.cmake), e2e (a program or script run as a user runs it), slurm (also e2e) and slow
# (20 s or more). `ctest -L unit` is the fast loop (scripts/test.sh --fast); `ctest -LE slow` leaves out the
# long ones.
set(ANDP_E2E_TESTS
    driver_lasa_shard_merge driver_lasa_end_to_end driver_stability_sweep_end_to_end cli_end_to_end
    readme_commands layering pre_commit_hook collect_results_tool check_regression_tool compare_results_tool reproduce_script
    driver_shard_merge bench_may_shard shapes_2d_quick_output driver_saved_models figures_module slurm_submit_plan
    slurm_sweep pouring_quick pouring_sweep_table pouring_demos_option python_package install_and_control_loop)
# Measured at 20-45 s each on 2 cores (ctest -j2, 2026-12-25); the whole suite took 167 s there.
set(ANDP_SLOW_TESTS slurm_sweep slurm_submit_plan driver_shard_merge cli_end_to_end reproduce_script figures_module
                    install_and_control_loop)
foreach(t IN LISTS ANDP_E2E_TESTS)
  if(TEST ${t})
    set_property(TEST ${t} APPEND PROPERTY LABELS e2e)
  endif()
endforeach()
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/label_discovered_tests.cmake)
foreach(t IN LISTS ANDP_SLOW_TESTS)
  if(TEST ${t})
    set_property(TEST ${t} APPEND PROPERTY LABELS slow)
  endif()
endforeach()
