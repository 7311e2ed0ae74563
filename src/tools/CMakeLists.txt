# Small command-line tools that generate assets; built into build/bin.
add_executable(make_sign_textures make_sign_textures.cpp)
target_link_libraries(make_sign_textures PRIVATE andp_sim CLI11::CLI11)
set_target_properties(make_sign_textures PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
