"""python/andp_figures: figures from a small fixture in every input format, from the committed results and from
a --quick driver's output (ANDP_FIGURES_QUICK_RESULTS, set by ctest); malformed inputs and figure names are
refused, naming the file; every axis is labelled with its unit; runs that did not converge are marked, not drawn
as a distribution; without numpy or matplotlib the command line names the packages to install."""

import importlib.util
import json
import math
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(ROOT, "python"))

import andp_figures as af  # noqa: E402
from andp_figures import figures as af_figures  # noqa: E402


def check_figure(path):
    assert os.path.getsize(path) > 1000, path
    with open(path, "rb") as f:
        head = f.read(5)
    if path.endswith(".pdf"):
        assert head == b"%PDF-", path
    else:
        root = ET.parse(path).getroot()  # raises on a malformed SVG
        assert root.tag.endswith("svg"), path
        assert len(list(root.iter())) > 20, path  # drawn, not an empty canvas


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def field_csv(n=6):
    lines = ["kind,index,x,y,u,v"]
    for i in range(n):
        for j in range(n):
            x, y = -1 + 2 * j / (n - 1), -1 + 2 * i / (n - 1)
            u, v = ("nan", "nan") if (i, j) == (0, 0) else (-x - 0.5 * y, 0.5 * x - y)
            lines.append(f"grid,{i * n + j},{x},{y},{u},{v}")
    for k in range(2):
        for s in range(20):
            a = s / 19
            lines.append(f"demo,{k},{(1 - a) * (0.8 - 0.3 * k)},{(1 - a) * 0.7},,")
            lines.append(f"rollout,{k},{(1 - a) * (0.8 - 0.3 * k)},{(1 - a) ** 2 * 0.7},,")
    lines.append("attractor,0,0,0,,")
    return "\n".join(lines) + "\n"


