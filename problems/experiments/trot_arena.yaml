# The controller arena on the paper's third experiment (Hammoud, Khadiv,
# Righetti, RA-L 2021, §IV-C, Table I): a 3 s trot planned on flat ground, played back at 1 kHz in the
# penalty simulator over terrains with unexpected blocks at planned
# footholds. Each sample places 1 to 13 blocks of 10 × 10 cm at distinct
# footholds, heights uniform in [min_height, max_height]; DDP's policy and
# the risk-sensitive one meet the same blocks. Two batches of 500 samples.
#
#   crocus experiment problems/experiments/trot_arena.yaml --out results/trot_arena
#
# Split across processes or machines (an array job), then merge:
#   crocus experiment problems/experiments/trot_arena.yaml --shard 0/4 --out results/trot_arena
#   …
#   crocus experiment merge results/trot/shard-*-of-4.json --out results/trot_arena
experiment: trot_monte_carlo
description: 3 s trot over unexpected blocks, the controller arena (DDP, the paper's policy, ral2021, Whittle's optimal output feedback, process-noise LEQG, DDP's gains scaled)
problem: ../solo12/trot_3s.yaml

seed: 2021
samples: 500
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

# The arena: every controller derived from a stated objective, at the σ its
# breakdown allows (`sigma: {of_breakdown: F}`: F·σ*, σ* the smallest σ > 0
# at which its first iteration from DDP's solution breaks down, found by the
# command; a negative F mirrors it, since with positive semi-definite costs
# a risk-seeking σ has no breakdown), beside DDP's gains scaled down (what
# softening alone does), and the original code's recursion at the σ of
# trot_monte_carlo.yaml (−1; −3 and +10 break down here). All play around
# DDP's nominal.
controllers:
  - {recursion: exact, sigma: {of_breakdown: 0.5}}
  - {recursion: exact, sigma: {of_breakdown: -0.5}}
  - {recursion: ral2021, sigma: -1.0}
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
