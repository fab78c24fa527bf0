#!/usr/bin/env python3
"""Time Crocoddyl's DDP pieces on an LQR of Solo12's size (ndx = 36, nu = 12,
T = 100), for a side-by-side ratio with `cargo bench --bench ddp_lqr`.

Usage: .venv/bin/python tools/bench_crocoddyl_lqr.py
Prints the median time of backwardPass, forwardPass(1), calc+calcDiff and one
solve iteration, each over 200 repetitions, on one thread.
"""
import statistics
import time

import numpy as np

import crocoddyl

NX, NU, T = 36, 12, 100


def median_time(f, reps=200):
    f()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main():
    np.random.seed(42)
    # Same construction as crocus's Lqr::random: A near the identity, a random
    # positive-definite cost Hessian [Q N; N' R].
    A = np.eye(NX) + 0.1 * np.random.uniform(-1, 1, (NX, NX))
    B = np.random.uniform(-1, 1, (NX, NU))
    f = 0.1 * np.random.uniform(-1, 1, NX)
    G = np.random.uniform(-1, 1, (NX + NU, NX + NU))
    H = G.T @ G / (NX + NU) + 0.1 * np.eye(NX + NU)
    Q, R, N = H[:NX, :NX], H[NX:, NX:], H[:NX, NX:]
    q = np.random.uniform(-1, 1, NX)
    r = np.random.uniform(-1, 1, NU)
    model = crocoddyl.ActionModelLQR(A, B, Q, R, N, f, q, r)
    problem = crocoddyl.ShootingProblem(np.full(NX, 0.1), [model] * T, model)
    problem.nthreads = 1
    us = [np.zeros(NU)] * T
    xs = problem.rollout(us)
    solver = crocoddyl.SolverDDP(problem)
    solver.setCandidate(xs, us, True)
    solver.calcDiff()

    def iteration():
        solver.solve(xs, us, 1, True)

    rows = [
        ("backward_pass", median_time(solver.backwardPass)),
        ("forward_pass", median_time(lambda: solver.forwardPass(1.0))),
        ("calc+calc_diff", median_time(lambda: (problem.calc(xs, us), problem.calcDiff(xs, us)))),
        ("ddp_iteration", median_time(iteration)),
    ]
    print(f"crocoddyl {crocoddyl.__version__}, LQR ndx={NX} nu={NU} T={T}, 1 thread")
    for name, t in rows:
        print(f"{name:16s} {t * 1e3:8.3f} ms  ({t * 1e6 / T:7.2f} us/knot)")


if __name__ == "__main__":
    main()
