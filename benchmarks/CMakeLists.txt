# Micro-benchmarks (Google Benchmark, JSON into results/) and experiment drivers (own timing, tables).
# micro_sim*.cpp and micro_render*.cpp benchmark the simulation layer: built only with ANDP_BUILD_SIM.
set(BENCH_OUT ${PROJECT_BINARY_DIR}/bin)
file(GLOB MICRO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro_*.cpp)
foreach(src ${MICRO_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^micro_(sim|render)" AND NOT TARGET andp_sim)
    continue()
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE andp benchmark::benchmark)
  if(TARGET andp_sim)
    target_link_libraries(${name} PRIVATE andp_sim)
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${BENCH_OUT})
endforeach()

# Experiment drivers: driver_<name>.cpp, each on the shared harness in support/ (common options, sharding,
# provenance). Drivers that need the simulator are named driver_sim_*.cpp.
file(GLOB DRIVER_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(andp_bench_support STATIC ${DRIVER_SUPPORT_SOURCES})
target_include_directories(andp_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(andp_bench_support PUBLIC andp andp_plot CLI11::CLI11)
file(GLOB DRIVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/driver_*.cpp)
foreach(src ${DRIVER_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^driver_sim_" AND NOT TARGET andp_sim)
    continue()
  endif()
  # A driver too large for one file keeps its pieces in a folder of its short name (driver_sim_multitask.cpp:
  # multitask/*.cpp).
  string(REGEX REPLACE "^driver_(sim_)?" "" short ${name})
  file(GLOB DRIVER_PARTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${short}/*.cpp)
  add_executable(${name} ${src} ${DRIVER_PARTS})
  target_link_libraries(${name} PRIVATE andp_bench_support)
  if(name STREQUAL "driver_lasa")
    target_link_libraries(${name} PRIVATE andp_lasa)
  endif()
  if(name MATCHES "^driver_sim_")
    target_link_libraries(${name} PRIVATE andp_sim)
    if(TARGET andp_tools)  # the multi-task data-set recorder
      target_link_libraries(${name} PRIVATE andp_tools)
    endif()
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${BENCH_OUT})
endforeach()

# End-to-end tests of drivers, run as a user runs them (scripts in tests/bench).
if(ANDP_BUILD_TESTS)
  add_test(NAME driver_lasa_end_to_end
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bench/lasa_driver_test.sh $<TARGET_FILE:driver_lasa>)
  add_test(NAME driver_stability_sweep_end_to_end
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bench/stability_sweep_test.sh
                   $<TARGET_FILE:driver_stability_sweep>)
  set_tests_properties(driver_lasa_end_to_end driver_stability_sweep_end_to_end PROPERTIES LABELS bench TIMEOUT 300)
endif()
