"""scripts/compare_results.py: what counts as reproduced, what does not, and what is refused."""
import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "compare_results.py"

REPORT = {
    "title": "t",
    "config": {"epochs": 10},
    "seed": 1,
    "driver": "driver_shapes_2d",
    "options": ["--quick"],
    "wall_seconds": 3.0,
    "provenance": {"build": "GNU 12.2.0, Release, arch=x86-64-v3"},
    "metrics": {"andp.fraction": 0.75},
    "tables": [
        {
            "title": "Per method",
            "columns": ["method", "runs", "error", "train [s]", "error (p25 / median / p75)"],
            "rows": [
                ["andp", 6, 0.125, 4.0, {"p25": 1.0, "median": 2.0, "p75": 3.0, "n": 4, "values": [1, 2, 2, 4]}],
                ["bc", 6, 0.5, 1.0, {"p25": 1.5, "median": 2.5, "p75": 3.5, "n": 4, "values": [1, 2, 3, 4]}],
            ],
        }
    ],
}


def run(tmp_path, committed, regenerated, tolerances=None):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(committed))
    b.write_text(json.dumps(regenerated))
    cmd = [sys.executable, str(SCRIPT), str(a), str(b)]
    if tolerances is not None:
        t = tmp_path / "tol.json"
        t.write_text(tolerances if isinstance(tolerances, str) else json.dumps(tolerances))
        cmd += ["--tolerances", str(t)]
    p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    return p.returncode, p.stdout + p.stderr


def test_identical_reports_reproduce(tmp_path):
    rc, out = run(tmp_path, REPORT, REPORT)
    assert rc == 0, out
    assert "reproduces" in out and "1 tables, 10 cells, 1 metrics" in out


def test_wall_clock_columns_and_provenance_are_not_compared(tmp_path):
    b = copy.deepcopy(REPORT)
    b["tables"][0]["rows"][0][3] = 99.0  # train [s]
    b["wall_seconds"] = 100.0
    b["provenance"]["build"] = "GNU 12.2.0, Release, arch=native"
    rc, out = run(tmp_path, REPORT, b)
    assert rc == 0, out
    assert "built differently" in out


def test_a_changed_number_is_named_by_table_row_and_column(tmp_path):
    b = copy.deepcopy(REPORT)
    b["tables"][0]["rows"][1][2] = 0.5000001
    rc, out = run(tmp_path, REPORT, b)
    assert rc == 1
    assert "table 'Per method', row 2 (bc), column 'error': 0.5 vs 0.5000001" in out


def test_numbers_within_the_stated_tolerance_agree(tmp_path):
    b = copy.deepcopy(REPORT)
    b["tables"][0]["rows"][1][2] = 0.5 * (1 + 1e-12)
    assert run(tmp_path, REPORT, b)[0] == 0
    loose = {"default": {"rel": 1e-9}, "columns": {"error": {"rel": 0.01}}}
    b["tables"][0]["rows"][1][2] = 0.504
    assert run(tmp_path, REPORT, b, loose)[0] == 0
    b["tables"][0]["rows"][1][2] = 0.51
    assert run(tmp_path, REPORT, b, loose)[0] == 1


def test_counts_are_exact_and_percentile_cells_compared_part_by_part(tmp_path):
    b = copy.deepcopy(REPORT)
    b["tables"][0]["rows"][0][1] = 5
    b["tables"][0]["rows"][0][4]["median"] = 2.5
    b["metrics"]["andp.fraction"] = 0.7
    rc, out = run(tmp_path, REPORT, b)
    assert rc == 1
    assert "column 'runs': 6 vs 5" in out
    assert "column 'error (p25 / median / p75)': median 2.0 vs 2.5" in out
    assert "metric 'andp.fraction': 0.75 vs 0.7" in out
    assert "3 differences" in out


def test_missing_tables_rows_and_text_changes_are_differences(tmp_path):
    b = copy.deepcopy(REPORT)
    b["tables"][0]["rows"][0][0] = "ANDP"
    b["tables"].append({"title": "Extra", "columns": ["x"], "rows": [[1]]})
    rc, out = run(tmp_path, REPORT, b)
    assert rc == 1
    assert "column 'method': \"andp\" vs \"ANDP\"" in out
    assert "table 'Extra': only in" in out
    b = copy.deepcopy(REPORT)
    b["tables"][0]["rows"].pop()
    rc, out = run(tmp_path, REPORT, b)
    assert rc == 1 and "2 rows vs 1" in out


def test_another_experiment_is_refused(tmp_path):
    b = copy.deepcopy(REPORT)
    b["config"]["epochs"] = 11
    rc, out = run(tmp_path, REPORT, b)
    assert rc == 2 and "not the same experiment: 'config' differs" in out
    b = copy.deepcopy(REPORT)
    b["seed"] = 2
    rc, out = run(tmp_path, REPORT, b)
    assert rc == 2 and "'seed' differs" in out


@pytest.mark.parametrize(
    "tolerances, message",
    [
        ("{", "is not JSON"),
        ({"default": {"rel": -1}}, "default.rel must be a finite number >= 0"),
        ({"columns": {}}, "field 'default' is missing"),
        ({"default": {"rel": 0}, "colums": {}}, "unknown field 'colums'"),
        ({"default": {"rel": 0}, "ignore_columns": "train [s]"}, "'ignore_columns' must be a list"),
        ({"default": {}}, "must be an object with 'abs' and/or 'rel'"),
    ],
)
def test_bad_tolerances_are_refused_with_the_reason(tmp_path, tolerances, message):
    rc, out = run(tmp_path, REPORT, REPORT, tolerances)
    assert rc == 2 and message in out, out


def test_unreadable_or_foreign_files_are_refused(tmp_path):
    rc, out = run(tmp_path, REPORT, {"tables": "no"})
    assert rc == 2 and "not a driver report" in out
    p = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "none.json"), str(tmp_path / "none.json")],
                       capture_output=True, text=True, check=False)
    assert p.returncode == 2 and "cannot read the committed results" in p.stderr


def test_the_committed_tolerances_file_is_valid(tmp_path):
    rc, out = run(tmp_path, REPORT, REPORT, (ROOT / "benchmarks" / "reproduction_tolerances.json").read_text())
    assert rc == 0, out
