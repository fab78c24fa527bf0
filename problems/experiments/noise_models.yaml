# The paper's first experiment (Hammoud, Khadiv, Righetti, RA-L 2021,
# §IV-A): the front-left foot of Solo12 steps 8 cm forward with a 10 cm
# apex (planned touchdown 0.56 s) and meets a 3 cm block under its landing
# spot. DDP against the risk-sensitive solver with the four noise models,
# for each recursion and σ below; every policy is played back at 1 kHz in
# the penalty simulator.
#
#   crocus experiment problems/experiments/noise_models.yaml --out results/noise_models
experiment: noise_models
description: single step onto an unexpected 3 cm block, DDP and the four noise models
problem: ../solo12/single_step.yaml

# A 10 × 10 × 3 cm block centred under the planned landing spot of FL_FOOT.
block: {under: FL_FOOT, offset: [0.0, 0.0], size: [0.1, 0.1], height: 0.03}

# The paper's values (§IV): Ω, Γ_fs, and from the swing's apex until
# `after_touchdown` knots after the planned touchdown the swing leg's joints
# (SwingJoints, rad² and rad²/s²) or the foot (Unconstrained, Contact; m² and
# m²/s², mapped by eqs. 22–24).
noise:
  process: 1.0e-6
  full_state: 5.0e-3
  after_touchdown: 4
  swing_joints: {position: 5.0e-2, velocity: 1.0e-2}
  foot: {position: 5.0e-4, velocity: 1.0e-4}

# The exact recursion breaks down for this noise from σ ≈ 5 (the paper's
# σ = 10 assumed the original code's much smaller effective covariances);
# the original recursion at the committed script's σ = −7.5.
controllers:
  - {recursion: exact, sigma: 1.0}
  - {recursion: ral2021, sigma: -7.5}

impact_time: 0.43   # where |Kp| and |Kd| are compared (the paper's heat maps)
simulator: {dt: 1.0e-4, stiffness: 1.0e5, damping: 3.0e2, friction: 0.7, control_dt: 1.0e-3}

# Every controller runs around DDP's nominal trajectory and feed-forward, so
# that only the gains differ (`shared`, the paper's setting); `own`: each
# around its own solution.
nominal: shared
