# shellcheck shell=bash
# What submit.sh, status.sh and the merge job share about a run folder (sourced; callers set -euo pipefail).
# A run folder RUN holds:
#   RUN/run.env            the submission: checkout, results root, sbatch options (shell, sourced)
#   RUN/drivers/KEY.env    one driver: executable, options, shard count, resources (shell, sourced)
#   RUN/state/KEY.shard-I.rc, RUN/state/KEY.merge.rc   one line each, "rc=N job=J host=H seconds=S"
#   RUN/logs/KEY.shard-I-of-N.JOBID.log, RUN/logs/KEY.merge.JOBID.log   every attempt's output
#   RUN/jobs.tsv           every sbatch: time, key, what, job id
# KEY is the driver's spec name (its --describe "name", also its results folder).

slurm_rc() {  # slurm_rc FILE: prints the exit status recorded in FILE, nothing if absent or unreadable
  local line
  [ -f "$1" ] && read -r line <"$1" && [[ $line =~ ^rc=([0-9]+) ]] && echo "${BASH_REMATCH[1]}"
  return 0
}

slurm_state() {  # slurm_state FILE: prints "ok", "missing" or "failed: <the recorded line>"
  local rc line
  rc=$(slurm_rc "$1")
  if [ -z "$rc" ]; then echo missing
  elif [ "$rc" = 0 ]; then echo ok
  else read -r line <"$1"; echo "failed: $line"; fi
}

slurm_shard_file() {  # slurm_shard_file OUT_DIR KEY I N: where the driver writes shard I of N (its harness)
  echo "$1/shards/$2.shard-$3-of-$4.json"
}

slurm_shard() {  # slurm_shard RUN KEY I N OUT_DIR: "ok", "missing", "failed: <line>" or "lost: <shard file>"
  local s
  s=$(slurm_state "$1/state/$2.shard-$3.rc")
  # A shard that ended well but whose file is gone (deleted, or the folder cleared by a later submission into
  # the same results folder) must run again before a merge.
  if [ "$s" = ok ] && [ "$4" -gt 1 ] && [ ! -f "$(slurm_shard_file "$5" "$2" "$3" "$4")" ]; then
    s="lost: $(slurm_shard_file "$5" "$2" "$3" "$4")"
  fi
  echo "$s"
}

slurm_not_ok() {  # slurm_not_ok RUN KEY N OUT_DIR: prints the shard indices 0..N-1 that must run (again)
  local i
  for ((i = 0; i < $3; i++)); do
    [ "$(slurm_shard "$1" "$2" "$i" "$3" "$4")" = ok ] || echo "$i"
  done
}

slurm_merge_done() {  # slurm_merge_done RUN KEY N OUT_DIR: true if the run wrote the report and it is still there
  local what=merge
  [ "$3" -gt 1 ] || what=shard-0
  [ "$(slurm_rc "$1/state/$2.$what.rc")" = 0 ] && [ -f "$4/$2.md" ]
}

slurm_log() {  # slurm_log RUN KEY WHAT: the newest log of WHAT (shard-I-of-N or merge), or a placeholder
  local f newest=""
  for f in "$1/logs/$2.$3".*.log; do
    [ -e "$f" ] && { [ -z "$newest" ] || [ "$f" -nt "$newest" ]; } && newest=$f
  done
  echo "${newest:-(no log in $1/logs)}"
}

slurm_job_name() {  # slurm_job_name RUN KEY: the sbatch --job-name of KEY's jobs in RUN (unique per run)
  local sum
  sum=$(printf '%s' "$1" | cksum)
  echo "andp.$(basename "$1").${sum%% *}.$2"  # the checksum of the full path: two runs named alike differ
}

slurm_active() {  # slurm_active RUN KEY: prints the queued or running job ids of KEY in RUN (squeue)
  squeue -h -o %i --name="$(slurm_job_name "$1" "$2")"
}

slurm_record() {  # slurm_record FILE RC SECONDS [NOTE]: writes FILE atomically in the state format
  local job=${SLURM_JOB_ID:-?}
  [ -n "${SLURM_ARRAY_JOB_ID:-}" ] && job=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}
  printf 'rc=%s job=%s host=%s seconds=%s%s\n' "$2" "$job" "$(hostname -s)" "$3" "${4:+ $4}" >"$1.tmp"
  mv -f "$1.tmp" "$1"
}
