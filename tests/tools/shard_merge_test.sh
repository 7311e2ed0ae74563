#!/usr/bin/env bash
# A driver run as a 2-shard job array and merged must give exactly the tables of a single run.
set -uo pipefail
driver=${1:?usage: shard_merge_test.sh path/to/driver}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
name=$(basename "$driver"); name=${name#driver_}
"$driver" --quick --verbose 0 --out "$dir/single" >/dev/null || { echo "FAIL: single run"; exit 1; }
"$driver" --quick --verbose 0 --out "$dir/sharded" --shard 0/2 >/dev/null || { echo "FAIL: shard 0/2"; exit 1; }
"$driver" --quick --verbose 0 --out "$dir/sharded" --merge >/dev/null 2>&1 && { echo "FAIL: merge with a shard missing succeeded"; exit 1; }
"$driver" --quick --verbose 0 --out "$dir/sharded" --shard 1/2 >/dev/null || { echo "FAIL: shard 1/2"; exit 1; }
"$driver" --quick --verbose 0 --out "$dir/sharded" --merge >/dev/null || { echo "FAIL: merge"; exit 1; }
# The per-run table (the driver's second); its last column, training time, legitimately differs.
for csv in "$dir"/single/*_1.csv; do
  a=$(sed 's/,[^,]*$//' "$csv"); b=$(sed 's/,[^,]*$//' "$dir/sharded/$(basename "$csv")")
  if [ "$a" != "$b" ]; then echo "FAIL: $(basename "$csv") differs between single and merged runs"; exit 1; fi
done
echo "shard_merge: 1 passed, 0 failed"
