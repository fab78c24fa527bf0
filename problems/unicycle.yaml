# Crocoddyl's unicycle example: 20 knots of the unicycle (dt = 0.1, cost
# weights 10 on the state and 1 on the control) from (-1, -1, 1) to the
# origin, solved by DDP from the cold start. The same problem as the
# bundled `crocus::bundled::unicycle()` (tests/language/dsl_problems.rs checks it).
name: unicycle
description: "Crocoddyl's unicycle example: 20 knots from (-1, -1, 1) to the origin"

x0: [-1, -1, 1]

phases:
  - {knots: 20, model: unicycle}
# No `terminal:`: the terminal knot is the model of the last running knot,
# as in Crocoddyl's example.

solver: {kind: ddp, max_iter: 100, init: cold}
