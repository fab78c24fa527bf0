# Talos arm reaching: Crocoddyl's examples/arm_manipulation.py as it was
# until Crocoddyl 1.x, on the Talos left arm (3.x moved the example to
# Kinova: kinova_arm_manipulation.yaml). The gripper frame
# `gripper_left_joint` reaches the placement (identity rotation,
# [0, 0, 0.4] m) from the example's posture, with free forward dynamics and
# the armature of talos.srdf's rotors (0.1 on the first six joints: the
# example set it by hand), 250 knots of 1 ms, and DDP from the cold start
# (the neutral state everywhere, zero torques). Like Crocoddyl 3.2.1, DDP
# stops at its 100 iterations before the threshold: the cost is still
# creeping down by 1e-7 per iteration there.
name: talos-arm-manipulation
description: Talos left arm reaching a placement, with rotor armature (Crocoddyl's arm_manipulation example before 2.0, 251 knots)

robot:
  urdf: ../robots/talos_left_arm.urdf
  srdf: ../robots/talos.srdf
  armature: srdf
x0: [0.173046, 1.0, -0.52366, 0, 0, 0.1, -0.005, 0, 0, 0, 0, 0, 0, 0]
dt: 0.001

costs:
  gripperPose:
    residual: frame_placement
    frame: gripper_left_joint
    reference: {translation: [0, 0, 0.4], rotation: [0, 0, 0, 1]}
  xReg: {residual: state, reference: neutral, weight: 1.0e-7}
  uReg: {residual: control, weight: 1.0e-7}

phases:
  - name: reach
    knots: 250
    costs: [{use: gripperPose, weight: 1.0e-3}, xReg, uReg]

terminal:
  costs: [gripperPose]

solver: {kind: ddp, max_iter: 100, init: cold}
