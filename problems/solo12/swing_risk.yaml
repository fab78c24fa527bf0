# The Solo12 single-leg swing of swing.yaml (the front-left foot steps 8 cm
# forward with a 10 cm apex while the other three stand) solved by the
# risk-sensitive solver with the noise of Hammoud, Khadiv, Righetti (RA-L
# 2021, §IV): process noise Ω = 1e-6·I, the full state measured with
# Γ_fs = 5e-3·I (predictor form), and the Risk-Contact model of the landing
# foot (Γ_c = 5e-4 on its position, 1e-4 on its velocity) from the swing's
# apex until 4 knots after touchdown, at σ = 1e-3 (near the largest the
# paper's covariances allow with these costs: at 2e-3 the expectation of
# exp(σL) no longer exists and the solver stops with a RiskBreakdown). `crocus solve problems/solo12/swing_risk.yaml --out DIR`
# writes the impedance schedule (Kp_norm, Kd_norm) and the filter.
name: solo12-swing-risk
description: Solo12 front-left leg swing (swing.yaml) with the risk-sensitive solver and the paper's contact-uncertainty noise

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
  sigma: 1.0e-3
  warm_start: fddp              # solve FDDP first and start from its solution
  noise:
    process: 1.0e-6             # Ω
    measurement:
      form: predictor
      full_state: 5.0e-3        # Γ_fs
      contact:
        model: contact          # Risk-Contact, eqs. (23)-(24)
        position: 5.0e-4        # Γ_c,p (m²)
        velocity: 1.0e-4        # Γ_c,ṗ (m²/s²)
        after_touchdown: 4
