#!/usr/bin/env python3
"""Generate tests/fixtures/pinocchio_*.json from the PyPI `pin` package.

For each robot (Solo12 with a free-flyer root; the fixed-base test robot
tests/fixtures/robots/testbot.urdf, which covers continuous, prismatic,
unaligned revolute and fixed joints; jointzoo.urdf adds planar and floating
joints inside the tree, and jointzoo_armature the same with an armature on
every dof) the script records the model structure
(joint and frame names in Pinocchio's order, idx_q, idx_v, nq, nv, mass) and,
at seeded random points (q, v, a, tau): the frame placements oMf, RNEA,
nonlinear effects, CRBA, ABA, the centre of mass, the centroidal momentum
matrix and momentum (ccrba) and the momentum's configuration derivative,
integrate and difference.

Usage (see tools/README.md):
    .venv/bin/python tools/gen_pinocchio_fixture.py
"""
import json
import os

import numpy as np
import pinocchio as pin

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROBOTS = {
    "solo12": (os.path.join(ROOT, "problems/robots/solo12.urdf"), True),
    "testbot": (os.path.join(ROOT, "tests/fixtures/robots/testbot.urdf"), False),
    "arm7": (os.path.join(ROOT, "tests/fixtures/robots/arm7.urdf"), False),
    "branched": (os.path.join(ROOT, "tests/fixtures/robots/branched.urdf"), True),
    "jointzoo": (os.path.join(ROOT, "tests/fixtures/robots/jointzoo.urdf"), False),
    "jointzoo_armature": (os.path.join(ROOT, "tests/fixtures/robots/jointzoo.urdf"), False),
}
# Robots with an armature (model.armature, which every Pinocchio algorithm
# includes): seeded numbers in [0.05, 0.5] on every dof, planar and floating
# joints included.
ARMATURE = {"jointzoo_armature": 20261224}
CONTACTS = {
    "solo12": ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"],
    "testbot": ["tip"],
    "arm7": ["tool0"],
    "branched": ["left_sole", "right_sole"],
    "jointzoo": ["camera", "slider"],
    "jointzoo_armature": ["camera", "slider"],
}
FRAMES = {
    "solo12": ["FL_FOOT", "HR_FOOT", "base_link"],
    "testbot": ["tip", "side", "turret"],
    "arm7": ["tool0", "link3", "j5"],
    "branched": ["left_sole", "right_ankle_mount", "antenna_link"],
    "jointzoo": ["camera", "slider", "sled"],
    "jointzoo_armature": ["camera", "slider", "sled"],
}
RF = {"LOCAL": pin.LOCAL, "WORLD": pin.WORLD, "LOCAL_WORLD_ALIGNED": pin.LOCAL_WORLD_ALIGNED}
POINTS = 20


def random_q(model, rng):
    v = rng.uniform(-1.0, 1.0, model.nv)
    return pin.integrate(model, pin.neutral(model), v)


def se3(m):
    return {"R": m.rotation.tolist(), "p": m.translation.tolist()}


