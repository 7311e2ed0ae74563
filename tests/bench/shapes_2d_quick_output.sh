#!/usr/bin/env bash
# Fixture of the saved-models and figures tests: driver_shapes_2d --quick with --save-models, its results in
# OUT/results/shapes_2d (tables, figure data) and its models in OUT/models.
#   shapes_2d_quick_output.sh DRIVER OUT
set -euo pipefail
driver="$1" out="$2"
rm -rf "$out"
mkdir -p "$out"
"$driver" --quick --verbose 0 --out "$out/results/shapes_2d" --save-models "$out/models" >"$out/driver.log" 2>&1 ||
  { tail -20 "$out/driver.log"; echo "FAIL: $driver --quick --save-models" >&2; exit 1; }
n=$(find "$out/models" -name '*.json' | wc -l)
[ "$n" -eq 12 ] || { echo "FAIL: expected 12 models (2 shapes x 6 methods), found $n" >&2; exit 1; }
# An unusable folder stops the run at once, naming it.
if "$driver" --quick --verbose 0 --out "$out/bad" --save-models /dev/null/models >"$out/bad.log" 2>&1; then
  echo "FAIL: --save-models /dev/null/models was accepted" >&2; exit 1
fi
grep -q "/dev/null/models" "$out/bad.log" || { cat "$out/bad.log"; echo "FAIL: the error does not name the folder" >&2; exit 1; }
echo "shapes_2d --quick --save-models: $n models in $out/models"
