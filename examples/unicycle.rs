//! Crocoddyl's unicycle example in crocus: a model, a problem, a solver.
//!
//! `cargo run --release --example unicycle`

use std::sync::Arc;

use crocus::action::toy::Unicycle;
use crocus::problem::ShootingProblem;
use crocus::solver::{Ddp, Solver, Verbose};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // One immutable model, shared by the 20 running knots and the terminal knot.
    let model = Arc::new(Unicycle::new());
    let x0 = vec![-1.0, -1.0, 1.0];
    let problem = ShootingProblem::new(x0, vec![model.clone(); 20], model)?;

    let mut ddp = Ddp::new(problem);
    ddp.add_callback(Box::new(Verbose::new()));
    let report = ddp.solve()?;

    println!("converged: {}, cost: {:.6}", report.converged(), report.cost);
    println!("final state: {:?}", ddp.xs().last().unwrap());
    // The feedback policy: u = u_t − K_t (x ⊖ x_t).
    println!("‖K_0‖_F = {:.4}", ddp.K()[0].norm_l2());
    Ok(())
}
