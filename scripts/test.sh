#!/usr/bin/env bash
# Installs missing packages, builds, and runs the whole test suite with ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install_deps.sh"
"$root/scripts/build.sh"
build=${ANDP_BUILD_DIR:-$root/build}
# Offscreen rendering in tests goes through EGL; on a CPU machine that is Mesa's surfaceless platform.
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
export LP_NUM_THREADS=${LP_NUM_THREADS:-1}
cd "$build"
ctest --output-on-failure -j "${ANDP_TEST_JOBS:-2}" --timeout 900
