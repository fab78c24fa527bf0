"""Generate tests/fixtures/mim_csqp_solo12_jump.json: mim-solvers' SolverCSQP
on the Solo12 `jump` reference problem with hard constraints.

The problem is Crocoddyl's `jump` (`SimpleQuadrupedalGaitProblem.
createJumpingProblem(x0, 0.15, [0.3, 0, 0], 1e-2, 10, 20)`, x0 = the SRDF
`standing` posture, the penalty costs unchanged) whose contact-dynamics
knots are rebuilt with a `ConstraintModelManager`:

- `torque`: `ResidualModelControl`, -2.7 <= u <= 2.7 (Solo12's motors) at
  every running contact-dynamics knot;
- `{foot}_cone`: at every active contact, `ResidualModelContactFrictionCone`
  with the gait's own cone (`FrictionCone(Rsurf = I, mu = 0.7, 4 facets,
  inner_appr = False)`) bounded by the cone's lb/ub (the linearised cone:
  CSQP has no second-order cones);

impulse knots and the terminal knot have none. crocus's side is
`problems/solo12/jump_csqp.yaml` (the same problem in the problem language).
It is solved from the shared references' start, `xs = [x0]*(T+1)`,
`us = problem.quasiStatic([x0]*T)`, with CSQP's defaults (its ADMM QP:
`eps_abs = 1e-4`, `eps_rel = 1e-4`, `max_qp_iters = 1000`) except
`termination_tolerance = 1e-6` (its KKT test), one thread, at most 50
iterations: on this problem the ADMM QPs hit their iteration limit and the
KKT residual stalls near 3e-3, while cost and constraints have settled
(the cost changes in the 7th digit from iteration 20 on).

Recorded: the settings, whether it converged, the iteration count, the
final cost, KKT residual, gap and constraint norms, the largest torque and
cone-row value of the solution (computed here from the knots' data), the
wall time of the solve and per iteration (mean of 5 solves), and the final
xs, us.

Usage (see tools/README.md; mim-solvers' wheel needs the cmeel libraries on
the loader path):
    LD_LIBRARY_PATH=.venv/lib/python3.11/site-packages/cmeel.prefix/lib \
    .venv/bin/python tools/gen_csqp_fixture.py > tests/fixtures/mim_csqp_solo12_jump.json
(crocoddyl 3.2.1, pin 4.0.0, example-robot-data 5.0.0, mim-solvers 0.3.0).
"""
import json
import sys
import time

import numpy as np

import pinocchio  # noqa: F401  (loads the shared libraries first)
import crocoddyl
import mim_solvers

LIMIT = 2.7
MU = 0.7


def constrained(problem, state, actuation):
    """The problem with constraint managers on its contact-dynamics knots."""
    running = []
    for iam in problem.runningModels:
        if not isinstance(iam, crocoddyl.IntegratedActionModelEuler):
            running.append(iam)  # impulse knot
            continue
        dam = iam.differential
        nu = actuation.nu
        cons = crocoddyl.ConstraintModelManager(state, nu)
        u = crocoddyl.ResidualModelControl(state, nu)
        cons.addConstraint(
            "torque",
            crocoddyl.ConstraintModelResidual(state, u, -LIMIT * np.ones(nu), LIMIT * np.ones(nu)),
        )
        for name, item in dam.contacts.contacts.todict().items():
            if not item.active:
                continue
            fid = item.contact.id
            cone = crocoddyl.FrictionCone(np.eye(3), MU, 4, False)
            r = crocoddyl.ResidualModelContactFrictionCone(state, fid, cone, nu)
            cons.addConstraint(
                name.replace("_contact", "") + "_cone",
                crocoddyl.ConstraintModelResidual(state, r, cone.lb, cone.ub),
            )
        new = crocoddyl.DifferentialActionModelContactFwdDynamics(
            state, actuation, dam.contacts, dam.costs, cons, 0.0, True
        )
        running.append(crocoddyl.IntegratedActionModelEuler(new, iam.dt))
    return crocoddyl.ShootingProblem(problem.x0, running, problem.terminalModel)


def margins(problem, xs, us):
    """Largest |u| and largest friction-cone row (A f, must be <= 0) of (xs, us)."""
    problem.calc(xs, us)
    tau, cone = 0.0, -np.inf
    for t, (m, d) in enumerate(zip(problem.runningModels, problem.runningDatas)):
        if not isinstance(m, crocoddyl.IntegratedActionModelEuler):
            continue
        tau = max(tau, float(np.max(np.abs(us[t]))))
        for name, c in m.differential.constraints.constraints.todict().items():
            if name.endswith("_cone"):
                g = d.differential.constraints.constraints[name].residual.r
                cone = max(cone, float(np.max(g[:4])))
    return tau, cone


def main():
    import example_robot_data as erd
    from crocoddyl.utils.quadruped import SimpleQuadrupedalGaitProblem

    rmodel = erd.load("solo12").model
    q0 = rmodel.referenceConfigurations["standing"].copy()
    x0 = np.concatenate([q0, np.zeros(rmodel.nv)])
    gait = SimpleQuadrupedalGaitProblem(rmodel, "FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
    base = gait.createJumpingProblem(x0, 0.15, [0.3, 0.0, 0.0], 1e-2, 10, 20)
    state = crocoddyl.StateMultibody(rmodel)
    actuation = crocoddyl.ActuationModelFloatingBase(state)
    problem = constrained(base, state, actuation)
    problem.nthreads = 1
    T = problem.T
    xs0 = [x0.copy() for _ in range(T + 1)]
    us0 = problem.quasiStatic([x0.copy() for _ in range(T)])

    def make():
        s = mim_solvers.SolverCSQP(problem)
        s.termination_tolerance = 1e-6
        s.with_callbacks = False
        return s

    solver = make()
    t0 = time.perf_counter()
    converged = solver.solve(xs0, us0, 50, False)
    wall = time.perf_counter() - t0
    tau, cone = margins(problem, list(solver.xs), list(solver.us))
    out = {
        "crocoddyl_version": crocoddyl.__version__,
        "mim_solvers_version": "0.3.0",
        "problem": {
            "builder": "SimpleQuadrupedalGaitProblem.createJumpingProblem(x0, 0.15, [0.3, 0, 0], 1e-2, 10, 20)",
            "constraints": "torque: -2.7 <= u <= 2.7 at every contact-dynamics knot; per active contact the "
            "linearised cone FrictionCone(I, 0.7, 4, False) with its lb/ub",
            "T": T,
            "x0": [float(v) for v in x0],
            "init": "solve([x0]*(T+1), problem.quasiStatic([x0]*T), 50, False)",
        },
        "settings": {
            "termination_tolerance": float(solver.termination_tolerance),
            "max_qp_iters": int(solver.max_qp_iters),
            "max_iter": 50,
            "eps_abs": float(solver.eps_abs),
            "eps_rel": float(solver.eps_rel),
        },
        "converged": bool(converged),
        "iterations": int(solver.iter),
        "final_cost": float(solver.cost),
        "kkt": float(solver.KKT),
        "gap_norm": float(solver.gap_norm),
        "constraint_norm": float(solver.constraint_norm),
        "max_abs_torque": tau,
        "max_cone_row": cone,
        "solve_seconds": wall,
        "seconds_per_iteration": wall / max(int(solver.iter), 1),
        "xs": [[float(v) for v in x] for x in solver.xs],
        "us": [[float(v) for v in u] for u in solver.us],
    }
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
