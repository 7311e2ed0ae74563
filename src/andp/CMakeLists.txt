# The ANDP learner. Knows nothing of MuJoCo. Its folders, in dependency order, are the architecture:
#   core/     stable matrices, the VelocityField interface, weight networks (MLP, CNN), and the one NLopt
#             wrapper (nlopt_minimizer), here because both methods/seds and learn/'s trainer minimise with it
#   methods/  the policies: andp/, bc/, seds/ (each a model, its policy and its objective)
#   data/     demonstrations, image data sets, synthetic shapes, orientation charts
#   learn/    objectives, the optimisers (AdamW, the adam+lbfgs chain) and the learners that build a model from data
#   eval/     rollouts, metrics, the stability certificate, statistics
#   io/       model files
# A folder may include from folders above it only. Sources are globbed so that adding a concept is adding a
# file. Plotting (OpenCV) and the LASA loader (libmatio) are targets of their own, so the learner's API carries
# neither.
set(ANDP_AREAS core methods data learn eval io)
set(ANDP_SOURCES)
foreach(area ${ANDP_AREAS})
  file(GLOB_RECURSE area_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  list(APPEND ANDP_SOURCES ${area_sources})
endforeach()
add_library(andp STATIC ${ANDP_SOURCES})
target_include_directories(andp PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>)
# OpenCV reads and resizes pictures inside the library only: the public headers take GreyImage views.
target_link_libraries(andp PUBLIC andp_common Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE NLopt::nlopt ${OpenCV_LIBS})
target_include_directories(andp SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# Figures: vector fields, demonstrations and rollouts drawn with OpenCV.
add_library(andp_plot STATIC plot/plot.cpp)
target_link_libraries(andp_plot PUBLIC andp ${OpenCV_LIBS})
target_include_directories(andp_plot SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# The LASA handwriting data set's MAT v5 files, read with libmatio (Debian libmatio-dev), which ships a
# pkg-config file only, no CMake config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET GLOBAL matio)
add_library(andp_lasa STATIC lasa/lasa.cpp)
target_link_libraries(andp_lasa PUBLIC andp PRIVATE PkgConfig::MATIO)
