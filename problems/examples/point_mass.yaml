# A problem on a model written in Rust: the point mass of
# examples/custom_model.rs, registered there under the name `point_mass`
# (`cargo run --release --example custom_model` solves this file). Without
# that registration, loading this file reports "no model named 'point_mass'".
#
# From rest at 0 to rest at 1 m in 2 s: 40 knots of 50 ms, and a terminal
# knot whose cost `½ w_T ((p − p*)² + v²)` weighs `terminal` (the builder
# makes it when it is asked for the terminal knot).
name: point_mass
description: "a 2 kg point mass from rest at 0 to rest at 1 m in 2 s (a model registered from Rust)"

x0: [0, 0]   # (position, velocity)

phases:
  - knots: 40
    model:
      type: point_mass
      mass: 2.0        # kg
      dt: 0.05         # s
      target: 1.0      # m
      weights: {position: 1, control: 0.01, terminal: 100}

terminal:
  model: {type: point_mass, mass: 2.0, dt: 0.05, target: 1.0, weights: {terminal: 100}}

solver: {kind: fddp, init: cold}
