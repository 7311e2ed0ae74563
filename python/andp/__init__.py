"""Autonomous Neural Dynamic Policies: the C++ learner from Python.

Arrays are numpy float64 with samples as rows: a batch of M states is (M, d), a trajectory of T samples
(T, d). Float64 C-contiguous arrays are read in place (no copy); results are new arrays or written into
``out=``. Configs are dicts with the C++ config's field names (unknown keys and bad values are errors naming
the field); reports come back as dicts.

    import andp
    model = andp.load_model("model.json")
    policy = model.policy()                       # own workspace: one per thread
    xdot = policy.evaluate(x)                     # x (d,) -> (d_c,)
    xdots = policy.evaluate_batch(states)         # (M, d) -> (M, d_c)
    cert = model.certificate()                    # around the training data's box
    model = andp.train("andp", x, xdot, attractor, t=t, demo=demo)  # each row's time and demo
"""

from ._andp import (  # noqa: F401  (the package's API)
    Demos,
    Model,
    Policy,
    lasa,
    load_demos,
    load_model,
    methods,
    metrics,
    synthetic_demos,
    synthetic_shape_names,
    train,
    train_demos,
)

__all__ = [
    "Demos",
    "Model",
    "Policy",
    "lasa",
    "load_demos",
    "load_model",
    "methods",
    "metrics",
    "synthetic_demos",
    "synthetic_shape_names",
    "train",
    "train_demos",
]
