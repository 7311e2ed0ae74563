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
target_link_libraries(andp_bench_support PUBLIC andp andp_images andp_plot CLI11::CLI11)
# The fingerprint of the code that trains the drivers' cached models (the learner, common and the drivers'
# own training code) and of the build: generated/code_fingerprint.hpp, regenerated when any of them changes.
file(GLOB_RECURSE FINGERPRINT_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/andp/*.[ch]pp
     ${PROJECT_SOURCE_DIR}/src/common/*.[ch]pp ${CMAKE_CURRENT_SOURCE_DIR}/multitask/*.[ch]pp
     ${CMAKE_CURRENT_SOURCE_DIR}/pouring/*.[ch]pp ${CMAKE_CURRENT_SOURCE_DIR}/support/*.[ch]pp)
set(FINGERPRINT_LIST ${PROJECT_BINARY_DIR}/generated/code_fingerprint_sources.txt)
string(REPLACE ";" "\n" _fingerprint_lines "${FINGERPRINT_SOURCES}")
file(GENERATE OUTPUT ${FINGERPRINT_LIST} CONTENT "${_fingerprint_lines}\n")
set(FINGERPRINT_HEADER ${PROJECT_BINARY_DIR}/generated/code_fingerprint.hpp)
add_custom_command(
  OUTPUT ${FINGERPRINT_HEADER}
  COMMAND ${CMAKE_COMMAND} -DLIST_FILE=${FINGERPRINT_LIST} -DROOT=${PROJECT_SOURCE_DIR}
          "-DBUILD=${ANDP_BUILD_DESCRIPTION}" -DOUTPUT=${FINGERPRINT_HEADER} -P
          ${PROJECT_SOURCE_DIR}/cmake/code_fingerprint.cmake
  DEPENDS ${FINGERPRINT_SOURCES} ${FINGERPRINT_LIST} ${PROJECT_SOURCE_DIR}/cmake/code_fingerprint.cmake
  COMMENT "Fingerprint of the learner's sources and build flags")
add_custom_target(andp_code_fingerprint DEPENDS ${FINGERPRINT_HEADER})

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
  target_include_directories(${name} PRIVATE ${PROJECT_BINARY_DIR}/generated)
  add_dependencies(${name} andp_code_fingerprint)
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
