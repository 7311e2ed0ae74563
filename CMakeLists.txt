cmake_minimum_required(VERSION 3.25)
project(andp_bench VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the benchmarks and the 1 kHz control loop are what people run.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ANDP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ANDP_BUILD_BENCHMARKS "Build Google Benchmark micro-benchmarks and the experiment drivers" ON)
option(ANDP_BUILD_SIM "Build the MuJoCo simulation layer" ON)
option(ANDP_BUILD_PYTHON "Build the Python package andp (pybind11, numpy)" ON)
# The instruction set of every target. x86-64-v3 (AVX2 + FMA: Intel since Haswell, AMD since Zen) is the
# results baseline: the same seed, config and data train the same model, bit for bit, on every such CPU.
# "native" (-march=native) adds what the build machine has beyond it (AVX-512 here: Eigen's wider packets sum
# in another order, so another model, and a cached model is then keyed by the CPU too); "generic" is the
# compiler's default x86-64 (SSE2), for a CPU without AVX2, and the CNN is 2.7x slower with it (40 vs 107 ms
# per training step of 64 images measured with AVX-512). On this project's AMD machines native is slower
# than x86-64-v3 (27.4 vs 21.9 ms per ANDP + paper CNN training step, interleaved).
set(ANDP_ARCH "x86-64-v3" CACHE STRING "Instruction set: x86-64-v3 (results baseline), native or generic")
set_property(CACHE ANDP_ARCH PROPERTY STRINGS x86-64-v3 native generic)
if(DEFINED ANDP_NATIVE_ARCH)  # the option before ANDP_ARCH: ON meant native, OFF the compiler's default
  if(ANDP_NATIVE_ARCH)
    set(ANDP_ARCH native CACHE STRING "" FORCE)
  else()
    set(ANDP_ARCH generic CACHE STRING "" FORCE)
  endif()
  message(WARNING "ANDP_NATIVE_ARCH is replaced by ANDP_ARCH: building with ANDP_ARCH=${ANDP_ARCH}")
  unset(ANDP_NATIVE_ARCH CACHE)
endif()
if(NOT ANDP_ARCH MATCHES "^(x86-64-v3|native|generic)$")
  message(FATAL_ERROR "ANDP_ARCH must be x86-64-v3, native or generic, not '${ANDP_ARCH}'")
endif()
# Sanitizers for every target, e.g. -DANDP_SANITIZE=address,undefined (scripts/sanitize.sh builds build-asan/
# so). Undefined behaviour aborts at its first report instead of printing and going on, so a test fails on it.
set(ANDP_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list for every target (empty: none)")
# libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh). The libraries get coverage instrumentation.
option(ANDP_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)

# Every dependency is a Debian 12 package (scripts/install_deps.sh); nothing is downloaded at build time.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(NLopt REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
if(ANDP_BUILD_SIM)
  find_package(mujoco REQUIRED CONFIG)
  # Debian's mujoco 2.2.2 config lists /usr/include/libqhull_r/, which no package installs: drop include
  # paths that do not exist rather than make users install an unrelated -dev package.
  get_target_property(_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_mj_inc_ok)
  foreach(_dir IN LISTS _mj_inc)
    if(EXISTS "${_dir}")
      list(APPEND _mj_inc_ok "${_dir}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mj_inc_ok}")
  find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
endif()
if(ANDP_BUILD_PYTHON)
  # numpy, pytest and pybind11 are Debian's packages, built for Debian's interpreter: prefer it over another
  # python3 earlier on PATH (pyenv, a virtualenv) unless Python3_EXECUTABLE is given.
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the package (Debian's)")
  endif()
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.10 REQUIRED CONFIG)
endif()

# The static libraries are linked into the Python extension too, which needs position-independent code.
# -fno-semantic-interposition keeps GCC's inlining (and so the floating-point results) as without -fPIC.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra -Wpedantic -fno-semantic-interposition)
# CI builds with warnings as errors (the dev preset, .ci/run); a user's newer compiler only warns.
option(ANDP_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (-Werror)" OFF)
if(ANDP_WARNINGS_AS_ERRORS)
  add_compile_options(-Werror)
endif()
if(ANDP_ARCH STREQUAL "x86-64-v3")
  include(cmake/arch_check.cmake)
  andp_check_x86_64_v3()
endif()
set(ANDP_ARCH_FLAGS)
if(ANDP_ARCH STREQUAL "native")
  set(ANDP_ARCH_FLAGS -march=native)
elseif(ANDP_ARCH STREQUAL "x86-64-v3")
  set(ANDP_ARCH_FLAGS -march=x86-64-v3)
endif()
if(ANDP_ARCH_FLAGS)
  # GCC 12 reports false -Wmaybe-uninitialized and -Warray-bounds inside its own AVX intrinsics when Eigen
  # uses them on fixed-size vectors.
  add_compile_options(${ANDP_ARCH_FLAGS} -Wno-maybe-uninitialized -Wno-array-bounds)
endif()
if(ANDP_SANITIZE)
  add_compile_options(-fsanitize=${ANDP_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ANDP_SANITIZE})
endif()
if(ANDP_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ANDP_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# The project root, so drivers and tests find models/ and write results/ without guessing the cwd.
add_compile_definitions(ANDP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# What built the binaries, recorded in every results file's provenance (the same seed can give other numbers
# with another compiler or instruction set).
string(TOUPPER "${CMAKE_BUILD_TYPE}" _andp_build_type)
set(ANDP_BUILD_DESCRIPTION
    "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}, flags: ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_andp_build_type}}, arch=${ANDP_ARCH}")
string(STRIP "${ANDP_BUILD_DESCRIPTION}" ANDP_BUILD_DESCRIPTION)
add_compile_definitions(ANDP_BUILD_DESCRIPTION="${ANDP_BUILD_DESCRIPTION}")
# Installed programs find models/ under the install prefix when the source folder is gone (common/data_path).
include(GNUInstallDirs)
set(ANDP_INSTALL_DATA_DIR "${CMAKE_INSTALL_FULL_DATADIR}/andp")

add_subdirectory(src/common)
add_subdirectory(src/andp)
if(ANDP_BUILD_SIM)
  add_subdirectory(src/sim)
endif()
add_subdirectory(src/tools)
add_subdirectory(src/cli)
if(ANDP_BUILD_PYTHON)
  add_subdirectory(python)
endif()
# cmake --install: headers, libraries, the CLI, models/ and the CMake package andp (cmake/).
include(cmake/andp_install.cmake)

# Benchmarks before tests: some tests run the drivers (sharding, quick regression).
if(ANDP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

if(ANDP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

if(ANDP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(tests)
endif()
