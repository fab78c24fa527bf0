"""RiskSensitive(problem, noise=...): the uncertainty given from Python, in
the keys of a problem file's `solver.noise` section."""

import numpy as np
import pytest

import crocus
from test_action_model import python_unicycle_problem

SWING_NOISE = {
    "process": 1.0e-6,
    "measurement": {
        "form": "predictor",
        "full_state": 5.0e-3,
        "contact": {"model": "contact", "position": 5.0e-4, "velocity": 1.0e-4, "after_touchdown": 4},
    },
}


def same_solution(a, b):
    assert a.iterations == b.iterations and a.cost == b.cost
    assert [K.tolist() for K in a.K] == [K.tolist() for K in b.K]
    assert a.risk == b.risk


def test_the_files_noise_as_a_dict_gives_the_files_solution(root):
    """Solo12's swing with the Risk-Contact model: the dict builds the file's
    noise, against the file's robot and phases, to the bit."""
    p = crocus.load_problem(root / "problems/solo12/swing_risk.yaml")
    a, b = crocus.RiskSensitive(p), crocus.RiskSensitive(p, noise=SWING_NOISE)
    a.solve()
    b.solve()
    same_solution(a, b)
    # Another noise gives other gains (half the contact's position variance).
    softer = {**SWING_NOISE, "measurement": {**SWING_NOISE["measurement"]}}
    softer["measurement"]["contact"] = {**SWING_NOISE["measurement"]["contact"], "position": 2.5e-4}
    c = crocus.RiskSensitive(p, noise=softer)
    c.solve()
    assert not np.array_equal(c.K[30], a.K[30])


def test_numpy_arrays_and_the_whittle_recursion(root):
    p = crocus.load_problem(root / "problems/linear_gaussian.yaml")
    noise = {
        "process": np.array([1.0e-4, 1.0e-3]),
        "initial": 1.0e-2,
        "measurement": {"form": "predictor", "jacobian": np.array([[1.0, 0.0]]), "covariance": [1.0e-3]},
    }
    a, b = crocus.RiskSensitive(p), crocus.RiskSensitive(p, noise=noise)
    a.solve()
    b.solve()
    assert a.risk["recursion"] == "whittle"
    same_solution(a, b)


def test_a_python_model_with_noise_equals_the_rust_model():
    """Process noise on the unicycle written in Python and on crocus's Rust
    unicycle (no file: FDDP warm start, σ given)."""
    noise = {"process": [1e-4, 1e-4, 1e-5]}
    a = crocus.RiskSensitive(python_unicycle_problem(), noise=noise, sigma=0.5)
    b = crocus.RiskSensitive(crocus.load_problem("unicycle"), noise=noise, sigma=0.5)
    assert a.solve() and b.solve()
    assert a.iterations == b.iterations
    assert a.cost == pytest.approx(b.cost, rel=1e-12)
    assert a.risk["objective"] == pytest.approx(b.risk["objective"], rel=1e-10)
    for Ka, Kb in zip(a.K, b.K):
        np.testing.assert_allclose(Ka, Kb, rtol=1e-9, atol=1e-10)
    # A risk-averse policy is not the risk-neutral one.
    ddp = crocus.DDP(crocus.load_problem("unicycle"))
    ddp.solve()
    assert not np.allclose(b.K[0], ddp.K[0], rtol=1e-6)


def test_a_bad_noise_is_a_clear_error(root):
    p = python_unicycle_problem()
    with pytest.raises(ValueError, match="unknown key 'proces'; did you mean 'process'"):
        crocus.RiskSensitive(p, noise={"proces": 1e-3}, sigma=0.5)
    with pytest.raises(ValueError, match="2 variances, but the state has ndx = 3"):
        crocus.RiskSensitive(p, noise={"process": [1e-3, 1e-3]}, sigma=0.5)
    with pytest.raises(ValueError, match="negative"):
        crocus.RiskSensitive(p, noise={"process": -1.0}, sigma=0.5)
    with pytest.raises(ValueError, match="robot"):
        crocus.RiskSensitive(p, noise=SWING_NOISE, sigma=0.5)
    with pytest.raises(ValueError, match=r"noise\['process'\]: expected a number.*got a value of type object"):
        crocus.RiskSensitive(p, noise={"process": object()}, sigma=0.5)
    with pytest.raises(ValueError, match="no `solver.sigma`"):
        crocus.RiskSensitive(p, noise={"process": 1e-3})
    with pytest.raises(ValueError, match="no `solver.noise` section"):
        crocus.RiskSensitive(p, sigma=0.5)
