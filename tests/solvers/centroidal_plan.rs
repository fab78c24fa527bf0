//! The centroidal planner (`crocus::plan`): its plans satisfy their cones,
//! unilaterality and dynamics, checked here from the returned numbers alone;
//! infeasible plans and bad inputs are typed errors.

use crocus::plan::{CentroidalPlan, CentroidalProblem, ContactPlan, PlanError, Stance, Swing};

const FEET: [&str; 4] = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
const MASS: f64 = 2.5;

fn feet() -> Vec<String> {
    FEET.iter().map(|s| s.to_string()).collect()
}

/// Solo12's standing footholds (m).
fn footholds() -> [[f64; 3]; 4] {
    [
        [0.195, 0.147, 0.0],
        [0.195, -0.147, 0.0],
        [-0.195, 0.147, 0.0],
        [-0.195, -0.147, 0.0],
    ]
}

/// The original trot's contact schedule (300 knots of 10 ms; diagonal pairs,
/// FR+HL first), each foot stepping `step` m forward per swing.
fn trot(step: f64) -> ContactPlan {
    let swings = diagonal_swings(
        &[26..50, 96..120, 166..190, 235..259],
        &[61..85, 131..155, 201..224],
        step,
    );
    ContactPlan::from_swings(feet(), &footholds(), 300, 0.01, &swings).unwrap()
}

/// The swings of a trot: FR and HL together over `fr_hl`, FL and HR over `fl_hr`.
fn diagonal_swings(fr_hl: &[std::ops::Range<usize>], fl_hr: &[std::ops::Range<usize>], step: f64) -> Vec<Swing> {
    let swing = |foot, knots: &std::ops::Range<usize>| Swing {
        foot,
        knots: knots.clone(),
        step: [step, 0.0, 0.0],
    };
    let mut swings = Vec::new();
    for r in fr_hl {
        swings.extend([swing(1, r), swing(2, r)]);
    }
    for r in fl_hr {
        swings.extend([swing(0, r), swing(3, r)]);
    }
    swings
}

/// The largest dynamics residual of `p` (momentum units), recomputed from
/// its numbers: `l⁺ = l + dt(mg + Σf)`, `c⁺ = c + dt l⁺/m`,
/// `k⁺ = k + dt Σ(p − c) × f`.
fn dynamics_residual(plan: &ContactPlan, p: &CentroidalPlan, mass: f64, g: [f64; 3]) -> f64 {
    let dt = plan.dt();
    let mut worst = 0.0f64;
    for t in 0..plan.knots() {
        let (c, l, k) = (p.com[t], p.lmom[t], p.amom[t]);
        let mut f = [0.0; 3];
        let mut tau = [0.0; 3];
        for &s in plan.active(t) {
            let st = &plan.stances()[s];
            let fi = p.forces[t][st.foot];
            let r = [st.position[0] - c[0], st.position[1] - c[1], st.position[2] - c[2]];
            let ti = [
                r[1] * fi[2] - r[2] * fi[1],
                r[2] * fi[0] - r[0] * fi[2],
                r[0] * fi[1] - r[1] * fi[0],
            ];
            for a in 0..3 {
                f[a] += fi[a];
                tau[a] += ti[a];
            }
        }
        for a in 0..3 {
            let dl = p.lmom[t + 1][a] - l[a] - dt * (mass * g[a] + f[a]);
            let dc = p.com[t + 1][a] - c[a] - dt * p.lmom[t + 1][a] / mass;
            let dk = p.amom[t + 1][a] - k[a] - dt * tau[a];
            worst = worst.max(dl.abs()).max(dc.abs()).max(dk.abs());
        }
    }
    worst
}

#[test]
fn the_trot_plan_satisfies_its_cones_and_dynamics() {
    let plan = trot(0.173);
    let com0 = [0.0, 0.0, 0.22];
    let goal = [0.605, 0.0, 0.22];
    let mut problem = CentroidalProblem::new(plan.clone(), MASS, com0, goal).unwrap();
    problem.max_reach = Some(0.45);
    let p = problem.solve().unwrap();
    for (i, it) in p.iterations.iter().enumerate() {
        eprintln!(
            "{i:2} cost {:.6e} merit {:.6e} defect {:.3e} step {:.3e} Δ {:.1e} {} ({} QP iterations)",
            it.cost, it.merit, it.defect, it.step, it.trust_region, it.accepted, it.qp_iterations
        );
    }
    assert!(
        p.iterations.len() >= 2,
        "the torque linearisation needs more than one subproblem"
    );
    assert!(
        p.scp_defect <= problem.settings.defect_tol,
        "SCP defect {:.3e}",
        p.scp_defect
    );
    assert!(
        p.rollout_change < 1e-6,
        "rollout moved the CoM by {:.3e}",
        p.rollout_change
    );
    let mu = problem.friction;
    for t in 0..plan.knots() {
        for (foot, f) in p.forces[t].iter().enumerate() {
            if !plan.in_contact(t, foot) {
                assert_eq!(*f, [0.0; 3], "force off contact at knot {t}, foot {foot}");
                continue;
            }
            assert!(f[2] >= 0.0, "negative normal force {f:?} at knot {t}");
            let ft = (f[0] * f[0] + f[1] * f[1]).sqrt();
            assert!(
                ft <= mu * f[2] + 1e-9,
                "knot {t} foot {foot}: ‖f_t‖ {ft} > μ f_z {}",
                mu * f[2]
            );
        }
    }
    let r = dynamics_residual(&plan, &p, MASS, problem.gravity);
    assert!(r < 1e-10, "dynamics residual {r:.3e}");
    let n = plan.knots();
    for a in 0..3 {
        assert!((p.com[n][a] - goal[a]).abs() < 0.02, "final CoM {:?}", p.com[n]);
        assert!(p.lmom[n][a].abs() < 1e-7, "final momentum {:?}", p.lmom[n]);
    }
    // The feet carry the weight on average.
    let mean_fz: f64 = (0..n)
        .map(|t| p.forces[t].iter().map(|f| f[2]).sum::<f64>())
        .sum::<f64>()
        / n as f64;
    assert!(
        (mean_fz - MASS * 9.81).abs() < 0.05 * MASS * 9.81,
        "mean vertical force {mean_fz}"
    );
}

