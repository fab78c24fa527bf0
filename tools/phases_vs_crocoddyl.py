#!/usr/bin/env python3
"""Where the solve time goes, crocus against Crocoddyl 3.2.1, phase by phase,
interleaved round by round in one run (the machine's speed drifts by tens of
percent between minutes, so only interleaved ratios mean anything).

crocus: the `time:` line that `crocus solve` prints (derivatives, backward
passes, rollouts: per call, over a real FDDP solve, serial).
Crocoddyl (pip, 1 thread, in-process): the same calls of its FDDP solver on
the same problem, 15 of each per round: `problem.calcDiff` (Crocoddyl's
`SolverDDP::calcDiff` after the first iteration: derivatives and gaps),
`backwardPass`, and `forwardPass(1)` (a trial rollout: `calc` of every knot).

Needs `pip install crocoddyl==3.2.1 pin==4.0.0 example-robot-data==5.0.0`.

Usage: phases_vs_crocoddyl.py CROCUS_BIN [TROT_YAML] [--rounds R]
"""
import os
import re
import subprocess
import sys
import time

os.environ["OMP_NUM_THREADS"] = "1"
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "..", "shared", "reference", "crocoddyl_solo12", "tools"))
import bench_solo12 as b  # noqa: E402
import crocoddyl  # noqa: E402

args = sys.argv[1:]
R = 9
if "--rounds" in args:
    i = args.index("--rounds")
    R = int(args[i + 1])
    del args[i : i + 2]
crocus = args[0]
yaml = args[1] if len(args) > 1 else os.path.join(ROOT, "problems", "solo12", "trot.yaml")

rmodel, x0 = b.load_solo12()
p = b.build_trot(rmodel, x0)
p.nthreads = 1
xs = [x0.copy() for _ in range(p.T + 1)]
us = p.quasiStatic([x0.copy() for _ in range(p.T)])
s = crocoddyl.SolverFDDP(p)
s.solve(xs, us, 100, False)
XS, US = list(s.xs), list(s.us)
N = 15

PHASES = ["derivatives", "backward passes", "rollouts"]
LINE = re.compile(
    r"time: derivatives (\d+) × ([\d.]+) ms, backward passes (\d+) × ([\d.]+) ms, rollouts (\d+) × ([\d.]+) ms"
)


def crocoddyl_round():
    out = []
    p.calc(XS, US)
    t = time.perf_counter()
    for _ in range(N):
        p.calcDiff(XS, US)
    out.append((time.perf_counter() - t) / N)
    t = time.perf_counter()
    for _ in range(N):
        s.backwardPass()
    out.append((time.perf_counter() - t) / N)
    t = time.perf_counter()
    for _ in range(N):
        s.forwardPass(1.0)
    out.append((time.perf_counter() - t) / N)
    s.setCandidate(XS, US, True)
    return out


def crocus_round():
    r = subprocess.run([crocus, "solve", yaml, "--solver", "fddp", "--serial", "--quiet"], capture_output=True, text=True)
    m = LINE.search(r.stdout)
    if m is None:
        sys.exit(f"no `time:` line in the output of {crocus}:\n{r.stdout}{r.stderr}")
    return [float(m.group(2)) * 1e-3, float(m.group(4)) * 1e-3, float(m.group(6)) * 1e-3]


cro, ours = [], []
for _ in range(R):
    cro.append(crocoddyl_round())
    ours.append(crocus_round())


def med(v):
    return sorted(v)[len(v) // 2]


print(f"Solo12 trot (T = {p.T}), per call, interleaved x{R}, medians:")
print(f"{'phase':<16} {'Crocoddyl':>11} {'crocus':>9} {'ratio':>7}")
tc = to = 0.0
for k, name in enumerate(PHASES):
    c, o = med([r[k] for r in cro]), med([r[k] for r in ours])
    tc, to = tc + c, to + o
    print(f"{name:<16} {c * 1e3:>8.3f} ms {o * 1e3:>6.3f} ms {c / o:>6.2f}x")
print(f"{'one of each':<16} {tc * 1e3:>8.3f} ms {to * 1e3:>6.3f} ms {tc / to:>6.2f}x")
