#!/usr/bin/env bash
# scripts/bench.sh shards exactly the drivers whose --describe says "may_shard" (the field of the driver's
# spec, not a list of names in the script), and every driver of the build keeps the choice it had.
set -uo pipefail
root=${1:?usage: bench_may_shard_test.sh SOURCE_DIR BIN_DIR}
bin=${2:?usage: bench_may_shard_test.sh SOURCE_DIR BIN_DIR}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
passed=0

# no_budgets NAME DESCRIBE_JSON: no recipe that feeds a table stops on the wall clock (a slow or busy machine
# would train fewer epochs, so another model).
no_budgets() {
  local budgets
  budgets=$(python3 -c '
import json, sys
def walk(v, path):
    if isinstance(v, dict):
        for k, x in v.items():
            if k == "max_seconds" and isinstance(x, (int, float)) and x > 0: print(path + "." + k, "=", x)
            walk(x, path + "." + k)
    elif isinstance(v, list):
        for i, x in enumerate(v): walk(x, f"{path}[{i}]")
walk(json.loads(sys.argv[1])["config"], "config")' "$2") || fail "$1: --describe is not JSON"
  [ -z "$budgets" ] || fail "$1: a wall-clock training budget in its config: $budgets"
}

# 1. The field decides: two stand-in drivers that differ only in what --describe says.
mkdir -p "$dir/build/bin"
for kind in true false; do
  cat >"$dir/build/bin/driver_fake_$kind" <<SH
#!/usr/bin/env bash
[ "\${*: -1}" = --describe ] && echo '{"name":"fake","may_shard":$kind}'
SH
  chmod +x "$dir/build/bin/driver_fake_$kind"
done
list=$(ANDP_BUILD_DIR="$dir/build" bash "$root/scripts/bench.sh" --list) || fail "bench.sh --list failed"
grep -qx "driver_fake_true (sharded)" <<<"$list" || fail "a driver with may_shard true is not sharded: $list"
grep -qx "driver_fake_false" <<<"$list" || fail "a driver with may_shard false is sharded: $list"
passed=$((passed + 1))

# 2. The real drivers: --describe is JSON naming the driver, and every one of them shards (LASA too: its fits
# are independent jobs, as the other drivers' runs are).
for exe in "$bin"/driver_*; do
  name=$(basename "$exe")
  args=()
  if [ "$name" = driver_lasa ]; then
    "$exe" --write-synthetic "$dir/lasa" >/dev/null || fail "driver_lasa --write-synthetic"
    args=(--data "$dir/lasa")
  fi
  d=$("$exe" "${args[@]}" --quick --out "$dir/out_$name" --describe 2>/dev/null) || fail "$name --describe failed"
  python3 -c 'import json, sys; j = json.loads(sys.argv[1]); assert {"name", "title", "num_jobs", "may_shard", "config"} <= set(j)' "$d" ||
    fail "$name --describe: not the expected JSON: $d"
  no_budgets "$name" "$d"
  [[ $d == *'"may_shard":true'* ]] || fail "$name: may_shard is not true"
  # --describe runs nothing: no results folder appears.
  [ ! -e "$dir/out_$name" ] || fail "$name --describe created its results folder"
  passed=$((passed + 1))
done
# The multi-task driver's paper-network recipe too (--paper-cnn, results/multitask_paper_cnn).
if [ -x "$bin/driver_sim_multitask" ]; then
  d=$("$bin/driver_sim_multitask" --paper-cnn --out "$dir/out_paper" --describe 2>/dev/null) ||
    fail "driver_sim_multitask --paper-cnn --describe failed"
  no_budgets "driver_sim_multitask --paper-cnn" "$d"
  passed=$((passed + 1))
fi
# --quick: the synthetic LASA folder holds a few shapes, not the 26 a full run needs.
list=$(ANDP_BUILD_DIR="$(dirname "$bin")" ANDP_LASA_DIR="$dir/lasa" bash "$root/scripts/bench.sh" --list --quick) ||
  fail "bench.sh --list on the build failed"
grep -qx "driver_shapes_2d (sharded)" <<<"$list" || fail "bench.sh does not shard driver_shapes_2d: $list"
grep -qx "driver_lasa (sharded)" <<<"$list" || fail "bench.sh does not shard driver_lasa: $list"
passed=$((passed + 1))
echo "bench_may_shard: $passed passed, 0 failed"
