#!/usr/bin/env python3
"""Compares a regenerated results file with the committed one, cell by cell, within stated tolerances.

    compare_results.py COMMITTED.json REGENERATED.json [--tolerances FILE]

Both files are a driver's report (results/<driver>/<driver>.json). They must come from the same
experiment: equal "config" and "seed". Then every table (matched by title), every row and every cell, and
every entry of "metrics", must agree: text and counts exactly, numbers within
|a - b| <= abs + rel * max(|a|, |b|) (the tolerances file: defaults, then per-column overrides), a
percentile cell in each of its p25 / median / p75 and n. Columns of wall-clock time are listed there as
ignored: they measure the machine, not the result. "provenance" and "wall_seconds" are reported, never
compared.

Exit 0: the tables agree; 1: they differ (every difference is printed, at most --max-report); 2: a file is
missing or malformed, or the two are not the same experiment.
"""
import argparse
import json
import math
import sys
from pathlib import Path

DEFAULT_TOLERANCES = Path(__file__).resolve().parent.parent / "benchmarks" / "reproduction_tolerances.json"


class Refused(Exception):
    """A file that cannot be compared (exit 2)."""


def load_json(path, what):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise Refused(f"{path}: cannot read the {what}: {e.strerror}") from e
    except json.JSONDecodeError as e:
        raise Refused(f"{path}: line {e.lineno}: the {what} is not JSON: {e.msg}") from e


def load_tolerances(path):
    tol = load_json(path, "tolerances file")
    if not isinstance(tol, dict):
        raise Refused(f"{path}: expected an object")
    known = {"comment", "default", "columns", "ignore_columns"}
    for key in tol:
        if key not in known:
            raise Refused(f"{path}: unknown field '{key}' (known: {', '.join(sorted(known))})")

    def bound(obj, where):
        if not isinstance(obj, dict) or set(obj) - {"abs", "rel"} or not obj:
            raise Refused(f"{path}: {where} must be an object with 'abs' and/or 'rel'")
        for k, v in obj.items():
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v < 0:
                raise Refused(f"{path}: {where}.{k} must be a finite number >= 0, not {v!r}")
        return {"abs": float(obj.get("abs", 0.0)), "rel": float(obj.get("rel", 0.0))}

    if "default" not in tol:
        raise Refused(f"{path}: field 'default' is missing")
    out = {"default": bound(tol["default"], "default"), "columns": {}, "ignore": set()}
    columns = tol.get("columns", {})
    if not isinstance(columns, dict):
        raise Refused(f"{path}: 'columns' must be an object of column name -> bound")
    for name, b in columns.items():
        out["columns"][name] = bound(b, f"columns['{name}']")
    ignore = tol.get("ignore_columns", [])
    if not isinstance(ignore, list) or not all(isinstance(c, str) for c in ignore):
        raise Refused(f"{path}: 'ignore_columns' must be a list of column names")
    out["ignore"] = set(ignore)
    return out


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def numbers_agree(a, b, bound):
    if isinstance(a, int) and isinstance(b, int):
        return a == b  # counts are exact
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= bound["abs"] + bound["rel"] * max(abs(a), abs(b))


def cell_differences(a, b, bound):
    """The ways two cells differ ([] when they agree)."""
    if is_number(a) and is_number(b):
        return [] if numbers_agree(a, b, bound) else [f"{a!r} vs {b!r}"]
    if isinstance(a, dict) and isinstance(b, dict) and set(a) == set(b):
        diffs = []
        for key in sorted(a):
            if key == "values":  # the raw sample behind a percentile cell: p25/median/p75/n stand for it
                continue
            for d in cell_differences(a[key], b[key], bound):
                diffs.append(f"{key} {d}")
        return diffs
    return [] if a == b else [f"{json.dumps(a)} vs {json.dumps(b)}"]


def compare(committed, regenerated, tol, names):
    """Returns the list of differences; raises Refused when the two are not comparable."""
    for doc, name in ((committed, names[0]), (regenerated, names[1])):
        if not isinstance(doc, dict) or not isinstance(doc.get("tables"), list):
            raise Refused(f"{name}: not a driver report (no 'tables' list)")
    for key in ("config", "seed"):
        if committed.get(key) != regenerated.get(key):
            raise Refused(f"not the same experiment: '{key}' differs between {names[0]} and {names[1]}")
    diffs = []
    tables_b = {t.get("title"): t for t in regenerated["tables"]}
    titles_a = [t.get("title") for t in committed["tables"]]
    for title in tables_b:
        if title not in titles_a:
            diffs.append(f"table '{title}': only in {names[1]}")
    for ta in committed["tables"]:
        title = ta.get("title")
        tb = tables_b.get(title)
        if tb is None:
            diffs.append(f"table '{title}': missing from {names[1]}")
            continue
        if ta.get("columns") != tb.get("columns"):
            diffs.append(f"table '{title}': columns {ta.get('columns')} vs {tb.get('columns')}")
            continue
        rows_a, rows_b = ta.get("rows", []), tb.get("rows", [])
        if len(rows_a) != len(rows_b):
            diffs.append(f"table '{title}': {len(rows_a)} rows vs {len(rows_b)}")
            continue
        for r, (ra, rb) in enumerate(zip(rows_a, rows_b)):
            for c, column in enumerate(ta["columns"]):
                if column in tol["ignore"]:
                    continue
                bound = tol["columns"].get(column, tol["default"])
                for d in cell_differences(ra[c], rb[c], bound):
                    diffs.append(f"table '{title}', row {r + 1} ({ra[0]}), column '{column}': {d}")
    metrics_a, metrics_b = committed.get("metrics", {}), regenerated.get("metrics", {})
    for key in sorted(set(metrics_a) | set(metrics_b)):
        if key not in metrics_a or key not in metrics_b:
            diffs.append(f"metric '{key}': only in {names[0] if key in metrics_a else names[1]}")
            continue
        for d in cell_differences(metrics_a[key], metrics_b[key], tol["default"]):
            diffs.append(f"metric '{key}': {d}")
    return diffs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("committed")
    ap.add_argument("regenerated")
    ap.add_argument("--tolerances", default=str(DEFAULT_TOLERANCES))
    ap.add_argument("--max-report", type=int, default=40, help="differences printed at most (default 40)")
    args = ap.parse_args(argv)
    if args.max_report < 1:
        print("compare_results: --max-report must be >= 1", file=sys.stderr)
        return 2
    try:
        tol = load_tolerances(args.tolerances)
        a = load_json(args.committed, "committed results")
        b = load_json(args.regenerated, "regenerated results")
        diffs = compare(a, b, tol, (args.committed, args.regenerated))
    except Refused as e:
        print(f"compare_results: {e}", file=sys.stderr)
        return 2
    build_a = (a.get("provenance") or {}).get("build", "?")
    build_b = (b.get("provenance") or {}).get("build", "?")
    if build_a != build_b:
        print(f"note: built differently: committed '{build_a}', regenerated '{build_b}'")
    n_cells = sum(len(t.get("rows", [])) * len(t.get("columns", [])) for t in a["tables"])
    if not diffs:
        print(f"{args.regenerated}: reproduces {args.committed} ({len(a['tables'])} tables, {n_cells} cells, "
              f"{len(a.get('metrics', {}))} metrics)")
        return 0
    print(f"{args.regenerated}: {len(diffs)} differences from {args.committed}:")
    for d in diffs[: args.max_report]:
        print(f"  {d}")
    if len(diffs) > args.max_report:
        print(f"  ... and {len(diffs) - args.max_report} more")
    return 1


if __name__ == "__main__":
    sys.exit(main())
