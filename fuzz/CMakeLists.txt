# libFuzzer targets for the readers of files a user hands the project (scripts/fuzz.sh builds and runs them;
# ANDP_BUILD_FUZZERS=ON, clang). Seeds and every crash found so far are in corpus/<target without fuzz_>/.
foreach(target fuzz_demo_csv fuzz_model_json fuzz_thresholds)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
target_link_libraries(fuzz_demo_csv PRIVATE andp)
target_link_libraries(fuzz_model_json PRIVATE andp)
target_link_libraries(fuzz_thresholds PRIVATE andp_thresholds)
add_custom_target(fuzzers DEPENDS fuzz_demo_csv fuzz_model_json fuzz_thresholds)
