"""The risk-sensitive solver from Python: with a problem file's noise, with a
noise given as a dict, and one of the paper's experiments run as
`crocus experiment` runs it. Run from the repository root after
`pip install ./python`:

    python examples/python/risk_sensitive.py [--plot gains.png]

The book's chapter "crocus from Python" shows this file; CI runs it.
"""

import argparse

import numpy as np

import crocus

parser = argparse.ArgumentParser()
parser.add_argument("--plot", help="write the swing's |Kp| for DDP and the risk-sensitive solver to this PNG")
args = parser.parse_args()

# ANCHOR: risk
problem = crocus.load_problem("problems/solo12/swing_risk.yaml")
solver = crocus.RiskSensitive(problem)      # the file's noise, σ, recursion; FDDP warm start
solver.solve()
print(solver.risk)                          # {'sigma': 0.001, 'recursion': 'exact', 'objective': ..., 'kept_gains': None}
try:
    crocus.RiskSensitive(problem, sigma=1e3).solve()
except crocus.RiskBreakdown as e:           # the expectation of exp(σL) does not exist
    print(f"σ = {e.sigma:g}: breakdown at knot {e.knot} ({e.condition})")
# ANCHOR_END: risk

# ANCHOR: noise
# The same section as a dict (numbers, lists or numpy arrays), here with the
# landing foot's position twice as uncertain as in the file.
noise = {
    "process": 1.0e-6,
    "measurement": {
        "form": "predictor",
        "full_state": 5.0e-3,
        "contact": {"model": "contact", "position": 1.0e-3, "velocity": 1.0e-4, "after_touchdown": 4},
    },
}
uncertain = crocus.RiskSensitive(problem, noise=noise, sigma=5e-4)
uncertain.solve()
print(f"σ = 5e-4, Γ_c,p = 1e-3: objective {uncertain.risk['objective']:.6f}")

# A problem without a file: process noise on Crocoddyl's unicycle, σ given.
unicycle = crocus.RiskSensitive(crocus.load_problem("unicycle"), noise={"process": np.array([1e-4, 1e-4, 1e-5])}, sigma=0.5)
unicycle.solve()
print(f"unicycle: {unicycle.iterations} iterations, expected cost {unicycle.cost:.6f}, "
      f"risk-sensitive objective {unicycle.risk['objective']:.6f}")
# ANCHOR_END: noise

# ANCHOR: experiment
r = crocus.run_experiment("problems/experiments/noise_models.yaml")
print(r["table"])              # as `crocus experiment` prints it
print(sorted(r["summary"]))    # summary.json, parsed
# ANCHOR_END: experiment

if args.plot:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ddp = crocus.FDDP(problem)
    ddp.solve()
    nv = problem.ndx // 2
    fig, ax = plt.subplots(figsize=(7, 3))
    for name, s in [("FDDP", ddp), ("risk-sensitive", solver), ("risk-sensitive, Γ_c,p = 1e-3", uncertain)]:
        ax.plot([np.linalg.norm(K[:, :nv]) for K in s.K], label=name)
    ax.set_xlabel("knot")
    ax.set_ylabel("|Kp|")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.plot, dpi=100)
    print(f"wrote {args.plot}")
