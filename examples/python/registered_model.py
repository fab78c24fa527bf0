"""A problem file that names an action model written in Python: register
the model with `crocus.register_model`, and `model: {type: NAME, ...}` in a
YAML phase builds it with the phase's parameters. Run from the repository
root after `pip install ./python`:

    python examples/python/registered_model.py [--plot path.png]

The book's chapter "crocus from Python" shows this file; CI runs it.
"""

import argparse

import numpy as np

import crocus

parser = argparse.ArgumentParser()
parser.add_argument("--plot", help="write the unicycle's path to this PNG (needs matplotlib)")
args = parser.parse_args()


# ANCHOR: register
@crocus.register_model("python_unicycle")
class PythonUnicycle(crocus.ActionModel):
    """Crocoddyl's unicycle: (x, y, θ) driven by speed and turn rate, quadratic cost."""

    def __init__(self, dt=0.1, state_weight=10.0, control_weight=1.0):
        super().__init__(nx=3, nu=2)
        self.dt, self.wx, self.wu = dt, state_weight, control_weight

    def calc(self, data, x, u):
        c, s = np.cos(x[2]), np.sin(x[2])
        data.xnext[:] = [x[0] + c * u[0] * self.dt, x[1] + s * u[0] * self.dt, x[2] + u[1] * self.dt]
        data.cost = 0.5 * (self.wx**2 * x @ x + self.wu**2 * u @ u)

    def calc_diff(self, data, x, u):
        c, s = np.cos(x[2]), np.sin(x[2])
        data.Fx[:] = np.eye(3)
        data.Fx[0, 2], data.Fx[1, 2] = -s * u[0] * self.dt, c * u[0] * self.dt
        data.Fu[:] = [[c * self.dt, 0.0], [s * self.dt, 0.0], [0.0, self.dt]]
        data.Lx[:] = self.wx**2 * x
        data.Lu[:] = self.wu**2 * u
        data.Lxx[:] = self.wx**2 * np.eye(3)
        data.Luu[:] = self.wu**2 * np.eye(2)
        data.Lxu[:] = 0.0


problem = crocus.load_problem("examples/python/unicycle.yaml")
print(problem.knot_names[:2], "...")       # ['PythonUnicycle', 'PythonUnicycle'] ...
solver = crocus.DDP(problem)
solver.solve()
print(f"Python unicycle: {solver.iterations} iterations, cost {solver.cost:.12f}")
# ANCHOR_END: register

# The same problem with crocus's Rust unicycle (problems/unicycle.yaml).
rust = crocus.DDP(crocus.load_problem("problems/unicycle.yaml"))
rust.solve()
print(f"Rust unicycle:   {rust.iterations} iterations, cost {rust.cost:.12f}")
assert solver.iterations == rust.iterations and abs(solver.cost - rust.cost) <= 1e-12 * rust.cost
print("largest derivative error:", max(crocus.check_derivatives(PythonUnicycle(), [0.3, -0.2, 0.5], [1.0, 0.4]).values()))

if args.plot:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs = np.array(solver.xs)
    fig, ax = plt.subplots(figsize=(4, 4))
    ax.plot(xs[:, 0], xs[:, 1], marker=".")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(args.plot, dpi=100)
    print(f"wrote {args.plot}")
