"""Action models written in Python, solved by the Rust solvers."""

import numpy as np
import pytest

import crocus


class Unicycle(crocus.ActionModel):
    """Crocoddyl's unicycle (dt 0.1, weights (10, 1)), as crocus's Rust one."""

    def __init__(self, dt=0.1, wx=10.0, wu=1.0):
        super().__init__(nx=3, nu=2)
        self.dt, self.wx, self.wu = dt, wx, wu

    def calc(self, data, x, u):
        c, s = np.cos(x[2]), np.sin(x[2])
        data.xnext[:] = [x[0] + c * u[0] * self.dt, x[1] + s * u[0] * self.dt, x[2] + u[1] * self.dt]
        data.cost = 0.5 * (np.sum((self.wx * x) ** 2) + np.sum((self.wu * u) ** 2))

    def calc_diff(self, data, x, u):
        c, s = np.cos(x[2]), np.sin(x[2])
        data.Fx[:] = np.eye(3)
        data.Fx[0, 2] = -s * u[0] * self.dt
        data.Fx[1, 2] = c * u[0] * self.dt
        data.Fu[:] = [[c * self.dt, 0.0], [s * self.dt, 0.0], [0.0, self.dt]]
        data.Lx[:] = self.wx**2 * x
        data.Lu[:] = self.wu**2 * u
        data.Lxx[:] = self.wx**2 * np.eye(3)
        data.Luu[:] = self.wu**2 * np.eye(2)
        data.Lxu[:] = 0.0


def python_unicycle_problem(T=20):
    m = Unicycle()
    return crocus.ShootingProblem(np.array([-1.0, -1.0, 1.0]), [m] * T, m)


def test_same_ddp_iterations_as_the_rust_unicycle():
    py_solver = crocus.DDP(python_unicycle_problem())
    rust_solver = crocus.DDP(crocus.load_problem("unicycle"))
    assert py_solver.solve() and rust_solver.solve()
    assert py_solver.iterations == rust_solver.iterations
    assert py_solver.cost == pytest.approx(rust_solver.cost, rel=1e-12)
    for a, b in zip(py_solver.xs, rust_solver.xs):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    for a, b in zip(py_solver.K, rust_solver.K):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-10)
    assert [h["cost"] for h in py_solver.history] == pytest.approx([h["cost"] for h in rust_solver.history], rel=1e-12)


def test_fddp_and_problem_solve():
    p = python_unicycle_problem()
    assert p.T == 20 and p.nx == 3 and p.nu == [2] * 20
    assert p.knot_names == ["Unicycle"] * 21
    s = p.solve()
    assert s.name == "FDDP" and s.converged


def test_finite_difference_check():
    rng = np.random.default_rng(7)
    for _ in range(3):
        err = crocus.check_derivatives(Unicycle(), rng.normal(size=3), rng.normal(size=2))
        assert max(err.values()) < 1e-6, err

    class Wrong(Unicycle):
        def calc_diff(self, data, x, u):
            super().calc_diff(data, x, u)
            data.Fx[0, 2] *= 2.0

    err = crocus.check_derivatives(Wrong(), [0.1, 0.2, 0.3], [1.0, 0.5])
    assert set(err) == {"Fx", "Fu", "Lx", "Lu", "Lxx", "Lxu", "Luu", "terminal Lx", "terminal Lxx"}
    assert err["Fx"] > 1e-3 and err["Fu"] < 1e-6

    with pytest.raises(ValueError, match="x: expected 3 numbers, got 2"):
        crocus.check_derivatives(Unicycle(), [0.1, 0.2], [1.0, 0.5])

    class Raising(Unicycle):
        def calc(self, data, x, u):
            raise ZeroDivisionError("calc failed")

    with pytest.raises(ZeroDivisionError, match="calc failed"):
        crocus.check_derivatives(Raising(), [0.1, 0.2, 0.3], [1.0, 0.5])


def test_an_exception_in_calc_is_raised_not_a_crash():
    class Broken(Unicycle):
        def calc(self, data, x, u):
            if x[0] > -0.9:
                raise ArithmeticError("broken model at x0 > -0.9")
            super().calc(data, x, u)

    m = Broken()
    p = crocus.ShootingProblem([-1.0, -1.0, 1.0], [m] * 20, m)
    s = crocus.DDP(p)
    with pytest.raises(ArithmeticError, match="broken model"):
        s.solve()
    xs = [np.zeros(3)] * 21
    us = [np.zeros(2)] * 20
    with pytest.raises(ArithmeticError, match="broken model"):
        p.calc(xs, us)
    # The problem stays usable.
    xs = [np.array([-1.0, -1.0, 1.0])] * 21
    assert np.isfinite(p.calc(xs, us))


def test_bad_outputs_are_clear_errors():
    class BadShape(Unicycle):
        def calc_diff(self, data, x, u):
            super().calc_diff(data, x, u)
            data.Fu = np.zeros((2, 3))

    m = BadShape()
    p = crocus.ShootingProblem([-1.0, -1.0, 1.0], [m] * 5, m)
    with pytest.raises(ValueError, match=r"BadShape: data.Fu: expected shape \(3, 2\), got \[2, 3\]"):
        crocus.DDP(p).solve()

    class NanCost(Unicycle):
        def calc(self, data, x, u):
            super().calc(data, x, u)
            data.xnext[1] = np.nan

    m = NanCost()
    p = crocus.ShootingProblem([-1.0, -1.0, 1.0], [m] * 5, m)
    with pytest.raises(ValueError, match=r"NanCost: data.xnext\[1\] is NaN"):
        p.calc([np.zeros(3)] * 6, [np.zeros(2)] * 5)


def test_model_definition_errors():
    with pytest.raises(ValueError, match="nx must be a positive integer"):
        crocus.ActionModel(0, 2)

    class NoInit(crocus.ActionModel):
        def __init__(self):
            pass

    with pytest.raises(ValueError, match="needs `nx`"):
        crocus.ShootingProblem([0.0], [NoInit()], NoInit())
    m = Unicycle()
    with pytest.raises(ValueError, match="x0: expected 3 numbers, got 2"):
        crocus.ShootingProblem([0.0, 0.0], [m], m)

    class Other(crocus.ActionModel):
        def __init__(self):
            super().__init__(4, 1)

    with pytest.raises(ValueError, match=r"running_models\[1\] \(Other\) has nx = 4"):
        crocus.ShootingProblem([0.0, 0.0, 0.0], [m, Other()], m)
    with pytest.raises(NotImplementedError):
        crocus.ActionModel(2, 1).calc(None, None, None)
