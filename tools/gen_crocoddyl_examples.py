#!/usr/bin/env python3
"""Crocoddyl's own example problems, solved by Crocoddyl, as parity fixtures.

Writes `tests/fixtures/crocoddyl_examples/<name>.json` for the problems that
`problems/crocoddyl/*.yaml` reproduce:

- `quadrupedal_gaits_fwddyn.py` (Crocoddyl 3.2.1) on ANYmal, and the same
  gaits on HyQ: walking, trotting, pacing, bounding and jumping, each built by
  `crocoddyl.utils.quadruped.SimpleQuadrupedalGaitProblem` with the example's
  parameters. Each problem starts from the robot's `standing` posture with a
  fresh gait builder (so walking, trotting and pacing begin with a half step),
  where the example chains the five from one builder and from the previous
  solution's last state; the chained run is recorded too (`chain`), see below;
- `arm_manipulation_fwddyn.py` on Kinova (the 3.2.1 example as shipped), and
  its Crocoddyl 1.x version on the Talos arm (DDP; armature from talos.srdf).

Each file holds x0, the state `x_init` of the initial guess at every knot, the knots (kind, contacts, cost names and weights), the
initial guess (`[x0]*(T+1)` and `problem.quasiStatic`, or for the arm the
solver's cold start: the neutral state and zero controls), the cost of every knot at that guess, and FDDP's result
from it (DDP's for the Talos arm, under the key of the solver): iterations
(callback calls, = iter + 1 at convergence), final cost, stop criterion,
cost per iteration, and the last state.

Environment: `pip install crocoddyl==3.2.1 pin==4.0.0 example-robot-data==5.0.0`.
Usage: tools/gen_crocoddyl_examples.py [OUT_DIR]
"""
import json
import os
import sys

import numpy as np
import example_robot_data
import pinocchio

import crocoddyl
from crocoddyl.utils.quadruped import SimpleQuadrupedalGaitProblem

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "tests", "fixtures", "crocoddyl_examples")

assert crocoddyl.__version__ == "3.2.1", crocoddyl.__version__
assert pinocchio.__version__ == "4.0.0", pinocchio.__version__

# quadrupedal_gaits_fwddyn.py, GAITPHASES (Crocoddyl 3.2.1).
GAITS = [
    ("walking", dict(stepLength=0.25, stepHeight=0.15, timeStep=1e-2, stepKnots=25, supportKnots=2)),
    ("trotting", dict(stepLength=0.15, stepHeight=0.1, timeStep=1e-2, stepKnots=25, supportKnots=2)),
    ("pacing", dict(stepLength=0.15, stepHeight=0.1, timeStep=1e-2, stepKnots=25, supportKnots=5)),
    ("bounding", dict(stepLength=0.15, stepHeight=0.1, timeStep=1e-2, stepKnots=25, supportKnots=5)),
    ("jumping", dict(jumpHeight=0.15, jumpLength=[0.0, 0.3, 0.0], timeStep=1e-2, groundKnots=10, flyingKnots=20)),
]
ROBOTS = {
    "anymal": ("LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"),
    "hyq": ("lf_foot", "rf_foot", "lh_foot", "rh_foot"),
}


class Log(crocoddyl.CallbackAbstract):
    def __init__(self):
        crocoddyl.CallbackAbstract.__init__(self)
        self.costs, self.stops = [], []

    def __call__(self, solver):
        self.costs.append(solver.cost)
        self.stops.append(solver.stop)


def build(gait, name, x0, p):
    if name == "jumping":
        return gait.createJumpingProblem(
            x0, p["jumpHeight"], list(p["jumpLength"]), p["timeStep"], p["groundKnots"], p["flyingKnots"]
        )
    make = getattr(gait, "create" + name.capitalize() + "Problem")
    return make(x0, p["stepLength"], p["stepHeight"], p["timeStep"], p["stepKnots"], p["supportKnots"])


def knots(problem):
    out = []
    for m in list(problem.runningModels) + [problem.terminalModel]:
        if isinstance(m, crocoddyl.ActionModelImpulseFwdDynamics):
            contacts = list(m.impulses.impulses.todict().keys())
            costs = m.costs.costs.todict()
            kind = "impulse"
        else:
            d = m.differential
            contacts = list(d.contacts.contacts.todict().keys())
            costs = d.costs.costs.todict()
            kind = "contact"
        out.append(
            {
                "kind": kind,
                "contacts": contacts,
                "costs": {k: v.weight for k, v in costs.items()},
            }
        )
    return out


def solve(problem, xs, us, is_feasible=False, maxiter=100, th_stop=None):
    solver = crocoddyl.SolverFDDP(problem)
    if th_stop is not None:
        solver.th_stop = th_stop
    log = Log()
    solver.setCallbacks([log])
    converged = solver.solve(xs, us, maxiter, is_feasible)
    return solver, result_of(solver, log, converged)


