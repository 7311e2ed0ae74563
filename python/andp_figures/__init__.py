"""Vector figures (PDF, SVG) for a paper from the committed results, drawn with matplotlib.

Reads only files under the results folder, and needs none of the project's compiled code:

- ``<driver>/figure_data/field_*.csv`` (kind,index,x,y,u,v; written by the 2-D drivers): the learned field's
  streamlines with the demos and rollouts, one figure per shape and method, plus an overview per driver;
- ``<driver>/figure_data/*.csv`` with columns series,group,t,... (the multi-task and pouring drivers): the
  time series, one panel per dimension;
- ``<driver>/<driver>.json``: a box plot for every table with percentile cells (objects holding the raw
  "values"), and for the pouring experiment the % of spheres in the bowl per replicate.

A file that is not in its format is refused with an error naming it (FigureError). Run it as
``python3 scripts/figures.py --results results --out build/figures``.
"""

from .figures import (
    FIGURE_EXTENSIONS,
    FigureError,
    check_figure_name,
    main,
    make_figures,
    read_field_csv,
    read_report,
    read_time_series_csv,
)

__all__ = [
    "FIGURE_EXTENSIONS",
    "FigureError",
    "check_figure_name",
    "main",
    "make_figures",
    "read_field_csv",
    "read_report",
    "read_time_series_csv",
]