def percentile(values):
    finite = sorted(v for v in values if isinstance(v, (int, float)))
    return {"p25": finite[0], "median": finite[len(finite) // 2], "p75": finite[-1], "n": len(values),
            "values": values}


def fixture_results(root, parts=("shapes_2d", "multitask", "pouring")):
    """A results folder with one driver of each kind of figure data, in the drivers' formats (those in parts)."""
    shapes = os.path.join(root, "shapes_2d" if "shapes_2d" in parts else "unused")
    for m in ("andp", "bc"):
        write(os.path.join(shapes, "figure_data", f"field_s_shape_{m}.csv"), field_csv())
    report = {
        "title": "2-D shapes",
        "config": {"shapes": ["s_shape"], "methods": ["andp", "bc"]},
        "tables": [
            {"title": "All shapes: percentiles", "columns": ["method", "SEDS err", "far conv. %", "runs"],
             "rows": [["andp", percentile([0.1, 0.2, 0.25, 0.4]), percentile([100, 100, 98.5, "nan"]),
                       {"count": 4, "of": 4}],
                      ["bc", percentile([0.05, 0.1, "inf", 0.3]), percentile([10, 20, 0, 55]),
                       {"count": 3, "of": 4}]]},
            {"title": "Per shape", "columns": ["shape", "method", "DTW"],
             "rows": [["s_shape", "andp", 1.5], ["s_shape", "bc", "inf"]]},
        ],
    }
    write(os.path.join(shapes, "shapes_2d.json"), json.dumps(report))
    if "shapes_2d" not in parts:
        import shutil

        shutil.rmtree(shapes)
    lines = ["series,group,t,x [m],y [m],z [m]"]
    for s, group in enumerate(["demo (sine)", "ANDP", "plain CNN"]):
        for k in range(50):
            t = 0.3 * k
            lines.append(f"{s},{group},{t},{0.4 + 0.01 * s * math.sin(t)},{0.1 * math.cos(t)},{0.3 - 0.001 * k}")
    if "multitask" in parts:
        write(os.path.join(root, "multitask", "figure_data", "multitask_sine.csv"), "\n".join(lines) + "\n")
    pouring = {
        "title": "Pouring",
        "tables": [
            {"title": "Demonstrations", "columns": ["demo", "start", "percent_in_bowl"],
             "rows": [[1, "demo start 1", 100], [2, "demo start 2", 95]]},
            {"title": "Protocol replicates", "columns": ["replicate", "paper_percent", "andp_percent", "bc_percent"],
             "rows": [[1, 90, 100, 0], [2, 100, 100, 0], [3, 50, 91.7, 8.3]]},
        ],
    }
    if "pouring" in parts:
        write(os.path.join(root, "pouring", "pouring.json"), json.dumps(pouring))


def test_fixture_figures(tmp_path):
    results, out = str(tmp_path / "results"), str(tmp_path / "figures")
    fixture_results(results)
    written = af.make_figures(results, out)
    names = sorted(os.path.relpath(p, out) for p in written)
    expected = []
    for stem in ["multitask/multitask_sine", "pouring/pouring_demos_in_bowl", "pouring/pouring_replicates_in_bowl",
                 "shapes_2d/field_s_shape_andp", "shapes_2d/field_s_shape_bc", "shapes_2d/shapes_2d_fields",
                 "shapes_2d/shapes_2d_table1_box"]:
        expected += [stem + ".pdf", stem + ".svg"]
    assert names == sorted(expected)
    for p in written:
        check_figure(p)
    # The readers return the data as written (the box plot draws the raw values, not the quartiles).
    data = af.read_field_csv(os.path.join(results, "shapes_2d", "figure_data", "field_s_shape_andp.csv"))
    assert data["u"].shape == (6, 6) and math.isnan(data["u"][0, 0]) and len(data["demos"]) == 2
    report = af.read_report(os.path.join(results, "shapes_2d", "shapes_2d.json"))
    assert math.isinf(report["tables"][0]["rows"][1][1]["values"][2])
    ts = af.read_time_series_csv(os.path.join(results, "multitask", "figure_data", "multitask_sine.csv"))
    assert [g for g, _, _ in ts["series"]] == ["demo (sine)", "ANDP", "plain CNN"]
    assert ts["series"][0][2].shape == (50, 3)


def test_png_and_bad_figure_names(tmp_path):
    results = str(tmp_path / "results")
    fixture_results(results, ["multitask", "pouring"])
    written = af.make_figures(results, str(tmp_path / "png"), ["png"])
    assert written and all(p.endswith(".png") for p in written)
    with open(written[0], "rb") as f:
        assert f.read(4) == b"\x89PNG"
    for name in ["figure.jpg", "figure", "figure.pdf.txt"]:
        with pytest.raises(af.FigureError, match=r"\.pdf, \.svg or \.png"):
            af.check_figure_name(name)
    with pytest.raises(af.FigureError, match="figure.eps"):
        af.make_figures(results, str(tmp_path / "eps"), ["eps"])
    assert af.check_figure_name("a/b.SVG") == "svg"


@pytest.mark.parametrize("name,text,message", [
    ("figure_data/field_x_andp.csv", "kind,index,x,y\n", "header must be"),
    ("figure_data/field_x_andp.csv", "kind,index,x,y,u,v\ngrid,0,0,0,1,1\ngrid,1,1,0,1,1\n", "grid rows"),
    ("figure_data/field_x_andp.csv", "kind,index,x,y,u,v\ngrid,0,0,zero,1,1\n", ":2: 'zero' is not a number"),
    ("figure_data/field_x_andp.csv", "kind,index,x,y,u,v\nstar,0,0,0,,\n", "kind 'star'"),
    ("figure_data/series.csv", "series,group,t,x\n0,a,1,0\n0,a,0.5,0\n", "time goes backwards"),
    ("figure_data/series.csv", "series,group,t,x\n0,a,1\n", "3 fields, expected 4"),
    ("figure_data/other.csv", "a,b,c\n1,2,3\n", "header must be series,group,t"),
    ("figure_data/notes.txt", "hello\n", "only CSV files"),
    ("drv.json", "{\"tables\": [", "not valid JSON"),
    ("drv.json", json.dumps({"tables": [{"title": "t", "columns": ["a"], "rows": [[1, 2]]}]}), "rows\\[0\\]"),
    ("drv.json", json.dumps({"tables": [{"title": "t", "columns": ["a"],
                                         "rows": [[{"p25": 1, "median": 2, "n": 3, "values": [1]}]]}]}),
     "lacks p75"),
    ("drv.json", json.dumps({"tables": [{"title": "t", "columns": ["a"],
                                         "rows": [[{"p25": 1, "median": 2, "p75": 3, "n": 1,
                                                    "values": ["many"]}]]}]}),
     r"values\[0\]: 'many' is not a number"),
    ("drv.json", json.dumps({"tables": [{"title": "t", "columns": ["a"], "rows": [[{"count": 1}]]}]}),
     r"\.of: missing"),
    ("drv.json", json.dumps({"tables": [{"title": "t", "columns": ["a"], "rows": [[[1, 2]]]}]}),
     "is not a table cell"),
])
def test_malformed_input_is_refused_naming_the_file(tmp_path, name, text, message):
    results = tmp_path / "results"
    path = results / "drv" / name
    write(str(path), text)
    with pytest.raises(af.FigureError, match=message) as e:
        af.make_figures(str(results), str(tmp_path / "out"))
    assert str(path) in str(e.value)


def test_command_line(tmp_path):
    results = str(tmp_path / "results")
    fixture_results(results, ["pouring"])
    script = os.path.join(ROOT, "scripts", "figures.py")
    out = subprocess.run([sys.executable, script, "--results", results, "--out", str(tmp_path / "f")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "wrote 4 files" in out.stdout
    bad = os.path.join(results, "pouring", "pouring.json")
    write(bad, "[]")
    out = subprocess.run([sys.executable, script, "--results", results, "--out", str(tmp_path / "g")],
                         capture_output=True, text=True)
    assert out.returncode == 1 and bad in out.stderr and "figures: error:" in out.stderr
    out = subprocess.run([sys.executable, script, "--results", results, "--out", str(tmp_path / "h"),
                          "--formats", "pdf,gif"], capture_output=True, text=True)
    assert out.returncode == 1 and "figure.gif" in out.stderr


def test_quick_driver_output(tmp_path, monkeypatch):
    results = os.environ.get("ANDP_FIGURES_QUICK_RESULTS")
    if not results:
        pytest.skip("ANDP_FIGURES_QUICK_RESULTS not set (ctest sets it to a --quick driver's results)")
    figures, save = [], af_figures._save
    monkeypatch.setattr(af_figures, "_save", lambda fig, *a: figures.append((a[1], fig)) or save(fig, *a))
    written = af.make_figures(results, str(tmp_path / "quick"))
    problems = [p for stem, fig in figures for p in unlabelled_axes(stem, fig)]
    assert not problems, "\n".join(problems)
    names = {os.path.relpath(p, str(tmp_path / "quick")) for p in written}
    # driver_shapes_2d --quick: 2 shapes x 5 methods, each field figure, and the overview.
    for shape in ("angle", "sine"):
        for method in ("andp", "andp_eps0.01", "bc", "seds", "lpvds"):
            for ext in ("pdf", "svg"):
                assert f"shapes_2d/field_{shape}_{method}.{ext}" in names
    assert "shapes_2d/shapes_2d_fields.pdf" in names
    # Its percentile table ("values" in every percentile cell) as box plots.
    assert "shapes_2d/shapes_2d_table1_box.svg" in names
    for p in written:
        check_figure(p)
    # The figure data stays small (committed results: well under 1 MB per driver).
    data_dir = os.path.join(results, "shapes_2d", "figure_data")
    size = sum(os.path.getsize(os.path.join(data_dir, f)) for f in os.listdir(data_dir))
    assert 0 < size < 200_000, size


def capture_figures(monkeypatch):
    """The figures make_figures draws, as (stem, matplotlib Figure), none written to disk."""
    figures = []

    def save(fig, out_dir, stem, formats):
        figures.append((stem, fig))
        af_figures._pyplot().close(fig)
        return [os.path.join(out_dir, f"{stem}.{fmt}") for fmt in formats]

    monkeypatch.setattr(af_figures, "_save", save)
    return figures


def unlabelled_axes(stem, fig):
    """Every axis of fig without a label, or (a numeric one) without a unit in brackets. A categorical axis (fixed
    tick labels: the box plots' rows, the replicates) needs only a label; a panel sharing an axis with a labelled
    one (the time series' common time axis) counts as labelled."""
    from matplotlib.ticker import FixedFormatter, FuncFormatter  # what boxplot's and set_xticks' labels install

    problems = []
    for k, ax in enumerate(fig.axes):
        if not ax.axison:
            continue
        for name, axis, shared in (("x", ax.xaxis, ax.get_shared_x_axes()), ("y", ax.yaxis, ax.get_shared_y_axes())):
            label = next((lb for lb in (a.get_xlabel() if name == "x" else a.get_ylabel()
                                        for a in [ax] + shared.get_siblings(ax)) if lb.strip()), "")
            categorical = isinstance(axis.get_major_formatter(), (FixedFormatter, FuncFormatter))
            if not label or not (categorical or re.search(r"\[[^]]+\]", label)):
                problems.append(f"{stem}: axes {k} {name}: label {label!r}")
    return problems


def test_every_axis_has_a_label_with_its_unit(tmp_path, monkeypatch):
    figures = capture_figures(monkeypatch)
    fixture_results(str(tmp_path / "results"))
    af.make_figures(str(tmp_path / "results"), str(tmp_path / "out"))
    assert len(figures) == 7
    problems = [p for stem, fig in figures for p in unlabelled_axes(stem, fig)]
    assert not problems, "\n".join(problems)
    by_stem = dict(figures)
    assert by_stem["field_s_shape_andp"].axes[0].get_xlabel() == "x [data units]"
    assert by_stem["multitask_sine"].axes[-1].get_xlabel() == "time [s]"
    box = by_stem["shapes_2d_table1_box"].axes
    assert [ax.get_xlabel() for ax in box] == ["SEDS err [dimensionless]", "far conv. [%]"]
    assert box[0].get_ylabel() == "method"


def test_committed_results_axes_are_labelled(tmp_path, monkeypatch):
    results = os.path.join(ROOT, "results")
    if not os.path.isdir(results):
        pytest.skip("no results folder")
    import matplotlib.axes

    # The streamlines take most of the time and label nothing.
    monkeypatch.setattr(matplotlib.axes.Axes, "streamplot", lambda self, *a, **k: None)
    figures = capture_figures(monkeypatch)
    af.make_figures(results, str(tmp_path / "out"))
    assert figures
    problems = [p for stem, fig in figures for p in unlabelled_axes(stem, fig)]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("column,label", [
    ("time to converge [s]", "time to converge [s]"), ("far conv. %", "far conv. [%]"), ("train s", "train [s]"),
    ("% in bowl (p25 / median / p75)", "in bowl [%]"), ("SEDS error (p25 / median / p75)", "SEDS error [dimensionless]"),
    ("DTW/N test", "DTW/N test [data units]"),
])
def test_axis_label_units(column, label):
    assert af.axis_label(column) == label


def box_rows(ax):
    """Row position -> whether any of the box plot's lines at that row has finite x data (something drawn)."""
    import numpy as np

    drawn = {}
    for line in ax.lines:
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        for pos in np.unique(np.round(y[np.isfinite(y)])):
            near = np.abs(y - pos) < 0.5
            drawn[int(pos)] = drawn.get(int(pos), False) or bool(np.any(np.isfinite(x[near])))
    return drawn


def test_runs_that_did_not_converge_are_marked_not_drawn(tmp_path, monkeypatch):
    figures = capture_figures(monkeypatch)
    cnn_bc = ["inf"] * 211 + [7.7]  # one finite run of 212: no distribution
    push = [0.5, 1.0, 2.0, 3.0] * 4 + ["inf", "inf"]  # 2 of 18 did not converge: a box of the 16, marked
    table = {"title": "Closed-loop runs", "columns": ["experiment", "model", "time to converge [s]"],
             "rows": [["multitask", "andp", percentile([4.1, 4.5, 5.0, 6.2])],
                      ["multitask", "cnn_bc", dict(percentile(cnn_bc), p25="inf", median="inf", p75="inf")],
                      ["push", "cnn_bc", percentile(push)]]}
    write(str(tmp_path / "results" / "drv" / "drv.json"), json.dumps({"title": "t", "tables": [table]}))
    af.make_figures(str(tmp_path / "results"), str(tmp_path / "out"))
    [(stem, fig)] = figures
    ax = fig.axes[0]
    texts = [t.get_text() for t in ax.texts]
    assert sorted(texts) == ["2/18 did not converge", "211/212 did not converge"], texts
    assert box_rows(ax) == {1: True, 2: False, 3: True}  # no box for cnn_bc's one finite run
    assert ax.get_xlabel() == "time to converge [s]" and ax.get_ylabel() == "experiment, model"


def blocked_module_dir(tmp_path, *modules):
    """A folder that, first on PYTHONPATH, makes `import <module>` fail as if it were not installed."""
    d = tmp_path / "blocked"
    for m in modules:
        write(str(d / f"{m}.py"), f"raise ModuleNotFoundError(\"No module named '{m}'\", name='{m}')\n")
    return str(d)


@pytest.mark.parametrize("blocked,packages", [
    (("numpy",), ["python3-numpy"]), (("matplotlib",), ["python3-matplotlib"]),
    (("numpy", "matplotlib"), ["python3-numpy", "python3-matplotlib"]),
])
def test_missing_packages_are_named(tmp_path, blocked, packages):
    results = str(tmp_path / "results")
    fixture_results(results, ["pouring"])
    env = dict(os.environ, PYTHONPATH=blocked_module_dir(tmp_path, *blocked))
    out = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "figures.py"), "--results", results,
                          "--out", str(tmp_path / "f")], capture_output=True, text=True, env=env)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert f"apt-get install {' '.join(packages)}`" in out.stderr, out.stderr
    for m in ("numpy", "matplotlib"):
        # numpy blocked: matplotlib fails on numpy, and only numpy is missing.
        assert (m in out.stderr) == (m in blocked or importlib.util.find_spec(m) is None), out.stderr
    assert not os.path.exists(str(tmp_path / "f"))
