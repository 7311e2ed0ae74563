#!/usr/bin/env bash
# cmake --install into a fresh prefix, then everything a robot controller's build does with it: the installed
# `andp` trains a model, examples/control_loop is configured against the installed CMake package
# (find_package(andp CONFIG REQUIRED COMPONENTS learner)), built and run on that model at 1 kHz, and the
# installed Python package loads the same model. The controller must link the learner's own dependencies
# only: ldd shows no MuJoCo, OpenCV, OpenGL/EGL or matio, and it configures and builds with those packages
# hidden (CMAKE_DISABLE_FIND_PACKAGE_<name>); the package's other components find theirs, and an unknown or
# unsatisfiable component fails naming it.
#   install_test.sh BUILD_DIR SOURCE_DIR [PYTHON]   (PYTHON: the interpreter the package was built for)
set -euo pipefail
build=${1:?usage: install_test.sh BUILD_DIR SOURCE_DIR}
src=${2:?usage: install_test.sh BUILD_DIR SOURCE_DIR}
python=${3:-}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
prefix=$dir/prefix
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$dir/install.log" 2>&1 || { tail -20 "$dir/install.log"; fail "cmake --install"; }
for f in bin/andp include/andp/io/model_io.hpp include/common/data_path.hpp lib/cmake/andp/andpConfig.cmake \
  lib/cmake/andp/andpCommonTargets.cmake lib/cmake/andp/andpLearnerTargets.cmake \
  lib/cmake/andp/andpImagesTargets.cmake lib/cmake/andp/andpPlotTargets.cmake lib/cmake/andp/andpLasaTargets.cmake \
  share/andp/models/panda.xml share/andp/models/textures; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done
sim=OFF
if grep -q "ANDP_BUILD_SIM:BOOL=ON" "$build/CMakeCache.txt"; then
  sim=ON
  for f in include/sim/pouring.hpp lib/cmake/andp/andpSimTargets.cmake; do
    [ -e "$prefix/$f" ] || fail "not installed: $f"
  done
fi
# No installed file may point back into the source or build folder.
if grep -rlI -e "$src/src" -e "$build" "$prefix/lib/cmake" >"$dir/leaks.txt"; then
  fail "installed CMake files refer to the source/build tree: $(cat "$dir/leaks.txt")"
fi

# The installed command line, run from an unrelated folder.
cd "$dir"
"$prefix/bin/andp" synth --shape angle --samples 300 -o demos.csv >/dev/null
"$prefix/bin/andp" train --demos demos.csv -o model.json --epochs 40 --lbfgs-evals 60 -q >/dev/null

# A controller built out of tree against the installed package only.
cmake -S "$src/examples/control_loop" -B example -DCMAKE_PREFIX_PATH="$prefix" \
  ${CMAKE_CXX_COMPILER_LAUNCHER:+-DCMAKE_CXX_COMPILER_LAUNCHER=$CMAKE_CXX_COMPILER_LAUNCHER} \
  >"$dir/configure.log" 2>&1 || { tail -30 "$dir/configure.log"; fail "configuring the example against the install"; }
cmake --build example -j2 >"$dir/build.log" 2>&1 || { tail -30 "$dir/build.log"; fail "building the example"; }
example/control_loop model.json --rate 1000 --steps 3000 | tee loop.txt
# 3 s of the quick model from the training box's corner: measured 41.4 -> 0.001 (the data's extent is ~50).
final=$(sed -n 's/^distance to the attractor: start .*, final \(.*\)$/\1/p' loop.txt)
[ -n "$final" ] || fail "the example printed no final distance"
awk -v f="$final" 'BEGIN { exit !(f < 1.0) }' || fail "the control loop ended $final from the attractor (>= 1)"
example/control_loop model.json --rate 0 >/dev/null 2>&1 && fail "--rate 0 was accepted"
example/control_loop "$dir/missing.json" 2>"$dir/err.txt" >/dev/null && fail "a missing model file was accepted"
grep -q "missing.json" "$dir/err.txt" || fail "the missing model file is not named: $(cat "$dir/err.txt")"

# The learner component looks for none of the other components' packages...
if grep -E '^(OpenCV_|mujoco_|OPENGL_|PKG_CONFIG_|MATIO_)' example/CMakeCache.txt >"$dir/searched.txt"; then
  fail "configuring the example (COMPONENTS learner) looked for: $(cat "$dir/searched.txt")"
fi
# ...and the controller links none of their libraries.
no_foreign_libraries() {
  ldd "$1" >"$dir/ldd.txt" || fail "ldd $1"
  local bad
  bad=$({ grep -oE 'lib(mujoco|opencv_[a-z0-9_]+|GL|EGL|OpenGL|GLX|GLdispatch|matio)\.so[.0-9]*' "$dir/ldd.txt" ||
    true; } | sort -u | tr '\n' ' ')
  [ -z "$bad" ] || fail "$1 links ${bad}(ldd; andp::andp must bring no MuJoCo, OpenCV, OpenGL/EGL or matio)"
}
no_foreign_libraries example/control_loop
echo "ldd example/control_loop:"
sed 's/^/  /' "$dir/ldd.txt"
# Configured and built where OpenCV, MuJoCo, OpenGL and pkg-config (matio) cannot be found.
hidden=(-DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON -DCMAKE_DISABLE_FIND_PACKAGE_mujoco=ON
  -DCMAKE_DISABLE_FIND_PACKAGE_OpenGL=ON -DCMAKE_DISABLE_FIND_PACKAGE_PkgConfig=ON)
