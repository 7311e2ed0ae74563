"""The readers (strict: a malformed file is an error naming it) and the figures."""

import argparse
import csv
import json
import math
import os
import re
import sys
import tempfile
import textwrap

FIGURE_EXTENSIONS = ("pdf", "svg", "png")
FIELD_HEADER = ["kind", "index", "x", "y", "u", "v"]
TIME_SERIES_HEADER = ["series", "group", "t"]
NON_FINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}

# matplotlib's "tab10", the palette of the drivers' PNGs (src/andp/plot/plot.hpp).
DEMO_COLOUR = "#1f77b4"
ROLLOUT_COLOUR = "#d62728"
OTHER_COLOURS = ["#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]
STREAM_COLOUR = "#afafaf"
NOT_CONVERGED_COLOUR = "#b2182b"
# The Debian packages that provide the modules the figures need.
DEBIAN_PACKAGES = {"numpy": "python3-numpy", "matplotlib": "python3-matplotlib"}
# Positions in the 2-D drivers' figure data: no unit is recorded (the shapes are synthetic).
POSITION_UNIT = "data units"


class FigureError(Exception):
    """A results file that is not in its format, or a figure that cannot be written."""


class MissingPackages(FigureError):
    """numpy or matplotlib cannot be imported: the message names the modules and the Debian packages."""


def require_packages():
    """Imports numpy and matplotlib (Agg), or raises MissingPackages naming what to install."""
    missing = {}
    for module, load in (("numpy", lambda: __import__("numpy")), ("matplotlib", _pyplot)):
        try:
            load()
        except ImportError as e:  # e.name: the module that is missing (numpy when matplotlib lacks it)
            name = e.name if e.name in DEBIAN_PACKAGES else module
            missing[name] = DEBIAN_PACKAGES[name]
    if missing:
        raise MissingPackages(
            f"{sys.executable} cannot import the Python module(s) {', '.join(missing)} that the figures need:"
            f" install the Debian package(s) with `apt-get install {' '.join(missing.values())}` (for"
            f" /usr/bin/python3), or for this interpreter `{sys.executable} -m pip install {' '.join(missing)}`")


def check_figure_name(path):
    """The extension of a figure file name (pdf, svg or png); anything else is refused."""
    ext = os.path.splitext(str(path))[1].lstrip(".").lower()
    if ext not in FIGURE_EXTENSIONS:
        raise FigureError(
            f"{path}: a figure file name must end in .pdf, .svg or .png"
            f" (got {'.' + ext if ext else 'no extension'})"
        )
    return ext


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["svg.hashsalt"] = "andp"  # the same SVG for the same data
    matplotlib.rcParams["font.size"] = 9
    import matplotlib.pyplot as plt

    return plt


def _number(text, where):
    try:
        return float(text)
    except (TypeError, ValueError):
        raise FigureError(f"{where}: '{text}' is not a number") from None


def _read_csv(path):
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise FigureError(f"{path}: cannot read: {e}") from None
    if not rows:
        raise FigureError(f"{path}: empty file")
    return rows


def read_field_csv(path):
    """A field figure's data: {"xs", "ys", "u", "v" (n x n, row i at ys[i]), "demos", "rollouts", "attractor"}."""
    import numpy as np

    rows = _read_csv(path)
    if rows[0] != FIELD_HEADER:
        raise FigureError(f"{path}: header must be {','.join(FIELD_HEADER)}, got {','.join(rows[0])}")
    grid, paths, attractor = [], {"demo": {}, "rollout": {}}, None
    for line, row in enumerate(rows[1:], start=2):
        where = f"{path}:{line}"
        if len(row) != len(FIELD_HEADER):
            raise FigureError(f"{where}: {len(row)} fields, expected {len(FIELD_HEADER)}")
        kind = row[0]
        try:
            index = int(row[1])
        except ValueError:
            raise FigureError(f"{where}: index '{row[1]}' is not an integer") from None
        x, y = _number(row[2], where), _number(row[3], where)
        if kind == "grid":
            if index != len(grid):
                raise FigureError(f"{where}: grid index {index}, expected {len(grid)}")
            grid.append((x, y, _number(row[4], where), _number(row[5], where)))
        elif kind in paths:
            if not (math.isfinite(x) and math.isfinite(y)):
                raise FigureError(f"{where}: a {kind} point must be finite")
            paths[kind].setdefault(index, []).append((x, y))
        elif kind == "attractor":
            attractor = (x, y)
        else:
            raise FigureError(f"{where}: kind '{kind}' is not grid, demo, rollout or attractor")
    n = math.isqrt(len(grid))
    if n < 2 or n * n != len(grid):
        raise FigureError(f"{path}: {len(grid)} grid rows, expected n x n with n >= 2")
    g = np.array(grid)
    xs, ys = g[:n, 0], g[::n, 1]
    if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys)) and np.all(np.diff(xs) > 0)
            and np.all(np.diff(ys) > 0)):
        raise FigureError(f"{path}: the grid's x and y must be finite and increasing")
    for name, a in (("x", xs), ("y", ys)):
        step = (a[-1] - a[0]) / (n - 1)
        if np.max(np.abs(np.diff(a) - step)) > 1e-3 * step:
            raise FigureError(f"{path}: the grid's {name} values are not equally spaced")
    # The file's values are rounded: the grid they stand for (streamplot needs exact spacing).
    xs, ys = np.linspace(xs[0], xs[-1], n), np.linspace(ys[0], ys[-1], n)
    return {
        "xs": xs,
        "ys": ys,
        "u": g[:, 2].reshape(n, n),
        "v": g[:, 3].reshape(n, n),
        "demos": [np.array(p) for _, p in sorted(paths["demo"].items())],
        "rollouts": [np.array(p) for _, p in sorted(paths["rollout"].items())],
        "attractor": attractor,
    }


