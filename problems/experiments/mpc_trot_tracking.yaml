# Model-predictive control on the 3 s tracking trot
# (problems/solo12/trot_tracking.yaml, planned from problems/plans/solo12_trot.yaml),
# in the penalty-contact simulator on flat ground, with an exact model and no
# disturbance: the fixed DDP policy (FDDP over the whole plan, its Riccati
# gains at 1 kHz) against a receding horizon over the same plan, re-solved
# from the measured state at every 10 ms knot.
#
#   crocus experiment problems/experiments/mpc_trot_tracking.yaml --out results/mpc
#   crocus mpc problems/solo12/trot_tracking.yaml --max-iter 10      # the same, other settings
#
# The window is 100 knots (1 s), warm-started from the previous tick's
# solution shifted by one knot; one FDDP iteration per tick (a real-time
# iteration: the tick does not solve the window, it improves the previous
# solution by one Newton-type step from the new state). Past the plan's end
# the window holds the plan's last running knot, and its terminal knot is the
# plan's knot t + N as a terminal model (the plan's terminal at the end).
#
# No time budget here: a budget makes the result depend on the machine.
# `time_budget: 0.01` stops a tick after 10 ms (the stop reason is in
# ticks.json).
experiment: mpc
description: 3 s tracking trot, the fixed DDP policy against MPC (FDDP, N = 100, 1 iteration per 10 ms tick)
problem: ../solo12/trot_tracking.yaml

mpc:
  horizon: 100      # knots in the window
  max_iter: 1       # FDDP iterations per tick
  period: 0.01      # s between re-solves: a whole number of knots
  delay: false      # true: a solve acts one knot late (its latency)