cmake -S "$src/examples/control_loop" -B example_hidden -DCMAKE_PREFIX_PATH="$prefix" "${hidden[@]}" \
  ${CMAKE_CXX_COMPILER_LAUNCHER:+-DCMAKE_CXX_COMPILER_LAUNCHER=$CMAKE_CXX_COMPILER_LAUNCHER} \
  >"$dir/configure_hidden.log" 2>&1 ||
  { tail -30 "$dir/configure_hidden.log"; fail "configuring the example without OpenCV, mujoco, OpenGL, PkgConfig"; }
cmake --build example_hidden -j2 >"$dir/build_hidden.log" 2>&1 ||
  { tail -30 "$dir/build_hidden.log"; fail "building the example without OpenCV, mujoco, OpenGL, PkgConfig"; }
no_foreign_libraries example_hidden/control_loop
example_hidden/control_loop model.json --steps 100 >/dev/null || fail "the example built without them does not run"

# The other components, configured only: probe/ finds andp with the arguments PROBE_ARGS and checks which
# andp:: targets exist (PROBE_HAS) and which do not (PROBE_LACKS).
mkdir probe
cat >probe/CMakeLists.txt <<'CMAKE'
cmake_minimum_required(VERSION 3.25)
project(andp_probe LANGUAGES CXX)
find_package(andp CONFIG REQUIRED ${PROBE_ARGS})
foreach(t IN LISTS PROBE_HAS)
  if(NOT TARGET andp::${t})
    message(FATAL_ERROR "probe: no target andp::${t}")
  endif()
endforeach()
foreach(t IN LISTS PROBE_LACKS)
  if(TARGET andp::${t})
    message(FATAL_ERROR "probe: andp::${t} was loaded")
  endif()
endforeach()
message(STATUS "probe: andp_plot_FOUND=${andp_plot_FOUND}")
CMAKE
n=0
probe() {  # probe EXPECT(ok|fail) LOG_MUST_CONTAIN ARGS HAS LACKS [more cmake arguments]
  local expect=$1 want=$2 args=$3 has=$4 lacks=$5
  shift 5
  n=$((n + 1))
  local rc=0
  cmake -S probe -B "probe_$n" -DCMAKE_PREFIX_PATH="$prefix" "-DPROBE_ARGS=$args" "-DPROBE_HAS=$has" \
    "-DPROBE_LACKS=$lacks" "$@" >"$dir/probe_$n.log" 2>&1 || rc=$?
  if [ "$expect" = ok ] && [ $rc -ne 0 ]; then
    tail -20 "$dir/probe_$n.log"; fail "find_package(andp $args) $* failed"
  fi
  if [ "$expect" = fail ] && [ $rc -eq 0 ]; then fail "find_package(andp $args) $* was accepted"; fi
  grep -q -- "$want" "$dir/probe_$n.log" || { tail -20 "$dir/probe_$n.log"; fail "find_package(andp $args) $*: no '$want'"; }
}
all="common;andp;images;plot;lasa"
[ "$sim" = ON ] && all="$all;sim"
# No COMPONENTS: everything installed, as before components.
probe ok "Configuring done" "" "$all" ""
probe ok "Configuring done" "COMPONENTS;images" "common;andp;images" "plot;lasa;sim" -DCMAKE_DISABLE_FIND_PACKAGE_mujoco=ON
probe ok "Configuring done" "COMPONENTS;lasa" "common;andp;lasa" "images;plot;sim" -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON
probe fail "component images: its dependency OpenCV was not found" "COMPONENTS;learner;images" "" "" \
  -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON
probe fail "component lasa: its dependency PkgConfig was not found" "COMPONENTS;lasa" "" "" \
  -DCMAKE_DISABLE_FIND_PACKAGE_PkgConfig=ON
# An optional component whose dependency is missing is left out; the required ones are loaded.
probe ok "probe: andp_plot_FOUND=FALSE" "COMPONENTS;learner;OPTIONAL_COMPONENTS;plot" "andp" "plot" \
  -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON
probe fail "unknown component(s) imagez" "COMPONENTS;learner;imagez" "" ""
if [ "$sim" = ON ]; then
  probe ok "Configuring done" "COMPONENTS;sim" "common;sim" "andp;images;plot;lasa"
  probe fail "component sim: its dependency mujoco was not found" "COMPONENTS;sim" "" "" \
    -DCMAKE_DISABLE_FIND_PACKAGE_mujoco=ON
else
  probe fail "component sim: not installed" "COMPONENTS;sim" "" ""
fi

# The installed Python package, when it was built.
if [ -n "$python" ]; then
  [ -d "$prefix/lib/python3/dist-packages/andp" ] || fail "the Python package was not installed"
  PYTHONPATH="$prefix/lib/python3/dist-packages" "$python" - <<'PY'
import numpy as np
import andp
assert "prefix/lib/python3/dist-packages/andp" in andp.__file__, andp.__file__
m = andp.load_model("model.json")
x = m.training["data"]["box_hi"]
v = m.policy().evaluate(np.array(x))
assert v.shape == (2,) and np.isfinite(v).all()
print("installed python package: ok")
PY
fi
echo "install test: ok"
