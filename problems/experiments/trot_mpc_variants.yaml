# Two variants of the receding horizon of trot_mpc.yaml on the same study
# (the same seed, batches, blocks, noise, fixed controllers and success
# criterion): MPC with up to ten FDDP iterations per tick (each tick then
# meets FDDP's stopping test on most ticks; on flat ground it plays the
# trot to its end, which one iteration per tick does not) and MPC whose
# solve acts one knot late (`delay: true`). As
# trot_tracking_mpc_variants.yaml for the tracking trot (book:
# *Model-predictive control*).
#
#   crocus experiment problems/experiments/trot_mpc_variants.yaml --out results/trot_mpc_variants
#
# The first 100 samples of each batch of the 500 (the samples are the same:
# each has its own random stream). Split into 5 shards of 20 samples per
# batch, then merge:
#   crocus experiment problems/experiments/trot_mpc_variants.yaml --shard 0/5 --out results/trot_mpc_variants
#   …
#   crocus experiment merge results/trot_mpc_variants/shard-*-of-5.json --out results/trot_mpc_variants
experiment: trot_monte_carlo
description: 3 s trot over unexpected blocks at the planned footholds, the fixed policies of Table I against MPC with converged ticks and with a one-knot delay
problem: ../solo12/trot_3s.yaml

seed: 2021
samples: 100
batches:
  - {max_height: 0.045}
  - {max_height: 0.034}
blocks: {count: [1, 13], size: 0.1, min_height: 0.005}

# The noise is the original code's effective covariances for this
# experiment (Ω̄ = 1e-9, Γ̄_fs = 1e-5, Γ_c = 5e-3 m² / 1e-5 m²/s²; research
# note §2.6), on both swinging feet from the apex of each swing until
# touchdown, projected onto the null space of the stance feet (Risk-Contact,
# eqs. 23–24). With the paper's stated values (Ω = 1e-6, Γ_fs = 5e-3,
# Γ_c = 5e-4 / 1e-4) both recursions break down on this problem, whose
# value Hessians are large (cost weights up to 1e6), for every σ that moves
# the gains.
noise:
  process: 1.0e-9
  full_state: 1.0e-5
  after_touchdown: 0
  foot: {position: 5.0e-3, velocity: 1.0e-5}

# The exact recursion (σ = 1; it breaks down from σ ≈ 5) and the original
# code's (σ = −1; −3 and the script's +10 break down). Every controller runs
# around DDP's nominal trajectory and feed-forward (`nominal: shared`, the
# default; `own`: each around its own).
controllers:
  - {recursion: exact, sigma: 1.0}
  - {recursion: ral2021, sigma: -1.0}

# The receding horizons (the keys of `experiment: mpc`; no time budget, so
# that the results do not depend on the machine). Their solve times are in
# timing.md.
mpc:
  - {horizon: 100, max_iter: 10}
  - {horizon: 100, max_iter: 1, delay: true}

# The original code's criterion (research note §3.4).
success: {base_velocity_error: 0.3}
simulator: {dt: 1.0e-4, stiffness: 1.0e5, damping: 3.0e2, friction: 0.7, control_dt: 1.0e-3}
