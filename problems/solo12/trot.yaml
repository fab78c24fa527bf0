# Solo12 trotting: two gait cycles of 25-knot steps on diagonal leg pairs.
# This is Crocoddyl's reference `trot` (SimpleQuadrupedalGaitProblem
# .createTrottingProblem, 0.15 m steps, 0.1 m apex, 10 ms knots), written
# in crocus's problem language; tests/language/dsl_solo12.rs checks it knot by knot.
name: solo12-trot
description: Solo12 trotting, 2 cycles of 25-knot steps (Crocoddyl's reference `trot`, 125 knots)

robot:
  urdf: ../robots/solo12.urdf
  srdf: ../robots/solo12.srdf
  base: free_flyer
x0: standing
dt: 0.01

contact: {type: point, force_frame: local_world_aligned, gains: [0, 50]}
com0: over_feet            # CoM anchor: above the feet's centre, at the CoM height of x0

costs:
  comTrack: {residual: com_position, weight: 1.0e6}
  frictionCone: {residual: friction_cone, for_each: contact, mu: 0.7, facets: 4, weight: 10}
  footTrack: {residual: frame_translation, for_each: swing, weight: 1.0e6}
  stateReg:
    residual: state        # reference: x0
    weight: 10
    activation:
      weighted_quad:       # Crocoddyl's gait squares its weights: 500² = 250000, 0.01² = 1e-4
        base_position: 0
        base_orientation: 250000
        joints: 1.0e-4
        base_linear_velocity: 100
        base_angular_velocity: 100
        joint_velocities: 1
  ctrlReg: {residual: control, weight: 0.1}
  stateBounds:
    residual: state
    reference: neutral
    activation: {barrier: state_limits}
    weight: 1000
  impactFootTrack: {name: footTrack, residual: frame_translation, for_each: contact, weight: 1.0e7}
  impactStateReg:
    name: stateReg
    residual: state
    weight: 10
    activation:
      weighted_quad: {base_position: 1, base_orientation: 1, joints: 100,
                      base_linear_velocity: 100, base_angular_velocity: 100, joint_velocities: 100}

# An impulse knot wherever feet touch down.
impact:
  costs: [impactFootTrack, impactStateReg]

templates:
  support:
    knots: 5
    contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
    costs: [frictionCone, stateReg, ctrlReg, stateBounds]
  step:
    knots: 25
    com: follow_feet
    costs: [comTrack, frictionCone, footTrack, stateReg, ctrlReg, stateBounds]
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
  # First cycle: a half step to start.
  - use: support
  - {use: step_rf_lh, swing: {frames: [FR_FOOT, HL_FOOT], step: [0.075, 0, 0], height: 0.1}}
  - use: support
  - use: step_lf_rh
  # Second cycle.
  - use: support
  - use: step_rf_lh
  - use: support
  - use: step_lf_rh

terminal: {use: support}

solver: {kind: fddp, max_iter: 100, init: quasi_static}   # or ddp, box_fddp (torque limits from the URDF)
