#!/usr/bin/env bash
# The pouring driver's --demos option: the default records four demonstrations; --demos N (1-4) is an
# ablation written under its own name (pouring_N_demos); any other value is refused, naming the option.
# Usage: pouring_demos_option.sh DRIVER PYTHON
set -euo pipefail
driver=$1 python=$2
describe() { "$driver" "$@" --describe | "$python" -c '
import json, sys
j = json.load(sys.stdin)
print(j["name"], j["config"]["demos"])'; }
[ "$(describe)" = "pouring 4" ] || { echo "default: $(describe)"; exit 1; }
[ "$(describe --demos 3)" = "pouring_3_demos 3" ] || { echo "--demos 3: $(describe --demos 3)"; exit 1; }
[ "$(describe --demos 4)" = "pouring 4" ] || { echo "--demos 4: $(describe --demos 4)"; exit 1; }
for bad in 0 5 -1 x; do
  if err=$("$driver" --demos "$bad" --describe 2>&1); then
    echo "--demos $bad was accepted"; exit 1
  fi
  [[ $err == *"--demos"* ]] || { echo "--demos $bad: the error does not name the option: $err"; exit 1; }
done
echo "--demos: default 4, ablation named, bad values refused"
