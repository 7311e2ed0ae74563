# shellcheck shell=bash
# Which experiment drivers exist, what each runs with and whether it shards: the one place for it, sourced by
# scripts/bench.sh (shards side by side on one machine) and scripts/slurm/*.sh (shards as job arrays).
# Drivers are BIN/driver_<name>; their short name drops driver_ and sim_ (driver_sim_pouring -> pouring),
# as results/<short>/ and --only use it. Callers run with `set -euo pipefail`.

andp_driver_short() {  # andp_driver_short EXE_OR_NAME: prints the short name
  local n=${1##*/}
  n=${n#driver_}
  echo "${n#sim_}"
}

andp_wanted() {  # andp_wanted NAME ONLY: true if ONLY (comma-separated) is empty or lists NAME
  [ -z "$2" ] && return 0
  case ",$2," in *",$1,"*) return 0 ;; esac
  return 1
}

andp_drivers() {  # andp_drivers BIN ONLY: prints the driver executables in BIN that ONLY selects
  local exe
  for exe in "$1"/driver_*; do
    [ -x "$exe" ] && andp_wanted "$(andp_driver_short "$exe")" "$2" && echo "$exe"
  done
  return 0
}

andp_driver_args() {  # andp_driver_args EXE QUICK: sets the array `args` to the options the driver runs with
  args=()
  [ -n "$2" ] && args+=("$2")
  # The trained models go into the build folder (EXE is <build>/bin/driver_*), never into results/.
  args+=(--save-models "$(cd "$(dirname "$1")/.." && pwd)/models/$(andp_driver_short "$1")")
  if [ "$(basename "$1")" = driver_lasa ]; then args+=(--data "${ANDP_LASA_DIR:-}"); fi
  return 0
}

andp_lasa_missing() {  # andp_lasa_missing EXE: true (and says why) if EXE is the LASA driver without data
  [ "$(basename "$1")" = driver_lasa ] && [ -z "${ANDP_LASA_DIR:-}" ] || return 1
  echo "   skipped: set ANDP_LASA_DIR to your copy of the LASA handwriting data set's DataSet/ folder"
  echo "   (free for non-commercial academic use; it may not be redistributed, so it is not shipped here)"
}

andp_describe() {  # andp_describe EXE ARGS...: the driver's spec as one line of JSON (its --describe)
  "$@" --describe 2>/dev/null
}

andp_may_shard() {  # andp_may_shard EXE ARGS...: true if the driver says its jobs may run as shards
  local d
  d=$(andp_describe "$@") && [[ $d == *'"may_shard":true'* ]]
}

andp_num_jobs() {  # andp_num_jobs EXE ARGS...: prints the driver's number of jobs (its --describe)
  local d
  d=$(andp_describe "$@") || { echo "$1 --describe failed" >&2; return 1; }
  [[ $d =~ \"num_jobs\":([0-9]+) ]] || { echo "$1 --describe: no num_jobs in $d" >&2; return 1; }
  echo "${BASH_REMATCH[1]}"
}

andp_run_driver() {  # andp_run_driver EXE OUT ARGS...: runs the driver with ARGS, its tables into OUT
  # A driver whose --describe says "may_shard" runs as ANDP_BENCH_SHARDS (default: one per core) shards side
  # by side, then --merge: what a cluster job array does. Returns the driver's status (77: skipped).
  local exe=$1 out=$2 status=0 n i name
  shift 2
  if andp_may_shard "$exe" "$@"; then
    n=${ANDP_BENCH_SHARDS:-$(nproc)} name=$(basename "$exe")
    rm -rf "$out/shards"  # stale shards of another shard count would block the merge
    local pids=()
    for ((i = 0; i < n; i++)); do
      "$exe" "$@" --out "$out" --shard "$i/$n" --verbose 0 >"/tmp/andp_bench_${name}_$i.log" 2>&1 & pids+=($!)
    done
    for i in "${pids[@]}"; do wait "$i" || status=$?; done
    if [ $status -eq 0 ]; then
      "$exe" "$@" --out "$out" --merge --verbose 0 || status=$?
      rm -rf "$out/shards"
    else
      for ((i = 0; i < n; i++)); do tail -5 "/tmp/andp_bench_${name}_$i.log"; done
    fi
  else
    "$exe" "$@" --out "$out" || status=$?
  fi
  return $status
}
