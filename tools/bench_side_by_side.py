#!/usr/bin/env python3
"""The criterion benches of two builds (before and after a change) run
alternately, bench by bench and round by round, in one run; reports each
benchmark's median estimate per round and the after/before ratio of their
medians over the rounds. The machine's speed drifts by tens of percent
between minutes, so only ratios of such interleaved runs mean anything.

Build the bench executables of each tree first (`cargo bench --no-run`,
e.g. the old commit in a `git worktree` with its own CARGO_TARGET_DIR);
each tree's executables are found in its `release/deps` folder.

Usage: bench_side_by_side.py BEFORE_TARGET_DIR AFTER_TARGET_DIR BENCH [BENCH ...]
       [--rounds R] [--measurement-time S] [--filter REGEX]
"""
import glob
import os
import re
import statistics
import subprocess
import sys
import tempfile

args = sys.argv[1:]


def option(name, default):
    if name in args:
        i = args.index(name)
        value = args[i + 1]
        del args[i : i + 2]
        return value
    return default


rounds = int(option("--rounds", "3"))
measurement = option("--measurement-time", "3")
filt = option("--filter", None)
before_dir, after_dir, benches = args[0], args[1], args[2:]
UNIT = {"ps": 1e-12, "ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}
# "name\n   time:   [lo unit mid unit hi unit]" (or the name on the same line).
PATTERN = re.compile(r"^(\S[^\n]*?)\s+time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", re.M)


def executable(target, bench):
    found = [
        p
        for p in glob.glob(os.path.join(target, "release", "deps", f"{bench}-*"))
        if os.access(p, os.X_OK) and not p.endswith(".d")
    ]
    if not found:
        sys.exit(f"no bench executable `{bench}` in {target}/release/deps (run `cargo bench --no-run` there)")
    return max(found, key=os.path.getmtime)


def run(exe, home):
    cmd = [exe, "--bench", "--noplot", "--warm-up-time", "1", "--measurement-time", measurement]
    if filt:
        cmd.append(filt)
    r = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "CRITERION_HOME": home})
    if r.returncode != 0:
        sys.exit(f"{exe} failed:\n{r.stdout}{r.stderr}")
    return {m[1].strip(): float(m[2]) * UNIT[m[3]] for m in PATTERN.finditer(r.stdout)}


results = {}
with tempfile.TemporaryDirectory() as h1, tempfile.TemporaryDirectory() as h2:
    for bench in benches:
        exes = (executable(before_dir, bench), executable(after_dir, bench))
        for r in range(rounds):
            for side, (exe, home) in enumerate(zip(exes, (h1, h2))):
                for name, t in run(exe, home).items():
                    results.setdefault(name, ([], []))[side].append(t)
            print(f"{bench}: round {r + 1}/{rounds} done", file=sys.stderr)

worst = 0.0
print(f"{'benchmark':<48} {'before':>12} {'after':>12} {'after/before':>13}")
for name, (b, a) in results.items():
    if not b or not a:
        print(f"{name:<48} (only in one build)")
        continue
    mb, ma = statistics.median(b), statistics.median(a)
    worst = max(worst, ma / mb)
    print(f"{name:<48} {mb * 1e3:>10.4f}ms {ma * 1e3:>10.4f}ms {ma / mb:>13.3f}")
print(f"largest after/before: {worst:.3f}")
