"""An action model written in Python, solved by crocus's Rust solvers: in a
shooting problem built in Python, and named in a problem file
(examples/python/unicycle.yaml) after `crocus.register_model`. Run from the
repository root after `pip install ./python`:

    python examples/python/python_model.py [--plot path.png]

The book's chapter "crocus from Python" shows this file; CI runs it.
"""

import argparse

import numpy as np

import crocus

parser = argparse.ArgumentParser()
parser.add_argument("--plot", help="write the unicycle's path to this PNG (needs matplotlib)")
args = parser.parse_args()


# ANCHOR: model
class Unicycle(crocus.ActionModel):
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
# ANCHOR_END: model


# ANCHOR: problem
m = Unicycle()
solver = crocus.DDP(crocus.ShootingProblem([-1.0, -1.0, 1.0], [m] * 20, m))
solver.solve()
print(f"Python unicycle: {solver.iterations} iterations, cost {solver.cost:.12f}")
print("largest derivative error:", max(crocus.check_derivatives(m, [0.3, -0.2, 0.5], [1.0, 0.4]).values()))
# ANCHOR_END: problem

# ANCHOR: register
crocus.register_model("python_unicycle", Unicycle)   # or @crocus.register_model("python_unicycle") above the class
problem = crocus.load_problem("examples/python/unicycle.yaml")
print(problem.knot_names[:2], "...")                 # ['Unicycle', 'Unicycle'] ...
from_file = crocus.DDP(problem)
from_file.solve()
print(f"from the file:   {from_file.iterations} iterations, cost {from_file.cost:.12f}")
# ANCHOR_END: register

# The same problem with crocus's Rust unicycle (problems/unicycle.yaml).
rust = crocus.DDP(crocus.load_problem("problems/unicycle.yaml"))
rust.solve()
print(f"Rust unicycle:   {rust.iterations} iterations, cost {rust.cost:.12f}")
for s in [solver, from_file]:
    assert s.iterations == rust.iterations and abs(s.cost - rust.cost) <= 1e-12 * rust.cost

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
