#!/usr/bin/env bash
# Submits the experiment drivers to Slurm: per driver one job array (one task per shard, `--shard i/n`) and a
# merge job that runs once every task has ended (`--merge`). Run it on a login node, from a built checkout on
# a file system the compute nodes share (build/bin/driver_*, the results folder, the run folder).
#   scripts/slurm/submit.sh                          every driver built (lasa with ANDP_LASA_DIR), full settings
#   scripts/slurm/submit.sh --only lasa,shapes_2d    selected drivers (short names, as scripts/bench.sh)
#   scripts/slurm/submit.sh --resubmit-failed RUN    again only the failed or missing shards (and merges) of RUN
# Options:
#   --quick                reduced settings            --arg ARG     one more driver option (repeatable)
#   --shards N             array size of every sharded driver (default: resources.conf, at most its jobs)
#   --cpus-per-task N, --mem SIZE, --time T    every driver's tasks (default: resources.conf per driver)
#   --resources FILE       another resource table (format: scripts/slurm/resources.conf)
#   --partition P, --account A, --qos Q        passed to sbatch; after `--`, any sbatch options
#   --max-running N        at most N tasks of an array at once (--array=...%N)
#   --out DIR              results root, DIR/<driver>/ each (default: the checkout's results/)
#   --run-dir DIR          logs and exit states (default: build/slurm/<date>-<time>)
#   --hold                 submit held (start with `scontrol release JOBID...`); not repeated on resubmit
#   --dry-run              print the sbatch commands, submit and change nothing
# A resubmission keeps the run's drivers, shards and options; --cpus-per-task, --mem, --time, --max-running,
# --hold and sbatch options after `--` may change (e.g. a longer --time after a time-out) and are kept.
# Then: scripts/slurm/status.sh RUN [--wait]. Exit: 0 submitted, 1 sbatch failed, 2 bad usage or refused.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
# shellcheck source-path=SCRIPTDIR source=../lib/drivers.sh
. "$root/scripts/lib/drivers.sh"
# shellcheck source-path=SCRIPTDIR source=lib.sh
. "$here/lib.sh"
die() { echo "submit.sh: $*" >&2; exit 2; }

quick="" only="" resubmit="" out="" run="" resources="$here/resources.conf" dry=0 hold=0
o_cpus="" o_mem="" o_time="" o_shards="" max_running=""
extra_args=() sbatch_extra=() fixed=() orig=("$@") submitted=()
while [ $# -gt 0 ]; do
  case "$1" in --*=*) set -- "${1%%=*}" "${1#*=}" "${@:2}" ;; esac  # --opt=value as --opt value
  case "$1" in
    --only|--arg|--shards|--cpus-per-task|--mem|--time|--resources|--partition|--account|--qos|--max-running|\
      --out|--run-dir|--resubmit-failed)
      if [ $# -lt 2 ] || [ -z "$2" ]; then die "$1 needs a value (see --help)"; fi ;;
  esac
  case "$1" in
    --quick) quick=--quick; fixed+=("$1") ;;
    --only) only=$2; fixed+=("$1"); shift ;;
    --arg) extra_args+=("$2"); fixed+=("$1"); shift ;;
    --shards) o_shards=$2; fixed+=("$1"); shift ;;
    --cpus-per-task) o_cpus=$2; shift ;;
    --mem) o_mem=$2; shift ;;
    --time) o_time=$2; shift ;;
    --resources) resources=$2; fixed+=("$1"); shift ;;
    --partition|--account|--qos) sbatch_extra+=("$1=$2"); shift ;;
    --max-running) max_running=$2; shift ;;
    --out) out=$2; fixed+=("$1"); shift ;;
    --run-dir) run=$2; fixed+=("$1"); shift ;;
    --resubmit-failed) resubmit=$2; shift ;;
    --hold) hold=1 ;;
    --dry-run) dry=1 ;;
    -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
    --) shift; sbatch_extra+=("$@"); break ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
  shift
