#!/usr/bin/env bash
# Where a run of scripts/slurm/submit.sh stands: per driver, each shard's and the merge's recorded exit,
# what is still queued or running (squeue), and the log of each failure.
#   scripts/slurm/status.sh RUN_DIR                   print it
#   scripts/slurm/status.sh RUN_DIR --wait [--timeout SECONDS] [--poll SECONDS]
#                                                     first wait until no job of the run is queued or running
# Exit: 0 every driver has its report, 1 some failed (resubmit them: submit.sh --resubmit-failed RUN_DIR),
# 3 jobs still queued or running (without --wait), 124 --timeout reached, 2 bad usage.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source-path=SCRIPTDIR source=lib.sh
. "$here/lib.sh"
die() { echo "status.sh: $*" >&2; exit 2; }
run="" wait=0 timeout=0 poll=5
while [ $# -gt 0 ]; do
  case "$1" in --*=*) set -- "${1%%=*}" "${1#*=}" "${@:2}" ;; esac
  case "$1" in
    --wait) wait=1 ;;
    --timeout|--poll)
      [[ ${2:-} =~ ^[0-9]+$ ]] || die "$1: expected a number of seconds, got '${2:-}'"
      if [ "$1" = --timeout ]; then timeout=$2; else poll=$2; fi
      shift ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *) [ -z "$run" ] || die "one run folder, got '$run' and '$1'"; run=$1 ;;
  esac
  shift
done
[ -n "$run" ] || die "usage: status.sh RUN_DIR [--wait [--timeout SECONDS]] (see --help)"
run=$(cd "$run" 2>/dev/null && pwd) || die "no such run folder '$run'"
[ -f "$run/run.env" ] || die "$run is not a run folder of submit.sh (no run.env)"
keys=()
for f in "$run"/drivers/*.env; do [ -f "$f" ] && keys+=("$(basename "$f" .env)"); done
[ ${#keys[@]} -gt 0 ] || die "$run/drivers holds no driver"

active_jobs() {  # prints the run's queued or running job ids, one line per driver that has any
  local key ids
  for key in "${keys[@]}"; do
    ids=$(slurm_active "$run" "$key") || die "squeue failed: is the Slurm controller reachable?"
    [ -z "$ids" ] || echo "$key: ${ids//$'\n'/ }"
  done
}

t0=$(date +%s)
if [ $wait -eq 1 ]; then
  while busy=$(active_jobs) && [ -n "$busy" ]; do
    if [ "$timeout" -gt 0 ] && [ $(($(date +%s) - t0)) -ge "$timeout" ]; then
      echo "status.sh: still queued or running after ${timeout} s: ${busy//$'\n'/; }" >&2
      exit 124
    fi
    sleep "$poll"
  done
fi

done_n=0 failed_n=0 busy_n=0
for key in "${keys[@]}"; do
  # shellcheck source=/dev/null
  . "$run/drivers/$key.env"
  # shellcheck disable=SC2154  # n, num_jobs and out_dir come from the driver's env file
  echo "$key: $n shard(s) of $num_jobs jobs -> $out_dir"
  ids=$(slurm_active "$run" "$key") || die "squeue failed: is the Slurm controller reachable?"
  unfinished="not finished"
  [ -n "$ids" ] || unfinished="MISSING: no exit status recorded and no job queued (never ran, or was killed)"
  for ((i = 0; i < n; i++)); do
    s=$(slurm_shard "$run" "$key" "$i" "$n" "$out_dir")
    case "$s" in
      ok) echo "  shard $i/$n: ok" ;;
      missing) echo "  shard $i/$n: $unfinished" ;;
      lost:*) echo "  shard $i/$n: LOST: ended well, but its file ${s#lost: } is gone" ;;
      *) echo "  shard $i/$n: FAILED (${s#failed: }); log: $(slurm_log "$run" "$key" "shard-$i-of-$n")" ;;
    esac
  done
  if [ "$n" -gt 1 ]; then
    s=$(slurm_state "$run/state/$key.merge.rc")
    case "$s" in
      ok) echo "  merge: ok" ;;
      missing) echo "  merge: $unfinished" ;;
      *) echo "  merge: FAILED (${s#failed: }); log: $(slurm_log "$run" "$key" merge)" ;;
    esac
  fi
  if [ -n "$ids" ]; then
    echo "  queued or running: jobs ${ids//$'\n'/ }"; busy_n=$((busy_n + 1))
  elif slurm_merge_done "$run" "$key" "$n" "$out_dir"; then
    echo "  report: $out_dir/$key.md"; done_n=$((done_n + 1))
  else
    what=merge
    [ "$n" -gt 1 ] || what=shard-0
    if [ "$(slurm_rc "$run/state/$key.$what.rc")" = 0 ] && [ ! -f "$out_dir/$key.md" ]; then
      echo "  report: MISSING (the run wrote $out_dir/$key.md, which is gone)"
    fi
    failed_n=$((failed_n + 1))
  fi
done
echo "$done_n done, $failed_n failed, $busy_n still queued or running (of ${#keys[@]} drivers)"
if [ $busy_n -gt 0 ]; then exit 3; fi
if [ $failed_n -gt 0 ]; then
  echo "resubmit only what failed: scripts/slurm/submit.sh --resubmit-failed $run"
  exit 1
fi
exit 0
