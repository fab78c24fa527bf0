# Kinova reaching: Crocoddyl 3.2.1's examples/arm_manipulation_fwddyn.py.
# The end effector `j2s6s200_end_effector` reaches the placement (identity
# rotation, [0.6, 0.2, 0.5] m) from the `arm_up` posture, with free forward
# dynamics (every joint actuated), 100 knots of 10 ms, and FDDP from
# Crocoddyl's cold start (`solver.solve()`: the neutral state everywhere,
# zero torques).
name: kinova-arm-manipulation
description: Kinova arm reaching a placement from arm_up (Crocoddyl's arm_manipulation example, 101 knots)

robot:
  urdf: ../robots/kinova.urdf
  srdf: ../robots/kinova.srdf
x0: arm_up
dt: 0.01

costs:
  gripperPose:
    residual: frame_placement
    frame: j2s6s200_end_effector
    reference: {translation: [0.6, 0.2, 0.5], rotation: [0, 0, 0, 1]}
  xReg: {residual: state, weight: 0.1}
  uReg: {residual: control, weight: 0.1}

phases:
  - name: reach
    knots: 100
    costs: [gripperPose, xReg, uReg]

terminal:
  costs:
    - {use: gripperPose, weight: 1000}

solver: {kind: fddp, max_iter: 100, init: cold}
