# The ANDP learner. Knows nothing of MuJoCo. Its folders, in dependency order, are the architecture:
#   core/     stable matrices, the VelocityField interface, weight networks (MLP, CNN), the one NLopt
#             wrapper (nlopt_minimizer) and the one GMM/EM (gmm), here because methods/ and learn/ use them
#   methods/  the policies: andp/, bc/, seds/, lpvds/, dmp/ (each a model, its policy and its fit)
#   data/     demonstrations, image data sets, synthetic shapes, orientation charts
#   learn/    objectives, the optimisers (AdamW, the adam+lbfgs chain) and the learners that build a model from data
#   eval/     rollouts, metrics, the stability certificate, statistics
#   io/       model files
# A folder may include from folders above it only. Sources are globbed so that adding a concept is adding a
# file. The learner links Eigen, nlohmann_json, NLopt and Threads only, so that a controller that evaluates
# models links nothing else: the code that reads, warps and resizes pictures with OpenCV (image data sets,
# augmentation, network_pixels, the image data of a fit) is the target andp_images, plotting (OpenCV) and the
# LASA loader (libmatio) are targets of their own. Their files stay in the learner's folders (the layering
# is by folder); only the target differs.
set(ANDP_AREAS core methods data learn eval io)
set(ANDP_IMAGE_SOURCES data/image_augmentation.cpp data/image_dataset.cpp methods/network_pixels.cpp
                       io/method_data.cpp)
list(TRANSFORM ANDP_IMAGE_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
set(ANDP_SOURCES)
foreach(area ${ANDP_AREAS})
  file(GLOB_RECURSE area_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  list(APPEND ANDP_SOURCES ${area_sources})
endforeach()
list(REMOVE_ITEM ANDP_SOURCES ${ANDP_IMAGE_SOURCES})
add_library(andp STATIC ${ANDP_SOURCES})
target_include_directories(andp PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>)
target_link_libraries(andp PUBLIC andp_common Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
                      PRIVATE NLopt::nlopt)

# Pictures: image data sets and augmentation (data/), camera picture -> network pixels (methods/), an image
# model's training data (io/method_data). OpenCV reads and resizes pictures inside the library only: the
# public headers take GreyImage views. ANDP_OPENCV_PICTURE_LIBS: the OpenCV modules of pictures (andp_images,
# andp_plot, the components images and plot of the installed package); the simulation's videos add videoio.
set(ANDP_OPENCV_PICTURE_LIBS opencv_core opencv_imgproc opencv_imgcodecs)
add_library(andp_images STATIC ${ANDP_IMAGE_SOURCES})
target_link_libraries(andp_images PUBLIC andp PRIVATE ${ANDP_OPENCV_PICTURE_LIBS})
target_include_directories(andp_images SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# Figures: vector fields, demonstrations and rollouts drawn with OpenCV.
add_library(andp_plot STATIC plot/canvas.cpp plot/figures.cpp)
target_link_libraries(andp_plot PUBLIC andp ${ANDP_OPENCV_PICTURE_LIBS})
target_include_directories(andp_plot SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# The LASA handwriting data set's MAT v5 files, read with libmatio (Debian libmatio-dev), which ships a
# pkg-config file only, no CMake config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET GLOBAL matio)
add_library(andp_lasa STATIC lasa/lasa.cpp)
target_link_libraries(andp_lasa PUBLIC andp PRIVATE PkgConfig::MATIO)
