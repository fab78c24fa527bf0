//! Box-FDDP against Crocoddyl 3.2.1's `SolverBoxFDDP`
//! (`tests/fixtures/crocoddyl_boxfddp.json`, from `tools/gen_boxfddp_fixture.py`):
//! the unicycle example with active control bounds and the Solo12 jump with
//! the URDF effort limits (inactive) and with 20 N·m leg torque limits
//! (active), iteration by iteration.

use std::sync::Arc;

use crocus::action::toy::Unicycle;
use crocus::gait::QuadrupedGait;
use crocus::linalg::Mat;
use crocus::multibody::{from_urdf_file, srdf, RootJoint};
use crocus::problem::ShootingProblem;
use crocus::solver::{BoxFddp, BoxQp, BoxQpOptions, Fddp, Solver, SolverOptions};
use crocus::state::StateMultibody;
use nalgebra::Vector3;
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    crocoddyl_version: String,
    cases: Vec<Case>,
    boxqp: Vec<serde_json::Value>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    problem: serde_json::Value,
    settings: Settings,
    converged: bool,
    iterations: usize,
    final_cost: f64,
    stop: f64,
    history: Vec<Row>,
    xs: Vec<Vec<f64>>,
    us: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct Settings {
    th_stop: f64,
    reg_min: f64,
    alphas: Vec<f64>,
}

#[derive(Deserialize)]
struct Row {
    iter: usize,
    cost: f64,
    stop: f64,
    preg: f64,
    step: f64,
    ffeas: f64,
}

fn fixture() -> Fixture {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/crocoddyl_boxfddp.json"
    ))
    .expect("fixture present");
    serde_json::from_str(&text).expect("fixture parses")
}

fn case(name: &str) -> Case {
    fixture()
        .cases
        .into_iter()
        .find(|c| c.name == name)
        .expect("case present")
}

/// Numbers, with "inf"/"-inf" for infinities.
fn nums(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| match x.as_str() {
            Some("inf") => f64::INFINITY,
            Some("-inf") => f64::NEG_INFINITY,
            _ => x.as_f64().unwrap(),
        })
        .collect()
}

fn matrix(v: &serde_json::Value) -> Mat<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(nums).collect();
    Mat::from_fn(rows.len(), rows.first().map_or(0, Vec::len), |i, j| rows[i][j])
}

#[test]
fn box_qp_matches_crocoddyl() {
    let f = fixture();
    let mut qp = BoxQp::new(6);
    let (mut worst_x, mut worst_inv): (f64, f64) = (0.0, 0.0);
    for (i, c) in f.boxqp.iter().enumerate() {
        *qp.options_mut() = match c["settings"].as_str().unwrap() {
            "box_fddp" => BoxQpOptions::box_fddp(),
            _ => BoxQpOptions::default(),
        };
        let o = qp.options();
        assert_eq!(o.max_iter as u64, c["maxiter"].as_u64().unwrap());
        assert_eq!(o.th_acceptstep, c["th_acceptStep"].as_f64().unwrap());
        assert_eq!(o.th_grad, c["th_grad"].as_f64().unwrap());
        assert_eq!(o.reg, c["reg"].as_f64().unwrap());
        let h = matrix(&c["H"]);
        let (q, lb, ub, x0) = (nums(&c["q"]), nums(&c["lb"]), nums(&c["ub"]), nums(&c["xinit"]));
        qp.solve(h.as_ref(), &q, &lb, &ub, &x0).unwrap();
        let x = nums(&c["x"]);
        for (a, b) in qp.x().iter().zip(&x) {
            worst_x = worst_x.max((a - b).abs());
            assert!((a - b).abs() < 1e-12, "box QP {i}: x {:?} vs Crocoddyl {x:?}", qp.x());
        }
        let idx = |k: &str| -> Vec<usize> {
            c[k].as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap() as usize)
                .collect()
        };
        assert_eq!(qp.free(), idx("free").as_slice(), "box QP {i}: free set");
        assert_eq!(qp.clamped(), idx("clamped").as_slice(), "box QP {i}: clamped set");
        let inv = qp.hff_inv();
        if qp.free().is_empty() {
            assert_eq!(inv.nrows(), 0);
            continue;
        }
        let reference = matrix(&c["Hff_inv"]);
        assert_eq!((inv.nrows(), inv.ncols()), (reference.nrows(), reference.ncols()));
        for a in 0..inv.nrows() {
            for b in 0..inv.ncols() {
                let d = (inv[(a, b)] - reference[(a, b)]).abs() / (1.0 + reference[(a, b)].abs());
                worst_inv = worst_inv.max(d);
                assert!(d < 1e-10, "box QP {i}: Hff_inv");
            }
        }
    }
    eprintln!(
        "{} box QPs: max |Δx| {worst_x:.1e}, max rel. |ΔHff⁻¹| {worst_inv:.1e}",
        f.boxqp.len()
    );
}

