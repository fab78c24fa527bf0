# The controller arena on Table I of the paper (Hammoud, Khadiv, Righetti,
# RA-L 2021, §IV-C), in the setting its code ran: the whole-body problem tracks a kino-dynamic
# reference with weight 1e5 (problems/solo12/trot_tracking.yaml, planned
# from problems/plans/solo12_trot.yaml), instead of the FDDP trot with
# swing-foot and CoM costs of trot_monte_carlo.yaml. Everything else is the
# same study: the same seeds, batches, noise, controllers and success
# criterion; the blocks are drawn as the original code drew them
# (`draw: original`: 1 to 13 footholds with repetition, never the first;
# `draw: distinct`, the default, is trot_monte_carlo.yaml's draw).
#
#   crocus experiment problems/experiments/trot_tracking_arena.yaml --out results/trot_tracking_arena
experiment: trot_monte_carlo
description: 3 s tracking trot over unexpected blocks, the controller arena (DDP, the paper's policy, ral2021, Whittle's optimal output feedback, process-noise LEQG, DDP's gains scaled)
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
# The arena: every controller derived from a stated objective, at the σ its
# breakdown allows (`sigma: {of_breakdown: F}`: F·σ*, σ* the smallest σ > 0
# at which its first iteration from DDP's solution breaks down, found by the
# command; a negative F mirrors it, since with positive semi-definite costs
# a risk-seeking σ has no breakdown), beside DDP's gains scaled down (what
# softening alone does). All play around DDP's nominal except the paper's
# Risk-Contact as its code ran it (`nominal: own`).
controllers:
  - {recursion: exact, sigma: {of_breakdown: 0.5}}
  - {recursion: exact, sigma: {of_breakdown: -0.5}}
  - {recursion: ral2021, sigma: 10.0, form: filtered, on_breakdown: keep_last_gains, nominal: own}
  - {recursion: whittle, sigma: {of_breakdown: 0.5}}
  - {recursion: whittle, sigma: {of_breakdown: -0.5}}
  - {recursion: whittle, sigma: {of_breakdown: -5.0}}
  - {recursion: exact, measurement: none, sigma: {of_breakdown: 0.5}}
  - {recursion: exact, measurement: none, sigma: {of_breakdown: -0.5}}
  - {scaled_ddp: 0.25}
  - {scaled_ddp: 0.5}
  - {scaled_ddp: 0.75}

# Every policy's exact J(σ) and E[L] on the local linear-Gaussian model, at
# half the exact recursion's breakdown σ*.
evaluate: {of_breakdown: 0.5}

# The original code's criterion (research note §3.4).
success: {base_velocity_error: 0.3}
simulator: {dt: 1.0e-4, stiffness: 1.0e5, damping: 3.0e2, friction: 0.7, control_dt: 1.0e-3}