def main():
    for name, (path, free_flyer) in ROBOTS.items():
        if free_flyer:
            model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        else:
            model = pin.buildModelFromUrdf(path)
        armature = None
        if name in ARMATURE:
            armature = np.random.default_rng(ARMATURE[name]).uniform(0.05, 0.5, model.nv)
            model.armature = armature
        data = model.createData()
        rng = np.random.default_rng(20261212)
        points = []
        for _ in range(POINTS):
            q = random_q(model, rng)
            q1 = random_q(model, rng)
            v = rng.uniform(-2.0, 2.0, model.nv)
            a = rng.uniform(-2.0, 2.0, model.nv)
            tau = rng.uniform(-2.0, 2.0, model.nv)
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            oMf = [se3(data.oMf[k]) for k in range(model.nframes)]
            rnea = pin.rnea(model, data, q, v, a).copy()
            nle = pin.nonLinearEffects(model, data, q, v).copy()
            M = pin.crba(model, data, q)
            M = np.triu(M) + np.triu(M, 1).T
            ddq = pin.aba(model, data, q, v, tau).copy()
            com = pin.centerOfMass(model, data, q).copy()
            Jcom = pin.jacobianCenterOfMass(model, data, q).copy()
            Minv = pin.computeMinverse(model, data, q)
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
            # Point contacts (LOCAL) at the CONTACTS frames: Jacobian rows, classical drift.
            pin.computeJointJacobians(model, data, q)
            pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
            Jc = np.vstack([pin.getFrameJacobian(model, data, model.getFrameId(f), pin.LOCAL)[:3] for f in CONTACTS[name]])
            gamma = np.concatenate([
                pin.getFrameClassicalAcceleration(model, data, model.getFrameId(f), pin.LOCAL).linear
                for f in CONTACTS[name]
            ])
            ddq_c = pin.forwardDynamics(model, data, q, v, tau, Jc, gamma, 0.0).copy()
            lambda_c = data.lambda_c.copy()
            v_after = pin.impulseDynamics(model, data, q, v, Jc, 0.3, 0.0).copy()
            impulse_c = data.impulse_c.copy()
            dtau_dq, dtau_dv, dtau_da = pin.computeRNEADerivatives(model, data, q, v, a)
            dtau_dq, dtau_dv = dtau_dq.copy(), dtau_dv.copy()
            ddq_dq, ddq_dv, ddq_dtau = pin.computeABADerivatives(model, data, q, v, tau)
            ddq_dq, ddq_dv = ddq_dq.copy(), ddq_dv.copy()
            Ag = pin.ccrba(model, data, q, v).copy()
            hg = data.hg.vector.copy()
            dh_dq = pin.computeCentroidalDynamicsDerivatives(model, data, q, v, a)[0].copy()
            pin.computeJointJacobiansTimeVariation(model, data, q, v)
            dJ = {}
            for fname in FRAMES[name]:
                fid = model.getFrameId(fname)
                dJ[fname] = {r: pin.getFrameJacobianTimeVariation(model, data, fid, rf).tolist() for r, rf in RF.items()}
            pin.computeJointJacobians(model, data, q)
            pin.forwardKinematics(model, data, q, v, a)
            frames = {}
            for fname in FRAMES[name]:
                fid = model.getFrameId(fname)
                entry = {}
                for rname, rf in RF.items():
                    entry["dJ_" + rname] = dJ[fname][rname]
                    entry["J_" + rname] = pin.getFrameJacobian(model, data, fid, rf).tolist()
                    entry["v_" + rname] = pin.getFrameVelocity(model, data, fid, rf).vector.tolist()
                    entry["a_" + rname] = pin.getFrameAcceleration(model, data, fid, rf).vector.tolist()
                    if rf != pin.WORLD:
                        entry["ac_" + rname] = pin.getFrameClassicalAcceleration(model, data, fid, rf).vector.tolist()
                frames[fname] = entry
            points.append(
                {
                    "q": q.tolist(),
                    "q1": q1.tolist(),
                    "v": v.tolist(),
                    "a": a.tolist(),
                    "tau": tau.tolist(),
                    "oMf": oMf,
                    "rnea": rnea.tolist(),
                    "nle": nle.tolist(),
                    "crba": M.tolist(),
                    "aba": ddq.tolist(),
                    "com": com.tolist(),
                    "Jcom": Jcom.tolist(),
                    "Minv": Minv.tolist(),
                    "frames": frames,
                    "contact_ddq": ddq_c.tolist(),
                    "contact_lambda": lambda_c.tolist(),
                    "impulse_v_after": v_after.tolist(),
                    "impulse_lambda": impulse_c.tolist(),
                    "dtau_dq": dtau_dq.tolist(),
                    "dtau_dv": dtau_dv.tolist(),
                    "ddq_dq": ddq_dq.tolist(),
                    "ddq_dv": ddq_dv.tolist(),
                    "Ag": Ag.tolist(),
                    "hg": hg.tolist(),
                    "dh_dq": dh_dq.tolist(),
                    "integrate": pin.integrate(model, q, v).tolist(),
                    "difference": pin.difference(model, q, q1).tolist(),
                    "dintegrate_dq": pin.dIntegrate(model, q, v, pin.ARG0).tolist(),
                    "dintegrate_dv": pin.dIntegrate(model, q, v, pin.ARG1).tolist(),
                    "ddifference_dq0": pin.dDifference(model, q, q1, pin.ARG0).tolist(),
                    "ddifference_dq1": pin.dDifference(model, q, q1, pin.ARG1).tolist(),
                }
            )
        out = {
            "generator": "tools/gen_pinocchio_fixture.py",
            "pinocchio_version": pin.__version__,
            "urdf": os.path.relpath(path, ROOT),
            "free_flyer": free_flyer,
            "nq": model.nq,
            "nv": model.nv,
            "mass": float(sum(model.inertias[i].mass for i in range(model.njoints))),
            "joints": [
                {"name": model.names[i], "idx_q": model.idx_qs[i], "idx_v": model.idx_vs[i],
                 "nq": model.nqs[i], "nv": model.nvs[i], "parent": model.parents[i]}
                for i in range(model.njoints)
            ],
            "frames": [
                {"name": f.name, "parent_joint": f.parentJoint, "type": str(f.type).split(".")[-1]}
                for f in model.frames
            ],
            "contacts": CONTACTS[name],
            "armature": None if armature is None else armature.tolist(),
            "points": points,
        }
        with open(os.path.join(ROOT, f"tests/fixtures/pinocchio_{name}.json"), "w") as fh:
            json.dump(out, fh, indent=0)
            fh.write("\n")
        print(name, model.nq, model.nv, model.nframes)


if __name__ == "__main__":
    main()
