#!/usr/bin/env python3
"""same_report.py SINGLE_DIR MERGED_DIR NAME: the report NAME of a merged sharded run equals the single
process run's, table by table, leaving out only what measures time (training seconds, wall time) and
provenance (machine, start time). Prints what differs and exits 1; prints a summary and exits 0."""
import csv
import json
import pathlib
import re
import sys

# Columns that hold measured durations: differ from run to run by nature.
TIMING = re.compile(r"(^|\b)(max |mean )?train( \[s\]| s)$|^seconds$|wall", re.IGNORECASE)


def strip(columns, rows):
    keep = [i for i, c in enumerate(columns) if not TIMING.search(str(c))]
    return [columns[i] for i in keep], [[row[i] for i in keep] for row in rows]


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: same_report.py SINGLE_DIR MERGED_DIR NAME")
    single, merged, name = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), sys.argv[3]
    problems = []
    a = json.loads((single / f"{name}.json").read_text())
    b = json.loads((merged / f"{name}.json").read_text())
    for key in ("title", "config", "seed", "metrics"):
        if a.get(key) != b.get(key):
            problems.append(f"{name}.json: '{key}' differs")
    if len(a["tables"]) != len(b["tables"]):
        problems.append(f"{name}.json: {len(a['tables'])} tables vs {len(b['tables'])}")
    dropped = set()
    for k, (ta, tb) in enumerate(zip(a["tables"], b["tables"])):
        ca, ra = strip(ta["columns"], ta["rows"])
        cb, rb = strip(tb["columns"], tb["rows"])
        dropped |= set(ta["columns"]) - set(ca)
        if ca != cb or ra != rb:
            problems.append(f"{name}.json: table {k} differs")
    csvs = sorted(p.name for p in single.glob("*.csv"))
    if csvs != sorted(p.name for p in merged.glob("*.csv")):
        problems.append(f"CSV files differ: {csvs} vs {sorted(p.name for p in merged.glob('*.csv'))}")
    for f in csvs:
        if not (merged / f).exists():
            continue
        rows_a = list(csv.reader((single / f).open()))
        rows_b = list(csv.reader((merged / f).open()))
        if strip(rows_a[0], rows_a[1:]) != strip(rows_b[0], rows_b[1:]):
            problems.append(f"{f} differs")
    if "Merged from shards" not in (merged / f"{name}.md").read_text():
        problems.append(f"{merged}/{name}.md does not say it was merged from shards")
    if not a["tables"] or not csvs:
        problems.append("nothing compared: no tables or no CSV files")
    for p in problems:
        print(f"same_report: {p}")
    if problems:
        return 1
    print(f"same_report: {name}: {len(a['tables'])} tables, {len(a['metrics'])} metrics and {len(csvs)} CSV "
          f"files equal (timing columns left out: {sorted(dropped) or 'none'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
