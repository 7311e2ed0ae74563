#!/usr/bin/env bash
# The main job: installs missing Debian packages, builds, runs every micro-benchmark and experiment driver,
# regenerates the tables under results/, and draws the vector figures (PDF, SVG) from them into
# build/figures (scripts/figures.py). The models the drivers train go to build/models/<driver>/.
#   scripts/bench.sh            full paper settings
#   scripts/bench.sh --quick    reduced settings (about 2 minutes)
#   scripts/bench.sh --only shapes_2d,micro_policy   selected drivers / benchmarks
#   scripts/bench.sh --list     print what would run ("(sharded)": one shard per core, then merged)
#   scripts/bench.sh --no-cache retrain every model a driver caches (build/multitask_cache), ANDP_NO_CACHE=1
# Drivers are build/bin/driver_<name>; the LASA driver runs when ANDP_LASA_DIR points at the data set.
# A driver whose --describe says "may_shard" (its jobs are independent and share no files) runs as
# ANDP_BENCH_SHARDS (default: one per core) shards side by side, then --merge: what a cluster job array does
# (scripts/slurm/submit.sh; both take the drivers, their options and the runner from scripts/lib/drivers.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
quick="" only="" list=0
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick="--quick" ;;
    --only) only="$2"; shift ;;
    --only=*) only="${1#--only=}" ;;
    --list) list=1 ;;
    --no-cache) export ANDP_NO_CACHE=1 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "bench.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
[ $list -eq 1 ] || "$root/scripts/install_deps.sh"
[ $list -eq 1 ] || "$root/scripts/build.sh"
bin=${ANDP_BUILD_DIR:-$root/build}/bin
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
export LP_NUM_THREADS=${LP_NUM_THREADS:-1}

# shellcheck source-path=SCRIPTDIR source=lib/drivers.sh
. "$root/scripts/lib/drivers.sh"

jobs=()
for exe in "$bin"/micro_*; do [ -x "$exe" ] && andp_wanted "$(basename "$exe")" "$only" && jobs+=("$exe"); done
while read -r exe; do jobs+=("$exe"); done < <(andp_drivers "$bin" "$only")
if [ $list -eq 1 ]; then
  for exe in "${jobs[@]}"; do
    name=$(basename "$exe")
    case "$name" in
      driver_*) andp_driver_args "$exe" "$quick"; andp_may_shard "$exe" "${args[@]}" && name="$name (sharded)" ;;
    esac
    echo "$name"
  done
  exit 0
fi
[ ${#jobs[@]} -gt 0 ] || { echo "bench.sh: nothing matches --only '$only'" >&2; exit 2; }

mkdir -p "$root/results/micro"
failed=() t_all=$(date +%s)
for k in "${!jobs[@]}"; do
  exe=${jobs[$k]} name=$(basename "$exe") t0=$(date +%s)
  echo "== [$((k + 1))/${#jobs[@]}] $name"
  status=0
  case "$name" in
    micro_*)
      min_time=$([ -n "$quick" ] && echo 0.05 || echo 0.5)
      # Google Benchmark records date, host and CPU; the revision goes in as custom context.
      rev=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)
      "$exe" --benchmark_min_time="$min_time" --benchmark_out="$root/results/micro/$name.json" \
        --benchmark_out_format=json --benchmark_counters_tabular=true \
        --benchmark_context=git_revision="$rev" --benchmark_context=quick="${quick:+1}" || status=$?
      ;;
    driver_*)
      andp_lasa_missing "$exe" && continue
      andp_driver_args "$exe" "$quick"
      andp_run_driver "$exe" "$root/results/$(andp_driver_short "$exe")" "${args[@]}" || status=$?
      ;;
    *) "$exe" $quick || status=$? ;;
  esac
  if [ $status -eq 77 ]; then echo "   $name: skipped (see its message above)"; continue; fi
  echo "   $name: $([ $status -eq 0 ] && echo ok || echo "FAILED ($status)") in $(( $(date +%s) - t0 )) s"
  [ $status -eq 0 ] || failed+=("$name")
done
# The paper's vector figures from the results just written (and those of the drivers not run this time).
figures=${ANDP_BUILD_DIR:-$root/build}/figures
echo "== figures (PDF, SVG) into $figures"
/usr/bin/python3 "$root/scripts/figures.py" --results "$root/results" --out "$figures" || failed+=(figures)
if [ -x "$bin/collect_results" ]; then "$bin/collect_results" --root "$root"; fi
echo "== done in $(( $(date +%s) - t_all )) s"
if [ ${#failed[@]} -gt 0 ]; then echo "failed: ${failed[*]}" >&2; exit 1; fi
