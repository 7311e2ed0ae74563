"""The Python package andp against the C++ learner: every model kind trained from numpy and from demo files,
model files, evaluation without copies, rollouts, the certificate, the metrics and the LASA loader."""

import math
import os

import numpy as np
import pytest

import andp

QUICK = {"trainer": {"epochs": 40, "lbfgs_max_evals": 60, "checkpoint_every": 0}}


@pytest.fixture(scope="module")
def demos():
    return andp.synthetic_demos({"name": "angle", "samples": 300})


@pytest.fixture(scope="module")
def model(demos):
    return andp.train_demos(demos, "andp", config=QUICK)


def stacked(demos):
    xs = [demos.demo(k)["x"] for k in range(len(demos))]
    return np.vstack(xs)


def test_methods_come_from_the_registry():
    names = [m["name"] for m in andp.methods()]
    assert {"andp", "bc", "seds", "lpvds", "dmp"} <= set(names)
    assert all(isinstance(m["trains_on_images"], bool) for m in andp.methods())


def test_demos_round_trip(tmp_path, demos):
    path = str(tmp_path / "demos.csv")
    demos.save(path)
    back = andp.load_demos(path)
    assert len(back) == len(demos) == 4
    assert back.state_names == demos.state_names
    np.testing.assert_array_equal(back.demo(2)["x"], demos.demo(2)["x"])
    np.testing.assert_array_equal(back.demo(2)["t"], demos.demo(2)["t"])
    with pytest.raises(IndexError, match="the set has 4 demos"):
        demos.demo(4)


def test_state_andp_from_demos_converges_and_is_certified(model, demos):
    assert model.kind == "andp" and model.state_dim == 2 and model.controlled_dim == 2
    assert not model.needs_image
    cert = model.certificate(config={"starts": 100})
    assert cert["passed"] is True, cert["reason"]
    assert cert["matrices"]["mu"] > 0
    start = demos.demo(0)["x"][0]
    roll = model.rollout(start, {"dt": 0.01, "max_steps": 3000, "integrator": "rk4"})
    assert roll["x"].shape == (3001, 2) and roll["t"].shape == (3001,)
    np.testing.assert_array_equal(roll["x"][0], start)
    extent = np.ptp(stacked(demos), axis=0).max()
    assert andp.metrics.final_distance(roll["x"], model.attractor) < 0.01 * extent
    report = model.evaluate_on_demos(demos)
    assert report["converged"] == 4
    assert len(report["demos"]) == 4 and report["mean"]["velocity_rmse"] > 0


def test_model_file_round_trip_is_bit_exact(tmp_path, model, demos):
    path = str(tmp_path / "model.json")
    model.save(path)
    back = andp.load_model(path)
    assert back.kind == "andp" and back.training["data"]["samples"] > 0
    states = stacked(demos)
    np.testing.assert_array_equal(back.policy().evaluate_batch(states), model.policy().evaluate_batch(states))


def test_evaluate_single_batch_and_out_agree_without_copies(model, demos):
    policy = model.policy()
    states = stacked(demos)
    batch = policy.evaluate_batch(states)
    assert batch.shape == (states.shape[0], 2)
    for k in (0, 17, states.shape[0] - 1):
        np.testing.assert_array_equal(policy.evaluate(states[k]), batch[k])
    out = np.empty(2)
    assert policy.evaluate(states[5], out=out) is out
    np.testing.assert_array_equal(out, batch[5])
    out_batch = np.empty_like(batch)
    assert policy.evaluate_batch(states, out=out_batch) is out_batch
    np.testing.assert_array_equal(out_batch, batch)
    # A Fortran-ordered or list input is converted (a copy) and gives the same numbers.
    np.testing.assert_array_equal(policy.evaluate_batch(np.asfortranarray(states)), batch)
    np.testing.assert_array_equal(policy.evaluate(list(states[5])), batch[5])
    # The attractor is an equilibrium.
    assert np.abs(policy.evaluate(model.attractor)).max() < 1e-9


