#!/usr/bin/env python3
"""Every command block of README.md is run by a test: this one, or the test it names.

Each indented code block of the README is preceded by a marker comment (invisible when rendered):
  <!-- readme-test: run -->            shell lines, run here in a temporary folder, in order, each must exit 0
                                       (`A=build/bin/andp` points at the andp under test)
  <!-- readme-test: output CMD -->     output shown for the last run block's line that starts with `$A CMD`:
                                       every shown line ("..." lines skip any number of lines) must appear in
                                       order; numbers must agree to the shown digits' rounding or, where the
                                       machine may change the last digits, within --rel-tol (the tolerance is
                                       printed with every mismatch)
  <!-- readme-test: python -->         a Python block, run here after the run blocks (PYTHONPATH: the build's
                                       package)
  <!-- readme-test: covered-by PATH... -->  run by other tests or scripts: the files must exist and name
                                       every program of the block (for `$A sub`: sub) and every option
  <!-- readme-test: not-a-command -->  a formula or a listing
A code block without a marker fails the test, so a new README command cannot go untested.
"""
import argparse
import math
import os
import pathlib
import re
import subprocess
import sys
import tempfile

MARKER = re.compile(r"<!--\s*readme-test:\s*(\S+)\s*(.*?)\s*-->")
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def blocks(readme_text):
    """(line number, marker kind, marker argument, block lines) for every indented code block."""
    lines = readme_text.split("\n")
    out, marker, k = [], None, 0
    while k < len(lines):
        m = MARKER.search(lines[k])
        if m:
            marker = (m.group(1), m.group(2))
        if lines[k].startswith("    ") and (k == 0 or lines[k - 1].strip() == "" or MARKER.search(lines[k - 1])):
            start, body = k + 1, []
            while k < len(lines) and (lines[k].startswith("    ") or lines[k].strip() == ""):
                body.append(lines[k][4:])
                k += 1
            while body and not body[-1].strip():
                body.pop()
            kind, arg = marker if marker else (None, "")
            out.append((start, kind, arg, body))
            marker = None
            continue
        k += 1
    return out


def numbers_agree(shown, got, rel_tol):
    """A shown number and a printed one: equal to the shown precision, or within rel_tol."""
    a, b = float(shown), float(got)
    if a == b:
        return True
    if math.isfinite(a) and math.isfinite(b):
        # Values that are zero up to round-off (1.8e-13, a converged distance) only need to stay that small.
        if abs(a) < 1e-9 and abs(b) < 1e-9:
            return True
        return abs(a - b) <= rel_tol * max(abs(a), abs(b))
    return False


def line_matches(shown, got, rel_tol):
    shown_parts, got_parts = NUMBER.split(shown.strip()), NUMBER.split(got.strip())
    if [re.sub(r"\s+", " ", p) for p in shown_parts] != [re.sub(r"\s+", " ", p) for p in got_parts]:
        return False
    return all(numbers_agree(a, b, rel_tol) for a, b in zip(NUMBER.findall(shown), NUMBER.findall(got)))


def check_output(shown_lines, output, rel_tol):
    """Problems (empty if none) comparing the README's shown output with a command's output."""
    got = output.split("\n")
    pos, problems = 0, []
    for shown in shown_lines:
        if not shown.strip() or shown.strip().startswith("..."):
            continue
        for j in range(pos, len(got)):
            if line_matches(shown, got[j], rel_tol):
                pos = j + 1
                break
        else:
            # Name the closest line: same words, numbers apart.
            words = [re.sub(r"\s+", " ", p) for p in NUMBER.split(shown.strip())]
            near = [g for g in got[pos:] if [re.sub(r"\s+", " ", p) for p in NUMBER.split(g.strip())] == words]
            problems.append(f"README line not in the output (rel. tolerance {rel_tol}): {shown.strip()!r}" +
                            (f"; printed instead: {near[0].strip()!r}" if near else ""))
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--source", required=True, help="the source folder (README.md, tests)")
    ap.add_argument("--andp", required=True, help="the andp command under test")
    ap.add_argument("--python-path", default="", help="folder holding the Python package andp (empty: skip)")
    ap.add_argument("--rel-tol", type=float, default=0.02,
                    help="relative tolerance of printed numbers (training on another CPU moves last digits)")
    args = ap.parse_args()
    args.andp = os.path.abspath(args.andp)  # the commands run in a temporary folder
    args.python_path = os.path.abspath(args.python_path) if args.python_path else ""
    source = pathlib.Path(args.source)
    readme = source / "README.md"
    problems, runs = [], 0
    outputs = {}  # "CMD" -> output of the last run line `$A CMD ...`
    with tempfile.TemporaryDirectory() as work:
        for start, kind, arg, body in blocks(readme.read_text()):
            where = f"README.md:{start}"
            if kind is None:
                problems.append(f"{where}: code block without a <!-- readme-test: ... --> marker")
            elif kind == "run":
                for k, line in enumerate(body):
                    cmd = line.split("#", 1)[0].strip() if not line.strip().startswith("#") else ""
                    if not cmd:
                        continue
                    if cmd.startswith("A="):
                        os.environ["A"] = args.andp
                        continue
                    r = subprocess.run(["bash", "-c", cmd], cwd=work, capture_output=True, text=True,
                                       timeout=900, env=os.environ)
                    runs += 1
                    if r.returncode != 0:
                        problems.append(f"README.md:{start + k}: `{cmd}` exited {r.returncode}: "
                                        f"{(r.stdout + r.stderr)[-800:]}")
                    m = re.match(r"\$A\s+(\S+)", cmd)
                    if m:
                        outputs[m.group(1)] = r.stdout + r.stderr
            elif kind == "output":
                if arg not in outputs:
                    problems.append(f"{where}: output of `$A {arg}`, but no run block ran it before")
                else:
                    problems += [f"{where}: {p}" for p in check_output(body, outputs[arg], args.rel_tol)]
            elif kind == "python":
                if not args.python_path:
                    print(f"{where}: Python block skipped (no --python-path)")
                    continue
                env = dict(os.environ, PYTHONPATH=args.python_path)
                r = subprocess.run([sys.executable, "-c", "\n".join(body)], cwd=work, capture_output=True,
                                   text=True, timeout=900, env=env)
                runs += 1
                if r.returncode != 0:
                    problems.append(f"{where}: the Python block exited {r.returncode}: {r.stderr[-1500:]}")
            elif kind == "covered-by":
                tests = [source / a for a in arg.split()]
                missing = [str(t) for t in tests if not t.is_file()]
                if not tests or missing:
                    problems.append(f"{where}: covered-by {arg}: no such file {' '.join(missing)}")
                    continue
                text = "\n".join(t.read_text() for t in tests)
                for line in body:
                    words = line.split("#", 1)[0].split()
                    if not words:
                        continue
                    # The program (for `$A sub`: the subcommand) and every option must appear there.
                    program = pathlib.Path(words[0].split("(")[0]).name if words[0] != "$A" else words[1]
                    for word in [program] + [w.split("=")[0] for w in words[1:] if w.startswith("-")]:
                        if word not in text:
                            problems.append(f"{where}: covered-by {arg}, which never names `{word}`")
            elif kind != "not-a-command":
                problems.append(f"{where}: unknown marker kind '{kind}'")
    for p in problems:
        print("FAIL:", p, file=sys.stderr)
    print(f"README commands: {runs} run, {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
