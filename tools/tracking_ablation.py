#!/usr/bin/env python3
"""The ablation of the tracking Table I (book: experiments, "Which ingredient
moved DDP from 16 % to 51 %"): DDP's success when one ingredient of
problems/experiments/trot_tracking_monte_carlo.yaml is changed at a time.

Each variant is the bundled file with one text edit (and the exact
recursion at σ = 1 as its only risk-sensitive controller, which the study
needs and which plays DDP's gains to three digits), written with absolute
paths to a temporary directory and run with `crocus experiment`. Standard
library only; about 40 s per variant on 2 cores (the simulator step 1e-5 s:
ten times the simulation, about half an hour; `--samples 100` for a quick
look).

Usage: tracking_ablation.py CROCUS_BIN [--samples N] [--only NAME ...]
"""
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
EXP = os.path.join(ROOT, "problems", "experiments")

# The original code's 14 footholds [x_land, y_land] (research note §3.3,
# trotting_with_random_blocks.py @cab8a29 l.52-66), in touchdown order.
ORIGINAL_FOOTHOLDS = (
    "[[-0.098, 0.151], [0.315, -0.142], [-0.015, -0.16], [0.40, 0.124], "
    "[0.102, 0.155], [0.512, -0.14], [0.181, -0.172], [0.59, 0.098], "
    "[0.299, 0.157], [0.71, -0.14], [0.37, -0.181], [0.772, 0.074], "
    "[0.399, 0.161], [0.805, -0.145]]"
)

# name, what, the experiment file to start from, its edits, the problem's
# edits (the problem's plan file, if it has one, gets those of them that
# apply to it: the `*_ANKLE` variant names the frames in both).
VARIANTS = [
    ("tracking", "the tracking setting", "trot_tracking_monte_carlo.yaml", [], []),
    (
        "fddp_reference",
        "the FDDP trot (trot_monte_carlo.yaml), original draw",
        "trot_monte_carlo.yaml",
        [("min_height: 0.005}", "min_height: 0.005, draw: original}")],
        [],
    ),
    ("weight_1e3", "tracking weight 1e3", "trot_tracking_monte_carlo.yaml", [], [("    weight: 1.0e5\n", "    weight: 1.0e3\n")]),
    ("ankle", "*_ANKLE contact frames", "trot_tracking_monte_carlo.yaml", [], [("_FOOT", "_ANKLE")]),
    ("distinct", "distinct footholds", "trot_tracking_monte_carlo.yaml", [("draw: original}", "draw: distinct}")], []),
    (
        "original_footholds",
        "the original's 14 footholds",
        "trot_tracking_monte_carlo.yaml",
        [("draw: original}", "draw: original, at: " + ORIGINAL_FOOTHOLDS + "}")],
        [],
    ),
    ("damping_240", "simulator damping 240", "trot_tracking_monte_carlo.yaml", [("damping: 3.0e2", "damping: 2.4e2")], []),
    ("friction_1", "friction 1.0", "trot_tracking_monte_carlo.yaml", [("friction: 0.7", "friction: 1.0")], []),
    (
        "explicit",
        "explicit Euler",
        "trot_tracking_monte_carlo.yaml",
        [("control_dt: 1.0e-3}", "control_dt: 1.0e-3, integrator: explicit}")],
        [],
    ),
    ("sim_dt_1e-5", "simulator step 1e-5 s", "trot_tracking_monte_carlo.yaml", [("dt: 1.0e-4,", "dt: 1.0e-5,")], []),
]


def edit(text, edits, what):
    for a, b in edits:
        if a not in text:
            sys.exit(f"{what}: `{a}` is not in the file")
        text = text.replace(a, b)
    return text


def main():
    args = sys.argv[1:]
    if not args or args[0].startswith("-"):
        sys.exit(__doc__)
    crocus = os.path.abspath(args[0])
    samples = None
    only = []
    i = 1
    while i < len(args):
        if args[i] == "--samples":
            samples = args[i + 1]
            i += 2
        elif args[i] == "--only":
            only.append(args[i + 1])
            i += 2
        else:
            sys.exit(f"unknown argument {args[i]}")
    tmp = tempfile.mkdtemp(prefix="crocus-ablation-")
    rows = []
    for name, what, base, exp_edits, problem_edits in VARIANTS:
        if only and name not in only:
            continue
        text = open(os.path.join(EXP, base)).read()
        # One risk-sensitive controller (the study needs one).
        start, end = text.index("controllers:"), text.index("# The original code's criterion")
        text = text[:start] + "controllers:\n  - {recursion: exact, sigma: 1.0}\n\n" + text[end:]
        text = edit(text, exp_edits, name)
        problem_line = next(line for line in text.splitlines() if line.startswith("problem:"))
        problem = os.path.normpath(os.path.join(EXP, problem_line.split(":", 1)[1].strip()))
        ptext = open(problem).read()
        ptext = edit(ptext, problem_edits, name)
        pdir = os.path.dirname(problem)
        ptext = ptext.replace("../robots/", os.path.normpath(os.path.join(pdir, "../robots")) + "/")
        plan = os.path.normpath(os.path.join(pdir, "../plans/solo12_trot.yaml"))
        if "../plans/solo12_trot.yaml" in ptext:
            plan_text = open(plan).read()
            for a, b in problem_edits:
                plan_text = plan_text.replace(a, b)
            plan_text = plan_text.replace("../robots/", os.path.normpath(os.path.join(pdir, "../robots")) + "/")
            plan_path = os.path.join(tmp, f"{name}_plan.yaml")
            open(plan_path, "w").write(plan_text)
            ptext = ptext.replace("../plans/solo12_trot.yaml", plan_path)
        ppath = os.path.join(tmp, f"{name}_problem.yaml")
        open(ppath, "w").write(ptext)
        text = text.replace(problem_line, f"problem: {ppath}")
        epath = os.path.join(tmp, f"{name}.yaml")
        open(epath, "w").write(text)
        out = os.path.join(tmp, name)
        cmd = [crocus, "experiment", epath, "--quiet", "--out", out]
        if samples:
            cmd += ["--samples", samples]
        print(f"{name}: {what} ...", file=sys.stderr, flush=True)
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        summary = json.load(open(os.path.join(out, "summary.json")))
        rates = [100.0 * b["success"]["ddp"] / b["samples"] for b in summary["batches"]]
        rows.append((what, rates))
    print("| ingredient | 45 mm | 34 mm |\n|---|---|---|")
    for what, (a, b) in rows:
        print(f"| {what} | {a:.1f} % | {b:.1f} % |")


if __name__ == "__main__":
    main()
