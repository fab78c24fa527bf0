# Why MPC loses in Table I's tracking setting, on one sample: the study's
# batch 1, sample 26 (problems/experiments/trot_tracking_mpc.yaml), one
# block of 25 mm under the front-left foot's next foothold, which the foot
# meets at 0.78 s, 70 ms before its planned touchdown. The fixed DDP policy
# survives it; MPC with one FDDP iteration per tick falls at knot 87.
# Beside every tick the same window is solved to convergence from the same
# state (`against_converged`), to show where one iteration falls behind
# (book: *Model-predictive control*, "MPC in Table I").
#
#   crocus experiment problems/experiments/mpc_trot_tracking_block.yaml --out results/mpc_block
#   crocus mpc problems/experiments/mpc_trot_tracking_block.yaml --max-iter 10   # survives
#   crocus mpc problems/experiments/mpc_trot_tracking_block.yaml --delay         # survives
experiment: mpc
description: 3 s tracking trot over one unexpected 25 mm block (Table I's batch 1, sample 26), the fixed DDP policy against MPC (FDDP, N = 100, 1 iteration per 10 ms tick)
problem: ../solo12/trot_tracking.yaml

mpc: {horizon: 100, max_iter: 1, period: 0.01}
# [x, y, sx, sy, h] (m), on the floor under the first stance: the sample's block.
blocks: [[0.40861920037696575, 0.16889160551948612, 0.1, 0.1, 0.024970016583979352]]
against_converged: true
# The study's simulator.
simulator: {dt: 1.0e-4, stiffness: 1.0e5, damping: 3.0e2, friction: 0.7, control_dt: 1.0e-3}
