"""Model-predictive control from Python: the pendulum swung up and held
(examples/python/pendulum_mpc.yaml, 200 knots of 20 ms), played at 1 kHz
with crocus's forward dynamics, first with the fixed policy
`u = u_t - K_t (x - x_t)` of one FDDP solve, then with a receding horizon
(`crocus.MPC`: a window of 100 knots re-solved from the measured state at
every knot, one FDDP iteration per tick, warm-started from the last
solution shifted), on the plan's plant and on one with viscous friction in
the hinge, which the plan does not know about. On the plan's plant both
hold the rod up; with the friction the fixed policy still does and MPC
does not. Run from the repository root after `pip install ./python`:

    python examples/python/mpc.py [--plot mpc.png]

The book's chapter "crocus from Python" shows this file; CI runs it.
"""

import argparse

import numpy as np

import crocus

parser = argparse.ArgumentParser()
parser.add_argument("--plot", help="write the hinge angle over time to this PNG (needs matplotlib)")
args = parser.parse_args()

# ANCHOR: mpc
problem = crocus.load_problem("examples/python/pendulum_mpc.yaml")
plan = crocus.FDDP(problem)
plan.solve()
model = crocus.Model.from_urdf("problems/robots/pendulum.urdf")


def play(policy, friction, knot_dt=0.02, substeps=20):
    """Semi-implicit Euler at 1 kHz; `policy(t, x)` gives the knot's (x̄, ū, K)."""
    h = knot_dt / substeps
    q, v = np.array(problem.x0[:1]), np.array(problem.x0[1:])
    angles = []
    for t in range(problem.T):
        x_bar, u_bar, K = policy(t, np.concatenate([q, v]))
        for _ in range(substeps):
            u = u_bar - K @ (np.concatenate([q, v]) - x_bar)
            v = v + h * model.aba(q, v, u - friction * v)  # the friction: not in the plan
            q = q + h * v
            angles.append(q[0])
    return np.array(angles)


def fixed(t, x):
    return plan.xs[t], plan.us[t], plan.K[t]


def receding_horizon():
    mpc = crocus.MPC(problem, plan.xs, plan.us, horizon=100, max_iter=1)
    ticks = []

    def policy(t, x):
        ticks.append(mpc.step(t, x))  # re-solve the window of knots t … t+99 from x
        return mpc.xs[0], mpc.us[0], mpc.K[0]

    return policy, ticks


hold = slice(-2000, None)  # the holding phase, the last 2 s
results = {}
for friction in [0.0, 0.05]:  # N m s
    policy, ticks = receding_horizon()
    for name, pol in [("fixed policy", fixed), ("MPC", policy)]:
        q = play(pol, friction)
        results[friction, name] = q
        print(f"friction {friction:.2f} N m s, {name}: largest angle error while holding "
              f"{np.abs(q[hold] - np.pi).max():.4f} rad")
    ms = np.median([t["seconds"] for t in ticks]) * 1e3
    print(f"  MPC: {len(ticks)} ticks, median {ms:.2f} ms per tick")
# ANCHOR_END: mpc

error = {k: np.abs(q[hold] - np.pi).max() for k, q in results.items()}
assert error[0.0, "fixed policy"] < 0.05 and error[0.0, "MPC"] < 0.05, "both should hold the rod up on the plan's plant"
assert error[0.05, "fixed policy"] < 0.05, "the fixed policy should hold the rod up despite the friction"

if args.plot:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3))
    for (friction, name), q in results.items():
        ax.plot(np.arange(1, len(q) + 1) * 1e-3, q, label=f"{name}, friction {friction} N m s")
    ax.axhline(np.pi, color="gray", lw=0.5)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (rad)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.plot, dpi=100)
    print(f"wrote {args.plot}")
