#!/usr/bin/env python3
"""Crocoddyl's velocity residuals on Solo12, for `tests/models/crocoddyl_residuals.rs`.

At seeded random states, the residual `r` and Jacobian `Rx` that Crocoddyl
3.2.1 computes inside its own action models for

- `ResidualModelFrameVelocity` (three frames, LOCAL / WORLD / LOCAL_WORLD_ALIGNED)
  and `ResidualModelCentroidalMomentum`, in a contact knot
  (`DifferentialActionModelContactFwdDynamics`, two 3D contacts, Euler);
- `ResidualModelImpulseCoM`, in an impulse knot (`ActionModelImpulseFwdDynamics`,
  two 3D impulses, r_coeff = 0, no damping);

and `crocoddyl.WrenchCone`'s `A`, `lb`, `ub` for several parameter sets, and on
Talos (`tests/fixtures/erd/talos_reduced.urdf`, free-flyer) with both soles in
6D contact (`ContactModel6D`, LOCAL_WORLD_ALIGNED and LOCAL), at seeded random
states, `r`, `Rx`, `Ru` and the cost of `ResidualModelContactWrenchCone` under
`ActivationModelQuadraticBarrier(ActivationBounds(cone.lb, cone.ub))`, weight 10,
as in Crocoddyl's biped example.

Usage: tools/gen_residuals_fixture.py > tests/fixtures/crocoddyl_residuals.json
"""
import json
import os

import crocoddyl
import numpy as np
import pinocchio

HERE = os.path.dirname(os.path.abspath(__file__))
URDF = os.path.join(HERE, "..", "problems", "robots", "solo12.urdf")

model = pinocchio.buildModelFromUrdf(URDF, pinocchio.JointModelFreeFlyer())
state = crocoddyl.StateMultibody(model)
actuation = crocoddyl.ActuationModelFloatingBase(state)
nu = actuation.nu
FEET = ["FL_FOOT", "HR_FOOT"]
RF = {"LOCAL": pinocchio.LOCAL, "WORLD": pinocchio.WORLD, "LOCAL_WORLD_ALIGNED": pinocchio.LOCAL_WORLD_ALIGNED}
VELOCITIES = [
    ("HR_FOOT", "LOCAL_WORLD_ALIGNED", [0.1, 0.0, -0.2, 0.0, 0.3, 0.0]),
    ("FL_LOWER_LEG", "LOCAL", [0.3, -0.1, 0.2, -0.5, 0.4, 0.1]),
    ("HL_LOWER_LEG", "WORLD", [0.0, 0.2, 0.0, 0.1, 0.0, -0.3]),
]
HREF = [0.5, 0.0, 0.1, 0.0, 0.2, 0.0]


def cost_sum(nu):
    costs = crocoddyl.CostModelSum(state, nu)
    for frame, rf, vref in VELOCITIES:
        res = crocoddyl.ResidualModelFrameVelocity(
            state, model.getFrameId(frame), pinocchio.Motion(np.array(vref)), RF[rf], nu
        )
        costs.addCost(f"{frame}_{rf}", crocoddyl.CostModelResidual(state, res), 1.0)
    res = crocoddyl.ResidualModelCentroidalMomentum(state, np.array(HREF), nu)
    costs.addCost("centroidal", crocoddyl.CostModelResidual(state, res), 1.0)
    return costs


def contact_knot():
    contacts = crocoddyl.ContactModelMultiple(state, nu)
    for f in FEET:
        c = crocoddyl.ContactModel3D(state, model.getFrameId(f), np.zeros(3), pinocchio.LOCAL, nu, np.zeros(2))
        contacts.addContact(f, c)
    dam = crocoddyl.DifferentialActionModelContactFwdDynamics(state, actuation, contacts, cost_sum(nu), 0.0, True)
    return crocoddyl.IntegratedActionModelEuler(dam, 1e-2)


def impulse_knot():
    impulses = crocoddyl.ImpulseModelMultiple(state)
    for f in FEET:
        impulses.addImpulse(f, crocoddyl.ImpulseModel3D(state, model.getFrameId(f), pinocchio.LOCAL))
    costs = crocoddyl.CostModelSum(state, 0)
    res = crocoddyl.ResidualModelImpulseCoM(state)
    costs.addCost("impulseCoM", crocoddyl.CostModelResidual(state, res), 1.0)
    return crocoddyl.ActionModelImpulseFwdDynamics(state, impulses, costs, 0.0, 0.0, True)


def residual(data, name):
    r = data[name].residual
    return {"r": r.r.tolist(), "Rx": r.Rx.tolist()}


rng = np.random.default_rng(11)
q0 = pinocchio.neutral(model)
q0[2] = 0.2
cases = []
for _ in range(3):
    q = pinocchio.integrate(model, q0, rng.uniform(-0.4, 0.4, model.nv))
    v = rng.uniform(-1.0, 1.0, model.nv)
    x = np.concatenate([q, v])
    u = rng.uniform(-2.0, 2.0, nu)
    m = contact_knot()
    d = m.createData()
    m.calc(d, x, u)
    m.calcDiff(d, x, u)
    costs = d.differential.costs.costs
    case = {"x": x.tolist(), "u": u.tolist(), "frame_velocity": [], "centroidal": residual(costs, "centroidal")}
    for frame, rf, vref in VELOCITIES:
        case["frame_velocity"].append({"frame": frame, "reference_frame": rf, "vref": vref, **residual(costs, f"{frame}_{rf}")})
    mi = impulse_knot()
    di = mi.createData()
    mi.calc(di, x)
    mi.calcDiff(di, x)
    case["impulse_com"] = residual(di.costs.costs, "impulseCoM")
    cases.append(case)



