//! Hard constraints in Rust: a planar double integrator (`x = (p, v)`,
//! `u = a`) with an acceleration box, a speed cone and a terminal equality,
//! solved by the constrained SQP. Run with
//! `cargo run --release --example constrained_lqr`.

use std::sync::Arc;

use crocus::action::toy::{Lqr, QuadraticCost};
use crocus::linalg::Mat;
use crocus::pieces::constraint::{ConstraintKind, ConstraintLayout};
use crocus::problem::ShootingProblem;
use crocus::solver::{Solver, Sqp};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // ANCHOR: model
    let dt = 0.1;
    let a = Mat::from_fn(4, 4, |i, j| {
        if i == j {
            1.0
        } else if j == i + 2 {
            dt
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(4, 2, |i, j| match (i, j) {
        (0, 0) | (1, 1) => 0.5 * dt * dt,
        (2, 0) | (3, 1) => dt,
        _ => 0.0,
    });
    // ½‖x − (2, 0, 0, 0)‖² + ½·0.1‖u‖²: drive to p = (2, 0).
    let q = Mat::from_fn(4, 4, |i, j| if i == j { 1.0 } else { 0.0 });
    let r = Mat::from_fn(2, 2, |i, j| if i == j { 0.1 } else { 0.0 });
    let cost = QuadraticCost::new(q, r, Mat::zeros(4, 2), vec![-2.0, 0.0, 0.0, 0.0], vec![0.0; 2])?;
    let plant = Lqr::new(a, b, vec![0.0; 4], cost)?;

    // Running knots: |a_i| ≤ 1 and the speed cone ‖v‖ ≤ 0.5·(1 + p_x),
    // i.e. g = (a_x, a_y, v_x, v_y, 1 + p_x) with the cone on its last three rows.
    let mut rows = ConstraintLayout::new();
    rows.push("accel", ConstraintKind::bounds(vec![-1.0; 2], vec![1.0; 2]))?;
    rows.push("speed", ConstraintKind::friction_cone(0.5, 0.0))?;
    let mut cx = Mat::zeros(5, 4);
    let mut cu = Mat::zeros(5, 2);
    (cu[(0, 0)], cu[(1, 1)]) = (1.0, 1.0);
    (cx[(2, 2)], cx[(3, 3)], cx[(4, 0)]) = (1.0, 1.0, 1.0);
    let running = plant
        .clone()
        .with_constraints(rows, cx, cu, vec![0.0, 0.0, 0.0, 0.0, 1.0])?;

    // Terminal knot: come to rest, v = 0 (an equality).
    let mut rest = ConstraintLayout::new();
    rest.push("rest", ConstraintKind::equality(vec![0.0; 2]))?;
    let mut cx = Mat::zeros(2, 4);
    (cx[(0, 2)], cx[(1, 3)]) = (1.0, 1.0);
    let terminal = plant.with_constraints(rest, cx, Mat::zeros(2, 2), vec![0.0; 2])?;
    // ANCHOR_END: model

    // ANCHOR: solve
    let running = Arc::new(running);
    let problem = ShootingProblem::new(vec![0.0; 4], vec![running; 30], Arc::new(terminal))?;
    let mut sqp = Sqp::new(problem);
    let report = sqp.solve()?;
    let (stationarity, gap, violation) = sqp.kkt();
    println!(
        "SQP: {:?} after {} iterations, cost {:.6}; KKT: stationarity {stationarity:.1e}, gaps {gap:.1e}, violation {violation:.1e}",
        report.status, report.iter, report.cost
    );
    // The policy u = ū − K (x − x̄) keeps the active constraints active.
    let k0 = &sqp.K()[0];
    println!(
        "u_0 = {:?}, K_0 row 0 = {:?}",
        sqp.us()[0],
        (0..4).map(|j| k0[(0, j)]).collect::<Vec<_>>()
    );
    let worst = sqp.constraint_violations().into_iter().fold(0.0, f64::max);
    println!("largest constraint violation of the solution: {worst:.1e}");
    // ANCHOR_END: solve
    assert!(report.converged() && worst < 1e-7);
    Ok(())
}
