#!/usr/bin/env bash
# The regression check must pass inside the thresholds, fail outside them and on a missing metric or file,
# and refuse (exit 2) thresholds that check nothing.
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
# A thresholds file or selection that checks nothing is an error (exit 2), never a pass.
echo '{"metrics": {"a.frac_min": 1.0, "b.err": 0.2}}' >"$dir/r/demo/demo.json"
n=6
for bad in '{}' 'null' '[]' '{"_doc": "only a comment"}' '{"demo": {}}' '{"demo": {"a.frac_min": {"minimum": 1}}}' \
           '{"demo": {"a.frac_min": {}}}' '{"demo": {"a.frac_min": {"min": "1"}}}'; do
  echo "$bad" >"$dir/bad.json"
  "$check" --results "$dir/r" --thresholds "$dir/bad.json" >/dev/null 2>&1
  rc=$?; n=$((n+1))
  [ $rc -eq 2 ] || { echo "FAIL: thresholds $bad gave exit $rc, not 2"; fails=$((fails+1)); }
done
"$check" --results "$dir/r" --thresholds "$dir/t.json" --only nodriver >/dev/null 2>&1
rc=$?; n=$((n+1))
[ $rc -eq 2 ] || { echo "FAIL: --only naming no driver gave exit $rc, not 2"; fails=$((fails+1)); }
msg=$("$check" --results "$dir/r" --thresholds "$dir/bad.json" 2>&1 >/dev/null)
n=$((n+1))
[[ "$msg" == *"bad.json: demo.a.frac_min.min: must be a finite number"* ]] || { echo "FAIL: message does not name the bound: $msg"; fails=$((fails+1)); }
echo '{"tables": {}}' >"$dir/r/demo/demo.json"
"$check" --results "$dir/r" --thresholds "$dir/t.json" >/dev/null 2>&1
rc=$?; n=$((n+1))
[ $rc -eq 2 ] || { echo "FAIL: results without metrics gave exit $rc, not 2"; fails=$((fails+1)); }
# A hostile results file nested a million deep is refused while parsing, without a crash.
python3 -c 'print("{\"metrics\": " + "[" * 1000000 + "]" * 1000000 + "}")' >"$dir/r/demo/demo.json"
msg=$("$check" --results "$dir/r" --thresholds "$dir/t.json" 2>&1 >/dev/null)
rc=$?; n=$((n+1))
{ [ $rc -eq 2 ] && [[ "$msg" == *"nested deeper than 64 levels"* ]]; } || { echo "FAIL: deep JSON gave exit $rc: $msg"; fails=$((fails+1)); }
echo "check_regression: $((n - fails)) passed, $fails failed"
[ $fails -eq 0 ]
