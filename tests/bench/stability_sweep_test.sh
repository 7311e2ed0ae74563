#!/usr/bin/env bash
# End-to-end test of driver_stability_sweep in quick mode: the machine-readable summary exists, covers the
# three methods, and every ANDP model converged from every start (its certificate guarantees it).
set -euo pipefail
driver="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
"$driver" --quick --starts 60 --out "$tmp" --verbose 0 > /dev/null
for f in stability_sweep.md stability_sweep.json stability_sweep.csv; do [ -s "$tmp/$f" ] || fail "$f not written"; done
for m in andp seds bc; do grep -q "^\"\?$m\"\?," "$tmp/stability_sweep.csv" || fail "method $m missing"; done
# per-method table: method,models,all starts converged,min converged fraction,...: ANDP min fraction is 1.
grep -E '^"?andp"?,' "$tmp/stability_sweep.csv" | awk -F, '{ if ($5 + 0 != 1) exit 1 }' ||
  fail "an ANDP model failed to converge from some start"
echo "stability sweep end-to-end: OK"
