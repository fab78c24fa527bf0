"""crocus from Python: solve Solo12's trot, read its impedance schedule,
check the dynamics against the solver's states, and play a policy in the
simulator. Run from the repository
root after `pip install ./python`:

    python examples/python/quickstart.py [--plot gains.png]

The book's chapter "crocus from Python" shows this file; CI runs it.
"""

import argparse

import numpy as np

import crocus

parser = argparse.ArgumentParser()
parser.add_argument("--plot", help="write |Kp| and |Kd| over time to this PNG (needs matplotlib)")
args = parser.parse_args()

# ANCHOR: solve
problem = crocus.load_problem("problems/solo12/trot.yaml")
print(problem)                       # T, nx, ndx, nu

solver = crocus.FDDP(problem)
xs, us = problem.initial_guess()     # the file's guess: x0 everywhere, quasi-static controls
solver.solve(xs, us, max_iter=100)
print(f"{solver.name}: cost {solver.cost:.6f} after {solver.iterations} iterations, stop {solver.stop:.2e}")
# ANCHOR_END: solve

# ANCHOR: gains
# The impedance schedule: K_t is nu x ndx; with ndx = 2 nv, its first nv
# columns act on the configuration error (stiffness), the last nv on the
# velocity error (damping).
nv = problem.ndx // 2
Kp = np.array([np.linalg.norm(K[:, :nv]) for K in solver.K])
Kd = np.array([np.linalg.norm(K[:, nv:]) for K in solver.K])
print(f"|Kp| from {Kp.min():.1f} to {Kp.max():.1f}, |Kd| from {Kd.min():.2f} to {Kd.max():.2f}")
# ANCHOR_END: gains

# ANCHOR: dynamics
# The rigid-body model of the same robot, Pinocchio's functions on numpy vectors.
model = crocus.Model.from_urdf("problems/robots/solo12.urdf", free_flyer=True)
q, v = solver.xs[40][: model.nq], solver.xs[40][model.nq :]
M = model.crba(q)
b = model.nle(q, v)
foot = model.frame_placement(q, "FL_FOOT")[:3, 3]
J = model.frame_jacobian(q, "FL_FOOT", "local_world_aligned")
print(f"knot 40: mass matrix {M.shape}, |b| = {np.linalg.norm(b):.3f}, FL_FOOT at z = {foot[2]:.4f}, "
      f"foot velocity {np.linalg.norm(J[:3] @ v):.4f} m/s")
# ANCHOR_END: dynamics

# ANCHOR: simulate
# The paper's tracking setting (3 s of trot), its FDDP policy played at 1 kHz
# in the penalty-contact simulator, with an unexpected 2 cm block where the
# front-left foot lands at 0.9 s.
tracking = crocus.load_problem("problems/solo12/trot_tracking.yaml")
policy = crocus.FDDP(tracking)
policy.solve()
log = crocus.simulate(policy, blocks=[[0.40, 0.17, 0.1, 0.1, 0.02]])   # (x, y, sx, sy, h) in m
fz = log["forces"][:, :, 2]                                             # steps x feet, world z (N)
print(f"simulated {log['t'][-1]:.2f} s of {tracking.T} knots (diverged: {log['diverged_at']}); "
      f"base at x = {log['q'][-1, 0]:.3f} m, planned {policy.xs[-1][0]:.3f}; "
      f"peak vertical force {fz.max():.1f} N on {log['contacts'][fz.max(axis=0).argmax()]}")
# ANCHOR_END: simulate

if args.plot:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 4))
    ax[0].plot(Kp)
    ax[0].set_ylabel("|Kp|")
    ax[1].plot(Kd)
    ax[1].set_ylabel("|Kd|")
    ax[1].set_xlabel("knot")
    fig.tight_layout()
    fig.savefig(args.plot, dpi=100)
    print(f"wrote {args.plot}")
