# The ANDP learner. Knows nothing of MuJoCo. Sources are globbed so that adding a concept is adding a file.
file(GLOB ANDP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(andp STATIC ${ANDP_SOURCES})
target_include_directories(andp PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(andp PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      ${OpenCV_LIBS} PRIVATE NLopt::nlopt)
# OpenCV is public: plot.hpp returns cv::Mat.
target_include_directories(andp SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# libmatio (Debian libmatio-dev) reads the LASA handwriting data set's MAT v5 files; it ships a pkg-config file
# only, no CMake config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET GLOBAL matio)
target_link_libraries(andp PRIVATE PkgConfig::MATIO)
