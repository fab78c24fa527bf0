# The pendulum of problems/pendulum.yaml swung up in 2 s and then held
# upright for 2 s (examples/python/mpc.py): the upright cost runs over the
# holding phase, so that a receding window of 1 s always sees the goal.
name: pendulum-swing-up-and-hold
description: "pendulum swing-up (2 s) and hold (2 s): a 1 kg, 0.5 m rod, 200 knots of 20 ms, torque within ±1 N m"

robot:
  urdf: ../../problems/robots/pendulum.urdf
x0: [0, 0]
dt: 0.02

costs:
  upright: {residual: state, reference: [3.141592653589793, 0]}
  effort: {residual: control, weight: 1.0e-2}
  torque_limit:
    residual: control
    activation: {barrier: {lower: [-1], upper: [1]}}
    weight: 1.0e3

phases:
  - name: swing_up
    knots: 100
    costs:
      - {use: upright, weight: 1.0e-4}
      - effort
      - torque_limit
  - name: hold
    knots: 100
    costs:
      - {use: upright, weight: 10.0}
      - effort
      - torque_limit

terminal:
  costs:
    - {use: upright, weight: 1.0e3}

solver: {kind: fddp, max_iter: 200}
