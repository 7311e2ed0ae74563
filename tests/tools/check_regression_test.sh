#!/usr/bin/env bash
# The regression check must pass inside the thresholds, fail outside them and on a missing metric or file.
set -uo pipefail
check=${1:?usage: check_regression_test.sh path/to/check_regression}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/r/demo"
cat >"$dir/t.json" <<'J'
{"_doc": "test", "demo": {"a.frac_min": {"min": 1.0}, "b.err": {"max": 0.5}}}
J
fails=0
echo '{"metrics": {"a.frac_min": 1.0, "b.err": 0.2}}' >"$dir/r/demo/demo.json"
"$check" --results "$dir/r" --thresholds "$dir/t.json" >/dev/null || { echo "FAIL: inside bounds rejected"; fails=$((fails+1)); }
echo '{"metrics": {"a.frac_min": 0.99, "b.err": 0.2}}' >"$dir/r/demo/demo.json"
"$check" --results "$dir/r" --thresholds "$dir/t.json" >/dev/null && { echo "FAIL: min violation passed"; fails=$((fails+1)); }
echo '{"metrics": {"a.frac_min": 1.0, "b.err": 0.7}}' >"$dir/r/demo/demo.json"
"$check" --results "$dir/r" --thresholds "$dir/t.json" >/dev/null && { echo "FAIL: max violation passed"; fails=$((fails+1)); }
echo '{"metrics": {"a.frac_min": 1.0}}' >"$dir/r/demo/demo.json"
"$check" --results "$dir/r" --thresholds "$dir/t.json" >/dev/null && { echo "FAIL: missing metric passed"; fails=$((fails+1)); }
rm "$dir/r/demo/demo.json"
"$check" --results "$dir/r" --thresholds "$dir/t.json" >/dev/null && { echo "FAIL: missing file passed"; fails=$((fails+1)); }
echo '{"metrics": ' >"$dir/r/demo/demo.json"
"$check" --results "$dir/r" --thresholds "$dir/t.json" >/dev/null 2>&1; [ $? -eq 2 ] || { echo "FAIL: corrupt file not exit 2"; fails=$((fails+1)); }
echo "check_regression: $((6 - fails)) passed, $fails failed"
[ $fails -eq 0 ]