def numbers(v):
    """Non-finite entries as the strings "inf", "-inf"."""
    return [float(e) if np.isfinite(e) else ("inf" if e > 0 else "-inf") for e in np.asarray(v).ravel()]


INF = float("inf")
# (roll-pitch-yaw of R, mu, box = (length, width), nf, inner_appr, min_nforce, max_nforce);
# the first is the biped example's cone (inner_appr is True by default).
CONES = [
    ([0.0, 0.0, 0.0], 0.7, [0.1, 0.05], 4, True, 0.0, INF),
    ([0.0, 0.0, 0.0], 0.7, [0.2, 0.1], 4, False, 0.0, INF),
    ([0.3, -0.2, 0.5], 0.5, [0.22, 0.13], 8, True, 5.0, 800.0),
    ([-0.1, 0.4, -1.2], 1.1, [0.3, 0.3], 12, False, 0.0, 1000.0),
    ([0.05, 0.1, 2.5], 0.3, [0.05, 0.2], 2, True, 1.0, INF),
    ([0.0, 0.0, 0.7], 0.9, [0.25, 0.12], 16, False, 20.0, 20.0),
]
cones = []
for rpy, mu, box, nf, inner, fmin, fmax in CONES:
    R = pinocchio.rpy.rpyToMatrix(np.array(rpy))
    c = crocoddyl.WrenchCone(R, mu, np.array(box), nf, inner, fmin, fmax)
    cones.append({"R": R.tolist(), "mu": mu, "box": box, "nf": nf, "inner": inner,
                  "min_nforce": fmin, "max_nforce": numbers([fmax])[0],
                  "A": c.A.tolist(), "lb": numbers(c.lb), "ub": numbers(c.ub)})

TALOS = os.path.join(HERE, "..", "tests", "fixtures", "erd", "talos_reduced.urdf")
tmodel = pinocchio.buildModelFromUrdf(TALOS, pinocchio.JointModelFreeFlyer())
tstate = crocoddyl.StateMultibody(tmodel)
tactuation = crocoddyl.ActuationModelFloatingBase(tstate)
# (frame, force frame, Baumgarte gains, reference rpy and translation, cone index)
SOLES = [
    ("left_sole_link", "LOCAL_WORLD_ALIGNED", [0.0, 30.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0),
    ("right_sole_link", "LOCAL", [10.0, 5.0], [0.1, -0.05, 0.2], [0.02, -0.1, 0.01], 2),
]


def talos_knot():
    nu = tactuation.nu
    contacts = crocoddyl.ContactModelMultiple(tstate, nu)
    costs = crocoddyl.CostModelSum(tstate, nu)
    for frame, rf, gains, rpy, t, k in SOLES:
        fid = tmodel.getFrameId(frame)
        pref = pinocchio.SE3(pinocchio.rpy.rpyToMatrix(np.array(rpy)), np.array(t))
        contacts.addContact(frame, crocoddyl.ContactModel6D(tstate, fid, pref, RF[rf], nu, np.array(gains)))
        rpy_c, mu, box, nf, inner, fmin, fmax = CONES[k]
        cone = crocoddyl.WrenchCone(pinocchio.rpy.rpyToMatrix(np.array(rpy_c)), mu, np.array(box), nf, inner, fmin, fmax)
        res = crocoddyl.ResidualModelContactWrenchCone(tstate, fid, cone, nu, True)
        act = crocoddyl.ActivationModelQuadraticBarrier(crocoddyl.ActivationBounds(cone.lb, cone.ub))
        costs.addCost(frame + "_wrenchCone", crocoddyl.CostModelResidual(tstate, act, res), 10.0)
    dam = crocoddyl.DifferentialActionModelContactFwdDynamics(tstate, tactuation, contacts, costs, 0.0, True)
    return crocoddyl.IntegratedActionModelEuler(dam, 1e-2)


trng = np.random.default_rng(23)
tq0 = pinocchio.neutral(tmodel)
tq0[2] = 1.0
talos_cases = []
for _ in range(2):
    q = pinocchio.integrate(tmodel, tq0, trng.uniform(-0.3, 0.3, tmodel.nv))
    v = trng.uniform(-0.5, 0.5, tmodel.nv)
    x = np.concatenate([q, v])
    u = trng.uniform(-10.0, 10.0, tactuation.nu)
    m = talos_knot()
    d = m.createData()
    m.calc(d, x, u)
    m.calcDiff(d, x, u)
    terms = []
    for frame, *_ in SOLES:
        c = d.differential.costs.costs[frame + "_wrenchCone"]
        terms.append({"r": c.residual.r.tolist(), "Rx": c.residual.Rx.tolist(), "Ru": c.residual.Ru.tolist(),
                      "cost": c.cost})
    talos_cases.append({"x": x.tolist(), "u": u.tolist(), "terms": terms})

wrench = {
    "cones": cones,
    "urdf": "tests/fixtures/erd/talos_reduced.urdf",
    "soles": [{"frame": f, "reference_frame": rf, "gains": g, "reference_R": pinocchio.rpy.rpyToMatrix(np.array(rpy)).tolist(),
               "reference_t": t, "cone": k, "weight": 10.0} for f, rf, g, rpy, t, k in SOLES],
    "cases": talos_cases,
}

print(json.dumps({"crocoddyl": crocoddyl.__version__, "pinocchio": pinocchio.__version__,
                  "feet": FEET, "href": HREF, "cases": cases, "wrench_cone": wrench}, separators=(",", ":")))