def read_time_series_csv(path):
    """A time-series figure's data: {"dims": names, "series": [(group, t (T), x (T x d))]}, in file order."""
    import numpy as np

    rows = _read_csv(path)
    header = rows[0]
    if header[:3] != TIME_SERIES_HEADER or len(header) < 4:
        raise FigureError(f"{path}: header must be series,group,t followed by one column per dimension")
    d = len(header) - 3
    series = {}
    for line, row in enumerate(rows[1:], start=2):
        where = f"{path}:{line}"
        if len(row) != len(header):
            raise FigureError(f"{where}: {len(row)} fields, expected {len(header)}")
        values = [_number(v, where) for v in row[2:]]
        if not math.isfinite(values[0]):
            raise FigureError(f"{where}: time '{row[2]}' is not finite")
        entry = series.setdefault(row[0], (row[1], []))
        if entry[0] != row[1]:
            raise FigureError(f"{where}: series {row[0]} changes group from '{entry[0]}' to '{row[1]}'")
        if entry[1] and values[0] < entry[1][-1][0]:
            raise FigureError(f"{where}: time goes backwards in series {row[0]}")
        entry[1].append(values)
    if not series:
        raise FigureError(f"{path}: no samples")
    out = []
    for group, samples in series.values():
        a = np.array(samples).reshape(-1, d + 1)
        out.append((group, a[:, 0], a[:, 1:]))
    return {"dims": header[3:], "series": out}


