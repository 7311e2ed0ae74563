# cmake --install: the libraries with their headers (include/andp, include/common, include/sim), the `andp`
# command, models/ under share/andp, and the CMake package andp for robot controllers:
#   find_package(andp CONFIG REQUIRED)
#   target_link_libraries(controller PRIVATE andp::andp)   # also andp::common, andp::plot, andp::lasa, andp::sim
include(CMakePackageConfigHelpers)

set(_andp_export_targets andp_common andp andp_plot andp_lasa)
set_target_properties(andp_common PROPERTIES EXPORT_NAME common)
set_target_properties(andp_plot PROPERTIES EXPORT_NAME plot)
set_target_properties(andp_lasa PROPERTIES EXPORT_NAME lasa)
if(TARGET andp_sim)
  list(APPEND _andp_export_targets andp_sim)
  set_target_properties(andp_sim PROPERTIES EXPORT_NAME sim)
endif()
install(TARGETS ${_andp_export_targets} EXPORT andpTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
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

set(_andp_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/andp)
install(EXPORT andpTargets NAMESPACE andp:: DESTINATION ${_andp_cmake_dir})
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
