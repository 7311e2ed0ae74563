# What the learner and the world both need and neither owns: provenance of results, atomic file writes and
# the one way configs are printed, written and read (config_json), checked reads of input files, and the
# rotation group (so3).
add_library(andp_common STATIC run_info.cpp config_json.cpp json_file.cpp input_file.cpp data_path.cpp
                               so3.cpp)
set_source_files_properties(data_path.cpp PROPERTIES COMPILE_DEFINITIONS
                            ANDP_INSTALL_DATA_DIR="${ANDP_INSTALL_DATA_DIR}")
target_include_directories(andp_common PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                              $<INSTALL_INTERFACE:include>)
target_link_libraries(andp_common PUBLIC nlohmann_json::nlohmann_json)
# Eigen for so3 in the build tree only: the installed component common finds nlohmann_json alone
# (cmake/andpConfig.cmake.in), and whoever includes common/so3.hpp from an installed package links the
# learner or the world, which bring Eigen.
target_link_libraries(andp_common PUBLIC $<BUILD_INTERFACE:Eigen3::Eigen>)