def test_bad_arguments_are_named(model, tmp_path):
    policy = model.policy()
    with pytest.raises(ValueError, match=r"x: expected shape \(2,\), got \(3,\)"):
        policy.evaluate(np.zeros(3))
    with pytest.raises(TypeError, match="out: must be a writable float64 C-contiguous array"):
        policy.evaluate(np.zeros(2), out=np.zeros(2, dtype=np.float32))
    with pytest.raises(ValueError, match=r"out: expected shape \(2,\)"):
        policy.evaluate(np.zeros(2), out=np.zeros(3))
    with pytest.raises(ValueError, match="x: expected 2 columns"):
        policy.evaluate_batch(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="rollout config: max_step"):
        model.rollout(np.zeros(2), {"max_step": 10})
    with pytest.raises(ValueError, match="config: unknown key 'trainr'"):
        andp.train("andp", np.zeros((5, 2)), np.zeros((5, 2)), np.zeros(2), config={"trainr": {}})
    with pytest.raises(ValueError, match="config.trainer: epochs"):
        andp.train("andp", np.zeros((5, 2)), np.zeros((5, 2)), np.zeros(2), config={"trainer": {"epochs": "x"}})
    with pytest.raises(ValueError, match="andp, bc"):
        andp.train("nosuch", np.zeros((5, 2)), np.zeros((5, 2)), np.zeros(2))
    missing = str(tmp_path / "missing.json")
    with pytest.raises(RuntimeError, match="missing.json"):
        andp.load_model(missing)
    with pytest.raises(ValueError, match="reads no picture"):
        model.rollout(np.zeros(2), image=np.zeros(4))


def times_of(demos):
    """Every row's time and demo index, in the row order of arrays_of."""
    t = np.concatenate([demos.demo(k)["t"] for k in range(len(demos))])
    demo = np.concatenate([np.full(len(demos.demo(k)["t"]), k) for k in range(len(demos))]).tolist()
    return t, demo


def arrays_of(demos):
    """x, xdot, attractor of demos with velocities by finite differences (a user's own numpy pipeline)."""
    xs, vs = [], []
    for k in range(len(demos)):
        d = demos.demo(k)
        xs.append(d["x"])
        v = np.gradient(d["x"], d["t"], axis=0)
        v[-1] = 0
        vs.append(v)
    ends = np.array([demos.demo(k)["x"][-1] for k in range(len(demos))])
    return np.vstack(xs), np.vstack(vs), ends.mean(axis=0)


@pytest.mark.parametrize("method", ["andp", "bc", "seds", "lpvds"])
def test_every_state_method_trains_from_numpy(method, demos):
    x, xdot, attractor = arrays_of(demos)
    config = dict(QUICK, seds={"components": 3, "max_evals": 100}, lpvds={"max_components": 4, "replicates": 2})
    t, demo = times_of(demos)  # the ANDP's rollout loss rolls out along the demos
    model = andp.train(method, x, xdot, attractor, config=config, state_names=["x", "y"], t=t, demo=demo)
    assert model.kind == method and model.state_names == ["x", "y"]
    pred = model.policy().evaluate_batch(x)
    # The fit explains the velocities far better than no motion does.
    assert andp.metrics.lpvds_rmse(xdot, pred) < 0.5 * andp.metrics.lpvds_rmse(xdot, np.zeros_like(xdot))
    check = model.check_stability(config={"starts": 20})
    assert check["starts"] == 20
    if method == "andp":
        assert model.certificate(config={"starts": 50})["passed"] is True
    elif method in ("seds", "lpvds"):
        # Stable by construction: the same two-part certificate, its proof from the A_k (and P).
        cert = model.certificate(config={"starts": 50})
        assert cert["matrices"]["positive_definite"] is True and cert["matrices"]["mu"] > 0
        assert cert["passed"] or cert["over_budget"], cert["reason"]
    else:
        with pytest.raises(RuntimeError, match=method):
            model.certificate()


