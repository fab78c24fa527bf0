# Solo12 single step: the front-left foot steps 8 cm forward with a 10 cm
# apex while the other three stand; planned touchdown at 0.56 s. The problem
# of the paper's first experiment (Hammoud, Khadiv, Righetti, RA-L 2021,
# §IV-A), after the original code's `createOneFootLiftingProblem`: rigid
# point contacts with Baumgarte damping 50, no impulse model at touchdown,
# the costs and per-coordinate state weights of that code (its weights
# squared), the CoM held at its initial position. Differences: the swing
# follows crocus's triangle profile over one 46-knot phase (the code scripted
# the foot reference knot by knot and froze it for the last 5), and the step
# is the paper's 8 cm (the code's profile summed to 10.25 cm).
name: solo12-single-step
description: Solo12 front-left single step, 8 cm forward, 10 cm apex, touchdown at 0.56 s (the paper's experiment 1)

robot:
  urdf: ../robots/solo12.urdf
  srdf: ../robots/solo12.srdf
  base: free_flyer
x0: standing
dt: 0.01

contact: {type: point, force_frame: local_world_aligned, gains: [0, 50]}

# ANCHOR: costs
costs:
  com: {residual: com_position, weight: 1.0e3}
  friction: {residual: friction_cone, for_each: contact, mu: 0.7, facets: 4, weight: 10}
  stanceVelocity: {residual: frame_velocity, for_each: contact, reference_frame: local_world_aligned, weight: 0.1}
  footTrack: {residual: frame_translation, for_each: swing, weight: 100}
  stateReg:
    residual: state
    weight: 0.01
    activation:
      weighted_quad: {base_position: 1.0e-12, base_orientation: 1.0e6,
                      joints: [1.0e-12, 1.0e-12, 1.0e-12, 1, 1, 1, 1, 1, 1, 1, 1, 1],
                      base_linear_velocity: 1, base_angular_velocity: 1,
                      joint_velocities: [1.0e-6, 1.0e-6, 1.0e-6, 1, 1, 1, 1, 1, 1, 1, 1, 1]}
  ctrlReg: {residual: control, weight: 1.0e-5}
# ANCHOR_END: costs

templates:
  support:
    knots: 10
    com: anchor
    contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
    costs: [com, friction, stanceVelocity, stateReg, ctrlReg]

phases:
  - use: support
  - name: swing
    knots: 46
    com: anchor
    contacts: [FR_FOOT, HL_FOOT, HR_FOOT]
    swing: {frames: [FL_FOOT], step: [0.08, 0, 0], height: 0.10}
    costs: [com, friction, stanceVelocity, footTrack, stateReg, ctrlReg]
  - use: support

terminal: {use: support}

solver: {kind: fddp, max_iter: 1000}