/// Tolerances of a comparison.
struct Tol {
    /// Relative, on the final cost.
    cost: f64,
    /// Relative, on the per-iteration costs.
    iteration_cost: f64,
    /// Relative (plus `stop_abs`), on the stopping criterion.
    stop: f64,
    stop_abs: f64,
    /// Absolute, on the final xs and us.
    traj: f64,
}

/// An initial guess `(xs, us)`.
type Guess<'a> = (&'a [Vec<f64>], &'a [Vec<f64>]);

/// Solves and compares with Crocoddyl: iteration count, per-iteration cost,
/// stop, regularisation and step, final cost and trajectory; the controls
/// must lie within `bounds(t)`.
fn compare(
    c: &Case,
    solver: &mut BoxFddp,
    guess: Option<Guess<'_>>,
    tol: &Tol,
    bounds: impl Fn(usize) -> Option<(Vec<f64>, Vec<f64>)>,
) {
    let name = &c.name;
    assert_eq!(solver.name(), "BoxFDDP");
    assert_eq!(solver.options().th_stop, c.settings.th_stop, "{name}: th_stop");
    assert_eq!(solver.options().reg_min, c.settings.reg_min, "{name}: reg_min");
    assert_eq!(solver.options().alphas, c.settings.alphas, "{name}: alphas");
    let report = match guess {
        Some((xs, us)) => solver.solve_from(xs, us, false).unwrap(),
        None => solver.solve().unwrap(),
    };
    let rel_cost = (report.cost - c.final_cost).abs() / c.final_cost.abs();
    eprintln!(
        "{name}: {} iterations (Crocoddyl {}), final cost {} (Crocoddyl {}, rel {rel_cost:.1e}), stop {:.3e} (Crocoddyl {:.3e})",
        report.iter, c.iterations, report.cost, c.final_cost, report.stop, c.stop
    );
    assert_eq!(report.converged(), c.converged, "{name}: convergence");
    assert_eq!(report.iter, c.iterations, "{name}: iterations");
    assert_eq!(report.history.len(), c.history.len(), "{name}: history length");
    let mut worst_cost: f64 = 0.0;
    let mut worst_stop: f64 = 0.0;
    for (ours, theirs) in report.history.iter().zip(&c.history) {
        let it = theirs.iter;
        assert_eq!(ours.iter, it);
        let rc = (ours.cost - theirs.cost).abs() / theirs.cost.abs();
        worst_cost = worst_cost.max(rc);
        if std::env::var("BOXFDDP_TRACE").is_ok() {
            eprintln!(
                "{name} iter {it}: cost rel {rc:.1e}, stop {} vs {}, step {} vs {}, preg {} vs {}",
                ours.stop, theirs.stop, ours.step, theirs.step, ours.preg, theirs.preg
            );
        }
        assert!(
            rc <= tol.iteration_cost || std::env::var("BOXFDDP_TRACE").is_ok(),
            "{name} iter {it}: cost {} vs {} (rel {rc:.1e})",
            ours.cost,
            theirs.cost
        );
        let ds = (ours.stop - theirs.stop).abs();
        worst_stop = worst_stop.max(ds / theirs.stop.abs());
        assert!(
            ds <= tol.stop * theirs.stop.abs() + tol.stop_abs,
            "{name} iter {it}: stop {} vs {}",
            ours.stop,
            theirs.stop
        );
        // (serde_json's float parsing may be off by an ulp: 9.999999999999999e-6 reads as 1e-5.)
        assert!(
            (ours.preg - theirs.preg).abs() <= 1e-15 * theirs.preg,
            "{name} iter {it}: preg {} vs {}",
            ours.preg,
            theirs.preg
        );
        assert_eq!(ours.step, theirs.step, "{name} iter {it}: step");
        assert!(
            (ours.ffeas - theirs.ffeas).abs() <= 1e-9 * (1.0 + theirs.ffeas),
            "{name} iter {it}: ffeas {} vs {}",
            ours.ffeas,
            theirs.ffeas
        );
    }
    assert!(rel_cost <= tol.cost, "{name}: final cost rel {rel_cost:e}");
    let mut worst_traj: f64 = 0.0;
    for (a, b) in solver.xs().iter().zip(&c.xs).chain(solver.us().iter().zip(&c.us)) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            worst_traj = worst_traj.max((x - y).abs());
        }
    }
    assert!(worst_traj <= tol.traj, "{name}: xs/us differ by {worst_traj:e}");
    let mut active = 0;
    for (t, u) in solver.us().iter().enumerate() {
        if let Some((lb, ub)) = bounds(t) {
            for i in 0..u.len() {
                assert!(
                    u[i] >= lb[i] && u[i] <= ub[i],
                    "{name}: u[{t}][{i}] = {} outside [{}, {}]",
                    u[i],
                    lb[i],
                    ub[i]
                );
                active += (u[i] == lb[i] || u[i] == ub[i]) as usize;
            }
        }
    }
    eprintln!(
        "{name}: worst rel. cost diff {worst_cost:.1e}, worst rel. stop diff {worst_stop:.1e}, max |Δxs|, |Δus| {worst_traj:.1e}, {active} controls at a bound"
    );
}

