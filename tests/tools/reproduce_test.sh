#!/usr/bin/env bash
# scripts/reproduce.sh on a folder of "committed" tables made here by a single run: the same table comes out
# of a 2-shard run and reproduces; a changed cell, a table without its command and an unknown name fail,
# each with its reason.
set -uo pipefail
root=${1:?usage: reproduce_test.sh SOURCE_DIR BUILD_DIR}
build=${2:?usage: reproduce_test.sh SOURCE_DIR BUILD_DIR}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
fail() { echo "FAIL: $1"; [ -f "$dir/out.txt" ] && cat "$dir/out.txt"; exit 1; }
reproduce() {
  ANDP_RESULTS_DIR="$dir/results" ANDP_BUILD_DIR="$build" ANDP_BENCH_SHARDS=2 \
    bash "$root/scripts/reproduce.sh" "$@" >"$dir/out.txt" 2>&1
}
table="$dir/results/shapes_2d/shapes_2d.json"
"$build/bin/driver_shapes_2d" --quick --verbose 0 --out "$dir/results/shapes_2d" >/dev/null || fail "driver run"

reproduce --only shapes_2d || fail "a fresh table did not reproduce"
grep -q "shapes_2d: reproduced" "$dir/out.txt" || fail "no 'reproduced' line"

cp "$table" "$dir/good.json"
/usr/bin/python3 - "$table" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
t = next(t for t in j["tables"] if t["title"].startswith("Per seed"))
c = t["columns"].index("SEDS err test")
t["rows"][0][c] *= 1.01
json.dump(j, open(sys.argv[1], "w"))
PY
reproduce --only shapes_2d && fail "a changed cell reproduced"
grep -q "row 1 (andp), column 'SEDS err test'" "$dir/out.txt" || fail "the changed cell is not named"
grep -q "NOT reproduced: shapes_2d" "$dir/out.txt" || fail "no summary of what failed"

/usr/bin/python3 - "$dir/good.json" "$table" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
del j["driver"]
json.dump(j, open(sys.argv[2], "w"))
PY
reproduce --only shapes_2d && fail "a table without its command reproduced"
grep -q "no 'driver' and 'options' recorded" "$dir/out.txt" || fail "no reason for the missing command"

reproduce --only nothing_here
[ $? -eq 2 ] || fail "an unknown table name did not exit 2"
grep -q "no committed table" "$dir/out.txt" || fail "no reason for the unknown name"
echo "reproduce: 4 passed, 0 failed"