done
positive() { [[ $2 =~ ^[1-9][0-9]*$ ]] || die "$1: expected a positive integer, got '$2'"; }
[ -z "$o_shards" ] || positive --shards "$o_shards"
[ -z "$o_cpus" ] || positive --cpus-per-task "$o_cpus"
[ -z "$max_running" ] || positive --max-running "$max_running"
[ -z "$o_mem" ] || [[ $o_mem =~ ^[1-9][0-9]*[KMGT]?$ ]] || die "--mem: expected e.g. 500M or 2G, got '$o_mem'"
[ -z "$o_time" ] || [[ $o_time =~ ^[0-9]+([:-][0-9]+)*$ ]] || die "--time: expected e.g. 30, 1:00:00 or 1-00:00:00, got '$o_time'"
if [ -n "$resubmit" ] && [ ${#fixed[@]} -gt 0 ]; then
  die "--resubmit-failed: ${fixed[*]} cannot change a submitted run (its shards must match); submit a new run"
fi
# need_slurm: called once the arguments are known to be valid, so a bad option is named even without Slurm.
need_slurm() {
  [ $dry -eq 1 ] || command -v sbatch >/dev/null ||
    die "sbatch not found: run this where Slurm's client commands are (a login node), or try --dry-run"
}

# sbatch_run WHAT KEY SBATCH_ARGS...: submits (or prints, with --dry-run) and sets `job` to the job id.
sbatch_run() {
  local what=$1 key=$2 outp
  shift 2
  if [ $dry -eq 1 ]; then
    printf '%q ' sbatch "$@"; echo; job="<$key.$what>"; return 0
  fi
  outp=$(sbatch --parsable "$@" 2>&1) || { echo "submit.sh: sbatch failed for $key ($what): $outp" >&2; exit 1; }
  job=${outp##*$'\n'}; job=${job%%;*}
  [[ $job =~ ^[0-9]+$ ]] || { echo "submit.sh: sbatch for $key ($what) printed no job id: $outp" >&2; exit 1; }
  printf '%s\t%s\t%s\t%s\n' "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "$key" "$what" "$job" >>"$run/jobs.tsv"
  submitted+=("$job")
}

# submit_driver KEY INDICES MERGE: the array of shards INDICES ("0-7" or "1,3") and, if MERGE is 1 and the
# driver has shards, its merge job. Reads exe, n, cpus, mem, time, run_args (a driver's env file).
submit_driver() {
  local key=$1 indices=$2 merge=$3 common array_job=""
  common=(--job-name="$(slurm_job_name "$run" "$key")" --chdir="$run" --cpus-per-task="$cpus" --mem="$mem"
    --time="$time")
  [ $hold -eq 0 ] || common+=(--hold)
  if [ -n "$indices" ]; then
    sbatch_run array "$key" "${common[@]}" --array="$indices${max_running:+%$max_running}" \
      --output="$run/logs/$key.shard-%a-of-$n.%A.log" "${sbatch_extra[@]}" \
      "$here/task.sh" "$here" "$run" "$key" "$n" "$exe" "${run_args[@]}"
    array_job=$job
  fi
  if [ "$merge" = 1 ] && [ "$n" -gt 1 ]; then
    sbatch_run merge "$key" "${common[@]}" ${array_job:+--dependency=afterany:$array_job} \
      --output="$run/logs/$key.merge.%j.log" "${sbatch_extra[@]}" \
      "$here/merge.sh" "$here" "$run" "$key" "$n" "$exe" "${run_args[@]}"
    echo "$key: ${indices:+array job $array_job (shards $indices of $n), }merge job $job"
  else
    echo "$key: array job $array_job (shards $indices of $n)"
  fi
}

print_array() {  # print_array NAME VALUES...: NAME=(VALUES...) as shell that sources back to the same array
  printf '%s=(' "$1"
  shift
  [ $# -eq 0 ] || printf '%q ' "$@"
  printf ')\n'
}

write_driver_env() {  # write_driver_env FILE: the variables submit_driver reads, for a resubmission
  {
    printf 'exe=%q\nn=%q\nnum_jobs=%q\ncpus=%q\nmem=%q\ntime=%q\nout_dir=%q\n' \
      "$exe" "$n" "$num_jobs" "$cpus" "$mem" "$time" "$out_dir"
    print_array run_args "${run_args[@]}"
  } >"$1"
}

write_run_env() {
  {
    printf 'root=%q\nout=%q\nmax_running=%q\n' "$root" "$out" "$max_running"
    print_array sbatch_extra "${sbatch_extra[@]}"
  } >"$run/run.env"
}

next_steps() {
  echo "run folder: $run"
  echo "  progress:  scripts/slurm/status.sh $run   (--wait to block until every job has ended)"
  echo "  failures:  scripts/slurm/submit.sh --resubmit-failed $run"
  [ $hold -eq 0 ] || echo "  held: start them with scontrol release ${submitted[*]}"
}

# ---- resubmission: only what did not succeed, with the run's own settings.
if [ -n "$resubmit" ]; then
  run=$(cd "$resubmit" 2>/dev/null && pwd) || die "--resubmit-failed: no such run folder '$resubmit'"
  [ -f "$run/run.env" ] || die "--resubmit-failed: $run is not a run folder of submit.sh (no run.env)"
  new_extra=("${sbatch_extra[@]}") new_max=$max_running
  # shellcheck source=/dev/null
  . "$run/run.env"
  sbatch_extra+=("${new_extra[@]}")
  max_running=${new_max:-$max_running}
  keys=()
  for f in "$run"/drivers/*.env; do [ -f "$f" ] && keys+=("$(basename "$f" .env)"); done
  [ ${#keys[@]} -gt 0 ] || die "--resubmit-failed: $run/drivers holds no driver"
  need_slurm
  busy=()
  for key in "${keys[@]}"; do
    ids=$(slurm_active "$run" "$key") || die "squeue failed: is the Slurm controller reachable?"
    [ -z "$ids" ] || busy+=("$key (jobs ${ids//$'\n'/ })")
  done
  [ ${#busy[@]} -eq 0 ] || die "still queued or running: ${busy[*]}; wait for them (scripts/slurm/status.sh" \
    "$run --wait) or scancel them, then resubmit"
  [ $dry -eq 1 ] || write_run_env
  count=0
  for key in "${keys[@]}"; do
    # shellcheck source=/dev/null
    . "$run/drivers/$key.env"
    if slurm_merge_done "$run" "$key" "$n" "$out_dir"; then echo "$key: done, nothing to resubmit"; continue; fi
    cpus=${o_cpus:-$cpus} mem=${o_mem:-$mem} time=${o_time:-$time}
    [ $dry -eq 1 ] || write_driver_env "$run/drivers/$key.env"
    # The shards to run again; none (all there) means the merge alone. Unsharded: the one task writes the report.
    failed=0
    [ "$n" -eq 1 ] || failed=$(slurm_not_ok "$run" "$key" "$n" "$out_dir" | paste -sd, -)
    submit_driver "$key" "$failed" 1
    count=$((count + 1))
  done
  [ $count -gt 0 ] || { echo "nothing to resubmit: every driver of $run has its report"; exit 0; }
  next_steps
  exit 0
fi

# ---- a new run.
bin=${ANDP_BUILD_DIR:-$root/build}/bin
[ -f "$resources" ] || die "--resources: no such file '$resources'"
mapfile -t exes < <(andp_drivers "$bin" "$only")
[ ${#exes[@]} -gt 0 ] || die "no driver in $bin matches '${only:-*}': build first (scripts/build.sh)"
if [ -n "$only" ]; then
  IFS=, read -ra names <<<"$only"
  for name in "${names[@]}"; do
    found=0
    for exe in "${exes[@]}"; do [ "$(andp_driver_short "$exe")" = "$name" ] && found=1; done
    [ $found -eq 1 ] || die "--only: no driver '$name' in $bin (there: $(andp_drivers "$bin" "" |
      while read -r e; do printf '%s ' "$(andp_driver_short "$e")"; done))"
  done
fi
out=$(realpath -m "${out:-$root/results}")
run=$(realpath -m "${run:-$(dirname "$bin")/slurm/$(date +%Y%m%d-%H%M%S)}")
[ ! -e "$run/run.env" ] || die "--run-dir: $run already holds a run (resubmit it with --resubmit-failed)"
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless} LP_NUM_THREADS=${LP_NUM_THREADS:-1}  # sbatch passes them on

# resource LINE_KEY: sets cpus mem time shards from the table's line for the driver (or "*").
resource() {
  local line
  line=$(awk -v k="$1" '!/^[[:space:]]*(#|$)/ && $1 == k { print NR ": " $0; exit }' "$resources")
  [ -n "$line" ] || line=$(awk '!/^[[:space:]]*(#|$)/ && $1 == "*" { print NR ": " $0; exit }' "$resources")
  [ -n "$line" ] || die "$resources: no line for driver '$1' and no '*' line"
  local lineno=${line%%:*} rest
  rest=${line#*: }
  read -r _ cpus mem time shards extra <<<"$rest"
  if [ -n "${extra:-}" ] || [ -z "${shards:-}" ]; then
    die "$resources:$lineno: expected 'driver cpus mem time shards', got '$rest'"
  fi
  [[ $cpus =~ ^[1-9][0-9]*$ ]] || die "$resources:$lineno: cpus: not a positive integer: '$cpus'"
  [[ $mem =~ ^[1-9][0-9]*[KMGT]?$ ]] || die "$resources:$lineno: mem: expected e.g. 500M or 2G, got '$mem'"
  [[ $time =~ ^[0-9]+([:-][0-9]+)*$ ]] || die "$resources:$lineno: time: expected e.g. 1:00:00, got '$time'"
  [[ $shards =~ ^[1-9][0-9]*$ ]] || die "$resources:$lineno: shards: not a positive integer: '$shards'"
}

# Plan every driver first (into a scratch folder), so a bad table line or driver submits nothing.
plan=$(mktemp -d)
trap 'rm -rf "$plan"' EXIT
declare -A seen=()
keys=()
for exe in "${exes[@]}"; do
  if andp_lasa_missing "$exe" >/dev/null; then
    andp_wanted lasa "${only:-none}" && die "lasa: set ANDP_LASA_DIR to the LASA data set's DataSet/ folder"
    echo "lasa: not submitted"; andp_lasa_missing "$exe"; continue
  fi
  andp_driver_args "$exe" "$quick"
  args+=("${extra_args[@]}")
  desc=$("$exe" "${args[@]}" --describe 2>&1) || die "$(basename "$exe") ${args[*]} --describe failed: $desc"
  [[ $desc =~ \"name\":\"([^\"]+)\" ]] || die "$(basename "$exe") --describe: no name in: $desc"
  key=${BASH_REMATCH[1]}
  [ -z "${seen[$key]:-}" ] || die "two drivers write '$key' (${seen[$key]} and $exe)"
  seen[$key]=$exe
  num_jobs=$(andp_num_jobs "$exe" "${args[@]}") || die "$(basename "$exe"): cannot read its number of jobs"
  resource "$key"
  cpus=${o_cpus:-$cpus} mem=${o_mem:-$mem} time=${o_time:-$time} shards=${o_shards:-$shards}
  n=1
  if [[ $desc == *'"may_shard":true'* ]] && [ "$num_jobs" -gt 1 ]; then
    n=$((shards < num_jobs ? shards : num_jobs))
  fi
  out_dir="$out/$key"
  run_args=("${args[@]}" --out "$out_dir")
  write_driver_env "$plan/$key.env"
  keys+=("$key")
  echo "$key: $n shard(s) of $num_jobs jobs, $cpus cpu, $mem, $time each -> $out_dir"
done
[ ${#keys[@]} -gt 0 ] || die "nothing to submit"
need_slurm
if [ $dry -eq 0 ]; then
  mkdir -p "$run/logs" "$run/state" || die "--run-dir: cannot create $run"
  mkdir -p "$run/drivers" && cp "$plan"/*.env "$run/drivers/"
  write_run_env
  { printf '%q ' "$0" "${orig[@]}"; echo; git -C "$root" describe --always --dirty 2>/dev/null || true; } \
    >"$run/submitted"
fi
for key in "${keys[@]}"; do
  # shellcheck source=/dev/null
  . "$plan/$key.env"
  # Shards of an earlier run (another shard count, or this count's failures) would join this merge.
  [ $dry -eq 1 ] || rm -rf "$out_dir/shards"
  submit_driver "$key" "0-$((n - 1))" 1
done
[ $dry -eq 1 ] || next_steps
