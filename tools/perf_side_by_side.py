#!/usr/bin/env python3
"""Two `crocus` binaries (before and after a change) timed side by side,
round by round in one run, on problem files: the solve time each prints
("… in N iterations (T ms)", the last such line), per evaluation
(T / (N + 1)), and the whole process (divided by the same count). The machine's speed drifts by tens of percent between minutes,
so only ratios of interleaved runs mean anything.

Usage: perf_side_by_side.py BEFORE_BIN AFTER_BIN PROBLEM.yaml [PROBLEM.yaml ...] [--rounds R] [--args "..."]
"""
import re
import subprocess
import sys
import time

args = sys.argv[1:]
rounds = 7
extra = ["--serial"]
if "--rounds" in args:
    i = args.index("--rounds")
    rounds = int(args[i + 1])
    del args[i : i + 2]
if "--args" in args:
    i = args.index("--args")
    extra = args[i + 1].split()
    del args[i : i + 2]
before, after, problems = args[0], args[1], args[2:]
pattern = re.compile(r"in (\d+) iterations \(([\d.]+) ms\)")


def run(binary, problem):
    t = time.perf_counter()
    r = subprocess.run([binary, "solve", problem, "--quiet", *extra], capture_output=True, text=True)
    whole = time.perf_counter() - t
    # The last solve printed (a risk-sensitive file prints its FDDP warm start first).
    found = pattern.findall(r.stdout + r.stderr)
    m = found[-1] if found else None
    if m is None:
        sys.exit(f"{binary} {problem}: no solve time in its output:\n{r.stdout}{r.stderr}")
    evals = int(m[0]) + 1
    return float(m[1]) / evals, whole * 1e3 / evals


def med(v):
    return sorted(v)[len(v) // 2]


for problem in problems:
    times = {"before": ([], []), "after": ([], [])}
    run(before, problem), run(after, problem)  # warm the file cache
    for _ in range(rounds):
        for label, binary in (("before", before), ("after", after)):
            s, w = run(binary, problem)
            times[label][0].append(s)
            times[label][1].append(w)
    (bs, bw), (a_s, aw) = times["before"], times["after"]
    print(
        f"{problem}: per evaluation, interleaved x{rounds}, medians: solve before {med(bs):.3f} ms, "
        f"after {med(a_s):.3f} ms (after/before {med(a_s) / med(bs):.3f}); whole process before "
        f"{med(bw):.3f} ms, after {med(aw):.3f} ms (after/before {med(aw) / med(bw):.3f})"
    )
