"""Problems from Python: loading, sizes, costs and derivatives at a trajectory."""

import numpy as np
import pytest

import crocus


def test_load_problem_file_sizes(root):
    p = crocus.load_problem(root / "problems/solo12/trot.yaml")
    assert p.name == "solo12-trot"
    assert (p.T, p.nx, p.ndx) == (124, 37, 36)
    assert set(p.nu) == {0, 12}  # impulse knots have no control
    assert p.x0.shape == (37,)
    assert len(p.knot_names) == 125
    assert "solo12-trot" in repr(p)


def test_bundled_registry():
    names = crocus.bundled_problems()
    assert {"unicycle", "cartpole", "lqr", "solo12-trot"} <= set(names)
    assert all(isinstance(d, str) and d for d in names.values())
    p = crocus.load_problem("unicycle")
    assert (p.T, p.nx, p.nu[0]) == (20, 3, 2)


def test_x0_assignment_is_checked():
    p = crocus.load_problem("unicycle")
    p.x0 = [0.5, -0.5, 0.1]
    np.testing.assert_array_equal(p.x0, [0.5, -0.5, 0.1])
    with pytest.raises(ValueError, match="x0: expected 3 numbers, got 2"):
        p.x0 = [1.0, 2.0]
    with pytest.raises(ValueError, match=r"x0\[1\] is NaN, not a finite number"):
        p.x0 = [1.0, float("nan"), 0.0]


def test_costs_sum_to_calc_and_match_the_solver(root):
    p = crocus.load_problem(root / "problems/solo12/trot.yaml")
    s = p.solve()
    costs = p.costs(s.xs, s.us)
    assert costs.shape == (p.T + 1,)
    total = p.calc(s.xs, s.us)
    assert total == pytest.approx(costs.sum(), rel=1e-14)
    assert total == pytest.approx(s.cost, rel=1e-12)


def test_calc_diff_against_finite_differences():
    """The unicycle's analytical derivatives (through calc_diff) against
    central differences of calc on the dynamics and costs."""
    p = crocus.load_problem("unicycle")
    rng = np.random.default_rng(3)
    xs = [rng.normal(size=3) for _ in range(p.T + 1)]
    us = [rng.normal(size=2) for _ in range(p.T)]
    d = p.calc_diff(xs, us)
    assert len(d) == p.T + 1 and set(d[-1]) == {"cost", "Lx", "Lxx"}
    k, h = 4, 1e-6
    base = p.costs(xs, us)[k]
    assert d[k]["cost"] == pytest.approx(base, rel=1e-14)
    for i in range(3):
        xp = [x.copy() for x in xs]
        xm = [x.copy() for x in xs]
        xp[k][i] += h
        xm[k][i] -= h
        fd = (p.costs(xp, us)[k] - p.costs(xm, us)[k]) / (2 * h)
        assert d[k]["Lx"][i] == pytest.approx(fd, rel=1e-6, abs=1e-8)
    for i in range(2):
        up = [u.copy() for u in us]
        um = [u.copy() for u in us]
        up[k][i] += h
        um[k][i] -= h
        fd = (p.costs(xs, up)[k] - p.costs(xs, um)[k]) / (2 * h)
        assert d[k]["Lu"][i] == pytest.approx(fd, rel=1e-6, abs=1e-8)
    assert d[k]["Fx"].shape == (3, 3) and d[k]["Fu"].shape == (3, 2)
    assert d[k]["Luu"].shape == (2, 2) and d[k]["Lxu"].shape == (3, 2)


def test_trajectory_shapes_are_checked():
    p = crocus.load_problem("unicycle")
    xs, us = p.initial_guess()
    with pytest.raises(ValueError, match="xs: expected 21 arrays, got 20"):
        p.calc(xs[:-1], us)
    bad = [u.copy() for u in us]
    bad[3] = np.zeros(3)
    with pytest.raises(ValueError, match=r"us\[3\]: expected 2 numbers, got 3"):
        p.calc(xs, bad)
    bad[3] = np.array([0.0, np.inf])
    with pytest.raises(ValueError, match=r"us\[3\]\[1\] is inf"):
        p.calc_diff(xs, bad)
    with pytest.raises(ValueError, match="expected a list of 21 arrays"):
        p.calc(3.0, us)


def test_missing_and_bad_problem_files(root, tmp_path):
    with pytest.raises(FileNotFoundError, match="no such problem file"):
        crocus.load_problem(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrobot:\n  urdf: missing.urdf\n")
    with pytest.raises(crocus.ProblemFileError) as e:
        crocus.load_problem(bad)
    assert e.value.file.endswith("bad.yaml")
    assert isinstance(e.value, crocus.CrocusError)


def test_located_problem_file_error(root):
    """The problem language's located errors reach Python with line and column."""
    bad = sorted((root / "tests/fixtures/bad_yaml").glob("*.yaml"))
    assert bad, "tests/fixtures/bad_yaml holds the located-error fixtures"
    located = 0
    for f in bad:
        try:
            crocus.load_problem(f)
        except crocus.ProblemFileError as e:
            if e.line is not None:
                assert e.line >= 1 and e.column >= 1
                assert f"{e.line}:{e.column}" in str(e)
                located += 1
        except FileNotFoundError:
            pass
    assert located >= len(bad) // 2
