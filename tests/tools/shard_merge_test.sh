#!/usr/bin/env bash
# A driver run as a 2-shard job array and merged must give exactly the tables of a single run.
#   shard_merge_test.sh path/to/driver [SOURCE_DIR]
# With SOURCE_DIR, every table of the JSON report is compared too (scripts/compare_results.py, wall-clock
# columns aside). driver_lasa runs on a synthetic folder in the data set's format (the data is not shipped).
set -uo pipefail
driver=${1:?usage: shard_merge_test.sh path/to/driver [SOURCE_DIR]}
root=${2:-}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
name=$(basename "$driver"); name=${name#driver_}; name=${name#sim_}  # the results' short name
args=(--quick --verbose 0)
if [ "$name" = lasa ]; then
  "$driver" --write-synthetic "$dir/data" >/dev/null || { echo "FAIL: --write-synthetic"; exit 1; }
  args+=(--data "$dir/data")
fi
"$driver" "${args[@]}" --out "$dir/single" >/dev/null || { echo "FAIL: single run"; exit 1; }
"$driver" "${args[@]}" --out "$dir/sharded" --shard 0/2 >/dev/null || { echo "FAIL: shard 0/2"; exit 1; }
"$driver" "${args[@]}" --out "$dir/sharded" --merge >/dev/null 2>&1 && { echo "FAIL: merge with a shard missing succeeded"; exit 1; }
"$driver" "${args[@]}" --out "$dir/sharded" --shard 1/2 >/dev/null || { echo "FAIL: shard 1/2"; exit 1; }
"$driver" "${args[@]}" --out "$dir/sharded" --merge >/dev/null || { echo "FAIL: merge"; exit 1; }
# The per-run table (the driver's second); its last column, training time, legitimately differs.
for csv in "$dir"/single/*_1.csv; do
  a=$(sed 's/,[^,]*$//' "$csv"); b=$(sed 's/,[^,]*$//' "$dir/sharded/$(basename "$csv")")
  if [ "$a" != "$b" ]; then echo "FAIL: $(basename "$csv") differs between single and merged runs"; exit 1; fi
done
if [ -n "$root" ]; then
  python3 "$root/scripts/compare_results.py" "$dir/single/$name.json" "$dir/sharded/$name.json" >"$dir/cmp" ||
    { cat "$dir/cmp"; echo "FAIL: $name.json: the merged tables differ from the single run's"; exit 1; }
fi
echo "shard_merge: 1 passed, 0 failed"
