#!/usr/bin/env bash
# End-to-end test of driver_lasa without the (non-redistributable) data: a missing folder is a skip (77)
# with a message saying where to get the data; a synthetic LASA-format folder runs the quick protocol and
# writes reports with finite numbers.
set -euo pipefail
driver="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

set +e
ANDP_LASA_DIR= "$driver" --quick --data "$tmp/nowhere" --out "$tmp/out0" 2> "$tmp/err"
rc=$?
set -e
[ "$rc" -eq 77 ] || fail "missing data: exit status $rc, expected 77"
grep -q "ANDP_LASA_DIR" "$tmp/err" || fail "missing data: message does not mention ANDP_LASA_DIR"
grep -q -- "--data" "$tmp/err" || fail "missing data: message does not mention --data"
grep -q "non-commercial" "$tmp/err" || fail "missing data: message does not give the licence"
[ ! -e "$tmp/out0/lasa.md" ] || fail "missing data: a report was written"

"$driver" --write-synthetic "$tmp/data" > /dev/null
for s in Angle CShape Sine; do [ -s "$tmp/data/$s.mat" ] || fail "synthetic $s.mat not written"; done

# The data folder from the environment variable, as scripts/bench.sh uses it.
ANDP_LASA_DIR="$tmp/data" "$driver" --quick --out "$tmp/out" --verbose 0 > /dev/null
for f in lasa.md lasa.csv lasa.json; do [ -s "$tmp/out/$f" ] || fail "$f not written"; done
ls "$tmp/out"/lasa*.csv > /dev/null
# Quick mode: 2 shapes (the first two present: Angle, CShape) x 1 split x 3 methods.
grep -q '"num_jobs"\|Angle' "$tmp/out/lasa.md" || fail "Angle missing from the report"
grep -q "CShape" "$tmp/out/lasa.md" || fail "CShape missing from the report"
for m in andp seds bc; do grep -q "| $m " "$tmp/out/lasa.md" || fail "method $m missing from the report"; done
grep -q "published: LPV-DS QLF" "$tmp/out/lasa.md" || fail "anchors missing"
# No NaN anywhere; every number of the ANDP and SEDS rows finite (BC may blow up to +inf: that is a result).
if grep -qi 'nan' "$tmp/out"/lasa*.csv; then grep -i nan "$tmp/out"/lasa*.csv >&2; fail "NaN in the tables"; fi
if grep -E '(^|,)"?(andp|seds)"?,' "$tmp/out"/lasa*.csv | grep -qiE '(^|,)-?inf(,|$)'; then
  fail "non-finite numbers in the ANDP/SEDS rows"
fi
# The per-shape table: the CSV whose header starts with shape,method and ends with the convergence count.
per_shape=$(grep -lE '^shape,method,.*,converged,converged of$' "$tmp/out"/lasa*.csv | head -1)
[ -n "$per_shape" ] || fail "no per-shape table (shape,method,...,converged,converged of)"
[ "$(grep -cE '(^|,)"?(andp|seds)"?,' "$per_shape")" -eq 4 ] || fail "per-shape table: expected 4 ANDP/SEDS rows"
# ANDP converges on every synthetic test demo (its field is globally stable).
# The table's last two fields are "converged" and "converged of" (the tidy CSV splits k/n).
grep -E '^"?(Angle|CShape)"?,"?andp"?,' "$per_shape" | awk -F, '{ n++; if ($(NF-1) != 3 || $NF != 3) bad++ }
  END { exit (n == 2 && bad == 0) ? 0 : 1 }' || fail "ANDP did not converge on all test demos"
echo "lasa driver end-to-end: OK"