def result_of(solver, log, converged):
    """What a fixture records of a solve."""
    return {
        "converged": bool(converged),
        "iterations": len(log.costs),
        "final_cost": solver.cost,
        "stop": solver.stop,
        "cost_per_iteration": log.costs,
        "x_final": list(solver.xs[-1]),
    }


def record(problem, xs, us, result, extra):
    total = problem.calc(xs, us)
    datas = list(problem.runningDatas) + [problem.terminalData]
    out = {
        "x0": list(problem.x0),
        "x_init": list(xs[0]),
        "T": problem.T,
        "knots": knots(problem),
        "us_init": [list(u) for u in us],
        "initial_cost": total,
        "knot_costs_at_init": [d.cost for d in datas],
        "FDDP": result,
    }
    out.update(extra)
    return out


def gait_problem(robot, name, p, x0):
    rd = example_robot_data.load(robot)
    gait = SimpleQuadrupedalGaitProblem(rd.model, *ROBOTS[robot])
    problem = build(gait, name, x0, p)
    xs = [x0] * (problem.T + 1)
    us = problem.quasiStatic([x0] * problem.T)
    return problem, xs, us


def write(name, data):
    path = os.path.join(OUT, name + ".json")
    with open(path, "w") as f:
        json.dump(data, f, separators=(",", ":"))
    kind = "DDP" if "DDP" in data else "FDDP"
    r = data[kind]
    print(f"{name}: T = {data['T']}, {kind} {r['iterations']} calls, cost {r['final_cost']!r}, converged {r['converged']}")


def quadrupeds():
    for robot in ROBOTS:
        rd = example_robot_data.load(robot)
        q0 = rd.model.referenceConfigurations["standing"].copy()
        x0 = np.concatenate([q0, np.zeros(rd.model.nv)])
        for name, p in GAITS:
            problem, xs, us = gait_problem(robot, name, p, x0)
            _, result = solve(problem, xs, us)
            write(f"{robot}_{name}", record(problem, xs, us, result, {"example": "quadrupedal_gaits_fwddyn.py", "parameters": p}))
        # The example as written: one builder, each gait from the last state of the previous.
        gait = SimpleQuadrupedalGaitProblem(rd.model, *ROBOTS[robot])
        chain = []
        x = x0
        for name, p in GAITS:
            problem = build(gait, name, x, p)
            xs = [x] * (problem.T + 1)
            us = problem.quasiStatic([x] * problem.T)
            solver, result = solve(problem, xs, us)
            result["gait"] = name
            result["x0"] = list(x)
            chain.append(result)
            x = solver.xs[-1]
        with open(os.path.join(OUT, f"{robot}_chain.json"), "w") as f:
            json.dump({"example": "quadrupedal_gaits_fwddyn.py", "gaits": chain}, f, separators=(",", ":"))
        print(f"{robot} chain:", [(c["gait"], c["iterations"], c["final_cost"]) for c in chain])


def kinova_problem():
    """arm_manipulation_fwddyn.py's problem (Crocoddyl 3.2.1), and its state."""
    rd = example_robot_data.load("kinova")
    model = rd.model
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    q0 = model.referenceConfigurations["arm_up"]
    x0 = np.concatenate([q0, np.zeros(model.nv)])
    nu = state.nv
    running = crocoddyl.CostModelSum(state)
    terminal = crocoddyl.CostModelSum(state)
    goal = crocoddyl.CostModelResidual(
        state,
        crocoddyl.ResidualModelFramePlacement(
            state, model.getFrameId("j2s6s200_end_effector"), pinocchio.SE3(np.eye(3), np.array([0.6, 0.2, 0.5])), nu
        ),
    )
    running.addCost("gripperPose", goal, 1)
    running.addCost("xReg", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelState(state, x0, nu)), 1e-1)
    running.addCost("uReg", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, nu)), 1e-1)
    terminal.addCost("gripperPose", goal, 1e3)
    dt = 1e-2
    rm = crocoddyl.IntegratedActionModelEuler(crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, running), dt)
    tm = crocoddyl.IntegratedActionModelEuler(crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, terminal), 0.0)
    T = 100
    return crocoddyl.ShootingProblem(x0, [rm] * T, tm), state