#[test]
fn a_foothold_out_of_reach_is_a_located_error() {
    let stance = |foot, start, end, x| Stance {
        foot,
        start,
        end,
        position: [x, 0.0, 0.0],
    };
    let two = vec!["A".to_string(), "B".to_string()];
    let plan = ContactPlan::new(two, 50, 0.01, vec![stance(0, 0, 30, 0.0), stance(1, 25, 50, 2.0)]).unwrap();
    let mut problem = CentroidalProblem::new(plan, MASS, [0.0, 0.0, 0.25], [0.3, 0.0, 0.25]).unwrap();
    problem.max_reach = Some(0.45);
    let e = problem.solve().unwrap_err();
    assert!(matches!(e, PlanError::OutOfReach { knot: 25, .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.starts_with("knot 25: the footholds of A and B are 2.000 m apart"),
        "{msg}"
    );
    problem.com0 = [0.0, 0.0, 0.5];
    let msg = problem.solve().unwrap_err().to_string();
    assert_eq!(
        msg,
        "knot 0: the initial CoM is 0.500 m from A, beyond the reach 0.45 m"
    );
}

/// Three footholds pairwise within twice the reach, but with no point within
/// the reach of all three (an equilateral triangle of side 1.9 r: its
/// circumradius is 1.1 r): the QP is infeasible, and the certificate points
/// at the knots where the three stand together.
#[test]
fn an_infeasible_plan_is_a_typed_error_naming_its_knots() {
    let r = 0.45;
    let side = 1.9 * r;
    let h = side * 3f64.sqrt() / 2.0;
    let pos = [[0.0, 0.0, 0.0], [side, 0.0, 0.0], [side / 2.0, h, 0.0]];
    let st = |foot: usize, start, end| Stance {
        foot,
        start,
        end,
        position: pos[foot],
    };
    let feet = vec!["A".to_string(), "B".to_string(), "C".to_string()];
    let plan = ContactPlan::new(feet, 100, 0.01, vec![st(0, 0, 100), st(1, 0, 20), st(2, 80, 100)]).unwrap();
    let mut problem =
        CentroidalProblem::new(plan.clone(), MASS, [side / 2.0, 0.05, 0.1], [side / 2.0, 0.1, 0.1]).unwrap();
    problem.max_reach = Some(r);
    problem.check_reach().unwrap();
    // Feasible as long as B has left before C lands (0.6 s on A alone to
    // move the CoM between the two lenses: its horizontal acceleration is at
    // most μg on average).
    problem.solve().unwrap();
    let plan = ContactPlan::new(
        problem.plan.feet().to_vec(),
        100,
        0.01,
        vec![st(0, 0, 100), st(1, 0, 85), st(2, 80, 100)],
    )
    .unwrap();
    problem.plan = plan;
    match problem.solve() {
        Err(PlanError::Infeasible { knots }) => {
            assert!(
                !knots.is_empty() && knots.iter().all(|k| (80..85).contains(k)),
                "{knots:?}"
            );
            let msg = PlanError::Infeasible { knots }.to_string();
            assert!(
                msg.starts_with("the plan is infeasible (certificate at knots 8"),
                "{msg}"
            );
        }
        other => panic!("expected an infeasibility, got {other:?}"),
    }
}

#[test]
fn bad_plans_and_numbers_are_input_errors() {
    let st = |foot, start, end| Stance {
        foot,
        start,
        end,
        position: [0.0; 3],
    };
    let two = || vec!["A".to_string(), "B".to_string()];
    let err = |r: Result<ContactPlan, PlanError>| match r {
        Err(PlanError::Input(m)) => m,
        other => panic!("expected an input error, got {other:?}"),
    };
    assert!(err(ContactPlan::new(two(), 10, 0.01, vec![st(2, 0, 5)])).contains("foot 2"));
    assert!(err(ContactPlan::new(two(), 10, 0.01, vec![st(0, 5, 12)])).contains("outside 0..10"));
    assert!(err(ContactPlan::new(two(), 10, 0.01, vec![st(0, 0, 6), st(0, 4, 9)])).contains("overlap"));
    assert!(err(ContactPlan::new(two(), 10, -0.01, vec![])).contains("dt"));
    let mut nan = st(1, 0, 5);
    nan.position[2] = f64::NAN;
    assert!(err(ContactPlan::new(two(), 10, 0.01, vec![nan])).contains("non-finite"));
    let plan = ContactPlan::new(two(), 10, 0.01, vec![st(0, 0, 10)]).unwrap();
    match CentroidalProblem::new(plan.clone(), -1.0, [0.0; 3], [0.0; 3]) {
        Err(PlanError::Input(m)) => assert!(m.contains("mass"), "{m}"),
        other => panic!("{other:?}"),
    }
    let mut p = CentroidalProblem::new(plan, 1.0, [0.0; 3], [0.0; 3]).unwrap();
    p.friction = 0.0;
    assert!(matches!(p.solve(), Err(PlanError::Input(m)) if m.contains("friction")));
}

/// Solo12 standing (the SRDF's posture): the model, `q0`, its feet and CoM.
fn solo12_standing() -> (
    std::sync::Arc<crocus::multibody::Model>,
    Vec<f64>,
    [[f64; 3]; 4],
    [f64; 3],
) {
    use crocus::multibody::{algorithms, from_urdf_file, srdf, Data, RootJoint};
    let root = env!("CARGO_MANIFEST_DIR");
    let m = from_urdf_file(format!("{root}/problems/robots/solo12.urdf"), RootJoint::FreeFlyer).unwrap();
    let postures = srdf::read_postures(&m, format!("{root}/problems/robots/solo12.srdf")).unwrap();
    let q0 = postures.iter().find(|(n, _)| n == "standing").unwrap().1.clone();
    let mut d = Data::new(&m);
    algorithms::forward_kinematics(&m, &mut d, &q0);
    algorithms::update_frame_placements(&m, &mut d);
    let feet = FEET.map(|f| {
        let p = d.oMf[m.frame_id(f).unwrap()].translation;
        [p.x, p.y, p.z]
    });
    let c = algorithms::center_of_mass(&m, &mut d, &q0);
    (std::sync::Arc::new(m), q0, feet, [c.x, c.y, c.z])
}

#[test]
fn the_whole_body_stage_follows_the_trot_plan() {
    use crocus::plan::{kinodynamic, whole_body, KinodynamicSettings, WholeBodySettings};
    let (robot, q0, feet_pos, com0) = solo12_standing();
    let mass: f64 = robot.inertias[1..].iter().map(|y| y.mass).sum();
    let swings = diagonal_swings(&[26..50, 96..120], std::slice::from_ref(&(61..85)), 0.08);
    let plan = ContactPlan::from_swings(feet(), &feet_pos, 140, 0.01, &swings).unwrap();
    let goal = [com0[0] + 0.12, com0[1], com0[2]];
    let mut problem = CentroidalProblem::new(plan.clone(), mass, com0, goal).unwrap();
    problem.max_reach = Some(0.45);
    let cp = problem.solve().unwrap();
    let wb = whole_body(&robot, &q0, &plan, &cp, &WholeBodySettings::default()).unwrap();
    eprintln!(
        "whole body: {} iterations, converged {}, CoM error {:.3e} m, stance error {:.3e} m, \
         momentum error {:.3e} (lin) {:.3e} (ang)",
        wb.iterations, wb.converged, wb.com_error, wb.stance_error, wb.lmom_error, wb.amom_error
    );
    assert!(wb.converged);
    assert!(wb.com_error < 1e-3, "CoM error {}", wb.com_error);
    assert!(wb.stance_error < 1e-3, "stance error {}", wb.stance_error);
    let peak = cp.lmom.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(wb.lmom_error < 1e-3 * peak.max(1.0) && wb.amom_error < 1e-3, "{wb:?}");
    // The kino-dynamic loop: here the first round already meets its tolerance.
    let kd = kinodynamic(&problem, &robot, &q0, &KinodynamicSettings::default()).unwrap();
    for (i, r) in kd.rounds.iter().enumerate() {
        eprintln!(
            "round {i}: {} SCP, {} FDDP iterations, momentum error {:.3e} (lin) {:.3e} (ang)",
            r.scp_iterations, r.fddp_iterations, r.lmom_error, r.amom_error
        );
    }
    assert!(kd.converged && kd.rounds.len() == 1, "{:?}", kd.rounds);
    let w = &kd.whole_body;
    eprintln!(
        "kino-dynamic: CoM error {:.3e} m, stance error {:.3e} m, momentum error {:.3e} {:.3e}",
        w.com_error, w.stance_error, w.lmom_error, w.amom_error
    );
}
