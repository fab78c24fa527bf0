# Solo12 trotting for 3 s on flat ground, the reference of the paper's third
# experiment (Hammoud, Khadiv, Righetti, RA-L 2021, §IV-C; Table I): seven
# 0.32 s steps on diagonal leg pairs (a half step, five full steps of
# 15 cm, a half step), 14 contact switches, 300 knots of 10 ms.
#
# Written for playback in the penalty simulator (`crocus experiment
# problems/experiments/trot_monte_carlo.yaml`), after the original code's
# choices (research note §2.1): rigid point contacts with Baumgarte damping
# 50 and no impulse model at touchdown. The costs are those of Crocoddyl's
# trotting problem (`trot.yaml`) with a small stance-foot velocity cost.
# Two choices come from trying the policy in the simulator: the four-foot
# supports between steps are short (6 knots; with 11, as in the paper's
# planner, DDP's policy lets the joints drift while the four feet stand and
# falls within a second on flat ground), and the joints' regularisation is
# light (1; at 10 or more the playback diverges).
name: solo12-trot-3s
description: Solo12 trotting 3 s on flat ground, 7 steps, 14 contact switches, no impulse knots (experiment 3's reference)

robot:
  urdf: ../robots/solo12.urdf
  srdf: ../robots/solo12.srdf
  base: free_flyer
x0: standing
dt: 0.01

contact: {type: point, force_frame: local_world_aligned, gains: [0, 50]}
com0: over_feet

costs:
  comTrack: {residual: com_position, weight: 1.0e6}
  frictionCone: {residual: friction_cone, for_each: contact, mu: 0.7, facets: 4, weight: 10}
  footTrack: {residual: frame_translation, for_each: swing, weight: 1.0e6}
  stanceVelocity: {residual: frame_velocity, for_each: contact, reference_frame: local_world_aligned, weight: 10}
  stateReg:
    residual: state
    weight: 10
    activation:
      weighted_quad:
        base_position: 0
        base_orientation: 250000
        joints: 1
        base_linear_velocity: 100
        base_angular_velocity: 100
        joint_velocities: 1
  ctrlReg: {residual: control, weight: 0.1}
  stateBounds:
    residual: state
    reference: neutral
    activation: {barrier: state_limits}
    weight: 1000

templates:
  support:
    knots: 6
    contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
    costs: [frictionCone, stanceVelocity, stateReg, ctrlReg, stateBounds]
  step:
    knots: 32
    com: follow_feet
    costs: [comTrack, frictionCone, stanceVelocity, footTrack, stateReg, ctrlReg, stateBounds]
  # Right-front and left-hind feet swing.
  step_rf_lh:
    use: step
    contacts: [FL_FOOT, HR_FOOT]
    swing: {frames: [FR_FOOT, HL_FOOT], step: [0.15, 0, 0], height: 0.1}
  # Left-front and right-hind feet swing.
  step_lf_rh:
    use: step
    contacts: [FR_FOOT, HL_FOOT]
    swing: {frames: [FL_FOOT, HR_FOOT], step: [0.15, 0, 0], height: 0.1}

phases:
  - {use: support, knots: 20}
  - {use: step_rf_lh, swing: {frames: [FR_FOOT, HL_FOOT], step: [0.075, 0, 0], height: 0.1}}
  - repeat: 2
    phases:
      - use: support
      - use: step_lf_rh
      - use: support
      - use: step_rf_lh
  - use: support
  - use: step_lf_rh
  - use: support
  - {use: step_rf_lh, swing: {frames: [FR_FOOT, HL_FOOT], step: [0.075, 0, 0], height: 0.1}}
  - {use: support, knots: 20}

terminal: {use: support}

solver: {kind: fddp, max_iter: 200, init: quasi_static}
