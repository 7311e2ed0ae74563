# The MuJoCo simulation layer. Knows nothing of learning (links andp_common: write_file_atomic, config JSON).
file(GLOB SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(andp_sim STATIC ${SIM_SOURCES})
target_include_directories(andp_sim PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>)
target_include_directories(andp_sim SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(andp_sim PUBLIC mujoco::mujoco Eigen3::Eigen ${OpenCV_LIBS} OpenGL::EGL OpenGL::OpenGL
                      Threads::Threads andp_common)