def arm_fixture(name, problem, state, solver_class, example, extra=None):
    """Solves an arm problem from the solver's cold start (`solve()`: the
    neutral state everywhere, zero controls; checked against the same solve
    from that guess given explicitly) and writes its fixture."""
    T, nu = problem.T, state.nv
    rm, tm = problem.runningModels[0], problem.terminalModel
    solver = solver_class(problem)
    log = Log()
    solver.setCallbacks([log])
    converged = solver.solve()
    xs = [state.zero()] * (T + 1)
    us = [np.zeros(nu)] * T
    check = solver_class(problem)
    check_log = Log()
    check.setCallbacks([check_log])
    check.solve(xs, us, 100, False)
    assert (len(check_log.costs), check.cost) == (len(log.costs), solver.cost)
    result = result_of(solver, log, converged)
    data = {
        "x0": list(problem.x0),
        "x_init": list(xs[0]),
        "T": T,
        "knots": [{"kind": "free", "contacts": [], "costs": {k: v.weight for k, v in m.differential.costs.costs.todict().items()}} for m in [rm, tm]],
        "us_init": [list(u) for u in us],
        "example": example,
    }
    data["initial_cost"] = problem.calc(xs, us)
    data["knot_costs_at_init"] = [d.cost for d in list(problem.runningDatas) + [problem.terminalData]]
    data.update(extra or {})
    data["DDP" if solver_class is crocoddyl.SolverDDP else "FDDP"] = result
    write(name, data)


def kinova():
    problem, state = kinova_problem()
    arm_fixture("kinova_arm_manipulation", problem, state, crocoddyl.SolverFDDP, "arm_manipulation_fwddyn.py")


def talos_arm_problem():
    """Crocoddyl 1.x's arm_manipulation.py on the Talos arm, in today's API.

    The example's armature (0.1 on the first six joints) is the one that
    example-robot-data now reads from talos.srdf (rotor inertia 1e-5 x gear
    ratio 100 squared); Crocoddyl 3.2.1's dynamics take it from the model
    (Pinocchio's ABA includes it).
    """
    rd = example_robot_data.load("talos_arm")
    model = rd.model
    assert list(model.armature) == [0.1] * 6 + [0.0], model.armature
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    nu = state.nv
    running = crocoddyl.CostModelSum(state, nu)
    terminal = crocoddyl.CostModelSum(state, nu)
    goal = crocoddyl.CostModelResidual(
        state,
        crocoddyl.ResidualModelFramePlacement(
            state, model.getFrameId("gripper_left_joint"), pinocchio.SE3(np.eye(3), np.array([0.0, 0.0, 0.4])), nu
        ),
    )
    running.addCost("gripperPose", goal, 1e-3)
    running.addCost("xReg", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelState(state, nu)), 1e-7)
    running.addCost("uReg", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, nu)), 1e-7)
    terminal.addCost("gripperPose", goal, 1)
    dt = 1e-3
    rdm = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, running)
    tdm = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, terminal)
    # Crocoddyl's own extra armature is zero; Pinocchio's ABA adds the model's.
    assert not rdm.armature.any()
    check_data = rdm.createData()
    xr, ur = state.rand(), np.random.rand(nu)
    rdm.calc(check_data, xr, ur)
    assert np.allclose(check_data.xout, pinocchio.aba(model, model.createData(), xr[:7], xr[7:], ur), atol=1e-12)
    rm = crocoddyl.IntegratedActionModelEuler(rdm, dt)
    tm = crocoddyl.IntegratedActionModelEuler(tdm, 0.0)
    T = 250
    q0 = np.array([0.173046, 1.0, -0.52366, 0.0, 0.0, 0.1, -0.005])
    x0 = np.concatenate([q0, np.zeros(model.nv)])
    return crocoddyl.ShootingProblem(x0, [rm] * T, tm), state, model


def talos_arm():
    problem, state, model = talos_arm_problem()
    problem.calc([problem.x0] * (problem.T + 1), [np.zeros(state.nv)] * problem.T)
    extra = {
        "armature": list(model.armature),
        # The dynamics with the armature, at a state: the first knot's next state from x0.
        "xnext_at_x0": list(problem.runningDatas[0].xnext),
    }
    arm_fixture(
        "talos_arm_manipulation", problem, state, crocoddyl.SolverDDP,
        "arm_manipulation.py (Crocoddyl 1.x, on the Talos arm)", extra,
    )


# bipedal_gaits_fwddyn.py, GAITPHASES (Crocoddyl 3.2.1); th_stop 1e-7.
BIPED_GAITS = [
    ("walking", dict(stepLength=0.6, stepHeight=0.1, timeStep=0.03, stepKnots=15, supportKnots=4)),
    ("jumping", dict(jumpHeight=0.1, jumpLength=[0.0, 0.3, 0.0], timeStep=0.03, groundKnots=9, flyingKnots=6)),
    ("walking", dict(stepLength=0.6, stepHeight=0.1, timeStep=0.03, stepKnots=15, supportKnots=2)),
]


