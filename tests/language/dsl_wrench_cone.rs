//! `residual: wrench_cone` in a problem file: Talos standing on both soles
//! (6D contacts, world-aligned wrenches, Crocoddyl's biped-example cone:
//! μ = 0.7, box [0.1, 0.05], the inner approximation, barrier weight 10),
//! then on its left sole with an explicit `activation: {barrier: cone}`, 8
//! facets and normal-force bounds. Each knot's cost equals that of the same
//! knot built in Rust (`ContactFwdDynamics` with `WrenchConeResidual`), and
//! the errors (a point contact, a bad sole, `cone` bounds on another
//! residual) point at the offending line.

use std::sync::Arc;

use crocus::action::integrator::Euler;
use crocus::action::multibody::{ContactFwdDynamics, ContactItem};
use crocus::action::ActionModel;
use crocus::dsl::Document;
use crocus::multibody::algorithms::{forward_kinematics, update_frame_placements};
use crocus::multibody::contact::{Contact, ContactKind};
use crocus::multibody::jacobians::ReferenceFrame;
use crocus::multibody::Data;
use crocus::pieces::activation::Activation;
use crocus::pieces::actuation::Actuation;
use crocus::pieces::cost::CostSum;
use crocus::pieces::residual::{WrenchCone, WrenchConeResidual};
use crocus::state::StateMultibody;
use nalgebra::Matrix3;

use crate::common::{random_vec, rng};

const SOLES: [&str; 2] = ["left_sole_link", "right_sole_link"];

fn yaml() -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    format!(
        "name: talos-wrench-cone
robot:
  urdf: {root}/tests/fixtures/erd/talos_reduced.urdf
  srdf: {root}/problems/robots/talos.srdf
  base: free_flyer
x0: half_sitting
dt: 0.01
contact: {{type: frame, force_frame: local_world_aligned, gains: [0, 30]}}
costs:
  wrenchCone: {{residual: wrench_cone, for_each: contact, mu: 0.7, box: [0.1, 0.05], inner: true, weight: 10}}
  wideCone:
    residual: wrench_cone
    frame: left_sole_link
    mu: 0.5
    box: [0.2, 0.1]
    facets: 8
    normal_force: [10, 2000]
    activation: {{barrier: cone}}
    weight: 3
  stateReg: {{residual: state, weight: 1}}
phases:
  - {{knots: 2, contacts: [left_sole_link, right_sole_link], costs: [wrenchCone]}}
  - {{knots: 2, contacts: [left_sole_link], costs: [wideCone]}}
terminal: {{contacts: [left_sole_link, right_sole_link], costs: [stateReg]}}
"
    )
}

/// The knot of `feet` in 6D contact with these cones `(foot, cone, weight)`,
/// as the problem file builds it: each contact's Baumgarte reference is its
/// placement at `x0`.
fn rust_knot(
    state: &Arc<StateMultibody>,
    x0: &[f64],
    feet: &[&str],
    cones: &[(&str, WrenchCone, f64)],
) -> Euler<ContactFwdDynamics> {
    let model = state.model();
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &x0[..model.nq]);
    update_frame_placements(model, &mut data);
    let items = feet
        .iter()
        .map(|n| {
            let f = model.frame_id(n).unwrap();
            ContactItem {
                name: n.to_string(),
                contact: Contact::new(f, ContactKind::Frame6D).with_baumgarte([0.0, 30.0], data.oMf[f]),
                frame: ReferenceFrame::LocalWorldAligned,
            }
        })
        .collect();
    let act = Actuation::floating_base(model).unwrap();
    let mut costs = CostSum::new(model.nv, act.nu());
    for (n, cone, weight) in cones {
        let f = model.frame_id(n).unwrap();
        costs
            .add(
                &format!("{n}_cone"),
                WrenchConeResidual::new(f, cone),
                Activation::quadratic_barrier(&cone.lb, &cone.ub).unwrap(),
                *weight,
            )
            .unwrap();
    }
    Euler::new(
        ContactFwdDynamics::new(state.clone(), act, items, costs, 0.0).unwrap(),
        0.01,
    )
    .unwrap()
}

