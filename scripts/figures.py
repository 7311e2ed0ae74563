#!/usr/bin/env python3
"""Vector figures (PDF, SVG) for a paper from results/: python3 scripts/figures.py --out build/figures.

A thin entry point to the package python/andp_figures (pure Python, matplotlib; no compiled code needed).
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))

from andp_figures import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