def talos_legs():
    """Talos's legs as example-robot-data's TalosLegsLoader builds them.

    The joints before `torso_1_joint` (the free flyer and the twelve leg
    joints) with their bodies, and the frames they carry; the armature and
    the `half_sitting` posture from talos.srdf. One difference: the loader
    adds the frames with `addFrame(frame)`, whose default `append_inertia`
    adds the inertia a fixed-joint frame carries (the 10 g sole links) to
    its joint a second time; here they are added once (`append_inertia` off).
    """
    from example_robot_data.robots_loader import readParamsFromSrdf

    rd = example_robot_data.load("talos")
    m1 = rd.model
    m2 = pinocchio.Model()
    m2.name = m1.name
    for jid in range(1, 14):
        j = m1.joints[jid]
        new = m2.addJoint(m1.parents[jid], getattr(pinocchio, j.shortname())(), m1.jointPlacements[jid], m1.names[jid])
        assert new == jid
        m2.appendBodyToJoint(new, m1.inertias[jid], pinocchio.SE3.Identity())
    for f in m1.frames:
        if f.parentJoint < 14:
            m2.addFrame(f, False)
    loader = example_robot_data.robots_loader.TalosLegsLoader
    srdf = loader().srdf_path
    readParamsFromSrdf(m2, srdf, False, True, "half_sitting")
    legs = example_robot_data.load("talos_legs").model
    mass = lambda m: sum(m.inertias[i].mass for i in range(m.njoints))
    assert abs(mass(legs) - mass(m2) - 0.02) < 1e-12, (mass(legs), mass(m2))
    assert (m2.armature == legs.armature).all()
    assert (m2.referenceConfigurations["half_sitting"] == legs.referenceConfigurations["half_sitting"]).all()
    return m2


def bipeds():
    from crocoddyl.utils.biped import SimpleBipedGaitProblem

    model = talos_legs()
    feet = ("right_sole_link", "left_sole_link")
    q0 = model.referenceConfigurations["half_sitting"].copy()
    x0 = np.concatenate([q0, np.zeros(model.nv)])
    # Each gait alone, from half_sitting, with a fresh builder.
    for name, p in BIPED_GAITS[:2]:
        gait = SimpleBipedGaitProblem(model, *feet)
        problem = build(gait, name, x0, p)
        xs = [x0] * (problem.T + 1)
        us = problem.quasiStatic([x0] * problem.T)
        _, result = solve(problem, xs, us, th_stop=1e-7)
        write(f"talos_legs_{name}", record(problem, xs, us, result, {"example": "bipedal_gaits_fwddyn.py", "parameters": p, "mass": sum(model.inertias[i].mass for i in range(model.njoints))}))
    # The example as written.
    gait = SimpleBipedGaitProblem(model, *feet)
    chain = []
    x = x0
    for name, p in BIPED_GAITS:
        problem = build(gait, name, x, p)
        xs = [x] * (problem.T + 1)
        us = problem.quasiStatic([x] * problem.T)
        solver, result = solve(problem, xs, us, th_stop=1e-7)
        result["gait"] = name
        result["parameters"] = p
        result["x0"] = list(x)
        chain.append(result)
        x = solver.xs[-1]
    with open(os.path.join(OUT, "talos_legs_chain.json"), "w") as f:
        json.dump({"example": "bipedal_gaits_fwddyn.py", "gaits": chain}, f, separators=(",", ":"))
    print("talos_legs chain:", [(c["gait"], c["iterations"], c["final_cost"], c["converged"]) for c in chain])


def example_problems():
    """Every standalone problem of the fixtures, as the perf tool needs them:
    (name, problem, xs, us, solver class, th_stop)."""
    from crocoddyl.utils.biped import SimpleBipedGaitProblem

    for robot in ROBOTS:
        rd = example_robot_data.load(robot)
        q0 = rd.model.referenceConfigurations["standing"].copy()
        x0 = np.concatenate([q0, np.zeros(rd.model.nv)])
        for name, p in GAITS:
            problem, xs, us = gait_problem(robot, name, p, x0)
            yield f"{robot}_{name}", problem, xs, us, crocoddyl.SolverFDDP, 1e-9
    model = talos_legs()
    q0 = model.referenceConfigurations["half_sitting"].copy()
    x0 = np.concatenate([q0, np.zeros(model.nv)])
    for name, p in BIPED_GAITS[:2]:
        problem = build(SimpleBipedGaitProblem(model, "right_sole_link", "left_sole_link"), name, x0, p)
        xs = [x0] * (problem.T + 1)
        yield f"talos_legs_{name}", problem, xs, problem.quasiStatic([x0] * problem.T), crocoddyl.SolverFDDP, 1e-7
    problem, state = kinova_problem()
    yield "kinova_arm_manipulation", problem, [], [], crocoddyl.SolverFDDP, 1e-9
    problem, state, _ = talos_arm_problem()
    yield "talos_arm_manipulation", problem, [], [], crocoddyl.SolverDDP, 1e-9


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    quadrupeds()
    kinova()
    talos_arm()
    bipeds()