def _cell_value(v, where):
    """A number of a table (JSON number, or "inf" / "-inf" / "nan")."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise FigureError(f"{where}: {json.dumps(v)} is not a number")
    if isinstance(v, str):
        if v not in NON_FINITE:
            raise FigureError(f"{where}: '{v}' is not a number (only \"inf\", \"-inf\", \"nan\" as strings)")
        return NON_FINITE[v]
    return float(v)


def _check_cell(cell, where):
    if cell is None or isinstance(cell, str) or (isinstance(cell, (int, float)) and not isinstance(cell, bool)):
        return
    if isinstance(cell, dict) and ("values" in cell or "median" in cell):  # a percentile cell
        missing = [k for k in ("p25", "median", "p75", "n", "values") if k not in cell]
        if missing:
            raise FigureError(f"{where}: percentile cell lacks {', '.join(missing)}")
        for k in ("p25", "median", "p75"):
            _cell_value(cell[k], f"{where}.{k}")
        if not isinstance(cell["n"], int) or isinstance(cell["n"], bool) or cell["n"] < 0:
            raise FigureError(f"{where}.n: {json.dumps(cell['n'])} is not a count")
        if not isinstance(cell["values"], list):
            raise FigureError(f"{where}.values: not a list")
        cell["values"] = [_cell_value(v, f"{where}.values[{i}]") for i, v in enumerate(cell["values"])]
        return
    if isinstance(cell, dict) and "count" in cell:  # a count cell
        for k in ("count", "of"):
            if not isinstance(cell.get(k), int) or isinstance(cell.get(k), bool):
                raise FigureError(f"{where}.{k}: missing or not an integer")
        return
    raise FigureError(f"{where}: {json.dumps(cell)[:80]} is not a table cell")


def read_report(path):
    """A driver's <name>.json with its tables checked: {"title", "config", "tables": [{title, columns, rows}]}."""
    try:
        with open(path, encoding="utf-8") as f:
            j = json.load(f)
    except (OSError, UnicodeDecodeError) as e:
        raise FigureError(f"{path}: cannot read: {e}") from None
    except json.JSONDecodeError as e:
        raise FigureError(f"{path}: not valid JSON: {e}") from None
    if not isinstance(j, dict) or not isinstance(j.get("tables"), list):
        raise FigureError(f"{path}: expected an object with a list \"tables\"")
    for t, table in enumerate(j["tables"]):
        where = f"{path}: tables[{t}]"
        if not isinstance(table, dict) or not isinstance(table.get("title"), str):
            raise FigureError(f"{where}: expected an object with a string \"title\"")
        columns, rows = table.get("columns"), table.get("rows")
        if not isinstance(columns, list) or not all(isinstance(c, str) for c in columns):
            raise FigureError(f"{where}.columns: expected a list of strings")
        if not isinstance(rows, list):
            raise FigureError(f"{where}.rows: expected a list")
        for r, row in enumerate(rows):
            if not isinstance(row, list) or len(row) != len(columns):
                raise FigureError(f"{where}.rows[{r}]: expected a list of {len(columns)} cells")
            for c, cell in enumerate(row):
                _check_cell(cell, f"{where}.rows[{r}][{c}]")
    return j


def _save(fig, out_dir, stem, formats):
    """Writes out_dir/stem.<format> for each format, each atomically (a temporary file, then a rename)."""
    plt = _pyplot()
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for fmt in formats:
        path = os.path.join(out_dir, f"{stem}.{fmt}")
        ext = check_figure_name(path)
        metadata = {"pdf": {"CreationDate": None}, "svg": {"Date": None}}.get(ext, {})
        fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=f".{stem}.", suffix=f".{ext}")
        os.close(fd)
        try:
            fig.savefig(tmp, format=ext, metadata=metadata, bbox_inches="tight")
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        written.append(path)
    plt.close(fig)
    return written


def _draw_field(ax, data, title=None, legend=True, density=1.0):
    import numpy as np

    u, v = data["u"], data["v"]
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(v))):  # masked arrays are slow: only if needed
        u, v = np.ma.masked_invalid(u), np.ma.masked_invalid(v)
    ax.streamplot(data["xs"], data["ys"], u, v, color=STREAM_COLOUR, linewidth=0.6, density=density,
                  arrowsize=0.6)
    for k, p in enumerate(data["demos"]):
        ax.plot(p[:, 0], p[:, 1], color=DEMO_COLOUR, lw=1.2, label="demos" if k == 0 else None)
        ax.plot(p[0, 0], p[0, 1], "o", mfc="none", mec=DEMO_COLOUR, ms=4)
    for k, p in enumerate(data["rollouts"]):
        ax.plot(p[:, 0], p[:, 1], color=ROLLOUT_COLOUR, lw=1.6, label="rollouts" if k == 0 else None)
    if data["attractor"] is not None:
        ax.plot(*data["attractor"], "*", color="black", ms=9, label="attractor")
    ax.set_xlim(data["xs"][0], data["xs"][-1])
    ax.set_ylim(data["ys"][0], data["ys"][-1])
    ax.set_aspect("equal")
    ax.set_xlabel(f"x [{POSITION_UNIT}]")
    ax.set_ylabel(f"y [{POSITION_UNIT}]")
    if title:
        ax.set_title(title)
    if legend:
        ax.legend(loc="upper right", fontsize=7, framealpha=0.9)


