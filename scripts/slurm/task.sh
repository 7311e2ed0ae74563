#!/usr/bin/env bash
# One task of a driver's job array, submitted by scripts/slurm/submit.sh (not meant to be run by hand):
#   sbatch --array=... task.sh SLURM_DIR RUN_DIR KEY N EXE ARGS...
# Runs shard $SLURM_ARRAY_TASK_ID of N (the whole driver when N is 1) and records its exit status in
# RUN_DIR/state/KEY.shard-I.rc, which the merge job and status.sh read. N is passed, not taken from
# $SLURM_ARRAY_TASK_COUNT: a resubmitted array holds only the failed indices. Slurm runs a copy of this
# script, so the shared helpers come from SLURM_DIR (the checkout's scripts/slurm).
set -euo pipefail
[ $# -ge 5 ] || { echo "task.sh: usage: task.sh SLURM_DIR RUN_DIR KEY N EXE ARGS... (see submit.sh)" >&2; exit 2; }
lib=$1 run=$2 key=$3 n=$4 exe=$5
shift 5
# shellcheck source-path=SCRIPTDIR source=lib.sh
. "$lib/lib.sh"
# As scripts/bench.sh: Mesa's offscreen renderer on a CPU node, one thread (a site may not pass them on).
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless} LP_NUM_THREADS=${LP_NUM_THREADS:-1}
i=${SLURM_ARRAY_TASK_ID:?task.sh: not a job array task (submit it with scripts/slurm/submit.sh)}
state="$run/state/$key.shard-$i.rc"
rm -f "$state"
# Slurm sends SIGTERM at the time limit and on scancel: the driver gets it too and exits; the trap keeps this
# shell alive long enough to record that it was stopped.
stopped=""
trap 'stopped="(stopped by SIGTERM: time limit or scancel)"' TERM
t0=$(date +%s)
echo "[slurm] $key shard $i/$n: job ${SLURM_ARRAY_JOB_ID:-?}_$i on $(hostname -s)," \
  "$(date -u +%Y-%m-%dT%H:%M:%SZ): $exe $*"
rc=0
if [ "$n" -gt 1 ]; then "$exe" "$@" --shard "$i/$n" || rc=$?; else "$exe" "$@" || rc=$?; fi
seconds=$(($(date +%s) - t0))
slurm_record "$state" "$rc" "$seconds" "$stopped"
echo "[slurm] $key shard $i/$n: exit $rc after $seconds s $stopped"
exit "$rc"