def test_the_andp_rollout_loss_needs_the_rows_times_or_is_switched_off(demos):
    x, xdot, attractor = arrays_of(demos)
    with pytest.raises(ValueError, match="rollout_weight"):
        andp.train("andp", x, xdot, attractor, config=QUICK)
    config = dict(QUICK, learner=dict(QUICK.get("learner", {}), rollout_weight=0))
    assert andp.train("andp", x, xdot, attractor, config=config).kind == "andp"


def test_the_time_indexed_dmp_trains_from_demos_and_rolls_out(demos):
    # A DMP needs the demos' times: train_demos has them, plain arrays do not (the error says so).
    x, xdot, attractor = arrays_of(demos)
    with pytest.raises(ValueError, match="sample times"):
        andp.train("dmp", x, xdot, attractor)
    model = andp.train_demos(demos, "dmp")
    assert model.kind == "dmp" and model.state_dim == 2
    # From arrays too, given each row's time and demo (both or neither).
    t, demo = times_of(demos)
    with pytest.raises(ValueError, match="go together"):
        andp.train("dmp", x, xdot, attractor, t=t)
    from_arrays = andp.train("dmp", x, xdot, attractor, t=t, demo=demo)
    assert from_arrays.kind == "dmp"
    with pytest.raises(ValueError, match="time-indexed"):
        model.check_stability(config={"starts": 5})
    start = demos.demo(0)["x"][0]
    r = model.rollout(start, config={"dt": 0.01, "max_steps": 1500})
    # The rollout is in the demos' coordinates (the DMP's velocity and phase are internal) and converges.
    assert r["x"].shape == (1501, 2)
    np.testing.assert_allclose(r["x"][0], start)
    assert np.linalg.norm(r["x"][-1] - model.attractor) < 1e-2 * np.ptp(x, axis=0).max()


IMAGE_CONFIG = {
    "image": {"cnn": {"height": 8, "width": 8, "channels": [2], "kernel": 3, "pool": 2, "fc_hidden": [8]}},
    "trainer": {"optimizer": "adam", "epochs": 5, "checkpoint_every": 0},
}


def picture(k):
    """Demo k's 8 x 8 grey picture: a bright stripe in row k."""
    img = np.zeros((8, 8), dtype=np.uint8)
    img[k % 8, :] = 255
    return img


def test_image_andp_trains_from_numpy(demos):
    x, xdot, attractor = arrays_of(demos)
    pixels = np.vstack(
        [np.tile(picture(k).reshape(1, -1) / 255.0, (demos.demo(k)["x"].shape[0], 1)) for k in range(len(demos))]
    )
    model = andp.train("andp", x, xdot, attractor, pixels=pixels, config=IMAGE_CONFIG)
    assert model.kind == "andp" and model.needs_image and model.controlled_dim == 2
    policy = model.policy()
    assert policy.needs_image and policy.image_shape == (8, 8)
    with pytest.raises(RuntimeError):
        policy.evaluate(x[0])  # no picture yet
    policy.set_image(np.kron(picture(1), np.ones((4, 4), dtype=np.uint8)))  # 32 x 32, area-averaged to 8 x 8
    fine = policy.evaluate(x[0])
    policy.set_image(pixels[300])  # demo 1's first sample: the same picture in network pixels
    np.testing.assert_allclose(policy.evaluate(x[0]), fine, rtol=1e-12)
    with pytest.raises(ValueError, match="needs image="):
        model.rollout(x[0])
    roll = model.rollout(x[0], {"max_steps": 100}, image=picture(0))
    assert roll["x"].shape == (101, 2)
    cert = model.certificate(config={"starts": 20}, image=picture(0))
    assert cert["matrices"]["positive_definite"] is True


def write_pgm(path, img):
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (img.shape[1], img.shape[0]) + img.tobytes())


