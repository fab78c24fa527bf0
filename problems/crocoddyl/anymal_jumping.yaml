# ANYmal jumping: Crocoddyl 3.2.1's examples/quadrupedal_gaits_fwddyn.py, gait "jumping"
# (crocoddyl.utils.quadruped.SimpleQuadrupedalGaitProblem.createJumpingProblem:
# 0.15 m high, 0.3 m to the left, 10 ground and 20 flying knots, 10 ms).
#
# It starts from the standing posture with a fresh builder (the example runs the
# five gaits in a row, each from the last state of the previous one, with one
# builder: tests/solvers/crocoddyl_examples.rs checks that chain too).
name: anymal-jumping
description: ANYmal sideways jump of 0.3 m, 0.15 m high (Crocoddyl's quadrupedal_gaits example, 61 knots)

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
  landed:
    contacts: [LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT]
    com: anchor
    costs: [comTrack, frictionCone, stateReg, ctrlReg, stateBounds]

phases:
  - name: ground
    knots: 10
    contacts: [LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT]
    costs: [frictionCone, stateReg, ctrlReg, stateBounds]
  - name: rising           # the CoM rises to half the length, full height
    knots: 20
    com: {ramp: [0, 0.15, 0.15]}
    costs: [comTrack, stateReg, ctrlReg, stateBounds]
  - name: falling          # the feet travel 0.3 m and land at z = 0; the CoM follows them
    knots: 20
    swing: {frames: [LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT], step: [0, 0.3, 0], land_z: 0}
    com: follow_feet
    costs: [stateReg, ctrlReg, stateBounds]
  - {name: landed, use: landed, knots: 9}

terminal: {use: landed}
