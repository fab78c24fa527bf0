#!/usr/bin/env python3
"""Generate tests/fixtures/unicycle_crocoddyl.json from the PyPI `crocoddyl` package.

The problem is the one of Crocoddyl's unicycle example (the notebook
"unicycle_towards_origin"): ActionModelUnicycle with its default cost weights
(10, 1) and dt = 0.1, T = 20 knots, x0 = (-1, -1, 1), the same model as terminal
node, and `solver.solve()` with no warm start (Crocoddyl then starts from
xs = zero states, us = zero controls, i.e. an infeasible guess).

For DDP and FDDP the script records the final cost, the iteration count and a
per-iteration history (cost, stop, preg, step length, dV, dVexp, ||ffeas||)
taken by a callback, so that crocus can be compared iteration by iteration.

Usage (see tools/README.md):
    python3 -m venv .venv && .venv/bin/pip install crocoddyl==3.2.1 pin==4.0.0
    .venv/bin/python tools/gen_unicycle_fixture.py > tests/fixtures/unicycle_crocoddyl.json
"""
import json
import sys

import numpy as np

import crocoddyl


class Recorder(crocoddyl.CallbackAbstract):
    def __init__(self):
        crocoddyl.CallbackAbstract.__init__(self)
        self.rows = []

    def __call__(self, solver):
        self.rows.append(
            {
                "iter": int(solver.iter),
                "cost": float(solver.cost),
                "stop": float(solver.stop),
                "grad": float(abs(solver.d[0])),
                "preg": float(solver.preg),
                "step": float(solver.stepLength),
                "dV": float(solver.dV),
                "dVexp": float(solver.dVexp),
                "ffeas": float(solver.ffeas),
            }
        )


def run(solver_cls, T=20, x0=(-1.0, -1.0, 1.0)):
    model = crocoddyl.ActionModelUnicycle()
    problem = crocoddyl.ShootingProblem(np.array(x0), [model] * T, model)
    solver = solver_cls(problem)
    rec = Recorder()
    solver.setCallbacks([rec])
    converged = solver.solve()
    return {
        "converged": bool(converged),
        "iterations": int(solver.iter),
        "final_cost": float(solver.cost),
        "history": rec.rows,
        "xs": [list(map(float, x)) for x in solver.xs],
        "us": [list(map(float, u)) for u in solver.us],
    }, model


def main():
    ddp, model = run(crocoddyl.SolverDDP)
    fddp, _ = run(crocoddyl.SolverFDDP)
    out = {
        "generator": "tools/gen_unicycle_fixture.py",
        "crocoddyl_version": crocoddyl.__version__,
        "problem": {
            "T": 20,
            "x0": [-1.0, -1.0, 1.0],
            "dt": float(model.dt),
            "cost_weights": list(map(float, model.costWeights)),
            "init": "solve() with no warm start: xs = 0, us = 0",
        },
        "ddp": ddp,
        "fddp": fddp,
    }
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
