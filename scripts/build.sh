#!/usr/bin/env bash
# Configures and builds into build/ (Release). Used by test.sh and bench.sh.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${ANDP_BUILD_DIR:-$root/build}
jobs=${ANDP_JOBS:-$(nproc)}
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$jobs"
