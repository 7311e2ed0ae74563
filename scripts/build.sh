#!/usr/bin/env bash
# Configures and builds into build/ with a preset of CMakePresets.json: release (default), or dev (release
# with warnings as errors, what CI builds: ANDP_PRESET=dev). Used by test.sh and bench.sh.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${ANDP_BUILD_DIR:-$root/build}
jobs=${ANDP_JOBS:-$(nproc)}
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
preset=${ANDP_PRESET:-release}
case "$preset" in release | dev) ;; *) echo "build.sh: ANDP_PRESET must be release or dev, got '$preset'" >&2; exit 2 ;; esac
(cd "$root" && cmake --preset "$preset" -B "$build" "${launcher[@]}" >/dev/null)
cmake --build "$build" -j "$jobs"
