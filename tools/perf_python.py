#!/usr/bin/env python3
"""The cost of calling crocus from Python, measured in one interleaved run
(this machine's speed drifts by tens of percent between minutes: only
ratios of interleaved runs mean anything).

1. Solo12's trot (problems/solo12/trot.yaml, FDDP from the file's guess,
   serial): `crocus.FDDP(problem).solve(...)` from Python against
   `crocus solve FILE --serial` (the solve time the binary prints, which
   excludes loading the file), round by round.
2. The unicycle written in Python: a `crocus.ActionModel` subclass solved by
   crocus's DDP against the same model as a `crocoddyl.ActionModelAbstract`
   subclass solved by Crocoddyl's DDP, time per iteration.

Usage (a virtualenv with crocus, crocoddyl==3.2.1, pin==4.0.0; see tools/README.md):
    .venv/bin/python tools/perf_python.py target/release/crocus [--rounds R] [--repeats N]
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import time

import numpy as np

import crocus

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TROT = os.path.join(ROOT, "problems/solo12/trot.yaml")


def unicycle_calc(self, data, x, u):
    """The unicycle's dynamics and cost, the same code for both libraries."""
    c, s = np.cos(x[2]), np.sin(x[2])
    data.xnext = np.array([x[0] + c * u[0] * self.dt, x[1] + s * u[0] * self.dt, x[2] + u[1] * self.dt])
    data.cost = 0.5 * (np.sum((self.wx * x) ** 2) + np.sum((self.wu * u) ** 2))


def unicycle_calc_diff(self, data, x, u):
    """The unicycle's derivatives, the same code for both libraries."""
    c, s = np.cos(x[2]), np.sin(x[2])
    Fx = np.eye(3)
    Fx[0, 2] = -s * u[0] * self.dt
    Fx[1, 2] = c * u[0] * self.dt
    data.Fx = Fx
    data.Fu = np.array([[c * self.dt, 0.0], [s * self.dt, 0.0], [0.0, self.dt]])
    data.Lx = self.wx**2 * x
    data.Lu = self.wu**2 * u
    data.Lxx = self.wx**2 * np.eye(3)
    data.Luu = self.wu**2 * np.eye(2)
    data.Lxu = np.zeros((3, 2))


class CrocusUnicycle(crocus.ActionModel):
    def __init__(self, dt=0.1, wx=10.0, wu=1.0):
        super().__init__(nx=3, nu=2)
        self.dt, self.wx, self.wu = dt, wx, wu

    calc = unicycle_calc
    calc_diff = unicycle_calc_diff


def crocoddyl_unicycle():
    import crocoddyl

    class Unicycle(crocoddyl.ActionModelAbstract):
        def __init__(self, dt=0.1, wx=10.0, wu=1.0):
            crocoddyl.ActionModelAbstract.__init__(self, crocoddyl.StateVector(3), 2, 5)
            self.dt, self.wx, self.wu = dt, wx, wu

        def calc(self, data, x, u=None):
            unicycle_calc(self, data, x, np.zeros(2) if u is None else u)

        def calcDiff(self, data, x, u=None):
            unicycle_calc_diff(self, data, x, np.zeros(2) if u is None else u)

    return crocoddyl, Unicycle


def time_trot_python(problem, guess):
    s = crocus.FDDP(problem)
    t = time.perf_counter()
    s.solve(*guess, max_iter=100)
    return (time.perf_counter() - t) * 1e3, s.iterations


def time_trot_cli(binary):
    out = subprocess.run([binary, "solve", TROT, "--serial", "--quiet"], check=True, capture_output=True, text=True).stdout
    m = re.search(r"in (\d+) iterations \(([\d.]+) ms\)", out)
    return float(m.group(2)), int(m.group(1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--knots", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=3, help="runs of each side per round (the fastest counts)")
    a = ap.parse_args()

    problem = crocus.load_problem(TROT)
    problem.parallel = False
    guess = problem.initial_guess()
    crocoddyl, CUnicycle = crocoddyl_unicycle()
    x0 = np.array([-1.0, -1.0, 1.0])
    T = a.knots

    def unicycle_crocus():
        m = CrocusUnicycle()
        s = crocus.DDP(crocus.ShootingProblem(x0, [m] * T, m))
        t = time.perf_counter()
        s.solve()
        return (time.perf_counter() - t) * 1e3 / s.iterations, s.iterations

    def unicycle_crocoddyl():
        c = CUnicycle()
        d = crocoddyl.SolverDDP(crocoddyl.ShootingProblem(x0, [c] * T, c))
        t = time.perf_counter()
        d.solve()
        return (time.perf_counter() - t) * 1e3 / (d.iter + 1), d.iter + 1

    runs = {
        "trot python": lambda: time_trot_python(problem, guess),
        "trot rust": lambda: time_trot_cli(a.binary),
        "unicycle crocus": unicycle_crocus,
        "unicycle crocoddyl": unicycle_crocoddyl,
    }
    rows = {k: [] for k in runs}
    its = {}
    for r in range(a.rounds):
        # Each side `repeats` times, alternating, and the fastest of each in
        # the round: the round's pair ran within a second or two.
        best = {k: float("inf") for k in runs}
        for _ in range(a.repeats):
            for k, run in runs.items():
                ms, its[k] = run()
                best[k] = min(best[k], ms)
        for k in runs:
            rows[k].append(best[k])
        print(f"round {r + 1}/{a.rounds}", file=sys.stderr)

    med = {k: statistics.median(v) for k, v in rows.items()}
    print(f"| what | iterations | median (ms) |")
    print("|---|---|---|")
    for k in rows:
        unit = " per iteration" if k.startswith("unicycle") else ""
        print(f"| {k} | {its[k]} | {med[k]:.3f}{unit} |")

    def paired(a, b):
        # The ratio of each round's pair (the two ran within seconds), so
        # that the machine's drift between rounds cancels: its median and range.
        r = [x / y for x, y in zip(rows[a], rows[b])]
        best = min(rows[a]) / min(rows[b])
        return f"{statistics.median(r):.3f} (rounds {min(r):.3f}-{max(r):.3f}; best of each {best:.3f})"

    print(f"\ntrot: Python / Rust = {paired('trot python', 'trot rust')}")
    print(f"unicycle (T = {T}) per iteration: crocus / Crocoddyl = {paired('unicycle crocus', 'unicycle crocoddyl')}")

if __name__ == "__main__":
    main()
