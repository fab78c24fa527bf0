#!/usr/bin/env python3
"""Generate tests/fixtures/erd/: every URDF of example-robot-data 5.0.0 that
Pinocchio 4.0 loads, copied as it comes (text only, no meshes), and
zoo.json with Pinocchio's dynamics of each.

For each robot, with a fixed base and with a free-flyer, at two seeded
random states (q = integrate(neutral, δ), δ ~ U(-1, 1); v, a, tau ~ U(-1, 1)):
nle, rnea, aba (null when M is singular), the centre of mass, and as
projections on probe vectors: M (crba), the derivatives of rnea and aba
(A·w and uᵀA), and every frame's placement (R·c, p) and LOCAL_WORLD_ALIGNED
Jacobian (J·w). A probe is the additive recurrence
w_k = 2·frac((k + 1)·0.7548776662 + salt·0.5698402910) − 1, which the test
computes too; a matrix error E shows as E·w ≠ 0 for almost every w, so
every entry of every matrix is compared while the file stays small. Values
are rounded to 14 significant digits. Files Pinocchio refuses are listed
with its reason.

Usage (see tools/README.md):
    .venv/bin/pip install crocoddyl==3.2.1 pin==4.0.0 example-robot-data==5.0.0
    .venv/bin/python tools/gen_robot_zoo_fixture.py
"""
import glob
import json
import os
import shutil

import numpy as np
import pinocchio as pin

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "tests/fixtures/erd")
STATES = 2


def share():
    import example_robot_data

    here = os.path.dirname(example_robot_data.__file__)
    for up in range(6):
        cand = os.path.join(here, *[".."] * up, "share", "example-robot-data", "robots")
        if os.path.isdir(cand):
            return os.path.normpath(cand)
    raise SystemExit("example-robot-data's robots folder not found")


def probe(n, salt):
    return np.array([((k + 1) * 0.7548776662 + salt * 0.5698402910) % 1.0 * 2.0 - 1.0 for k in range(n)])


def r14(x):
    return [float(f"{v:.13e}") for v in np.asarray(x).ravel()]


def proj(a, salt):
    a = np.asarray(a)
    return {"Aw": r14(a @ probe(a.shape[1], salt)), "uA": r14(probe(a.shape[0], salt + 0.5) @ a)}


def case(model, seed):
    data = model.createData()
    rng = np.random.default_rng(seed)
    q = pin.integrate(model, pin.neutral(model), rng.uniform(-1, 1, model.nv))
    v, a, tau = (rng.uniform(-1, 1, model.nv) for _ in range(3))
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    out = {"q": q.tolist(), "v": v.tolist(), "a": a.tolist(), "tau": tau.tolist()}
    out["Mw"] = r14(M.reshape(model.nv, model.nv) @ probe(model.nv, 1))
    out["nle"] = r14(pin.nonLinearEffects(model, data, q, v))
    out["rnea"] = r14(pin.rnea(model, data, q, v, a))
    com = pin.centerOfMass(model, data, q)
    # Without a moving mass (a fixed robot without joints) the CoM is 0/0.
    out["com"] = r14(com) if np.all(np.isfinite(com)) else None
    dq, dv, _ = pin.computeRNEADerivatives(model, data, q, v, a)
    out["drnea_dq"], out["drnea_dv"] = proj(dq, 2), proj(dv, 3)
    singular = model.nv > 0 and np.linalg.eigvalsh(M).min() <= 1e-12 * max(1.0, np.abs(M).max())
    if singular:
        out["aba"] = None
    else:
        out["cond_M"] = float(f"{np.linalg.cond(M):.3e}") if model.nv > 0 else 1.0
        out["aba"] = r14(pin.aba(model, data, q, v, tau))
        pin.computeABADerivatives(model, data, q, v, tau)
        out["daba_dq"], out["daba_dv"] = proj(data.ddq_dq, 4), proj(data.ddq_dv, 5)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    frames = []
    for i, f in enumerate(model.frames):
        # (Pinocchio 4.0's getFrameJacobian crashes on a model without
        # degrees of freedom: its 6×0 Jacobian times the empty w is zero.)
        m = data.oMf[i]
        w = probe(model.nv, 100 + i)
        jw = pin.getFrameJacobian(model, data, i, pin.LOCAL_WORLD_ALIGNED) @ w if model.nv > 0 else np.zeros(6)
        frames.append(r14(m.rotation @ probe(3, 6)) + r14(m.translation) + r14(jw))
    out["frames"] = frames
    return out


def main():
    robots = share()
    os.makedirs(OUT, exist_ok=True)
    import example_robot_data

    dist = glob.glob(os.path.join(os.path.dirname(example_robot_data.__file__), "..", "example_robot_data-*.dist-info", "licenses", "LICENSE"))
    dist += glob.glob(os.path.join(robots, "..", "..", "..", "..", "example_robot_data-*.dist-info", "licenses", "LICENSE"))
    if dist:
        shutil.copyfile(dist[0], os.path.join(OUT, "LICENSE"))
    zoo = {"generator": "tools/gen_robot_zoo_fixture.py", "pinocchio": pin.__version__, "robots": [], "refused": []}
    for path in sorted(glob.glob(os.path.join(robots, "**", "*.urdf"), recursive=True)):
        rel = os.path.relpath(path, robots)
        name = os.path.splitext(os.path.basename(path))[0]
        if any(r["name"] == name for r in zoo["robots"]):
            name = rel.split(os.sep)[0].replace("_description", "") + "-" + name
        try:
            fixed = pin.buildModelFromUrdf(path)
            free = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        except Exception as e:  # Pinocchio refuses it: so may we
            zoo["refused"].append({"file": rel, "why": str(e).strip().splitlines()[0][:200]})
            continue
        shutil.copyfile(path, os.path.join(OUT, name + ".urdf"))
        top = rel.split(os.sep)[0]
        lic = os.path.join(robots, top, "LICENSE")
        if os.path.isfile(lic):
            os.makedirs(os.path.join(OUT, "licenses"), exist_ok=True)
            shutil.copyfile(lic, os.path.join(OUT, "licenses", top))
        entry = {"name": name, "source": rel, "models": []}
        for root, model in (("fixed", fixed), ("free_flyer", free)):
            entry["models"].append(
                {
                    "root": root,
                    "nq": model.nq,
                    "nv": model.nv,
                    "mass": float(sum(i.mass for i in model.inertias)),
                    "frames": [f.name for f in model.frames],
                    "states": [case(model, 1000 * len(zoo["robots"]) + 10 * k + (root == "free_flyer")) for k in range(STATES)],
                }
            )
        zoo["robots"].append(entry)
    with open(os.path.join(OUT, "zoo.json"), "w") as f:
        json.dump(zoo, f, separators=(",", ":"), allow_nan=False)
    print(f"{len(zoo['robots'])} robots, {len(zoo['refused'])} refused: {[r['file'] for r in zoo['refused']]}")


if __name__ == "__main__":
    main()
