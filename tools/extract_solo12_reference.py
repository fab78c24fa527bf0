#!/usr/bin/env python3
"""Compact Crocoddyl references for the four Solo12 problems.

Reads the shared reference (`<dir>/<p>.spec.json`, `<dir>/<p>.json`, written by
Crocoddyl 3.2.1 + Pinocchio 4.0.0, see its README) and writes
`tests/fixtures/crocoddyl_solo12/<p>.json` with what the parity tests need:

- `x0`, the per-knot model definitions (deduplicated: `definitions` and
  `knot_definition`; their cost terms index the shared list `costs`),
  contacts/impulses, costs with residual and activation
  parameters, exactly as Crocoddyl stored them (non-finite numbers as the
  strings "inf", "-inf", "nan");
- the initial guess `us_init`, `initial_cost`, `knot_costs_at_init`;
- the DDP and FDDP results: iterations, final cost, stop, cost per iteration.

Usage: tools/extract_solo12_reference.py [SHARED_DIR] [OUT_DIR]
(defaults: ../shared/reference/crocoddyl_solo12 and tests/fixtures/crocoddyl_solo12).
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "..", "shared", "reference", "crocoddyl_solo12")
OUT = sys.argv[2] if len(sys.argv) > 2 else os.path.join(HERE, "..", "tests", "fixtures", "crocoddyl_solo12")

RESIDUAL_KEYS = {
    "ResidualModelState": ["xref"],
    "ResidualModelControl": ["uref"],
    "ResidualModelCoMPosition": ["cref"],
    "ResidualModelFrameTranslation": ["frame_name", "translation_ref"],
    "ResidualModelContactFrictionCone": ["frame_name", "contact_name", "cone"],
}


def residual(r):
    keys = RESIDUAL_KEYS[r["class"]]
    out = {"class": r["class"], "nr": r["nr"]}
    for k in keys:
        v = r[k]
        if k == "cone":
            v = {"A": v["A"], "lb": v["lb"], "ub": v["ub"], "mu": v["mu"], "nf": v["nf"]}
        out[k] = v
    return out


def activation(a):
    out = {"class": a["class"], "nr": a["nr"]}
    if "weights" in a:
        out["weights"] = a["weights"]
    if "bounds" in a:
        out["lb"] = a["bounds"]["lb"]
        out["ub"] = a["bounds"]["ub"]
        out["beta"] = a["bounds"]["beta"]
    return out


def definition(k):
    d = {"type": "impulse" if k["type"].startswith("ActionModelImpulse") else "contact", "nu": k["nu"]}
    dyn = k["dynamics"]
    d["damping"] = dyn["JMinvJt_damping"]
    if d["type"] == "impulse":
        d["r_coeff"] = dyn["r_coeff"]
        d["impulses"] = [
            {"name": c["name"], "frame_name": c["frame_name"], "reference_frame": c["reference_frame"]}
            for c in k["impulses"]
        ]
    else:
        d["dt"] = k["integrator"]["dt"]
        d["contacts"] = [
            {
                "name": c["name"],
                "frame_name": c["frame_name"],
                "reference_frame": c["reference_frame"],
                "gains": c["gains"],
                "reference": c["reference"],
            }
            for c in k["contacts"]
        ]
    d["costs"] = [
        {
            "name": c["name"],
            "weight": c["weight"],
            "active": c["active"],
            "residual": residual(c["residual"]),
            "activation": activation(c["activation"]),
        }
        for c in k["costs"]
    ]
    return d


def main():
    os.makedirs(OUT, exist_ok=True)
    for p in ["trot", "trot_stock", "jump", "swing"]:
        spec = json.load(open(os.path.join(SRC, p + ".spec.json")))
        ref = json.load(open(os.path.join(SRC, p + ".json")))
        defs, index, keys = [], [], {}
        pool, pool_keys = [], {}
        for k in spec["knots"]:
            d = definition(k)
            # Cost terms are shared between knots: refer to them by index into `costs`.
            refs = []
            for c in d["costs"]:
                ck = json.dumps(c, sort_keys=True)
                if ck not in pool_keys:
                    pool_keys[ck] = len(pool)
                    pool.append(c)
                refs.append(pool_keys[ck])
            d["costs"] = refs
            key = json.dumps(d, sort_keys=True)
            if key not in keys:
                keys[key] = len(defs)
                defs.append(d)
            index.append(keys[key])
        out = {
            "problem": p,
            "description": ref["description"],
            "source": "Crocoddyl 3.2.1 + Pinocchio 4.0.0 (shared reference), via tools/extract_solo12_reference.py",
            "x0": spec["x0"],
            "costs": pool,
            "definitions": defs,
            "knot_definition": index,
            "terminal_knot": len(spec["knots"]) - 1,
            "us_init": spec["initial_guess"]["us"],
            "initial_cost": ref["initial_cost"],
            "knot_costs_at_init": ref["knot_costs_at_init"],
            "solvers": {
                s: {
                    "iterations": ref[s]["iterations"],
                    "final_cost": ref[s]["final_cost"],
                    "stop": ref[s]["stop"],
                    "converged": ref[s]["converged"],
                    "cost_per_iteration": ref[s]["cost_per_iteration"],
                }
                for s in ["DDP", "FDDP"]
            },
        }
        path = os.path.join(OUT, p + ".json")
        with open(path, "w") as f:
            json.dump(out, f, separators=(",", ":"))
        print(f"{path}: {len(defs)} definitions for {len(index)} knots, {os.path.getsize(path)} bytes")


if __name__ == "__main__":
    main()
