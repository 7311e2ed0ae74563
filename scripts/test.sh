#!/usr/bin/env bash
# Installs missing packages, checks formatting (scripts/check_format.sh), builds, runs the whole test suite
# with ctest, then the library, CLI and unit tests under ASan + UBSan (scripts/sanitize.sh, build-asan/), the
# fuzz targets on their corpus and for 30 s each (scripts/fuzz.sh, build-fuzz/), then the quick benchmark
# suite, the stability regression check against benchmarks/regression_thresholds.json, and the reproduction
# check's quick form (scripts/reproduce.sh --quick: a committed table regenerated and compared cell by cell).
#   ANDP_SKIP_QUICK_SUITE=1 scripts/test.sh   # no quick suite, no reproduction check
#   ANDP_SKIP_SANITIZERS=1 scripts/test.sh    # no sanitizer build, no fuzzing (CI runs both)
#   ANDP_FUZZ_SECONDS=300 scripts/test.sh     # fuzz each target longer
#   scripts/test.sh --fast                    # the fast loop: format check, incremental build, unit tests only
# ANDP_PRESET=dev (what .ci/run sets) builds with warnings as errors.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
fast=0
case "${1:-}" in
  "") ;;
  --fast) fast=1 ;;
  -h | --help) sed -n '2,13p' "$0"; exit 0 ;;
  *) echo "test.sh: unknown option '$1' (--fast, or none)" >&2; exit 2 ;;
esac
if [ $fast -eq 1 ]; then
  # No package installs: a warm build/ from an earlier scripts/test.sh or build.sh is assumed.
  "$root/scripts/check_format.sh"
  "$root/scripts/build.sh"
  # As the unit preset of CMakePresets.json, in whichever folder ANDP_BUILD_DIR names.
  export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless} LP_NUM_THREADS=${LP_NUM_THREADS:-1}
  (cd "${ANDP_BUILD_DIR:-$root/build}" && ctest -L '^unit$' --output-on-failure -j "${ANDP_TEST_JOBS:-2}" --timeout 900)
  exit 0
fi
"$root/scripts/install_deps.sh"
"$root/scripts/check_format.sh"
"$root/scripts/build.sh"
build=${ANDP_BUILD_DIR:-$root/build}
# Offscreen rendering in tests goes through EGL; on a CPU machine that is Mesa's surfaceless platform.
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
export LP_NUM_THREADS=${LP_NUM_THREADS:-1}
(cd "$build" && ctest --output-on-failure -j "${ANDP_TEST_JOBS:-2}" --timeout 900)

# A sanitizer or fuzzer failure is reported at the end, after the quick suite has run too.
sanitizers=0
if [ "${ANDP_SKIP_SANITIZERS:-0}" = 1 ]; then
  echo "sanitizers: skipped (ANDP_SKIP_SANITIZERS=1)"
else
  "$root/scripts/sanitize.sh" || sanitizers=1
  "$root/scripts/fuzz.sh" --seconds "${ANDP_FUZZ_SECONDS:-30}" || sanitizers=1
  [ $sanitizers -eq 0 ] || echo "sanitizers: FAILED (the sanitizer build's tests or a fuzz target, above)"
fi

[ "${ANDP_SKIP_QUICK_SUITE:-0}" = 1 ] && exit $sanitizers
# shellcheck source-path=SCRIPTDIR source=lib/drivers.sh
source "$root/scripts/lib/drivers.sh"
# The quick suite writes into the build folder, never over the committed results/.
quick="$build/quick_results"
rm -rf "$quick"
mkdir -p "$quick"
failed=()
t_suite=$(date +%s)
for exe in "$build"/bin/driver_*; do
  [ -x "$exe" ] || continue
  name=$(basename "$exe"); name=${name#driver_}; name=${name#sim_}
  if [ "$name" = lasa ]; then echo "quick suite: lasa skipped (needs the LASA data set)"; continue; fi
  t0=$(date +%s)
  # Sharded as scripts/bench.sh runs it (one shard per core, then --merge), where the driver allows it.
  if andp_run_driver "$exe" "$quick/$name" --quick >"$quick/$name.log" 2>&1; then
    echo "quick suite: $name ok in $(( $(date +%s) - t0 )) s"
  else
    echo "quick suite: $name FAILED; log:"; tail -20 "$quick/$name.log"; failed+=("$name")
  fi
done
# The vector figures of the quick suite's results (a few seconds; scripts/figures.py).
if /usr/bin/python3 "$root/scripts/figures.py" --results "$quick" --out "$build/quick_figures"; then
  echo "quick suite: figures ok"
else
  echo "quick suite: figures FAILED"; failed+=(figures)
fi
echo "quick suite: drivers and figures in $(( $(date +%s) - t_suite )) s"
status=0
"$build/bin/check_regression" --results "$quick" || status=$?
"$root/scripts/reproduce.sh" --quick || status=1
[ ${#failed[@]} -eq 0 ] || { echo "quick suite failed: ${failed[*]}"; exit 1; }
[ $sanitizers -eq 0 ] || exit 1
exit $status
