//! The gait module rebuilds the four Solo12 reference problems of Crocoddyl
//! 3.2.1 from their parameters alone (standing posture from the SRDF):
//! quasi-static controls, every knot's cost at the initial guess, and the DDP
//! and FDDP solves are compared with Crocoddyl's
//! (`tests/fixtures/crocoddyl_solo12/`).

use std::sync::Arc;

use crocus::gait::{GaitProblem, QuadrupedGait};
use crocus::multibody::{from_urdf_file, srdf, RootJoint};
use crocus::solver::{Ddp, Fddp, Solver};
use crocus::state::StateMultibody;
use nalgebra::Vector3;

use crate::common;

use common::{json_num as num, json_nums as nums, solo12_reference as load};

fn gait() -> (QuadrupedGait, Vec<f64>) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots");
    let model = from_urdf_file(format!("{dir}/solo12.urdf"), RootJoint::FreeFlyer).unwrap();
    let postures = srdf::read_postures(&model, format!("{dir}/solo12.srdf")).unwrap();
    let q0 = postures.iter().find(|(n, _)| n == "standing").unwrap().1.clone();
    let mut x0 = q0;
    x0.extend(vec![0.0; model.nv]);
    let state = Arc::new(StateMultibody::new(Arc::new(model)));
    let g = QuadrupedGait::new(state, ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"], x0.clone()).unwrap();
    (g, x0)
}

fn build(name: &str, g: &QuadrupedGait, x0: &[f64]) -> GaitProblem {
    let dt = 1e-2;
    match name {
        "trot" => g.trotting(x0, 0.15, 0.1, dt, 25, 5, 2),
        "trot_stock" => g.trotting(x0, 0.15, 0.1, dt, 25, 5, 1),
        "jump" => g.jumping(x0, 0.15, Vector3::new(0.3, 0.0, 0.0), dt, 10, 20),
        _ => g.single_leg_swing(x0, 0, 0.08, 0.10, dt, 50, 5),
    }
    .unwrap()
}

fn check(name: &str) {
    let r = load(name);
    let (g, x0) = gait();
    let reference_x0 = nums(&r["x0"]);
    for (a, b) in x0.iter().zip(&reference_x0) {
        assert!((a - b).abs() < 1e-15, "{name}: x0 {x0:?} vs {reference_x0:?}");
    }
    let gp = build(name, &g, &x0);
    let mut p = gp.build().unwrap();
    let (xs, us) = gp.initial_guess(&g);
    // Quasi-static controls.
    let us_ref: Vec<Vec<f64>> = r["us_init"].as_array().unwrap().iter().map(nums).collect();
    assert_eq!(us.len(), us_ref.len(), "{name}: horizon");
    common::assert_quasi_static_controls(name, &us, &us_ref, |x, y| (x - y).abs() < 1e-9 * (1.0 + y.abs()));
    // Knot costs at the initial guess.
    let total = p.calc(&xs, &us_ref);
    let expected = nums(&r["knot_costs_at_init"]);
    for (k, e) in expected.iter().enumerate() {
        let got = common::knot(&p, k).data().cost;
        let rel = (got - e).abs() / e.abs().max(1.0);
        assert!(rel < 1e-9, "{name}, knot {k}: {got} vs Crocoddyl {e} (rel {rel:.2e})");
    }
    let initial = num(&r["initial_cost"]);
    assert!(
        (total - initial).abs() / initial < 1e-9,
        "{name}: total {total} vs {initial}"
    );
    // Solves from the gait's own initial guess.
    for solver in ["DDP", "FDDP"] {
        let problem = gp.build().unwrap();
        let mut s: Box<dyn Solver> = if solver == "DDP" {
            Box::new(Ddp::new(problem))
        } else {
            Box::new(Fddp::new(problem))
        };
        let report = s.solve_from(&xs, &us, false).unwrap();
        common::assert_matches_crocoddyl(&format!("{name}/{solver}"), &report, &r["solvers"][solver]);
    }
}

solo12_tests!(check);

/// A non-finite state gives NaN quasi-static controls (which the solver
/// reports as a typed error) instead of hanging in the SVD.
#[test]
fn quasi_static_at_a_non_finite_state_is_nan() {
    let (g, x0) = gait();
    let gp = build("swing", &g, &x0);
    let mut x = x0.clone();
    x[3..7].copy_from_slice(&[0.0; 4]); // a zero quaternion: NaN rotations
    x[0] = f64::NAN;
    let us = g.quasi_static(&gp.knots[..3], &x);
    assert_eq!(us.len(), 3);
    for u in &us {
        assert_eq!(u.len(), 12);
        assert!(u.iter().all(|v| v.is_nan()), "{u:?}");
    }
    // At a finite state the same call gives finite controls.
    let us = g.quasi_static(&gp.knots[..3], &x0);
    assert!(us.iter().flatten().all(|v| v.is_finite()));
}
