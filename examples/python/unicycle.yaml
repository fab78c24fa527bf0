# Crocoddyl's unicycle example with the unicycle written in Python: the
# model `python_unicycle` is registered by examples/python/python_model.py
# (crocus.register_model), which loads this file. The same problem as
# problems/unicycle.yaml, whose unicycle is crocus's Rust one.
name: python_unicycle
description: "the unicycle example, its model written in Python and named here"

x0: [-1, -1, 1]

# ANCHOR: phases
phases:
  # `model:` with parameters: the registered factory is called as
  # Unicycle(dt=0.1, state_weight=10.0, control_weight=1.0).
  - knots: 20
    model: {type: python_unicycle, dt: 0.1, state_weight: 10.0, control_weight: 1.0}
# ANCHOR_END: phases

solver: {kind: ddp, max_iter: 100, init: cold}
