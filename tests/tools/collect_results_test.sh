#!/usr/bin/env bash
# collect_results on a copy of the committed results: it reads every report and every micro-benchmark file
# (Google Benchmark JSON and the Python overhead measurement), and writes results/README.md, leaving the
# front-door README alone; a results file it
# cannot read is named.
#   collect_results_test.sh SOURCE_DIR path/to/collect_results
set -uo pipefail
root=${1:?usage: collect_results_test.sh SOURCE_DIR COLLECT_RESULTS}
tool=${2:?usage: collect_results_test.sh SOURCE_DIR COLLECT_RESULTS}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cp -r "$root/README.md" "$root/results" "$dir/"
out=$("$tool" --root "$dir" 2>&1) || fail "collect_results failed on the committed results: $out"
for f in "$dir"/results/micro/*.json; do
  name=$(basename "$f" .json)
  grep -q "\*\*$name\*\*" "$dir/results/README.md" || fail "results/README.md lacks micro-benchmark $name"
done
for f in "$dir"/results/*/*.json; do
  [ "$(basename "$(dirname "$f")")" = micro ] && continue
  [ "$(basename "$f" .json)" = "$(basename "$(dirname "$f")")" ] || continue
  title=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["title"])' "$f")
  grep -qF "$title" "$dir/results/README.md" || fail "results/README.md lacks the report '$title'"
done
cmp -s "$dir/README.md" "$root/README.md" || fail "collect_results changed the front-door README"
# A truncated report is named, and results/README.md is left as it was.
cp "$dir/results/README.md" "$dir/README.before"
echo '{"title": ' >"$dir/results/shapes_2d/shapes_2d.json"
out=$("$tool" --root "$dir" 2>&1) && fail "a truncated report was accepted"
[[ $out == *"shapes_2d.json"* ]] || fail "the error does not name the file: $out"
cmp -s "$dir/results/README.md" "$dir/README.before" || fail "a failed collection changed results/README.md"
echo "collect_results: OK"
