# Solo12 forward jump (problems/solo12/jump.yaml) with the constraints
# mim-solvers' SolverCSQP can express (tools/gen_csqp_fixture.py): the
# gait's linearised friction cone (4 facets, μ = 0.7, rows A f ≤ 0 and
# f_z ≥ 0) as bounds on every stance foot, and ±2.7 N·m torque limits at
# every knot with contact dynamics. jump_constrained.yaml has the exact cones.
#   crocus solve problems/solo12/jump_csqp.yaml
name: solo12-jump-csqp
description: Solo12 forward jump with linearised friction cones and ±2.7 N·m torque limits (as mim-solvers' CSQP)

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
  stateReg:
    residual: state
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
    weight: 10
    activation:
      weighted_quad: {base_position: 1, base_orientation: 1, joints: 100,
                      base_linear_velocity: 100, base_angular_velocity: 100, joint_velocities: 100}

impact:
  costs: [impactFootTrack, impactStateReg]

templates:
  landed:
    contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
    com: anchor
    costs: [comTrack, frictionCone, stateReg, ctrlReg, stateBounds]
    constraints: &stance
      - {name: cone, constraint: bounds, residual: friction_cone, for_each: contact, mu: 0.7, facets: 4,
         lower: [-.inf, -.inf, -.inf, -.inf, 0], upper: [0, 0, 0, 0, .inf]}
      - {name: torque, constraint: control_bounds, limit: 2.7}

phases:
  - name: ground
    knots: 10
    contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
    costs: [frictionCone, stateReg, ctrlReg, stateBounds]
    constraints: *stance
  - name: rising           # the CoM rises to half the length, full height
    knots: 20
    com: {ramp: [0.15, 0, 0.15]}
    costs: [comTrack, stateReg, ctrlReg, stateBounds]
    constraints: &flight
      - {name: torque, constraint: control_bounds, limit: 2.7}
  - name: falling          # the feet travel 0.3 m and land at z = 0; the CoM follows them
    knots: 20
    swing: {frames: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], step: [0.3, 0, 0], land_z: 0}
    com: follow_feet
    costs: [stateReg, ctrlReg, stateBounds]
    constraints: *flight
  - {name: landed, use: landed, knots: 9}

terminal: {use: landed, constraints: []}

solver: {kind: sqp, max_iter: 100}
