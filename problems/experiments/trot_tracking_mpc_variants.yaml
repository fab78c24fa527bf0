# Two variants of the receding horizon of trot_tracking_mpc.yaml on the same
# study (the same seed, batches, blocks, noise, fixed controllers and
# success criterion): MPC with up to ten FDDP iterations per tick (each
# tick then meets FDDP's stopping test, in 3 to 5 iterations on most
# ticks) and MPC whose solve acts one knot late (`delay: true`: over each
# knot the previous solve's policy plays on, as when the solve takes the
# whole knot). Both ask what made one iteration per tick lose (book:
# *Model-predictive control*, "Why MPC loses").
#
#   crocus experiment problems/experiments/trot_tracking_mpc_variants.yaml --out results/trot_tracking_mpc_variants
#
# A ten-iteration run is ~1000 solver iterations (~8 s), so the study
# takes the first 100 samples of each batch of the 500 (the samples are
# the same: each has its own random stream), ~25 min on two cores. Split
# into 5 shards of 20 samples per batch, then merge:
#   crocus experiment problems/experiments/trot_tracking_mpc_variants.yaml --shard 0/5 --out results/trot_tracking_mpc_variants
#   …
#   crocus experiment merge results/trot_tracking_mpc_variants/shard-*-of-5.json --out results/trot_tracking_mpc_variants
# CI reruns shard 0 of 5 and compares it to the committed one, byte for
# byte.
experiment: trot_monte_carlo
description: 3 s tracking trot over unexpected blocks at the planned footholds, the fixed policies of Table I against MPC with converged ticks and with a one-knot delay
problem: ../solo12/trot_tracking.yaml

seed: 2021
samples: 100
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
  - {horizon: 100, max_iter: 10}
  - {horizon: 100, max_iter: 1, delay: true}

# The original code's criterion (research note §3.4).
success: {base_velocity_error: 0.3}
simulator: {dt: 1.0e-4, stiffness: 1.0e5, damping: 3.0e2, friction: 0.7, control_dt: 1.0e-3}
