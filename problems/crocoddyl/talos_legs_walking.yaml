# Talos legs walking: Crocoddyl 3.2.1's examples/bipedal_gaits_fwddyn.py,
# gait "walking" (crocoddyl.utils.biped.SimpleBipedGaitProblem.createWalkingProblem:
# step length 0.6 m, height 0.1 m, 15-knot steps, 4 support knots, 30 ms;
# FDDP with th_stop 1e-7) on example-robot-data's `talos_legs`: Talos without
# the subtree of torso_1_joint, with the rotors' armature. (The loader of
# example-robot-data counts the two 10 g sole links twice; this file, and the
# fixture its test compares with, count them once.)
#
# It starts from half_sitting with a fresh builder, so the first step is a
# half step (the example walks, jumps and walks again from one builder, each
# gait from the last state of the previous one: tests/solvers/crocoddyl_examples.rs
# checks that chain too). The last knot is the left foot's touch-down.
name: talos-legs-walking
description: Talos legs walking two 0.6 m steps with 6D foot contacts (Crocoddyl's bipedal_gaits example, 40 knots)

robot:
  urdf: ../robots/talos_reduced.urdf
  srdf: ../robots/talos.srdf
  base: free_flyer
  remove_subtrees: [torso_1_joint]
  armature: srdf
x0: half_sitting
dt: 0.03

contact: {type: frame, force_frame: local_world_aligned, gains: [0, 30]}
com0: over_feet

costs:
  comTrack: {residual: com_position, weight: 1.0e6}
  wrenchCone: {residual: wrench_cone, for_each: contact, mu: 0.7, box: [0.1, 0.05], inner: true, weight: 10}
  footTrack: {residual: frame_placement, for_each: swing, rotation: [0, 0, 0, 1], weight: 1.0e6}
  stateReg:
    residual: state
    reference: half_sitting
    weight: 10
    activation:
      weighted_quad: {base_position: 0, base_orientation: 250000, joints: 1.0e-4,
                      base_linear_velocity: 100, base_angular_velocity: 100, joint_velocities: 100}
  ctrlReg: {residual: control, weight: 0.1}
  impulseFootTrack: {name: footTrack, residual: frame_placement, for_each: contact, rotation: [0, 0, 0, 1], weight: 1.0e8}
  impulseStateReg:
    name: stateReg
    residual: state
    reference: half_sitting
    weight: 10
    activation:
      weighted_quad: {base_position: 1, base_orientation: 1, joints: 0.01,
                      base_linear_velocity: 100, base_angular_velocity: 100, joint_velocities: 100}

templates:
  support:
    knots: 4
    contacts: [right_sole_link, left_sole_link]
    costs: [wrenchCone, stateReg, ctrlReg]
  step:
    knots: 15
    com: follow_feet
    costs: [comTrack, wrenchCone, footTrack, stateReg, ctrlReg]

phases:
  - use: support
  - use: step
    contacts: [left_sole_link]
    swing: {frames: [right_sole_link], step: [0.3, 0, 0], height: 0.1}
  - {impulse: [right_sole_link], costs: [impulseFootTrack, impulseStateReg]}
  - use: support
  - use: step
    contacts: [right_sole_link]
    swing: {frames: [left_sole_link], step: [0.6, 0, 0], height: 0.1}

terminal: {impulse: [left_sole_link], costs: [impulseFootTrack, impulseStateReg]}

solver: {kind: fddp, threshold: 1.0e-7}
