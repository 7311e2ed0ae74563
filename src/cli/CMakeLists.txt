file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(andp_cli ${CLI_SOURCES})
set_target_properties(andp_cli PROPERTIES OUTPUT_NAME andp RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(andp_cli PRIVATE andp andp_images andp_plot CLI11::CLI11 ${OpenCV_LIBS})