#[test]
fn fixture_is_from_crocoddyl_3_2_1() {
    assert_eq!(fixture().crocoddyl_version, "3.2.1");
}

fn unicycle_problem(c: &Case) -> (ShootingProblem, Vec<f64>, Vec<f64>) {
    let p = &c.problem;
    let (lb, ub) = (nums(&p["u_lb"]), nums(&p["u_ub"]));
    let w = nums(&p["cost_weights"]);
    let mut m = Unicycle::new().with_control_limits(lb.clone(), ub.clone()).unwrap();
    m.dt = p["dt"].as_f64().unwrap();
    m.cost_weights = [w[0], w[1]];
    let m = Arc::new(m);
    let t = p["T"].as_u64().unwrap() as usize;
    (
        ShootingProblem::new(nums(&p["x0"]), vec![m.clone(); t], m).unwrap(),
        lb,
        ub,
    )
}

fn check_unicycle(name: &str) {
    let c = case(name);
    let (p, lb, ub) = unicycle_problem(&c);
    let tol = Tol {
        cost: 1e-9,
        iteration_cost: 1e-9,
        stop: 1e-6,
        stop_abs: 1e-12,
        traj: 1e-7,
    };
    compare(&c, &mut BoxFddp::new(p), None, &tol, |_| Some((lb.clone(), ub.clone())));
}

#[test]
fn unicycle_symmetric_bounds_match_crocoddyl() {
    check_unicycle("unicycle_symmetric");
}

#[test]
fn unicycle_asymmetric_bounds_match_crocoddyl() {
    check_unicycle("unicycle_asymmetric");
}

#[test]
fn fddp_and_ddp_ignore_the_bounds() {
    // The same problem under FDDP: the unconstrained solution, with controls
    // outside the bounds (as Crocoddyl's FDDP, which ignores u_lb/u_ub).
    let c = case("unicycle_asymmetric");
    let (p, lb, ub) = unicycle_problem(&c);
    let mut s = Fddp::new(p);
    let r = s.solve().unwrap();
    assert!(r.converged());
    assert!(s.us().iter().any(|u| (0..2).any(|i| u[i] < lb[i] || u[i] > ub[i])));
    assert!(r.cost < c.final_cost);
}

