# ANYmal walking: Crocoddyl 3.2.1's examples/quadrupedal_gaits_fwddyn.py, gait "walking"
# (crocoddyl.utils.quadruped.SimpleQuadrupedalGaitProblem.createWalkingProblem:
# step length 0.25 m, height 0.15 m, 25-knot steps, 2 support knots, 10 ms).
#
# It starts from the standing posture with a fresh builder (the example runs the
# five gaits in a row, each from the last state of the previous one, with one
# builder: tests/solvers/crocoddyl_examples.rs checks that chain too).
name: anymal-walking
description: ANYmal walking, one foot at a time, 0.25 m steps (Crocoddyl's quadrupedal_gaits example, 109 knots)

robot:
  urdf: ../robots/anymal.urdf
  srdf: ../robots/anymal.srdf
  base: free_flyer
x0: standing
dt: 0.01

contact: {type: point, force_frame: local_world_aligned, gains: [0, 50]}
com0: over_feet

costs:
  comTrack: {residual: com_position, weight: 1.0e6}
  frictionCone: {residual: friction_cone, for_each: contact, mu: 0.7, facets: 4, weight: 10}
  footTrack: {residual: frame_translation, for_each: swing, weight: 1.0e6}
  stateReg:
    residual: state
    reference: standing
    weight: 10
    activation:
      weighted_quad: {base_position: 0, base_orientation: 250000, joints: 1.0e-4,
                      base_linear_velocity: 100, base_angular_velocity: 100, joint_velocities: 1}
  ctrlReg: {residual: control, weight: 0.1}
  stateBounds: {residual: state, reference: neutral, activation: {barrier: state_limits}, weight: 1000}
  impactFootTrack: {name: footTrack, residual: frame_translation, for_each: contact, weight: 1.0e7}
  impactStateReg:
    name: stateReg
    residual: state
    reference: standing
    weight: 10
    activation:
      weighted_quad: {base_position: 1, base_orientation: 1, joints: 100,
                      base_linear_velocity: 100, base_angular_velocity: 100, joint_velocities: 100}

impact:
  costs: [impactFootTrack, impactStateReg]

templates:
  support:
    knots: 2
    contacts: [LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT]
    costs: [frictionCone, stateReg, ctrlReg, stateBounds]
  step:
    knots: 25
    com: follow_feet
    costs: [comTrack, frictionCone, footTrack, stateReg, ctrlReg, stateBounds]

phases:
  - use: support
  - use: step
    contacts: [LF_FOOT, RF_FOOT, LH_FOOT]
    swing: {frames: [RH_FOOT], step: [0.125, 0, 0], height: 0.15}
  - use: step
    contacts: [LF_FOOT, LH_FOOT, RH_FOOT]
    swing: {frames: [RF_FOOT], step: [0.125, 0, 0], height: 0.15}
  - use: support
  - use: step
    contacts: [LF_FOOT, RF_FOOT, RH_FOOT]
    swing: {frames: [LH_FOOT], step: [0.25, 0, 0], height: 0.15}
  - use: step
    contacts: [RF_FOOT, LH_FOOT, RH_FOOT]
    swing: {frames: [LF_FOOT], step: [0.25, 0, 0], height: 0.15}

terminal: {use: support}