def field_figures(driver_dir, out_dir, formats):
    """One figure per figure_data/field_*.csv, and an overview (shapes x methods) from the report's config."""
    plt = _pyplot()
    data_dir = os.path.join(driver_dir, "figure_data")
    stems = sorted(f[:-4] for f in os.listdir(data_dir) if f.startswith("field_") and f.endswith(".csv"))
    fields, written = {}, []
    for stem in stems:
        data = read_field_csv(os.path.join(data_dir, stem + ".csv"))
        fields[stem] = data
        fig, ax = plt.subplots(figsize=(4, 3.6))
        _draw_field(ax, data, stem[len("field_"):].replace("_", " "))
        written += _save(fig, out_dir, stem, formats)
    name = os.path.basename(os.path.normpath(driver_dir))
    report = os.path.join(driver_dir, name + ".json")
    if fields and os.path.exists(report):
        config = read_report(report).get("config", {})
        shapes, methods = config.get("shapes", []), config.get("methods", [])
        grid = [[fields.get(f"field_{s}_{m}") for m in methods] for s in shapes]
        if shapes and methods and any(f is not None for row in grid for f in row):
            fig, axes = plt.subplots(len(shapes), len(methods), squeeze=False,
                                     figsize=(2.2 * len(methods), 2.0 * len(shapes)))
            for i, s in enumerate(shapes):
                for j, m in enumerate(methods):
                    ax = axes[i][j]
                    if grid[i][j] is None:
                        ax.axis("off")
                        continue
                    _draw_field(ax, grid[i][j], m if i == 0 else None, legend=False, density=0.6)
                    ax.tick_params(labelsize=6)
                    ax.set_xlabel(ax.get_xlabel(), fontsize=6, labelpad=1)
                    ax.set_ylabel(f"{s}\n{ax.get_ylabel()}" if j == 0 else ax.get_ylabel(),
                                  fontsize=8 if j == 0 else 6, labelpad=1)
            handles, labels = next(ax for row in axes for ax in row if ax.lines).get_legend_handles_labels()
            fig.tight_layout(rect=(0, 0.03, 1, 1), h_pad=0.6, w_pad=0.4)
            fig.legend(handles, ["demos", "rollouts", "attractor"][:len(handles)], loc="lower center",
                       ncol=3, bbox_to_anchor=(0.5, 0.0))
            written += _save(fig, out_dir, f"{name}_fields", formats)
    return written


