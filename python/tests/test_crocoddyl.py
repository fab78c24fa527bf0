"""crocus and Crocoddyl 3.2.1 on the same Solo12 problem, from one script:
Crocoddyl's own `createTrottingProblem` (its quadruped example utility)
against crocus's problems/solo12/trot_stock.yaml, both by FDDP from the
quasi-static guess. Needs `pip install crocoddyl==3.2.1 pin==4.0.0
example-robot-data==5.0.0`; CI installs them and sets
CROCUS_REQUIRE_CROCODDYL=1, which turns a missing Crocoddyl into a failure."""

import os

import numpy as np
import pytest

import crocus

if os.environ.get("CROCUS_REQUIRE_CROCODDYL"):
    import crocoddyl  # noqa: F401
crocoddyl = pytest.importorskip("crocoddyl")


def crocoddyl_trot():
    import example_robot_data as erd
    from crocoddyl.utils.quadruped import SimpleQuadrupedalGaitProblem

    rmodel = erd.load("solo12").model
    x0 = np.concatenate([rmodel.referenceConfigurations["standing"].copy(), np.zeros(rmodel.nv)])
    gait = SimpleQuadrupedalGaitProblem(rmodel, "FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
    problem = gait.createTrottingProblem(x0, 0.15, 0.1, 1e-2, 25, 5)
    problem.nthreads = 1
    return problem, x0


def test_the_same_solo12_trot_as_crocoddyl(root):
    cp, x0 = crocoddyl_trot()
    solver = crocoddyl.SolverFDDP(cp)
    xs = [x0] * (cp.T + 1)
    us = cp.quasiStatic([x0] * cp.T)
    solver.solve(xs, us, 100, False)

    p = crocus.load_problem(root / "problems/solo12/trot_stock.yaml")
    assert p.T == cp.T
    np.testing.assert_allclose(p.x0, x0, atol=1e-12)
    # The same initial guess, in Crocoddyl's arrays (lists of numpy vectors).
    gx, gu = p.initial_guess()
    for a, b in zip(gu, us):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)
    s = crocus.FDDP(p)
    s.solve(xs, us, max_iter=100)  # warm-started from Crocoddyl's lists
    assert s.iterations == solver.iter + 1
    assert s.cost == pytest.approx(solver.cost, rel=1e-6)
    # The solution goes back into Crocoddyl as its own arrays.
    assert cp.calc(s.xs, s.us) == pytest.approx(s.cost, rel=1e-6)
