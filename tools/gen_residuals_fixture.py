#!/usr/bin/env python3
"""Crocoddyl's velocity residuals on Solo12, for `tests/models/crocoddyl_residuals.rs`.

At seeded random states, the residual `r` and Jacobian `Rx` that Crocoddyl
3.2.1 computes inside its own action models for

- `ResidualModelFrameVelocity` (three frames, LOCAL / WORLD / LOCAL_WORLD_ALIGNED)
  and `ResidualModelCentroidalMomentum`, in a contact knot
  (`DifferentialActionModelContactFwdDynamics`, two 3D contacts, Euler);
- `ResidualModelImpulseCoM`, in an impulse knot (`ActionModelImpulseFwdDynamics`,
  two 3D impulses, r_coeff = 0, no damping).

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

print(json.dumps({"crocoddyl": crocoddyl.__version__, "pinocchio": pinocchio.__version__,
                  "feet": FEET, "href": HREF, "cases": cases}, separators=(",", ":")))
