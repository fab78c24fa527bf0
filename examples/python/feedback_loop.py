"""crocus's gains driving a loop written in Python: the pendulum swing-up of
problems/pendulum.yaml solved by FDDP, then played at 1 kHz on a plant that
the plan did not know about (viscous friction in the hinge), integrated in
Python with crocus's forward dynamics. The open-loop torques fail to bring
the rod up; the solver's feedback `u = u_t - K_t (x - x_t)` does. Run from
the repository root after `pip install ./python`:

    python examples/python/feedback_loop.py [--plot loop.png]

The book's chapter "crocus from Python" shows this file; CI runs it.
"""

import argparse

import numpy as np

import crocus

parser = argparse.ArgumentParser()
parser.add_argument("--plot", help="write the hinge angle over time to this PNG (needs matplotlib)")
args = parser.parse_args()

# ANCHOR: loop
problem = crocus.load_problem("problems/pendulum.yaml")   # 100 knots of 20 ms, |torque| <= 1 N m
solver = crocus.FDDP(problem)
solver.solve()
model = crocus.Model.from_urdf("problems/robots/pendulum.urdf")

def play(feedback, friction, knot_dt=0.02, substeps=20):
    """Semi-implicit Euler at knot_dt / substeps; returns the angle at every step."""
    h = knot_dt / substeps
    q, v = np.array(problem.x0[:1]), np.array(problem.x0[1:])
    angles = []
    for t in range(problem.T):
        for _ in range(substeps):
            u = solver.us[t].copy()
            if feedback:
                u -= solver.K[t] @ (np.concatenate([q, v]) - solver.xs[t])
            v = v + h * model.aba(q, v, u - friction * v)  # the hinge's friction: not in the plan
            q = q + h * v
            angles.append(q[0])
    return np.array(angles)

for friction in [0.0, 0.05]:
    for feedback in [False, True]:
        q = play(feedback, friction)
        print(f"friction {friction:.2f} N m s, {'feedback' if feedback else 'open loop'}: "
              f"final angle {q[-1]:.3f} rad (upright: {np.pi:.3f})")
# ANCHOR_END: loop

open_loop, closed_loop = play(False, 0.05), play(True, 0.05)
assert abs(closed_loop[-1] - np.pi) < 0.1 < abs(open_loop[-1] - np.pi), "the feedback should bring the rod up"

if args.plot:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.arange(1, len(open_loop) + 1) * 1e-3
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(t, open_loop, label="open loop")
    ax.plot(t, closed_loop, label="u_t - K_t (x - x_t)")
    ax.axhline(np.pi, color="gray", lw=0.5)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (rad)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.plot, dpi=100)
    print(f"wrote {args.plot}")
