#!/usr/bin/env bash
# The figures module (python/andp_figures) under pytest; skips (77) only where matplotlib is not installed
# (scripts/install_deps.sh installs Debian's python3-matplotlib).
#   figures_test.sh PYTHON SOURCE_DIR [QUICK_RESULTS]
set -euo pipefail
python="$1" src="$2"
if ! "$python" -c "import matplotlib" 2>/dev/null; then
  echo "SKIP: $python has no matplotlib (scripts/install_deps.sh installs python3-matplotlib)"
  exit 77
fi
export ANDP_FIGURES_QUICK_RESULTS="${3:-}"
PYTHONPATH="$src/python${PYTHONPATH:+:$PYTHONPATH}" exec "$python" -m pytest -q -p no:cacheprovider "$src/tests/figures"