def test_image_andp_trains_from_a_demo_file(tmp_path, demos):
    lines = ["demo,t,x,y,image"]
    for k in range(len(demos)):
        write_pgm(str(tmp_path / ("sign%d.pgm" % k)), picture(k))
        d = demos.demo(k)
        for j in range(0, d["t"].shape[0], 3):
            lines.append("%d,%r,%r,%r,sign%d.pgm" % (d["id"], d["t"][j], d["x"][j, 0], d["x"][j, 1], k))
    path = tmp_path / "image_demos.csv"
    path.write_text("\n".join(lines) + "\n")
    set_ = andp.load_demos(str(path))
    assert set_.has_image_column
    model = andp.train_demos(set_, "andp", images={"width": 8, "height": 8}, config=IMAGE_CONFIG)
    assert model.needs_image and model.training["data"]["images"]["width"] == 8
    policy = model.policy()
    policy.set_image(picture(2))
    assert np.isfinite(policy.evaluate(set_.demo(2)["x"][0])).all()


def test_lasa_loader_round_trip_and_training(tmp_path, demos):
    assert len(andp.lasa.shape_names()) == 30 and len(andp.lasa.single_pattern_names()) == 26
    path = str(tmp_path / "Angle.mat")
    andp.lasa.save_shape(path, demos)
    shape = andp.lasa.load_shape(path)
    assert shape["name"] == "Angle" and len(shape["demos"]) == 4
    np.testing.assert_array_equal(shape["demos"].demo(1)["x"], demos.demo(1)["x"])
    assert shape["demos"].demo(1)["xdot"].shape == demos.demo(1)["x"].shape
    half = andp.lasa.subsample(shape["demos"], 2)
    assert half.demo(0)["x"].shape[0] == 150
    folder = andp.lasa.open_folder(str(tmp_path))
    assert folder["names"] == ["Angle"] and len(folder["missing"]) == 29
    # The LPV-DS protocol trains on the stored velocities: velocity=None keeps them.
    model = andp.train_demos(half, "andp", velocity=None, config=QUICK)
    assert model.certificate(config={"starts": 50})["passed"] is True
    with pytest.raises(RuntimeError, match="Nothing.mat"):
        andp.lasa.load_shape(str(tmp_path / "Nothing.mat"))


def test_metrics():
    t = np.linspace(0, 1, 50)
    a = np.column_stack([t, t**2])
    b = a + np.array([0.0, 0.1])
    assert andp.metrics.dtw(a, a) == 0
    assert andp.metrics.frechet_discrete(a, b) == pytest.approx(0.1)
    assert andp.metrics.final_distance(a, np.array([1.0, 0.0])) == pytest.approx(1.0)
    assert andp.metrics.lpvds_rmse(a, b) == pytest.approx(0.1 / math.sqrt(2))
    assert andp.metrics.cosine_error(a[1:], a[1:]) == pytest.approx(0, abs=1e-12)
    assert andp.metrics.seds_error(a[1:], a[1:]) == pytest.approx(0, abs=1e-9)
    assert andp.metrics.resample_by_arc_length(a, 7).shape == (7, 2)
    # Within 0.05 of (1, 1) from sample 48 on (its distance is 0.045, sample 47's 0.089).
    assert andp.metrics.time_to_converge(t, a, np.array([1.0, 1.0]), 0.05) == t[48]
    assert andp.metrics.max_distance_increase(a, np.array([1.0, 1.0])) < 0
    assert andp.metrics.swept_error_area(a, b) == pytest.approx(0.1)  # a band 0.1 high over x in [0, 1]
    with pytest.raises(ValueError, match="rows"):
        andp.metrics.dtw(a, np.zeros((5, 3)))


def test_package_location():
    # Importable from the build tree (PYTHONPATH=build/python) or from an install.
    assert os.path.basename(os.path.dirname(andp.__file__)) == "andp"


def _quat_about_z(angle):
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


@pytest.fixture(scope="module")
def pose_demos():
    """Three 6-D pose demos: the position goes to (0.5, 0.1, 0.3), the orientation turns about z to 0.3 rad."""
    demos = []
    for k, (p0, a0) in enumerate([((0.2, -0.1, 0.5), -0.6), ((0.7, 0.3, 0.45), 0.9), ((0.3, 0.4, 0.2), -0.2)]):
        t = np.linspace(0.0, 4.0, 120)
        s = (1 - np.exp(-1.5 * t)) / (1 - np.exp(-6.0))  # 0 to 1, the end at the target exactly
        p = np.array(p0) + np.outer(s, np.array([0.5, 0.1, 0.3]) - np.array(p0))
        q = np.array([_quat_about_z(a0 + (0.3 - a0) * si) for si in s])
        demos.append((t, np.hstack([p, q])))
    return andp.Demos.from_arrays(demos, ["x", "y", "z", "qw", "qx", "qy", "qz"])


