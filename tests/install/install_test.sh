#!/usr/bin/env bash
# cmake --install into a fresh prefix, then everything a robot controller's build does with it: the installed
# `andp` trains a model, examples/control_loop is configured against the installed CMake package
# (find_package(andp CONFIG)), built and run on that model at 1 kHz, and the installed Python package loads
# the same model.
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
  lib/cmake/andp/andpTargets.cmake share/andp/models/panda.xml share/andp/models/textures; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done
if grep -q "ANDP_BUILD_SIM:BOOL=ON" "$build/CMakeCache.txt"; then
  [ -e "$prefix/include/sim/pouring.hpp" ] || fail "not installed: include/sim/pouring.hpp"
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
