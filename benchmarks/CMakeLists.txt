# Micro-benchmarks (Google Benchmark, JSON into results/) and experiment drivers (own timing, tables).
set(BENCH_OUT ${PROJECT_BINARY_DIR}/bin)
file(GLOB MICRO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro_*.cpp)
foreach(src ${MICRO_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE andp benchmark::benchmark)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${BENCH_OUT})
endforeach()
