# Small command-line tools that generate assets and data sets, collect results and check regressions; built
# into build/bin. The last two need no simulation, so they are built (and tested) without ANDP_BUILD_SIM too.

# The thresholds file of the regression check, parsed and validated (a library so that fuzz/ can call it).
add_library(andp_thresholds STATIC regression_thresholds.cpp)
target_include_directories(andp_thresholds PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(andp_thresholds PUBLIC andp_common)

# Collects results/*/*.json into results/README.md.
add_executable(collect_results collect_results.cpp)
target_link_libraries(collect_results PRIVATE andp CLI11::CLI11)
set_target_properties(collect_results PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# CI regression check of stability metrics against benchmarks/regression_thresholds.json.
add_executable(check_regression check_regression.cpp)
target_link_libraries(check_regression PRIVATE andp_thresholds CLI11::CLI11)
set_target_properties(check_regression PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

if(NOT ANDP_BUILD_SIM)
  return()
endif()

add_executable(make_sign_textures make_sign_textures.cpp)
target_link_libraries(make_sign_textures PRIVATE andp_sim CLI11::CLI11)
set_target_properties(make_sign_textures PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# Code that needs both the learner's data formats (andp, andp_images) and the simulation (andp_sim): the
# data-set recorder.
add_library(andp_tools STATIC multitask_dataset.cpp)
target_include_directories(andp_tools PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(andp_tools PUBLIC andp andp_images andp_sim)

add_executable(make_multitask_dataset make_multitask_dataset.cpp)
target_link_libraries(make_multitask_dataset PRIVATE andp_tools CLI11::CLI11)
set_target_properties(make_multitask_dataset PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
