"""crocus: multi-contact optimal control of robots, from Python.

The Rust crate crocus (DDP, FDDP, Box-FDDP, the risk-sensitive solver, the
constrained SQP, rigid-body dynamics with analytical derivatives, YAML
problem files) with Crocoddyl's and Pinocchio's names::

    import crocus
    problem = crocus.load_problem("problems/solo12/trot.yaml")
    solver = crocus.FDDP(problem)
    solver.solve()                      # the problem's initial guess
    print(solver.cost, solver.iter)
    K = solver.K                        # the feedback gains, nu x ndx per knot

Arrays go in as anything numpy reads as float64 (checked for shape and
finiteness) and come out as new float64 arrays. Solves release the GIL.
"""

from ._crocus import (  # noqa: F401
    __version__,
    # problems
    Problem,
    ShootingProblem,
    load_problem,
    bundled_problems,
    check_derivatives,
    register_model,
    registered_models,
    # solvers
    Solver,
    DDP,
    FDDP,
    BoxFDDP,
    SQP,
    RiskSensitive,
    MPC,
    simulate,
    run_experiment,
    # multibody
    Model,
    # errors
    CrocusError,
    ProblemFileError,
    UrdfError,
    SolverError,
    InvalidSolverOptions,
    WarmStartError,
    NonFiniteInitialCost,
    QuuNotPositiveDefinite,
    NonFiniteValueFunction,
    NonFiniteRollout,
    RiskBreakdown,
    SingularInnovation,
    QpInfeasible,
    QpFailed,
    LineSearchFailed,
    ActiveSetNotPositive,
    RegularizationExhausted,
)
from .action import ActionData, ActionModel  # noqa: F401

__all__ = [
    "Problem",
    "ShootingProblem",
    "ActionModel",
    "ActionData",
    "check_derivatives",
    "register_model",
    "registered_models",
    "load_problem",
    "bundled_problems",
    "Solver",
    "DDP",
    "FDDP",
    "BoxFDDP",
    "SQP",
    "RiskSensitive",
    "MPC",
    "simulate",
    "run_experiment",
    "Model",
    "CrocusError",
    "ProblemFileError",
    "UrdfError",
    "SolverError",
    "InvalidSolverOptions",
    "WarmStartError",
    "NonFiniteInitialCost",
    "QuuNotPositiveDefinite",
    "NonFiniteValueFunction",
    "NonFiniteRollout",
    "RiskBreakdown",
    "SingularInnovation",
    "QpInfeasible",
    "QpFailed",
    "LineSearchFailed",
    "ActiveSetNotPositive",
    "RegularizationExhausted",
]
