#!/usr/bin/env bash
# scripts/slurm/submit.sh --dry-run, which needs no Slurm: the sbatch lines it would run (array size from the
# driver's --describe and the resource table, the merge depending on the array, pass-through options), that
# it creates nothing, and that bad options and tables are refused with a message naming them.
#   slurm_submit_plan_test.sh SOURCE_DIR BIN_DIR
set -uo pipefail
root=${1:?usage: slurm_submit_plan_test.sh SOURCE_DIR BIN_DIR}
bin=${2:?usage: slurm_submit_plan_test.sh SOURCE_DIR BIN_DIR}
submit=$root/scripts/slurm/submit.sh
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# The whole test runs with a PATH that has no Slurm, whatever this machine has installed (the slurm_sweep
# test installs it): every program of the PATH's folders but Slurm's client commands, linked into one folder.
mkdir -p "$dir/path"
IFS=: read -ra path_dirs <<<"$PATH"
for d in "${path_dirs[@]}"; do
  for f in "$d"/*; do
    name=$(basename "$f")
    case "$name" in sbatch | squeue | scontrol | scancel | sacct | sinfo | srun | salloc | sstat) continue ;; esac
    [ -x "$f" ] && [ ! -e "$dir/path/$name" ] && ln -s "$f" "$dir/path/$name"
  done
done
export PATH=$dir/path
! command -v sbatch >/dev/null || fail "sbatch still on the test's PATH"
passed=0
plan() { ANDP_BUILD_DIR=$(dirname "$bin") "$submit" --dry-run --out "$dir/out" --run-dir "$dir/run" "$@" 2>&1; }
refused() {  # refused MESSAGE ARGS...: submit.sh --dry-run ... ARGS exits 2 and says MESSAGE
  local want=$1 got rc
  shift
  if [ "$1" = --resubmit-failed ]; then got=$("$submit" "$@" 2>&1); else got=$(plan "$@"); fi
  rc=$?
  [ $rc -eq 2 ] || fail "submit.sh $* exited $rc, not 2: $got"
  [[ $got == *"$want"* ]] || fail "submit.sh $*: message lacks '$want': $got"
  passed=$((passed + 1))
}

# 1. A sharded driver: one array of --shards tasks, then the merge after it; resources from the table.
out=$(plan --only stability_sweep --quick --shards 3 --partition debug --max-running 2 -- --qos=low) ||
  fail "dry run: $out"
array=$(grep "^sbatch .*task.sh" <<<"$out") || fail "no array line: $out"
merge=$(grep "^sbatch .*merge.sh" <<<"$out") || fail "no merge line: $out"
for want in "--array=0-2%2" "--cpus-per-task=1" "--mem=1G" "--time=00:30:00" "--partition=debug" "--qos=low" \
  "--output=$dir/run/logs/stability_sweep.shard-%a-of-3.%A.log" "stability_sweep 3 $bin/driver_stability_sweep --quick --save-models $(dirname "$bin")/models/stability_sweep --out $dir/out/stability_sweep"; do
  [[ $array == *" $want"* ]] || fail "array line lacks '$want': $array"
done
for want in "--dependency=afterany:" "--partition=debug" "--qos=low" "--output=$dir/run/logs/stability_sweep.merge.%j.log"; do
  [[ $merge == *" $want"* ]] || fail "merge line lacks '$want': $merge"
done
[ ! -e "$dir/run" ] || fail "--dry-run created the run folder"
[ ! -e "$dir/out" ] || fail "--dry-run created the results folder"
passed=$((passed + 1))

# 1b. --arg passes driver options through, in order (`--arg --seeds --arg 5` of docs/cluster.md).
out=$(plan --only stability_sweep --quick --shards 2 --arg --seeds --arg 5) || fail "dry run with --arg: $out"
grep -q -- "stability_sweep 2 $bin/driver_stability_sweep --quick --save-models $(dirname "$bin")/models/stability_sweep --seeds 5 --out " <<<"$out" ||
  fail "--arg --seeds --arg 5 not passed to the driver: $out"
passed=$((passed + 1))

# 2. The array never exceeds the driver's jobs (6 in quick mode); --mem/--time/--cpus-per-task override.
out=$(plan --only stability_sweep --quick --shards 100 --mem 300M --time 10 --cpus-per-task 2) || fail "$out"
grep -q -- "--array=0-7 " <<<"$out" || fail "--shards 100 not capped at the 8 jobs: $out"
grep -q -- "--cpus-per-task=2 --mem=300M --time=10 " <<<"$out" || fail "overrides not applied: $out"
passed=$((passed + 1))

# 3. A driver whose spec does not say may_shard runs as one task and has no merge; "*" covers unlisted ones.
mkdir -p "$dir/fake/bin"
for kind in true false; do
  cat >"$dir/fake/bin/driver_fake_$kind" <<SH
#!/usr/bin/env bash
[ "\${*: -1}" = --describe ] && echo '{"name":"fake_$kind","num_jobs":5,"may_shard":$kind}'
SH
  chmod +x "$dir/fake/bin/driver_fake_$kind"
done
printf 'fake_true 2 3G 2:00:00 4\n* 1 1G 0:10:00 9\n' >"$dir/table"
out=$(ANDP_BUILD_DIR=$dir/fake "$submit" --dry-run --resources "$dir/table" --run-dir "$dir/run" 2>&1) || fail "$out"
grep -q -- "--cpus-per-task=2 --mem=3G --time=2:00:00 --array=0-3 .*fake_true 4 " <<<"$out" ||
  fail "fake_true: not 4 shards with its table line: $out"
grep -q -- "--cpus-per-task=1 --mem=1G --time=0:10:00 --array=0-0 .*fake_false 1 " <<<"$out" ||
  fail "fake_false: not one task with the '*' line: $out"
[ "$(grep -c "merge.sh" <<<"$out")" -eq 1 ] || fail "a merge for the unsharded driver, or none for the other: $out"
passed=$((passed + 1))

# 4. Refusals, each naming what is wrong.
refused "--shards: expected a positive integer, got '0'" --only stability_sweep --shards 0
refused "--mem: expected e.g. 500M or 2G, got '2X'" --only stability_sweep --mem 2X
refused "--time: expected" --only stability_sweep --time soon
refused "unknown option '--bogus'" --bogus
refused "--partition needs a value" --partition
refused "--only: no driver 'nope'" --only stability_sweep,nope
printf 'stability_sweep 1 1G 0:10:00\n' >"$dir/short_table"
refused "$dir/short_table:1: expected 'driver cpus mem time shards'" --only stability_sweep --resources "$dir/short_table"
printf 'shapes_2d 1 1G 0:10:00 2\n' >"$dir/no_star"
refused "$dir/no_star: no line for driver 'stability_sweep' and no '*' line" --only stability_sweep --resources "$dir/no_star"
printf 'stability_sweep one 1G 0:10:00 2\n' >"$dir/bad_cpus"
refused "$dir/bad_cpus:1: cpus: not a positive integer: 'one'" --only stability_sweep --resources "$dir/bad_cpus"
refused "--resources: no such file" --only stability_sweep --resources "$dir/none"
refused "--resubmit-failed: no such run folder" --resubmit-failed "$dir/none"
mkdir -p "$dir/not_a_run"
refused "is not a run folder of submit.sh" --resubmit-failed "$dir/not_a_run"
refused "--resubmit-failed: --quick cannot change a submitted run" --resubmit-failed "$dir/not_a_run" --quick
# 5. Without --dry-run and without Slurm: a valid plan is refused for want of sbatch, after the arguments are
#    checked (a bad option is still named as such), and nothing is created.
got=$(ANDP_BUILD_DIR=$(dirname "$bin") "$submit" --only stability_sweep --quick --run-dir "$dir/run" 2>&1)
rc=$?
[ $rc -eq 2 ] && [[ $got == *"sbatch not found"* ]] || fail "no-Slurm submission: exit $rc: $got"
[ ! -e "$dir/run" ] || fail "a submission refused for want of sbatch created the run folder"
passed=$((passed + 1))
got=$(ANDP_BUILD_DIR=$(dirname "$bin") "$submit" --only stability_sweep --shards 0 2>&1)
[[ $got == *"--shards: expected a positive integer"* ]] || fail "bad option without Slurm not named: $got"
passed=$((passed + 1))
if [ -x "$bin/driver_lasa" ]; then
  ANDP_LASA_DIR="" refused "lasa: set ANDP_LASA_DIR" --only lasa
fi
echo "slurm_submit_plan: $passed passed, 0 failed"
