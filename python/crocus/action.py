"""Action models written in Python (Crocoddyl's ``ActionModelAbstract``).

Subclass :class:`ActionModel`, call ``super().__init__(nx, nu)``, and write
``calc(data, x, u)`` (``data.xnext``, ``data.cost``) and
``calc_diff(data, x, u)`` (``data.Fx``, ``Fu``, ``Lx``, ``Lu``, ``Lxx``,
``Lxu``, ``Luu``) with numpy. ``crocus.ShootingProblem(x0, [model] * T,
terminal)`` makes a problem that the Rust solvers solve.

The state is Euclidean (``ndx = nx``). The terminal knot calls
``calc_terminal(data, x)`` and ``calc_diff_terminal(data, x)``; by default
they are the running model's at zero control (Crocoddyl's convention for
``calc(data, x)``).
"""

import numpy as np


class ActionData:
    """The outputs of one knot: preallocated float64 arrays that ``calc`` and
    ``calc_diff`` fill in place (assigning a new array of the same shape is
    fine too)."""

    def __init__(self, model):
        nx, nu = model.nx, model.nu
        self.xnext = np.zeros(nx)
        self.cost = 0.0
        self.Fx = np.zeros((nx, nx))
        self.Fu = np.zeros((nx, nu))
        self.Lx = np.zeros(nx)
        self.Lu = np.zeros(nu)
        self.Lxx = np.zeros((nx, nx))
        self.Lxu = np.zeros((nx, nu))
        self.Luu = np.zeros((nu, nu))


class ActionModel:
    """The base of action models written in Python: ``x_next = f(x, u)``,
    cost ``l(x, u)``, with ``nx`` states and ``nu`` controls."""

    def __init__(self, nx, nu):
        if int(nx) != nx or nx < 1 or int(nu) != nu or nu < 0:
            raise ValueError(f"ActionModel(nx={nx}, nu={nu}): nx must be a positive integer, nu a non-negative one")
        self.nx = int(nx)
        self.nu = int(nu)

    def create_data(self):
        """The data of one knot (override to add your own fields)."""
        return ActionData(self)

    def calc(self, data, x, u):
        """Writes ``data.xnext`` and ``data.cost`` at ``(x, u)``."""
        raise NotImplementedError(f"{type(self).__name__}.calc(data, x, u)")

    def calc_diff(self, data, x, u):
        """Writes the derivatives ``data.Fx``, ``Fu``, ``Lx``, ``Lu``,
        ``Lxx``, ``Lxu``, ``Luu`` at ``(x, u)`` (after ``calc`` at the same point)."""
        raise NotImplementedError(f"{type(self).__name__}.calc_diff(data, x, u)")

    def calc_terminal(self, data, x):
        """The terminal cost at ``x``: by default the running cost at zero control."""
        self.calc(data, x, np.zeros(self.nu))

    def calc_diff_terminal(self, data, x):
        """The terminal derivatives ``data.Lx``, ``data.Lxx``: by default the running ones at zero control."""
        self.calc_diff(data, x, np.zeros(self.nu))
