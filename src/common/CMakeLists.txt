# What the learner and the world both need and neither owns: provenance of results, atomic file writes and
# the one way configs are printed, written and read (config_json), checked reads of input files.
add_library(andp_common STATIC run_info.cpp config_json.cpp json_file.cpp input_file.cpp data_path.cpp)
set_source_files_properties(data_path.cpp PROPERTIES COMPILE_DEFINITIONS
                            ANDP_INSTALL_DATA_DIR="${ANDP_INSTALL_DATA_DIR}")
target_include_directories(andp_common PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                              $<INSTALL_INTERFACE:include>)
target_link_libraries(andp_common PUBLIC nlohmann_json::nlohmann_json)
