//! Parity with Crocoddyl 3.2.1 on the four Solo12 reference problems
//! (`tests/fixtures/crocoddyl_solo12/`, from `tools/extract_solo12_reference.py`):
//! the problems are rebuilt knot by knot from Crocoddyl's own model
//! definitions, and every knot's cost at Crocoddyl's initial guess must equal
//! Crocoddyl's to 1e-9 relative.

use std::sync::Arc;

use crocus::action::integrator::Euler;
use crocus::action::multibody::{ContactFwdDynamics, ContactItem, ImpulseFwdDynamics};
use crocus::multibody::contact::{Contact, ContactKind};
use crocus::multibody::jacobians::ReferenceFrame;
use crocus::multibody::{from_urdf_file, RootJoint};
use crocus::pieces::activation::Activation;
use crocus::pieces::actuation::Actuation;
use crocus::pieces::cost::CostSum;
use crocus::pieces::residual::{CoMPosition, Control, FrameTranslation, FrictionConeResidual, StateResidual};
use crocus::problem::{ProblemBuilder, ShootingProblem};
use crocus::spatial::Se3;
use crocus::state::StateMultibody;
use nalgebra::Vector3;
use serde_json::Value;

use crate::common;

use common::{json_num as num, json_nums as nums, solo12_reference as load};

fn state() -> Arc<StateMultibody> {
    let m = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::FreeFlyer,
    )
    .unwrap();
    Arc::new(StateMultibody::new(Arc::new(m)))
}

fn reference_frame(s: &str) -> ReferenceFrame {
    match s {
        "LOCAL" => ReferenceFrame::Local,
        "WORLD" | "LOCAL_WORLD_ALIGNED" => ReferenceFrame::LocalWorldAligned,
        _ => panic!("unknown reference frame {s}"),
    }
}

fn costs(s: &Arc<StateMultibody>, pool: &[Value], refs: &Value, nu: usize) -> CostSum {
    let model = s.model();
    let mut sum = CostSum::new(model.nv, nu);
    for r in refs.as_array().unwrap() {
        let c = &pool[r.as_u64().unwrap() as usize];
        let (res, act) = (&c["residual"], &c["activation"]);
        let nr = res["nr"].as_u64().unwrap() as usize;
        let activation = match act["class"].as_str().unwrap() {
            "ActivationModelQuad" => Activation::Quad { nr },
            "ActivationModelWeightedQuad" => Activation::weighted_quad(nums(&act["weights"])).unwrap(),
            "ActivationModelQuadraticBarrier" => {
                assert_eq!(num(&act["beta"]), 1.0);
                Activation::quadratic_barrier(&nums(&act["lb"]), &nums(&act["ub"])).unwrap()
            }
            other => panic!("activation {other}"),
        };
        let frame = || model.frame_id(res["frame_name"].as_str().unwrap()).unwrap();
        let v3 = |v: &Value| {
            let x = nums(v);
            Vector3::new(x[0], x[1], x[2])
        };
        let name = c["name"].as_str().unwrap();
        let weight = num(&c["weight"]);
        let residual: Box<dyn crocus::pieces::residual::Residual> = match res["class"].as_str().unwrap() {
            "ResidualModelState" => Box::new(StateResidual::new(s.clone(), nums(&res["xref"])).unwrap()),
            "ResidualModelControl" => Box::new(Control::new(nums(&res["uref"]))),
            "ResidualModelCoMPosition" => Box::new(CoMPosition::new(v3(&res["cref"]))),
            "ResidualModelFrameTranslation" => Box::new(FrameTranslation::new(frame(), v3(&res["translation_ref"]))),
            "ResidualModelContactFrictionCone" => {
                let rows = res["cone"]["A"].as_array().unwrap().iter().map(nums).collect();
                Box::new(FrictionConeResidual::from_rows(frame(), rows))
            }
            other => panic!("residual {other}"),
        };
        sum.add_boxed(name, residual, activation, weight).unwrap();
        if !c["active"].as_bool().unwrap() {
            sum.set_active(name, false).unwrap();
        }
    }
    sum
}

fn contact_items(s: &StateMultibody, list: &Value) -> Vec<ContactItem> {
    list.as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let frame = s.model().frame_id(c["frame_name"].as_str().unwrap()).unwrap();
            let mut contact = Contact::new(frame, ContactKind::Point3D);
            if let Some(g) = c.get("gains") {
                let g = nums(g);
                let p = nums(&c["reference"]);
                contact = contact.with_baumgarte(
                    [g[0], g[1]],
                    Se3::new(nalgebra::Matrix3::identity(), Vector3::new(p[0], p[1], p[2])),
                );
            }
            ContactItem {
                name: c["name"].as_str().unwrap().into(),
                contact,
                frame: reference_frame(c["reference_frame"].as_str().unwrap()),
            }
        })
        .collect()
}

enum Knot {
    Contact(Arc<Euler<ContactFwdDynamics>>),
    Impulse(Arc<ImpulseFwdDynamics>),
}

