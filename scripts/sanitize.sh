#!/usr/bin/env bash
# Builds the library, the CLI and the unit tests with AddressSanitizer and UndefinedBehaviorSanitizer into
# build-asan/ (g++, -O1, assertions on; no simulation, benchmarks or Python package) and runs their ctest: a
# memory error, a leak or undefined behaviour anywhere the tests reach fails the test that reached it. The
# tests that count heap allocations skip themselves there (the sanitizer owns malloc); the Release build runs
# them.
#   scripts/sanitize.sh            build and test
#   ANDP_ASAN_BUILD_DIR=dir ...    another build folder
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${ANDP_ASAN_BUILD_DIR:-$root/build-asan}
jobs=${ANDP_JOBS:-$(nproc)}
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
t0=$(date +%s)
# float-cast-overflow: a JSON or CSV number too large for the int it is read into; GCC's "undefined" omits it.
# The configuration is the asan preset of CMakePresets.json.
(cd "$root" && cmake --preset asan -B "$build" "${launcher[@]}" >/dev/null)
cmake --build "$build" -j "$jobs"
t1=$(date +%s)
echo "sanitize: build in $((t1 - t0)) s"
# Leaks are reported too (LeakSanitizer, part of ASan on Linux); every report stops the process with a stack.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
# Not here: the install test (it builds an example against the installed libraries without the sanitizer's
# flags), the Python package (a sanitized module needs the runtime preloaded into python) and the README
# commands (their shown numbers come from the Release build).
(cd "$build" && ctest --output-on-failure -j "${ANDP_TEST_JOBS:-2}" --timeout 1800 -LE '^(install|python|readme)$') ||
  status=$?
echo "sanitize: tests in $(($(date +%s) - t1)) s"
exit $status
