# The Solo12 single-leg swing of swing.yaml solved by the `ral2021` variant
# of the risk-sensitive solver (the first-order recursion and outer loop of
# the code behind Hammoud, Khadiv, Righetti, RA-L 2021; not the exact
# risk-sensitive solution, see the book's "The `ral2021` variant"), with the
# covariances that code's experiment-1 Risk-Contact script actually used
# (effective values, after its 0.01 diffusion scaling): process noise
# Ω = 1e-11·I, the full state measured with Γ_fs = 1e-7·I in the filtered
# form (for ral2021: F = A_t, as the RA-L code), the Risk-Contact term of
# the landing foot (5e-5 on its position, 1e-5 on its velocity), the
# initial covariance 1e-7·I (the code's unscaled process covariance), and
# the paper's σ = 10.
#
# The contact window: the original ran the term on knots [30, 60) of its
# 66, from the swing's apex until 4 knots after its planned touchdown at
# knot 56. Here the swing lands at knot 55 (the impact knot after the
# 50-knot swing 5..55) and its apex is knot 30, so `after_touchdown: 4`
# gives knots [30, 59): the same 0.04 s after touchdown, one knot shorter
# (`after_touchdown: 5` would give the original's indices [30, 60)).
#
# `crocus solve problems/solo12/swing_ral2021.yaml --out DIR` writes the
# impedance schedule (Kp_norm, Kd_norm), the filter's covariances and gains.
name: solo12-swing-ral2021
description: Solo12 front-left leg swing (swing.yaml) with the ral2021 risk-sensitive recursion and the RA-L code's experiment-1 Contact covariances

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
  footTrack: {residual: frame_translation, for_each: swing, weight: 1.0e6}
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
  support:
    knots: 5
    contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
    costs: [frictionCone, stateReg, ctrlReg, stateBounds]

phases:
  - use: support
  - name: swing
    knots: 50
    contacts: [FR_FOOT, HL_FOOT, HR_FOOT]
    swing: {frames: [FL_FOOT], step: [0.08, 0, 0], height: 0.10}
    com: follow_feet
    costs: [comTrack, frictionCone, footTrack, stateReg, ctrlReg, stateBounds]
  - use: support

terminal: {use: support}

solver:
  kind: risk_sensitive
  recursion: ral2021            # the RA-L 2021 code's first-order recursion (exact: the default)
  sigma: 10                     # the paper's σ
  warm_start: fddp              # solve FDDP first and start from its solution (as the original)
  noise:
    process: 1.0e-11            # Ω̄
    initial: 1.0e-7             # Σ₀
    measurement:
      form: filtered            # ral2021: the next state, F = A_t (the RA-L code)
      full_state: 1.0e-7        # Γ̄_fs
      contact:
        model: contact          # Risk-Contact, eqs. (23)-(24)
        position: 5.0e-5        # Γ_c,p (m²)
        velocity: 1.0e-5        # Γ_c,ṗ (m²/s²)
        after_touchdown: 4      # knots [30, 59) (see above)
