#!/usr/bin/env bash
# The models a driver saves with --save-models are usable by the CLI: `andp info`, `andp check` (the
# certificate of an ANDP from the training box the file records), `andp eval` against the held-out demos the
# driver saved beside it and `andp plot` of the field. Reads the output of the shapes_2d_quick_output fixture.
#   saved_models_test.sh ANDP_CLI MODELS_DIR
set -euo pipefail
cli="$1" models="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
for m in andp andp_eps0.01 bc seds; do
  f="$models/angle_seed0_$m.json"
  [ -s "$f" ] || fail "$f not written"
  "$cli" info -m "$f" >"$tmp/info.txt" || fail "andp info -m $f"
  grep -q "training" "$tmp/info.txt" || fail "andp info shows no training record for $f"
  "$cli" eval -m "$f" --demos "$models/angle_seed0_test.csv" --json "$tmp/eval_$m.json" >/dev/null ||
    fail "andp eval -m $f"
  [ -s "$tmp/eval_$m.json" ] || fail "andp eval wrote no report for $f"
  "$cli" plot -m "$f" --demos "$models/angle_seed0_test.csv" -o "$tmp/field_$m.png" >/dev/null ||
    fail "andp plot -m $f"
  [ "$(head -c 4 "$tmp/field_$m.png" | od -An -c | tr -d ' ')" = "211PNG" ] || fail "andp plot: not a PNG"
done
# The saved DMP (time-indexed): andp eval scores its rollouts; plot and check say why they do not apply.
f="$models/angle_seed0_dmp.json"
"$cli" eval -m "$f" --demos "$models/angle_seed0_test.csv" >"$tmp/eval_dmp.txt" || fail "andp eval -m $f"
grep -q "converged (final distance < .*): 3/3" "$tmp/eval_dmp.txt" || fail "the saved DMP: $(tail -3 "$tmp/eval_dmp.txt")"
if "$cli" plot -m "$f" --demos "$models/angle_seed0_test.csv" -o "$tmp/field_dmp.png" >"$tmp/plot_dmp.txt" 2>&1 ||
  ! grep -q "time-indexed" "$tmp/plot_dmp.txt"; then
  fail "andp plot -m $f: $(cat "$tmp/plot_dmp.txt")"
fi
# The certificate holds for the saved ANDP (exit 0), with starts from the training box in the file.
"$cli" check -m "$models/sine_seed0_andp.json" --starts 100 --json "$tmp/check.json" >"$tmp/check.txt" ||
  { cat "$tmp/check.txt"; fail "andp check -m sine_seed0_andp.json"; }
grep -q '"passed": *true' "$tmp/check.json" || fail "andp check: certificate not passed"
# The file says what it was trained on.
grep -q '"source": *"angle_seed0_train.csv"' "$models/angle_seed0_andp.json" || fail "no data source recorded"
[ -s "$models/angle_seed0_train.csv" ] || fail "training demos not saved beside the models"
echo "saved models: info, eval, plot, check OK"
