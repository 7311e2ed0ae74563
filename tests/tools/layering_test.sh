#!/usr/bin/env bash
# The architecture as a test: the learner's folders include only from folders before them in
#   core -> methods -> data -> learn -> eval -> io   (then plot/ and lasa/, which no learner folder includes),
# the world (src/sim) never includes the learner, and src/common includes neither.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root/src"
order=(core methods data learn eval io plot lasa)
rank() { local k; for k in "${!order[@]}"; do [ "${order[$k]}" = "$1" ] && { echo "$k"; return; }; done; echo -1; }
bad=0
while IFS= read -r f; do
  area=$(echo "$f" | cut -d/ -f2)
  ra=$(rank "$area")
  [ "$ra" -ge 0 ] || { echo "layering: $f is in no known area of src/andp"; bad=1; continue; }
  while IFS= read -r inc; do
    rb=$(rank "$inc")
    if [ "$rb" -lt 0 ] || [ "$rb" -gt "$ra" ] || { [ "$area" != "$inc" ] && [ "$rb" -ge 6 ]; }; then
      echo "layering: $f includes andp/$inc/ (allowed: folders before $area/)"; bad=1
    fi
  done < <(grep -o '#include "andp/[a-z_]*/' "$f" | sed 's|#include "andp/||; s|/$||' | sort -u)
done < <(find andp -name '*.[hc]pp' | sort)
if grep -rln '#include "andp/' sim common >/dev/null 2>&1; then
  echo "layering: the world or common includes the learner:"; grep -rn '#include "andp/' sim common; bad=1
fi
if grep -rln '#include "sim/' common andp >/dev/null 2>&1; then
  echo "layering: common or the learner includes the world:"; grep -rn '#include "sim/' common andp; bad=1
fi
n=$(find andp sim common -name '*.[hc]pp' | wc -l)
[ $bad -eq 0 ] && echo "layering: $n files follow the dependency order"
exit $bad
