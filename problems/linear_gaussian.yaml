# A linear-Gaussian study as a file: a double integrator (position p,
# velocity v; force u, 0.1 s knots) driven from p = 1 m to rest at 0, whose
# velocity is weighed 100-fold in a window of 4 knots in the middle (where a
# contact would be), with process noise, an uncertain start and only the
# position measured. Whittle's optimal output feedback (`recursion:
# whittle`) at σ = 0.2: on a linear-quadratic problem one full step reaches
# it, and `crocus evaluate` of its solution gives the exact J and E[L].
#
#   crocus solve problems/linear_gaussian.yaml --out results/lg
#   crocus evaluate results/lg/solution.json
name: linear_gaussian
description: "a double integrator with a stiff window, noisy, its position measured: Whittle's controller"

x0: [1.0, 0.0]   # (p, v)

phases:
  - knots: 8
    model: &free
      type: linear
      A: [[1.0, 0.1], [0.0, 1.0]]
      B: [[0.005], [0.1]]
      Q: [[1.0, 0.0], [0.0, 0.1]]
      R: [[0.01]]
  - knots: 4
    model:
      type: linear
      A: [[1.0, 0.1], [0.0, 1.0]]
      B: [[0.005], [0.1]]
      Q: [[1.0, 0.0], [0.0, 10.0]]
      R: [[0.01]]
  - knots: 8
    model: *free

terminal:
  model: {type: linear, Q: [[100.0, 0.0], [0.0, 10.0]]}

solver:
  kind: risk_sensitive
  recursion: whittle
  sigma: 0.2
  init: cold
  noise:
    process: [1.0e-4, 1.0e-3]      # Ω (variances of p, v)
    initial: 1.0e-2                # P₀
    measurement:
      form: predictor
      jacobian: [[1.0, 0.0]]       # the position only
      covariance: [1.0e-3]         # Γ
