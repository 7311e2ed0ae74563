#!/usr/bin/env bash
# collect_results on a copy of the committed results: it reads every report and every micro-benchmark file
# (Google Benchmark JSON and the Python overhead measurement), and writes both summaries; a results file it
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
grep -q "results:begin" "$dir/README.md" || fail "the README lost its results markers"
# A truncated report is named, and the README is left as it was.
cp "$dir/README.md" "$dir/README.before"
echo '{"title": ' >"$dir/results/shapes_2d/shapes_2d.json"
out=$("$tool" --root "$dir" 2>&1) && fail "a truncated report was accepted"
[[ $out == *"shapes_2d.json"* ]] || fail "the error does not name the file: $out"
cmp -s "$dir/README.md" "$dir/README.before" || fail "a failed collection changed the README"
echo "collect_results: OK"
