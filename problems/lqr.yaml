# A random LQR with cross terms (nx = 6, nu = 3, seed 7; `Lqr::random`),
# 50 knots: the bundled `crocus::bundled::lqr()`. DDP solves it in one
# Newton step (tests/language/dsl_problems.rs checks it against the bundled one).
name: lqr
description: "a random LQR with cross terms: nx = 6, nu = 3, 50 knots"

x0: [1, -1, 0.5, 0, 0.2, -0.3]

phases:
  - {knots: 50, model: {type: lqr, nx: 6, nu: 3, seed: 7}}

solver: {kind: ddp, init: cold}