def test_pose_demos_without_a_chart_are_refused_as_the_cli_refuses_them(pose_demos):
    with pytest.raises(Exception, match=r"columns qw,qx,qy,qz hold an orientation \(quaternion"):
        andp.train_demos(pose_demos, "andp", config=QUICK)
    with pytest.raises(ValueError, match="rotation_scale applies to pose demos"):
        andp.train_demos(pose_demos, "andp", config=QUICK, rotation_scale=0.1)
    with pytest.raises(ValueError, match="orientation must be 'logmap' or 'euler'"):
        andp.train_demos(pose_demos, "andp", config=QUICK, orientation="quaternion")


def test_pose_model_maps_poses_to_states_and_back(tmp_path, pose_demos):
    model = andp.train_demos(pose_demos, "andp", config=QUICK, orientation="logmap", rotation_scale=0.2)
    assert model.state_dim == 6 and model.controlled_dim == 6
    assert model.pose_columns == ["x", "y", "z", "qw", "qx", "qy", "qz"]
    pose = model.pose
    assert pose["chart"] == "rotation_vector" and pose["rotation_scale"] == 0.2
    # R* is the demos' final orientation: its quaternion is about z by 0.3 rad.
    assert np.allclose(pose["R_star_quaternion"], _quat_about_z(0.3), atol=1e-9)
    assert np.allclose(model.attractor[3:], 0.0) and np.allclose(model.attractor[:3], [0.5, 0.1, 0.3], atol=1e-6)
    # A pose to the state: the orientation rows are 0.2 x the rotation vector relative to R*.
    start = np.array([0.2, -0.1, 0.5, *_quat_about_z(-0.6)])
    x0 = model.pose_to_state(start)
    assert np.allclose(x0[3:], [0.0, 0.0, 0.2 * (-0.9)], atol=1e-12)
    # -q is the same rotation as q.
    assert np.allclose(model.pose_to_state(np.r_[start[:3], -start[3:]]), x0, atol=1e-12)
    assert np.allclose(model.state_to_pose(x0), start, atol=1e-12)
    both = model.pose_to_state(np.vstack([start, start]))
    assert both.shape == (2, 6) and np.allclose(both[1], x0)
    with pytest.raises(Exception, match="norm"):
        model.pose_to_state(np.r_[start[:3], 1.5 * start[3:]])
    # A rollout returns poses in the demo file's columns, ending at the attractor pose.
    r = model.rollout(x0, {"max_steps": 3000, "dt": 0.01})
    assert r["pose"].shape == (r["x"].shape[0], 7)
    assert np.allclose(np.linalg.norm(r["pose"][:, 3:], axis=1), 1.0, atol=1e-12)
    assert np.allclose(r["pose"][-1], model.state_to_pose(r["x"][-1]), atol=1e-12)
    assert np.linalg.norm(r["x"][-1] - model.attractor) < 0.01
    # The file records the chart as andp train does, so the CLI reads the Python model (and back).
    path = str(tmp_path / "pose.json")
    model.save(path)
    assert andp.load_model(path).pose["R_star_quaternion"] == pose["R_star_quaternion"]
    report = model.evaluate_on_demos(pose_demos)
    assert report["converged"] == 3
    plain = andp.train_demos(andp.synthetic_demos({"name": "angle", "samples": 100}), "andp", config=QUICK)
    assert plain.pose is None and plain.pose_columns is None
    with pytest.raises(ValueError, match="not a pose model"):
        plain.pose_to_state(start)
    with pytest.raises(Exception, match="hold an orientation"):
        plain.evaluate_on_demos(pose_demos)
