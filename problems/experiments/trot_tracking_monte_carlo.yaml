# Table I of the paper (Hammoud, Khadiv, Righetti, RA-L 2021, §IV-C) in the
# setting its code ran: the whole-body problem tracks a kino-dynamic
# reference with weight 1e5 (problems/solo12/trot_tracking.yaml, planned
# from problems/plans/solo12_trot.yaml), instead of the FDDP trot with
# swing-foot and CoM costs of trot_monte_carlo.yaml. Everything else is the
# same study: the same seeds, batches, noise, controllers and success
# criterion; the blocks are drawn as the original code drew them
# (`draw: original`: 1 to 13 footholds with repetition, never the first;
# `draw: distinct`, the default, is trot_monte_carlo.yaml's draw).
#
#   crocus experiment problems/experiments/trot_tracking_monte_carlo.yaml --out results/trot_tracking
experiment: trot_monte_carlo
description: 3 s tracking trot (kino-dynamic reference, weight 1e5) over unexpected blocks at the planned footholds, DDP against Risk-Contact
problem: ../solo12/trot_tracking.yaml

seed: 2021
samples: 500
batches:
  - {max_height: 0.045}
  - {max_height: 0.034}
blocks: {count: [1, 13], size: 0.1, min_height: 0.005, draw: original}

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

# The original code's criterion (research note §3.4).
success: {base_velocity_error: 0.3}
simulator: {dt: 1.0e-4, stiffness: 1.0e5, damping: 3.0e2, friction: 0.7, control_dt: 1.0e-3}
