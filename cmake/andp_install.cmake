# cmake --install: the libraries with their headers (include/andp, include/common, include/sim), the `andp`
# command, models/ under share/andp, and the CMake package andp for robot controllers, in components, each
# finding only its own dependencies (cmake/andpConfig.cmake.in):
#   find_package(andp CONFIG REQUIRED COMPONENTS learner)   # Eigen3, nlohmann_json, NLopt, Threads only
#   target_link_libraries(controller PRIVATE andp::andp)
# Components and their targets: common (andp::common), learner (andp::andp), images (andp::images: OpenCV),
# plot (andp::plot: OpenCV), lasa (andp::lasa: matio through pkg-config) and, when built with the
# simulation, sim (andp::sim: mujoco, OpenGL EGL, OpenCV). Without COMPONENTS every installed one is loaded.
# One export set, and so one targets file (andp<Component>Targets.cmake), per component: the config includes
# a component's file only after that component's dependencies were found.
include(CMakePackageConfigHelpers)

# The components in dependency order (each needs only components before it) and their targets.
set(_andp_components common learner images plot lasa)
set(_andp_target_common andp_common)
set(_andp_target_learner andp)
set(_andp_target_images andp_images)
set(_andp_target_plot andp_plot)
set(_andp_target_lasa andp_lasa)
if(TARGET andp_sim)
  list(APPEND _andp_components sim)
  set(_andp_target_sim andp_sim)
endif()
set(_andp_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/andp)
foreach(_component IN LISTS _andp_components)
  set(_target ${_andp_target_${_component}})
  if(NOT _component STREQUAL "learner")  # andp is exported as andp::andp
    set_target_properties(${_target} PROPERTIES EXPORT_NAME ${_component})
  endif()
  string(SUBSTRING ${_component} 0 1 _first)
  string(TOUPPER ${_first} _first)
  string(SUBSTRING ${_component} 1 -1 _rest)
  set(_export ${_first}${_rest})  # learner: andpLearnerTargets
  install(TARGETS ${_target} EXPORT andp${_export}Targets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT andp${_export}Targets NAMESPACE andp:: DESTINATION ${_andp_cmake_dir})
endforeach()
# The config's list of what this installation has (sim only when built with it).
set(ANDP_INSTALLED_COMPONENTS ${_andp_components})
install(TARGETS andp_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

set(_andp_header_dirs andp common)
if(TARGET andp_sim)
  list(APPEND _andp_header_dirs sim)
endif()
foreach(_dir IN LISTS _andp_header_dirs)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/${_dir} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.hpp")
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models DESTINATION ${CMAKE_INSTALL_DATADIR}/andp)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/andpConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/andpConfig.cmake INSTALL_DESTINATION ${_andp_cmake_dir}
                              PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/andpConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/andpConfig.cmake ${PROJECT_BINARY_DIR}/andpConfigVersion.cmake
        DESTINATION ${_andp_cmake_dir})

# Eigen's vectorisation (and with it the alignment of its matrices) must be the same in the libraries and in
# the programs built against them: the installed targets carry the instruction set they were built for.
if(ANDP_ARCH_FLAGS)
  set_property(TARGET andp_common APPEND PROPERTY INTERFACE_COMPILE_OPTIONS
                                                  $<INSTALL_INTERFACE:${ANDP_ARCH_FLAGS}>)
endif()
