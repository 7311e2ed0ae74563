#!/usr/bin/env bash
# The pouring driver's per-run sweep table: one row per ANDP sweep run, and the cause named for every run that
# does not converge (the field when its open-loop rollout misses the tolerance too, the arm when it does not).
# One protocol replicate: the smallest run still writes every table and figure (its figure once refused it).
# Usage: pouring_sweep_table.sh DRIVER PYTHON
set -euo pipefail
driver=$1 python=$2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$driver" --quick --replicates 1 --sweep 2 --no-video --verbose 0 --out "$out" >"$out/log" 2>&1 || { tail -20 "$out/log"; exit 1; }
"$python" - "$out/pouring.json" <<'PY'
import json, sys
report = json.load(open(sys.argv[1]))
tables = [t for t in report["tables"] if t["title"].startswith("Sweep runs (ANDP)")]
assert len(tables) == 1, [t["title"] for t in report["tables"]]
t = tables[0]
col = {c: i for i, c in enumerate(t["columns"])}
assert len(t["rows"]) == 2, t["rows"]
for row in t["rows"]:
    def v(name):
        return row[col[name]]
    converged, open_loop = v("converged") == "yes", v("open_loop_converged") == "yes"
    expected = "-" if converged else ("arm" if open_loop else "field")
    assert v("not_converged_by") == expected, row
    assert 0 <= v("percent_in_bowl") <= 100, row
    assert v("open_loop_pos_err_mm") >= 0 and v("pos_err_mm") >= 0, row
md = open(sys.argv[1][:-len(".json")] + ".md").read()
assert md.count("Sweep runs not converged (ANDP): ") == 1 and " of 2; by the field" in md, md
print("sweep table: 2 runs, causes consistent")
PY
