# The paper's second experiment (Hammoud, Khadiv, Righetti, RA-L 2021,
# §IV-B): Solo12 jumps with a 0.5 s flight and a 3 cm plate appears under
# its feet in mid-flight, so that the feet touch down before the plan
# expects. DDP against Risk-Contact (the contact noise on every airborne
# foot) for each recursion and σ below; every policy is played back at 1 kHz
# in the penalty simulator, with the plate and on flat ground.
#
#   crocus experiment problems/experiments/jump.yaml --out results/jump
experiment: jump
description: jump with a 0.5 s flight onto a 3 cm plate that appears mid-flight, DDP and Risk-Contact
problem: ../solo12/jump_flight.yaml

# The foot whose force and height are reported (the paper's Figs. 8–9).
watch: FL_FOOT

# A 1.5 × 1.5 m plate, 3 cm high, centred under the planned landing
# footprint; it appears at the start of the knot at `at` seconds (default:
# the middle of the flight).
plate: {size: [1.5, 1.5], height: 0.03}

# The original code's effective covariances for this experiment (research
# note §2.6: Ω̄ = 1e-9, Γ̄_fs = 1e-5, Γ_c = 5e-7 / 1e-7 before the A† map of
# eqs. 22–24) on each airborne foot, from lift-off (`from: lift_off`, as the
# original code did; `apex`: the landing half of the flight only) until
# `after_touchdown` knots after the planned touchdown. With the paper's
# values (Ω = 1e-6, Γ_fs = 5e-3, Γ_c = 5e-4 / 1e-4) the exact recursion
# breaks down from σ ≈ 1e-2 and the original one at σ = ±1 and 10.
noise:
  process: 1.0e-9
  full_state: 1.0e-5
  from: lift_off
  after_touchdown: 0
  foot: {position: 5.0e-7, velocity: 1.0e-7}

# The exact recursion at σ = 1 (it breaks down at the script's σ = 10) and
# the original code's at σ = 1 (σ = 10 and σ = −1 break down).
controllers:
  - {recursion: exact, sigma: 1.0}
  - {recursion: ral2021, sigma: 1.0}

# Both controllers run around DDP's nominal trajectory and feed-forward
# (`shared`); `own`: each around its own.
nominal: shared

simulator: {dt: 1.0e-4, stiffness: 1.0e5, damping: 3.0e2, friction: 0.7, control_dt: 1.0e-3}