def time_series_figure(path, out_dir, formats):
    plt = _pyplot()
    data = read_time_series_csv(path)
    dims = data["dims"]
    fig, axes = plt.subplots(len(dims), 1, sharex=True, squeeze=False, figsize=(6, 1.3 * len(dims) + 0.6))
    colours, seen = {}, set()
    for group, t, x in data["series"]:
        if group not in colours:
            if "demo" in group.lower():
                colours[group] = (DEMO_COLOUR, "--")
            elif group.upper().startswith("ANDP"):
                colours[group] = (ROLLOUT_COLOUR, "-")
            else:
                others = [c for c in OTHER_COLOURS if c not in {v[0] for v in colours.values()}]
                colours[group] = (others[0] if others else "grey", "-")
        colour, style = colours[group]
        for k, name in enumerate(dims):
            axes[k][0].plot(t, x[:, k], style, color=colour, lw=1.0,
                            label=group if (k == 0 and group not in seen) else None)
        seen.add(group)
    for k, name in enumerate(dims):
        axes[k][0].set_ylabel(name if re.search(r"\[[^]]+\]", name) else f"{name} [{POSITION_UNIT}]")
        axes[k][0].grid(True, lw=0.3, color="#e8e8e8")
    axes[-1][0].set_xlabel("time [s]")
    fig.legend(loc="upper center", ncol=min(len(colours), 4), bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    stem = os.path.splitext(os.path.basename(path))[0]
    return _save(fig, out_dir, stem, formats)


def _row_label(columns, row, skip):
    parts = [str(c) for k, c in enumerate(row) if k not in skip and isinstance(c, str) and c]
    return ", ".join(parts) if parts else f"row {row}"


def axis_label(column):
    """A table column's name as an axis label with its unit in brackets: the one the name gives ("[mm]", "%",
    a trailing " s"), dimensionless for the SEDS error (src/andp/eval/metrics.hpp), else the data's units."""
    name = re.sub(r"\s*\(p25 / median / p75\)$", "", column).strip()
    if re.search(r"\[[^]]+\]", name):
        return name
    if "%" in name:
        return f"{' '.join(w for w in name.split() if w != '%')} [%]"
    if re.search(r"[ _]s$", name):
        return f"{name[:-2]} [s]"
    if name.lower().startswith("seds err"):
        return f"{name} [dimensionless]"
    return f"{name} [{POSITION_UNIT}]"


def split_converged(cell):
    """A percentile cell's finite values, how many of its values are not finite (runs that did not converge),
    their number, and whether most did not converge (then the finite few are no distribution to draw)."""
    import numpy as np

    vals = np.array(cell["values"] if isinstance(cell, dict) and "values" in cell else [], float)
    finite = vals[np.isfinite(vals)]
    bad = vals.size - finite.size
    most = bad > vals.size / 2 or (isinstance(cell, dict) and not math.isfinite(_cell_value(cell["median"], "")))
    return finite, bad, vals.size, most


def box_plot_figures(report_path, out_dir, formats):
    """A box plot of every table with percentile cells: one panel per such column, one box per row. A row whose
    runs did not all converge (non-finite values) is marked "k/n did not converge"; where that is most of them,
    no box is drawn, only the marker."""
    import numpy as np

    plt = _pyplot()
    report = read_report(report_path)
    name = os.path.splitext(os.path.basename(report_path))[0]
    written = []
    for t, table in enumerate(report["tables"]):
        columns, rows = table["columns"], table["rows"]
        cols = [c for c in range(len(columns)) if any(isinstance(r[c], dict) and "values" in r[c] for r in rows)]
        if not cols:
            continue
        labels = [_row_label(columns, r, set(cols)) for r in rows]
        keys = [k for k in range(len(columns)) if k not in cols and any(isinstance(r[k], str) and r[k] for r in rows)]
        fig, axes = plt.subplots(1, len(cols), sharey=True, squeeze=False,
                                 figsize=(2.6 * len(cols) + 1.2, 0.35 * len(labels) + 1.4))
        for a, c in enumerate(cols):
            ax = axes[0][a]
            data, marks = [], []
            for pos, r in enumerate(rows, start=1):
                finite, bad, n, most = split_converged(r[c])
                data.append(np.array([]) if most else finite)
                if bad or most:
                    marks.append((pos, f"{bad}/{n} did not converge", most))
            ax.boxplot(data, vert=False, labels=labels, widths=0.6, flierprops={"markersize": 2})
            drawn = np.concatenate([d for d in data if d.size]) if any(d.size for d in data) else np.array([])
            if drawn.size and drawn.min() > 0 and drawn.max() / drawn.min() > 1e3:
                ax.set_xscale("log")
            for pos, text, most in marks:  # x in axes fractions, y at the row
                if most:
                    ax.text(0.5, pos, text, transform=ax.get_yaxis_transform(), ha="center", va="center",
                            fontsize=7, color=NOT_CONVERGED_COLOUR, fontstyle="italic")
                else:
                    ax.text(0.98, pos + 0.32, text, transform=ax.get_yaxis_transform(), ha="right", va="top",
                            fontsize=6, color=NOT_CONVERGED_COLOUR)
            ax.set_xlabel(axis_label(columns[c]), fontsize=8)
            ax.grid(True, axis="x", lw=0.3, color="#e8e8e8")
        axes[0][0].set_ylabel(", ".join(columns[k] for k in keys) or "row")
        axes[0][0].invert_yaxis()  # the table's first row on top
        fig.suptitle(textwrap.fill(table["title"], 90), fontsize=9)
        fig.tight_layout()
        written += _save(fig, out_dir, f"{name}_table{t + 1}_box", formats)
    return written


def pouring_figures(report_path, out_dir, formats):
    """% of spheres in the bowl per protocol replicate (one bar per method), and per demonstration."""
    import numpy as np

    plt = _pyplot()
    report = read_report(report_path)
    written = []
    for table in report["tables"]:
        columns = table["columns"]
        if "replicate" in columns and any(c.endswith("_percent") for c in columns):
            key = "replicate"
        elif "demo" in columns and "percent_in_bowl" in columns:
            key = "demo"
        else:
            continue
        bars = [c for c in columns if c.endswith("_percent") or c == "percent_in_bowl"]
        rows = table["rows"]
        where = f"{report_path}: table '{table['title']}'"
        x = np.arange(len(rows))
        fig, ax = plt.subplots(figsize=(min(7.0, max(3.0, 0.18 * len(rows) * len(bars) + 1.5)), 2.6))
        width = 0.8 / len(bars)
        for b, col in enumerate(bars):
            c = columns.index(col)
            heights = [_cell_value(r[c], f"{where}, column {col}") for r in rows]
            label = {"paper_percent": "paper (real robot)", "andp_percent": "ANDP", "bc_percent": "BC",
                     "percent_in_bowl": "demonstration"}.get(col, col.replace("_percent", ""))
            colour = {"andp_percent": ROLLOUT_COLOUR, "percent_in_bowl": DEMO_COLOUR, "paper_percent": "#7f7f7f"}.get(
                col, OTHER_COLOURS[b % len(OTHER_COLOURS)])
            ax.bar(x + (b - (len(bars) - 1) / 2) * width, heights, width, label=label, color=colour)
        ax.set_xticks(x, [str(r[columns.index(key)]) for r in rows])
        ax.set_xlabel({"replicate": "protocol replicate", "demo": "demonstration"}[key])
        ax.set_ylabel("spheres in the bowl [%]")
        ax.set_ylim(0, 105)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        ax.set_title(textwrap.fill(table["title"], 70), fontsize=8)
        written += _save(fig, out_dir, f"pouring_{key}s_in_bowl", formats)
    return written


def make_figures(results_dir, out_dir, formats=("pdf", "svg")):
    """Every figure the results folder has data for, into out_dir/<driver>/; returns the files written."""
    require_packages()
    for fmt in formats:
        check_figure_name(f"figure.{fmt}")
    if not os.path.isdir(results_dir):
        raise FigureError(f"{results_dir}: not a folder")
    written = []
    for name in sorted(os.listdir(results_dir)):
        driver_dir = os.path.join(results_dir, name)
        if not os.path.isdir(driver_dir) or name == "micro":
            continue
        target = os.path.join(out_dir, name)
        data_dir = os.path.join(driver_dir, "figure_data")
        if os.path.isdir(data_dir):
            for f in sorted(os.listdir(data_dir)):
                path = os.path.join(data_dir, f)
                if not f.endswith(".csv"):
                    raise FigureError(f"{path}: figure_data holds only CSV files")
                if f.startswith("field_"):
                    continue  # field_figures below
                written += time_series_figure(path, target, formats)
            written += field_figures(driver_dir, target, formats)
        report = os.path.join(driver_dir, name + ".json")
        if os.path.exists(report):
            written += box_plot_figures(report, target, formats)
            if name == "pouring":
                written += pouring_figures(report, target, formats)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="figures", description="Vector figures (PDF, SVG) from the results folder, with matplotlib")
    parser.add_argument("--results", default="results", help="The results folder (default: results)")
    parser.add_argument("--out", required=True, help="Folder the figures go to (<out>/<driver>/...)")
    parser.add_argument("--formats", default="pdf,svg", help="Comma-separated: pdf, svg, png (default pdf,svg)")
    args = parser.parse_args(argv)
    formats = [f for f in args.formats.split(",") if f]
    try:
        if not formats:
            raise FigureError("--formats: no format given")
        written = make_figures(args.results, args.out, formats)
    except MissingPackages as e:
        print(f"figures: error: {e}", file=sys.stderr)
        return 2
    except FigureError as e:
        print(f"figures: error: {e}", file=sys.stderr)
        return 1
    print(f"figures: wrote {len(written)} files under {args.out}")
    return 0
