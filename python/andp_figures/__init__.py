"""Vector figures (PDF, SVG) for a paper from the committed results, drawn with matplotlib.

Reads only files under the results folder, and needs none of the project's compiled code:

- ``<driver>/figure_data/field_*.csv`` (kind,index,x,y,u,v; written by the 2-D drivers): the learned field's
  streamlines with the demos and rollouts, one figure per shape and method, plus an overview per driver;
- ``<driver>/figure_data/*.csv`` with columns series,group,t,... (the multi-task and pouring drivers): the
  time series, one panel per dimension;
- ``<driver>/<driver>.json``: a box plot for every table with percentile cells (objects holding the raw
  "values"; a row whose runs did not all converge, non-finite values, is marked "k/n did not converge", and
  drawn as no box where that is most of them), and for the pouring experiment the % of spheres in the bowl per
  replicate.

Every axis is labelled with its unit in brackets ("[data units]" for the 2-D drivers' positions, which record
none). Without numpy or matplotlib, make_figures raises MissingPackages naming the Debian packages to install
(the command line prints it and exits with status 2).

A file that is not in its format is refused with an error naming it (FigureError). Run it as
``python3 scripts/figures.py --results results --out build/figures``.
"""

from .figures import (
    FIGURE_EXTENSIONS,
    FigureError,
    MissingPackages,
    axis_label,
    check_figure_name,
    main,
    make_figures,
    read_field_csv,
    read_report,
    read_time_series_csv,
    require_packages,
)

__all__ = [
    "FIGURE_EXTENSIONS",
    "FigureError",
    "MissingPackages",
    "axis_label",
    "check_figure_name",
    "main",
    "make_figures",
    "read_field_csv",
    "read_report",
    "read_time_series_csv",
    "require_packages",
]
