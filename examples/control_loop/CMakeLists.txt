# A robot controller built against an installed andp (cmake --install):
#   cmake -S examples/control_loop -B build_example -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build build_example && build_example/control_loop model.json
cmake_minimum_required(VERSION 3.25)
project(andp_control_loop LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# The learner alone: Eigen3, nlohmann_json, NLopt and Threads, no OpenCV, MuJoCo, OpenGL or matio (the
# components images, plot, lasa and sim bring those; see the comment at the top of andpConfig.cmake).
find_package(andp CONFIG REQUIRED COMPONENTS learner)
add_executable(control_loop main.cpp)
target_link_libraries(control_loop PRIVATE andp::andp)