fn knot(s: &Arc<StateMultibody>, pool: &[Value], d: &Value) -> Knot {
    let nu = d["nu"].as_u64().unwrap() as usize;
    let damping = num(&d["damping"]);
    match d["type"].as_str().unwrap() {
        "contact" => {
            let act = Actuation::floating_base(s.model()).unwrap();
            let m = ContactFwdDynamics::new(
                s.clone(),
                act,
                contact_items(s, &d["contacts"]),
                costs(s, pool, &d["costs"], nu),
                damping,
            )
            .unwrap();
            Knot::Contact(Arc::new(Euler::new(m, num(&d["dt"])).unwrap()))
        }
        _ => Knot::Impulse(Arc::new(
            ImpulseFwdDynamics::new(
                s.clone(),
                contact_items(s, &d["impulses"]),
                costs(s, pool, &d["costs"], 0),
                num(&d["r_coeff"]),
                damping,
            )
            .unwrap(),
        )),
    }
}

/// The reference problem rebuilt from Crocoddyl's definitions, with its initial guess.
fn problem(name: &str) -> (ShootingProblem, Vec<Vec<f64>>, Vec<Vec<f64>>, Value) {
    let r = load(name);
    let s = state();
    let pool = r["costs"].as_array().unwrap().clone();
    let defs: Vec<Knot> = r["definitions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| knot(&s, &pool, d))
        .collect();
    let index: Vec<usize> = r["knot_definition"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let x0 = nums(&r["x0"]);
    let mut b: ProblemBuilder = ShootingProblem::builder(x0.clone());
    let t = index.len() - 1;
    for &i in &index[..t] {
        b = match &defs[i] {
            Knot::Contact(m) => b.running(m.clone()),
            Knot::Impulse(m) => b.running(m.clone()),
        };
    }
    let p = match &defs[index[t]] {
        Knot::Contact(m) => b.terminal(m.clone()),
        Knot::Impulse(m) => b.terminal(m.clone()),
    }
    .unwrap();
    let us: Vec<Vec<f64>> = r["us_init"].as_array().unwrap().iter().map(nums).collect();
    let xs = vec![x0; t + 1];
    (p, xs, us, r)
}

fn check_initial_costs(name: &str) {
    let (mut p, xs, us, r) = problem(name);
    let total = p.calc(&xs, &us);
    let expected = nums(&r["knot_costs_at_init"]);
    assert_eq!(expected.len(), p.horizon() + 1);
    let mut worst: f64 = 0.0;
    for (k, e) in expected.iter().enumerate() {
        let got = common::knot(&p, k).data().cost;
        let rel = (got - e).abs() / e.abs().max(1.0);
        worst = worst.max(rel);
        assert!(
            rel < 1e-9,
            "{name}, knot {k} ({}): {got} vs Crocoddyl {e} (rel {rel:.2e})",
            p.node(k.min(p.horizon() - 1)).name()
        );
    }
    let initial = num(&r["initial_cost"]);
    let rel = (total - initial).abs() / initial;
    assert!(rel < 1e-9, "{name}: total {total} vs {initial}");
    eprintln!(
        "{name}: {} knots, worst knot-cost rel. error {worst:.1e}, total {total} (Crocoddyl {initial})",
        expected.len()
    );
}

#[test]
fn trot_initial_costs() {
    check_initial_costs("trot");
}

#[test]
fn trot_stock_initial_costs() {
    check_initial_costs("trot_stock");
}

#[test]
fn jump_initial_costs() {
    check_initial_costs("jump");
}

#[test]
fn swing_initial_costs() {
    check_initial_costs("swing");
}

fn check_solve(name: &str, solver: &str) {
    use crocus::solver::{Ddp, Fddp, Solver};
    let (p, xs, us, r) = problem(name);
    let mut s: Box<dyn Solver> = match solver {
        "DDP" => Box::new(Ddp::new(p)),
        _ => Box::new(Fddp::new(p)),
    };
    let t = std::time::Instant::now();
    let report = s.solve_from(&xs, &us, false).unwrap();
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let reference = &r["solvers"][solver];
    let expected = num(&reference["final_cost"]);
    // Crocoddyl's reference counts callback calls: iter + 1 at convergence.
    let iterations = reference["iterations"].as_u64().unwrap() as i64;
    let rel = (report.cost - expected).abs() / expected;
    eprintln!(
        "{name}/{solver}: {} iterations (Crocoddyl {}), cost {} (Crocoddyl {expected}, rel {rel:.1e}), stop {:.1e}, {ms:.1} ms (informative; see the benchmarks)",
        report.iter + 1,
        iterations,
        report.cost,
        report.stop
    );
    common::assert_matches_crocoddyl(&format!("{name}/{solver}"), &report, reference);
}

#[test]
fn trot_solves() {
    check_solve("trot", "DDP");
    check_solve("trot", "FDDP");
}

#[test]
fn trot_stock_solves() {
    check_solve("trot_stock", "DDP");
    check_solve("trot_stock", "FDDP");
}

#[test]
fn jump_solves() {
    check_solve("jump", "DDP");
    check_solve("jump", "FDDP");
}

#[test]
fn swing_solves() {
    check_solve("swing", "DDP");
    check_solve("swing", "FDDP");
}
