"""Model-predictive control from Python: `crocus mpc`'s ticks, from the
states its simulator measured."""

import json
import subprocess

import numpy as np
import pytest

import crocus


def test_mpc_replays_the_command_lines_ticks(root, crocus_bin, tmp_path):
    file = root / "problems/solo12/trot_tracking.yaml"
    subprocess.run([crocus_bin, "mpc", str(file), "--quiet", "--out", str(tmp_path)], check=True, capture_output=True)
    with open(tmp_path / "ticks.json") as f:
        ticks = json.load(f)
    with open(tmp_path / "logs" / "mpc-fddp-n-100-1-iteration.json") as f:
        log = json.load(f)

    problem = crocus.load_problem(file)
    plan = crocus.FDDP(problem)
    plan.solve()
    mpc = crocus.MPC(problem, plan.xs, plan.us, horizon=100, max_iter=1)
    assert mpc.horizon == 100 and mpc.tick == 0
    # The state measured at the start of knot k >= 1 is the log's row at
    # t = k * 10 ms (one row per 1 ms control period, the first at 1 ms).
    every = round(log["knot_times"][1] / log["dt"])
    for k in range(0, 40):
        x = plan.xs[0] if k == 0 else np.concatenate([log["q"][every * k - 1], log["v"][every * k - 1]])
        r = mpc.step(k, x)
        ref = ticks[k]
        assert r["tick"] == ref["tick"] == k
        assert r["iterations"] == ref["iterations"] == 1
        assert r["converged"] == ref["converged"]
        assert r["cost"] == pytest.approx(ref["cost"], rel=1e-12)
        assert r["stop"] == pytest.approx(ref["stop"], rel=1e-9)
        assert r["seconds"] > 0
    xs, us, K = mpc.xs, mpc.us, mpc.K
    assert len(xs) == 101 and len(us) == 100 and len(K) == 100
    assert K[0].shape == (12, 36)
    # The policy at the coming knot starts from the measured state.
    assert np.array_equal(xs[0], x)


def test_mpc_settings_and_ticks_are_checked(root):
    problem = crocus.load_problem(root / "problems/solo12/trot_tracking.yaml")
    T = problem.T
    with pytest.raises(ValueError, match="longer than the plan"):
        crocus.MPC(problem, horizon=T + 1)
    with pytest.raises(ValueError, match="max_iter = 0"):
        crocus.MPC(problem, max_iter=0)
    with pytest.raises(ValueError, match="time_budget = 0"):
        crocus.MPC(problem, time_budget=0.0)
    with pytest.raises(ValueError, match="solver"):
        crocus.MPC(problem, solver="sqp")
    with pytest.raises(ValueError, match="init_xs"):
        crocus.MPC(problem, init_xs=[np.zeros(37)] * 3)
    mpc = crocus.MPC(problem, horizon=20, time_budget=1.0)
    x0 = mpc.xs[0]
    with pytest.raises(ValueError, match="x: expected 37 numbers"):
        mpc.step(0, x0[:-1])
    mpc.step(2, x0)
    assert mpc.tick == 2
    with pytest.raises(ValueError, match="does not go back"):
        mpc.step(1, x0)
    assert "MPC(FDDP, horizon=20, tick=2)" in repr(mpc)


def test_mpc_refuses_a_plan_with_impulse_knots(root):
    problem = crocus.load_problem(root / "problems/solo12/trot.yaml")
    with pytest.raises(ValueError, match="impulse knots"):
        crocus.MPC(problem, horizon=50)