#[test]
fn a_wrench_cone_problem_is_the_rust_built_one() {
    let dir = std::env::temp_dir().join(format!("crocus-wrench-{}", std::process::id()));
    let doc = Document::from_text(dir.join("talos.yaml"), yaml()).unwrap_or_else(|e| panic!("{e}"));
    let mut p = doc.build().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.problem.horizon(), 4);
    let model = p.model.clone().unwrap();
    let state = Arc::new(StateMultibody::new(model.clone()));
    let x0 = p.problem.x0().to_vec();
    let summary: Vec<Vec<String>> = p.phases.iter().map(|ph| ph.costs.clone()).collect();
    assert_eq!(
        summary[..2],
        [
            vec![
                "left_sole_link_wrenchCone".to_string(),
                "right_sole_link_wrenchCone".into()
            ],
            vec!["wideCone".to_string()]
        ]
    );
    let i = Matrix3::identity();
    let biped = WrenchCone::new(&i, 0.7, [0.1, 0.05], 4, true, 0.0, f64::INFINITY).unwrap();
    let wide = WrenchCone::new(&i, 0.5, [0.2, 0.1], 8, false, 10.0, 2000.0).unwrap();
    let both = rust_knot(
        &state,
        &x0,
        &SOLES,
        &[(SOLES[0], biped.clone(), 10.0), (SOLES[1], biped, 10.0)],
    );
    let left = rust_knot(&state, &x0, &SOLES[..1], &[(SOLES[0], wide, 3.0)]);
    let mut g = rng(41);
    let nu = model.nv - 6;
    for (k, rust) in [(0, &both), (1, &both), (2, &left), (3, &left)] {
        let mut x = x0.clone();
        for (e, d) in x[model.nq..].iter_mut().zip(random_vec(&mut g, model.nv, 0.5)) {
            *e += d;
        }
        let u = random_vec(&mut g, nu, 20.0);
        let node = p.problem.node_mut(k);
        node.calc(&x, &u);
        let from_file = node.data().cost;
        let (mut d, mut w) = (rust.create_data(), rust.create_workspace());
        rust.calc(&mut d, &mut w, &x, &u);
        assert!(d.cost > 1e-3, "knot {k}: the barrier is not active ({})", d.cost);
        assert!(
            (from_file - d.cost).abs() <= 1e-12 * d.cost,
            "knot {k}: the file's cost {from_file} vs the Rust-built {}",
            d.cost
        );
    }
}

#[test]
fn wrench_cone_errors_point_at_the_line() {
    let dir = std::env::temp_dir().join(format!("crocus-wrench-errors-{}", std::process::id()));
    let text = yaml();
    // (from, to, message, line of the error)
    let cases = [
        (
            "contact: {type: frame,",
            "contact: {type: point,",
            "the wrench cone needs a 6D contact, but 'left_sole_link' is a point (3D) contact here",
            10,
        ),
        ("box: [0.1, 0.05]", "box: [0.1]", "expected 2 numbers, found 1", 10),
        (
            "box: [0.2, 0.1]",
            "box: [0.2, -0.1]",
            "must be positive, found -0.1",
            15,
        ),
        ("facets: 8", "facets: 7", "7 facets", 16),
        ("normal_force: [10, 2000]", "normal_force: [10, 5]", "0 ≤ min ≤ max", 17),
        ("    box: [0.2, 0.1]\n", "", "the key 'box' is missing", 12),
        (
            "stateReg: {residual: state, weight: 1}",
            "stateReg: {residual: state, weight: 1, activation: {barrier: cone}}",
            "`cone` bounds are for friction- and wrench-cone residuals",
            20,
        ),
    ];
    for (from, to, want, line) in cases {
        let bad = text.replacen(from, to, 1);
        assert_ne!(bad, text, "{want}");
        let e = match Document::from_text(dir.join("bad.yaml"), bad).and_then(|d| d.build()) {
            Ok(_) => panic!("`{to}` was accepted"),
            Err(e) => e,
        };
        let pos = e.position.unwrap_or_else(|| panic!("{want}: no position in {e}"));
        assert!(e.message.contains(want), "{want}: {e}");
        assert_eq!(pos.line, line, "{want}: {e}");
    }
}
