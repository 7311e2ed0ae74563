#!/usr/bin/env bash
# Regenerates committed tables and compares them with results/, cell by cell (scripts/compare_results.py,
# tolerances in benchmarks/reproduction_tolerances.json): a table the current code no longer produces fails
# loudly, naming each cell that differs.
#   scripts/reproduce.sh                         every committed driver table (LASA when ANDP_LASA_DIR is set)
#   scripts/reproduce.sh --quick                 the quick form CI runs: the stability sweep's table (~1 min)
#   scripts/reproduce.sh --only shapes_2d,pouring   the tables of results/<name>/ for these names
#   scripts/reproduce.sh --keep DIR              leave the regenerated tables in DIR (default: a temporary one)
# Each results/<name>/<name>.json names the driver and the options that made it ("driver", "options"); the
# script runs them again (training every model anew) with the build in build/ (ANDP_BUILD_DIR), sharded as
# scripts/bench.sh does; it has no install or build step of its own (run scripts/build.sh first).
# results/micro (timings) and results/multitask_samples (camera pictures) are not tables and are not
# compared. ANDP_RESULTS_DIR names another folder of committed tables (default: results/).
# Exit 0: every selected table reproduces; 1: one differs or its driver failed; 2: bad usage or input.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
only="" keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) only="stability_sweep" ;;
    --only) [ $# -ge 2 ] || { echo "reproduce.sh: --only needs a list" >&2; exit 2; }; only="$2"; shift ;;
    --only=*) only="${1#--only=}" ;;
    --keep) [ $# -ge 2 ] || { echo "reproduce.sh: --keep needs a folder" >&2; exit 2; }; keep="$2"; shift ;;
    --keep=*) keep="${1#--keep=}" ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "reproduce.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
bin=${ANDP_BUILD_DIR:-$root/build}/bin
results=${ANDP_RESULTS_DIR:-$root/results}
# Every model is trained again: a cached one (build/multitask_cache) would hide a training that no longer
# reproduces.
export ANDP_NO_CACHE=1
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
export LP_NUM_THREADS=${LP_NUM_THREADS:-1}
# shellcheck source-path=SCRIPTDIR source=lib/drivers.sh
. "$root/scripts/lib/drivers.sh"

if [ -n "$keep" ]; then
  mkdir -p "$keep"
  out=$(cd "$keep" && pwd)
else
  out=$(mktemp -d /tmp/andp_reproduce.XXXXXX)
  trap 'rm -rf "$out"' EXIT
fi

names=()
for dir in "$results"/*/; do
  name=$(basename "$dir")
  [ -f "$dir/$name.json" ] && andp_wanted "$name" "$only" && names+=("$name")
done
if [ -n "$only" ]; then
  IFS=, read -ra asked <<<"$only"
  for a in "${asked[@]}"; do
    [ -f "$results/$a/$a.json" ] || { echo "reproduce.sh: no committed table $results/$a/$a.json" >&2; exit 2; }
  done
fi
[ ${#names[@]} -gt 0 ] || { echo "reproduce.sh: no committed tables selected" >&2; exit 2; }

failed=() skipped=()
for name in "${names[@]}"; do
  committed="$results/$name/$name.json"
  # The driver and its options, one per line, as the committed file records them.
  if ! command_lines=$(/usr/bin/python3 - "$committed" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1], encoding="utf-8"))
driver, options = j.get("driver"), j.get("options")
if not isinstance(driver, str) or not driver.startswith("driver_") or "/" in driver \
        or not isinstance(options, list) or not all(isinstance(o, str) and "\n" not in o for o in options):
    sys.exit(f"{sys.argv[1]}: no 'driver' and 'options' recorded (written by an older driver): "
             "regenerate it with scripts/bench.sh")
print(driver)
for o in options:
    print(o)
EOF
  ); then
    failed+=("$name"); continue
  fi
  mapfile -t command <<<"$command_lines"
  exe="$bin/${command[0]}"
  args=("${command[@]:1}")
  [ -x "$exe" ] || { echo "reproduce.sh: $exe is missing (run scripts/build.sh)" >&2; exit 2; }
  if [ "${command[0]}" = driver_lasa ]; then
    if andp_lasa_missing "$exe"; then skipped+=("$name"); continue; fi
    args+=(--data "$ANDP_LASA_DIR")
  fi
  echo "== $name: ${command[*]}"
  t0=$(date +%s) status=0
  andp_run_driver "$exe" "$out/$name" "${args[@]}" >"$out/$name.log" 2>&1 || status=$?
  if [ $status -ne 0 ]; then
    echo "   $name: the driver FAILED ($status); log:"; tail -20 "$out/$name.log"; failed+=("$name"); continue
  fi
  if /usr/bin/python3 "$root/scripts/compare_results.py" "$committed" "$out/$name/$name.json"; then
    echo "   $name: reproduced in $(( $(date +%s) - t0 )) s"
  else
    failed+=("$name")
  fi
done
[ ${#skipped[@]} -eq 0 ] || echo "reproduce.sh: skipped ${skipped[*]}"
if [ ${#failed[@]} -gt 0 ]; then
  echo "reproduce.sh: NOT reproduced: ${failed[*]} (regenerated tables in ${keep:-a temporary folder})" >&2
  exit 1
fi
echo "reproduce.sh: $(( ${#names[@]} - ${#skipped[@]} )) table file(s) regenerated, all reproduce"
