#!/usr/bin/env bash
# The merge job of a driver's job array, submitted by scripts/slurm/submit.sh (not meant to be run by hand):
#   sbatch --dependency=afterany:ARRAY merge.sh SLURM_DIR RUN_DIR KEY N EXE ARGS...
# It runs once every task has ended, whatever their exit, so a failed shard is reported here rather than
# leaving the merge pending forever. It refuses to merge unless every shard recorded exit 0, naming each
# one that did not with its log; then `EXE ARGS --merge` (which itself refuses a missing shard file).
set -euo pipefail
[ $# -ge 5 ] || { echo "merge.sh: usage: merge.sh SLURM_DIR RUN_DIR KEY N EXE ARGS... (see submit.sh)" >&2; exit 2; }
lib=$1 run=$2 key=$3 n=$4 exe=$5
shift 5
# shellcheck source-path=SCRIPTDIR source=lib.sh
. "$lib/lib.sh"
# As scripts/bench.sh: Mesa's offscreen renderer on a CPU node, one thread (a site may not pass them on).
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless} LP_NUM_THREADS=${LP_NUM_THREADS:-1}
out_dir=""  # where the driver writes (its --out), from the driver's env file
# shellcheck source=/dev/null
. "$run/drivers/$key.env"
[ -n "$out_dir" ] || { echo "merge.sh: $run/drivers/$key.env names no out_dir" >&2; exit 2; }
state="$run/state/$key.merge.rc"
rm -f "$state"
t0=$(date +%s)
bad=()
for ((i = 0; i < n; i++)); do
  s=$(slurm_shard "$run" "$key" "$i" "$n" "$out_dir")
  [ "$s" = ok ] && continue
  bad+=("$i")
  case "$s" in
    missing) s="recorded no exit status (never started, or killed before it could write one)" ;;
    lost:*) s="ended well but its file ${s#lost: } is gone" ;;
  esac
  echo "merge $key: shard $i/$n $s; log: $(slurm_log "$run" "$key" "shard-$i-of-$n")" >&2
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "merge $key: FAILED: ${#bad[@]} of $n shards did not succeed (shard ${bad[*]}); nothing merged." \
    "Resubmit only those with: scripts/slurm/submit.sh --resubmit-failed $run" >&2
  slurm_record "$state" 1 0 "shards failed: ${bad[*]}"
  exit 1
fi
echo "[slurm] $key merge of $n shards: job ${SLURM_JOB_ID:-?} on $(hostname -s): $exe $* --merge"
rc=0
"$exe" "$@" --merge || rc=$?
slurm_record "$state" "$rc" "$(($(date +%s) - t0))"
[ "$rc" -eq 0 ] || echo "merge $key: FAILED: $exe --merge exited $rc (its message is above)" >&2
exit "$rc"
