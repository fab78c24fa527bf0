#!/usr/bin/env python3
"""crocus against Pinocchio on rigid-body algorithms, robot by robot,
interleaved in one run (the machine's speed drifts by tens of percent
between minutes: only ratios of interleaved runs mean anything).

It compiles tools/pinocchio_timings.cpp against the PyPI `pin` wheel (its
headers and precompiled instantiations; Eigen's and urdfdom's headers come
from the `cmeel-eigen` and `cmeel-urdfdom-headers` wheels), builds
`cargo bench --bench multibody_robots`, and runs the two in turn, R rounds
over the robots. Each prints the median microseconds per call over its
batches; the table gives the median over the rounds and the ratio
Pinocchio / crocus (> 1: crocus is faster).

`--tilted` adds Talos with every joint axis tilted by 1e-6 rad off the
coordinate axes: Pinocchio then loads its joints as JointModelRevoluteUnaligned
instead of its axis-specialised JointModelRX/RY/RZ (crocus has one revolute
joint for every axis), which measures what that specialisation buys it.
`--only NAME,...` keeps some robots (by the names of the table).

Usage (see tools/README.md):
    .venv/bin/pip install pin==4.0.0 example-robot-data==5.0.0 cmeel-eigen==3.4.1 cmeel-urdfdom-headers==3.0.0
    .venv/bin/python tools/perf_multibody.py [--rounds R] [--tilted] [--only NAME,...]
"""
import glob
import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ERD = os.path.join(ROOT, "tests/fixtures/erd")
ROBOTS = [
    ("Solo12", os.path.join(ROOT, "problems/robots/solo12.urdf"), True),
    ("ANYmal B", os.path.join(ERD, "anymal.urdf"), True),
    ("Talos (full)", os.path.join(ERD, "talos_full_v2.urdf"), True),
    ("Panda", os.path.join(ERD, "panda.urdf"), False),
]
ALGOS = ["rnea", "crba", "aba", "rnea_derivatives", "aba_derivatives", "fk_and_frames", "joint_jacobians"]


def prefix():
    import pinocchio

    here = os.path.dirname(pinocchio.__file__)
    for up in range(8):
        cand = os.path.normpath(os.path.join(here, *[".."] * up, "cmeel.prefix"))
        if os.path.isdir(os.path.join(cand, "include", "pinocchio")):
            return cand
    sys.exit("the pin wheel's cmeel.prefix (headers and libraries) was not found")


def build_cpp(p):
    out = os.path.join(ROOT, "target", "pinocchio_timings")
    src = os.path.join(ROOT, "tools", "pinocchio_timings.cpp")
    if os.path.exists(out) and os.path.getmtime(out) > os.path.getmtime(src):
        return out
    # Pinocchio's own interface definitions (its CMake config); no -march:
    # the wheel's libraries are built for generic x86-64, and Eigen's
    # alignment must match them.
    defs = [
        "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
        "BOOST_MPL_LIMIT_LIST_SIZE=30",
        "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
        "BOOST_FUSION_INVOKE_MAX_ARITY=12",
        "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
        "PINOCCHIO_WITH_URDFDOM",
    ]
    inc = [os.path.join(p, "include"), os.path.join(p, "include", "eigen3"), os.path.join(p, "include", "urdfdom_headers")]
    lib = os.path.join(p, "lib")
    cmd = ["g++", "-O3", "-DNDEBUG", "-std=c++17", *[f"-D{d}" for d in defs], *[f"-I{i}" for i in inc], src,
           f"-L{lib}", "-lpinocchio_parsers", "-lpinocchio_default", "-lurdfdom_model", f"-Wl,-rpath,{lib}", "-o", out]
    print("compiling tools/pinocchio_timings.cpp (about 15 s)", file=sys.stderr)
    subprocess.run(cmd, check=True)
    return out


def build_rust():
    r = subprocess.run(["cargo", "bench", "--bench", "multibody_robots", "--no-run", "--message-format=json"],
                       cwd=ROOT, capture_output=True, text=True, check=True)
    for line in r.stdout.splitlines():
        m = json.loads(line)
        if m.get("reason") == "compiler-artifact" and m.get("target", {}).get("name") == "multibody_robots" and m.get("executable"):
            return m["executable"]
    sys.exit("cargo did not report the multibody_robots executable")


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def tilted(urdf):
    """A copy of `urdf` with every zero component of a joint axis made 1e-6."""
    text = open(urdf).read()

    def tilt(m):
        parts = [("1e-6" if float(x) == 0.0 else x) for x in m.group(1).split()]
        return f'<axis xyz="{" ".join(parts)}"'

    out = os.path.join(ROOT, "target", "talos_tilted_axes.urdf")
    with open(out, "w") as f:
        f.write(re.sub(r'<axis\s+xyz="([^"]*)"', tilt, text))
    return out


def main():
    global ROBOTS
    rounds = int(sys.argv[sys.argv.index("--rounds") + 1]) if "--rounds" in sys.argv else 5
    if "--tilted" in sys.argv:
        ROBOTS = ROBOTS + [("Talos (tilted axes)", tilted(os.path.join(ERD, "talos_full_v2.urdf")), True)]
    if "--only" in sys.argv:
        keep = sys.argv[sys.argv.index("--only") + 1].split(",")
        ROBOTS = [r for r in ROBOTS if r[0] in keep]
    cpp, rust = build_cpp(prefix()), build_rust()
    res = {name: {"pin": {a: [] for a in ALGOS}, "crocus": {a: [] for a in ALGOS}, "nv": 0} for name, _, _ in ROBOTS}
    for r in range(rounds):
        for name, urdf, ff in ROBOTS:
            flag = ["--free-flyer"] if ff else []
            # Alternate which goes first, round by round.
            order = [("pin", [cpp, urdf, *flag]), ("crocus", [rust, urdf, *flag])]
            for who, cmd in order if r % 2 == 0 else order[::-1]:
                out = run(cmd)
                res[name]["nv"] = int(out["nv"])
                for a in ALGOS:
                    res[name][who][a].append(out[a])
        print(f"round {r + 1}/{rounds} done", file=sys.stderr)
    med = lambda v: sorted(v)[len(v) // 2]
    print(f"| robot (nv) | algorithm | crocus (µs) | Pinocchio 4.0.0 (µs) | Pinocchio / crocus |")
    print("|---|---|---|---|---|")
    for name, _, _ in ROBOTS:
        for a in ALGOS:
            c, p = med(res[name]["crocus"][a]), med(res[name]["pin"][a])
            print(f"| {name} ({res[name]['nv']}) | {a} | {c:.3f} | {p:.3f} | {p / c:.2f} |")


if __name__ == "__main__":
    main()
