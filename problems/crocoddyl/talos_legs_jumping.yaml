# Talos legs jumping: Crocoddyl 3.2.1's examples/bipedal_gaits_fwddyn.py,
# gait "jumping" (crocoddyl.utils.biped.SimpleBipedGaitProblem.createJumpingProblem:
# 0.1 m high, 0.3 m to the left, 9 ground and 6 flying knots of 30 ms; FDDP
# with th_stop 1e-7) on example-robot-data's `talos_legs` (see
# talos_legs_walking.yaml), from half_sitting.
name: talos-legs-jumping
description: Talos legs jumping 0.3 m sideways, 0.1 m high, with 6D foot contacts (Crocoddyl's bipedal_gaits example, 26 knots)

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

phases:
  - name: take-off
    knots: 9
    contacts: [right_sole_link, left_sole_link]
    costs: [wrenchCone, stateReg, ctrlReg]
  - name: rising           # the CoM rises to half the length, full height
    knots: 6
    com: {ramp: [0, 0.15, 0.1]}
    costs: [comTrack, stateReg, ctrlReg]
  - name: falling          # the feet travel 0.3 m and land at z = 0; the CoM follows them
    knots: 6
    swing: {frames: [right_sole_link, left_sole_link], step: [0, 0.3, 0], land_z: 0}
    com: follow_feet
    costs: [stateReg, ctrlReg]
  - {name: landing, impulse: [right_sole_link, left_sole_link], costs: [impulseFootTrack, impulseStateReg]}
  - name: landed
    knots: 3
    contacts: [right_sole_link, left_sole_link]
    com: anchor
    costs: [comTrack, wrenchCone, stateReg, ctrlReg]

terminal:
  contacts: [right_sole_link, left_sole_link]
  com: anchor
  costs: [comTrack, wrenchCone, stateReg, ctrlReg]

solver: {kind: fddp, threshold: 1.0e-7}
