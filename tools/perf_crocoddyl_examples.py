#!/usr/bin/env python3
"""Crocoddyl 3.2.1 and crocus solving Crocoddyl's own examples, interleaved.

For each problem of `problems/crocoddyl/` (built in Crocoddyl exactly as
`tools/gen_crocoddyl_examples.py` builds its fixtures), round by round:
Crocoddyl's solver in this process (one thread, `problem.nthreads = 1`,
from the same initial guess, warm: the problem is built once) and
`crocus solve FILE --quiet --serial` (the solve time it prints, which
excludes loading the file). Both take the same iterations; the table gives
the median solve time of each over the rounds and their ratio. This
machine's speed drifts by tens of percent between minutes, so only the
ratios of these interleaved runs mean anything.

Usage: perf_crocoddyl_examples.py CROCUS_BIN [--rounds R] [--only NAME,...]
"""
import os
import re
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import gen_crocoddyl_examples as gen  # noqa: E402

args = sys.argv[1:]
rounds = 5
only = None
if "--rounds" in args:
    i = args.index("--rounds")
    rounds = int(args[i + 1])
    del args[i : i + 2]
if "--only" in args:
    i = args.index("--only")
    only = set(args[i + 1].split(","))
    del args[i : i + 2]
binary = args[0]
pattern = re.compile(r"in (\d+) iterations \(([\d.]+) ms\)")
root = os.path.join(HERE, "..")


def crocus(name):
    path = os.path.join(root, "problems", "crocoddyl", name + ".yaml")
    r = subprocess.run([binary, "solve", path, "--quiet", "--serial"], capture_output=True, text=True)
    found = pattern.findall(r.stdout + r.stderr)
    if not found:
        sys.exit(f"{name}: no solve time in crocus's output:\n{r.stdout}{r.stderr}")
    return int(found[-1][0]), float(found[-1][1])


def crocoddyl(problem, xs, us, solver_class, th_stop):
    problem.nthreads = 1
    solver = solver_class(problem)
    solver.th_stop = th_stop
    t = time.perf_counter()
    solver.solve(xs, us, 100, False)
    return solver.iter, (time.perf_counter() - t) * 1e3


rows = []
for name, problem, xs, us, solver_class, th_stop in gen.example_problems():
    if only and name not in only:
        continue
    ours, theirs = [], []
    for _ in range(rounds):
        it_c, ms_c = crocoddyl(problem, xs, us, solver_class, th_stop)
        it_r, ms_r = crocus(name)
        theirs.append(ms_c)
        ours.append(ms_r)
    a, b = statistics.median(theirs), statistics.median(ours)
    rows.append((name, it_r, a, b, a / b))
    print(f"{name}: Crocoddyl {a:.2f} ms, crocus {b:.2f} ms ({it_r} iterations), ratio {a / b:.2f}", flush=True)

print()
print(f"| problem | iterations | Crocoddyl 3.2.1 (ms) | crocus (ms) | Crocoddyl / crocus |")
print("|---|---|---|---|---|")
for name, it, a, b, r in rows:
    print(f"| `{name}` | {it} | {a:.2f} | {b:.2f} | {r:.2f} |")
