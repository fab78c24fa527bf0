# Table I in the tracking setting (trot_tracking_monte_carlo.yaml: the same
# seed, batches, blocks, noise, fixed controllers and success criterion)
# with model-predictive control beside the fixed policies: a receding
# horizon of 100 knots (1 s) over the same plan, re-solved from the
# simulator's state at every 10 ms knot with one FDDP iteration,
# warm-started from the previous tick's solution shifted, its Riccati gains
# applied at 1 kHz in between (book: *Model-predictive control*). It meets
# the same blocks as the fixed policies, sample by sample.
#
#   crocus experiment problems/experiments/trot_tracking_mpc.yaml --out results/trot_tracking_mpc
#
# One MPC run is ~300 solves (~2.5 s): 2 × 500 of them take ~25 min on two
# cores. Split across processes or machines, then merge:
#   crocus experiment problems/experiments/trot_tracking_mpc.yaml --shard 0/5 --out results/trot_tracking_mpc
#   …
#   crocus experiment merge results/trot_tracking_mpc/shard-*-of-5.json --out results/trot_tracking_mpc
# CI reruns shard 0 of 5 (100 samples per batch) and compares it to the
# committed one, byte for byte.
experiment: trot_monte_carlo
description: 3 s tracking trot over unexpected blocks at the planned footholds, the fixed policies of Table I against MPC
problem: ../solo12/trot_tracking.yaml

seed: 2021
samples: 500
batches:
  - {max_height: 0.045}
  - {max_height: 0.034}
blocks: {count: [1, 13], size: 0.1, min_height: 0.005, draw: original}

# The noise is the original code's effective covariances for this
# experiment (Ω̄ = 1e-9, Γ̄_fs = 1e-5, Γ_c = 5e-3 m² / 1e-5 m²/s²; research
# note §2.6), on both swinging feet for the whole swing, as the trot script
# applied it (`from: lift_off`; the paper says from the apex, `from: apex`),
# projected onto the null space of the stance feet (Risk-Contact,
# eqs. 23–24). With the paper's stated values (Ω = 1e-6, Γ_fs = 5e-3,
# Γ_c = 5e-4 / 1e-4) both recursions break down on this problem, whose
# value Hessians are large (cost weights up to 1e6), for every σ that moves
# the gains.
noise:
  process: 1.0e-9
  full_state: 1.0e-5
  from: lift_off
  after_touchdown: 0
  foot: {position: 5.0e-3, velocity: 1.0e-5}

# The controllers of trot_monte_carlo.yaml (the exact recursion at σ = 1,
# the original code's at σ = −1), the exact recursion at the paper's
# σ = 10 (in this setting neither recursion breaks down at σ = 10), and the
# paper's Risk-Contact as its code ran it: the `ral2021` recursion at the
# script's σ = 10, measuring the next state (`form: filtered`, F = A_t,
# cab8a29), keeping its last gains if its regularisation reached the cap
# (`on_breakdown: keep_last_gains`; here it does not), and played around
# its own nominal trajectory and feed-forward (`nominal: own`). The others
# play around DDP's (`nominal: shared`, the default), so that only the
# gains differ.
controllers:
  - {recursion: exact, sigma: 1.0}
  - {recursion: ral2021, sigma: -1.0}
  - {recursion: exact, sigma: 10.0}
  - {recursion: ral2021, sigma: 10.0, form: filtered, on_breakdown: keep_last_gains, nominal: own}

# The receding horizons (the keys of `experiment: mpc`; no time budget, so
# that the results do not depend on the machine). Their solve times are in
# timing.md.
mpc:
  - {horizon: 100, max_iter: 1}

# The original code's criterion (research note §3.4).
success: {base_velocity_error: 0.3}
simulator: {dt: 1.0e-4, stiffness: 1.0e5, damping: 3.0e2, friction: 0.7, control_dt: 1.0e-3}