/// The Solo12 jump of the shared references, built by the gait module, with
/// the leg effort limits optionally replaced (on the model, before the
/// problem is built, as the generator does on Pinocchio's `effortLimit`).
fn solo12_jump(effort: Option<f64>) -> (ShootingProblem, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots");
    let mut model = from_urdf_file(format!("{dir}/solo12.urdf"), RootJoint::FreeFlyer).unwrap();
    if let Some(e) = effort {
        for j in model.joints.iter_mut().skip(2) {
            j.effort.iter_mut().for_each(|v| *v = e);
        }
    }
    let postures = srdf::read_postures(&model, format!("{dir}/solo12.srdf")).unwrap();
    let mut x0 = postures.iter().find(|(n, _)| n == "standing").unwrap().1.clone();
    x0.extend(vec![0.0; model.nv]);
    let state = Arc::new(StateMultibody::new(Arc::new(model)));
    let g = QuadrupedGait::new(state, ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"], x0.clone()).unwrap();
    let gp = g.jumping(&x0, 0.15, Vector3::new(0.3, 0.0, 0.0), 1e-2, 10, 20).unwrap();
    let (xs, us) = gp.initial_guess(&g);
    (gp.build().unwrap(), xs, us)
}

/// `iteration_cost`: the first iterations of this problem amplify rounding
/// differences (crocus's FDDP on it, against Crocoddyl's: 2e-9 at iteration
/// 6, 1e-15 at the end); with the 20 N·m bounds the infeasible phase lasts
/// 16 iterations and the costs of its iterates agree to ~1e-6 only, before
/// the later iterations bring the difference back to ~1e-16.
fn check_solo12(name: &str, effort: Option<f64>, iteration_cost: f64, traj: f64) {
    let c = case(name);
    let (p, xs, us) = solo12_jump(effort);
    assert_eq!(p.horizon(), c.problem["T"].as_u64().unwrap() as usize);
    let x0 = nums(&c.problem["x0"]);
    assert!(p.x0().iter().zip(&x0).all(|(a, b)| (a - b).abs() < 1e-15));
    // The bounds of the contact knots: ∓ the effort limits of the leg joints.
    let (lb0, ub0) = p.node(0).control_limits().unwrap();
    assert_eq!(lb0, nums(&c.problem["u_lb_knot0"]).as_slice());
    assert_eq!(ub0, nums(&c.problem["u_ub_knot0"]).as_slice());
    let bounds: Vec<Option<(Vec<f64>, Vec<f64>)>> = (0..p.horizon())
        .map(|t| p.node(t).control_limits().map(|(l, u)| (l.to_vec(), u.to_vec())))
        .collect();
    let tol = Tol {
        cost: 1e-9,
        iteration_cost,
        stop: 1e-4,
        stop_abs: 1e-9,
        traj,
    };
    let mut s = BoxFddp::new(p);
    let t0 = std::time::Instant::now();
    compare(&c, &mut s, Some((&xs, &us)), &tol, |t| bounds[t].clone());
    eprintln!("{name}: {:.1} ms (informative)", t0.elapsed().as_secs_f64() * 1e3);
}

#[test]
fn solo12_jump_urdf_limits_match_crocoddyl() {
    check_solo12("solo12_jump_urdf", None, 1e-7, 1e-7);
}

#[test]
fn solo12_jump_20nm_limits_match_crocoddyl() {
    check_solo12("solo12_jump_effort20", Some(20.0), 3e-6, 1e-7);
}

#[test]
fn box_fddp_defaults_are_crocoddyls() {
    let c = case("unicycle_symmetric");
    let (p, _, _) = unicycle_problem(&c);
    let s = BoxFddp::new(p);
    assert_eq!(s.options(), &SolverOptions::box_fddp());
    assert_eq!(s.options().th_stop, 5e-5);
    let qp = s.box_qp_options();
    assert_eq!(
        (qp.max_iter, qp.th_acceptstep, qp.th_grad, qp.reg),
        (100, 0.1, 1e-5, 0.0)
    );
}
