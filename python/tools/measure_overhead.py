#!/usr/bin/env python3
"""Overhead of one single-sample policy call from Python over the same C++ call, in one process.

The C++ side is VelocityField::evaluate timed in a C++ loop (Policy._cpp_seconds_per_call); the Python side
is Policy.evaluate(x, out=out) (no allocation) and Policy.evaluate(x) (a new result array) timed in a Python
loop, whose own cost per iteration (an empty loop over the same range) is subtracted. Each figure is the
median over repeats. The model is a state ANDP of the suite's default recipe (8 systems, hidden 16-16, 2-D),
quickly trained on synthetic demos: the weights do not change the cost of a call.

    PYTHONPATH=build/python python3 python/tools/measure_overhead.py [--out results/micro/python_overhead.json]
"""

import argparse
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

import andp


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def empty_loop_ns(rng):
    t0 = time.perf_counter_ns()
    for _ in rng:
        pass
    return time.perf_counter_ns() - t0


def python_seconds_per_call(policy, x, out, calls):
    """Per call of evaluate(x, out) and of evaluate(x), less the loop's own cost."""
    f = policy.evaluate
    rng = range(calls)
    t0 = time.perf_counter_ns()
    for _ in rng:
        f(x, out)
    t1 = time.perf_counter_ns()
    for _ in rng:
        f(x)
    t2 = time.perf_counter_ns()
    loop = empty_loop_ns(rng)
    return ((t1 - t0) - loop) * 1e-9 / calls, ((t2 - t1) - loop) * 1e-9 / calls


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/micro/python_overhead.json")
    ap.add_argument("--calls", type=int, default=20000, help="calls per repeat")
    ap.add_argument("--repeats", type=int, default=31)
    ap.add_argument("--model", help="a model file (default: train the default recipe quickly)")
    args = ap.parse_args()
    if args.calls < 1 or args.repeats < 1:
        ap.error("--calls and --repeats must be at least 1")

    if args.model:
        model = andp.load_model(args.model)
    else:
        demos = andp.synthetic_demos({"name": "angle", "samples": 300})
        model = andp.train_demos(demos, "andp", config={"trainer": {"epochs": 5, "lbfgs_max_evals": 5, "checkpoint_every": 0}})
    policy = model.policy()
    x = np.ascontiguousarray(model.training["data"]["box_hi"], dtype=float)
    out = np.empty(model.controlled_dim)
    policy.evaluate(x, out=out)  # warm-up

    cpp, py_out, py_new = [], [], []
    for _ in range(args.repeats):
        cpp.append(policy._cpp_seconds_per_call(x, args.calls))
        with_out, new_array = python_seconds_per_call(policy, x, out, args.calls)
        py_out.append(with_out)
        py_new.append(new_array)
    ns = lambda v: statistics.median(v) * 1e9  # noqa: E731
    result = {
        "what": "one single-sample policy call: Python Policy.evaluate vs the C++ VelocityField::evaluate, same process",
        "model": {"kind": model.kind, "state_dim": model.state_dim, "controlled_dim": model.controlled_dim,
                  "recipe": "default learner (8 systems, hidden 16-16)" if not args.model else args.model},
        "calls_per_repeat": args.calls,
        "repeats": args.repeats,
        "cpp_ns_per_call": ns(cpp),
        "python_out_ns_per_call": ns(py_out),
        "python_new_array_ns_per_call": ns(py_new),
        "overhead_out_ns": ns(py_out) - ns(cpp),
        "overhead_new_array_ns": ns(py_new) - ns(cpp),
        "goal_overhead_ns": 2000,
        "note": "Python figures: a for loop calling the bound method, less an empty loop's cost",
        "machine": {"cpu": cpu_name(), "cpus": os.cpu_count(), "python": platform.python_version(),
                    "numpy": np.__version__, "host": platform.node()},
    }
    result["meets_goal"] = result["overhead_out_ns"] <= 2000 and result["overhead_new_array_ns"] <= 2000
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=2)
        f.write("\n")
    print(json.dumps({k: result[k] for k in ("cpp_ns_per_call", "python_out_ns_per_call",
                                              "python_new_array_ns_per_call", "overhead_out_ns",
                                              "overhead_new_array_ns", "meets_goal")}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
