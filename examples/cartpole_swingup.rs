//! A differential model integrated with semi-implicit Euler, solved by FDDP
//! from an infeasible guess (multiple shooting): the cart-pole swing-up.
//!
//! `cargo run --release --example cartpole_swingup`

use std::sync::Arc;

use crocus::action::integrator::Euler;
use crocus::action::toy::{CartPole, CartPoleParams, StateControlCost};
use crocus::problem::ShootingProblem;
use crocus::solver::{Fddp, Solver, Verbose};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = CartPoleParams::default();
    // Running cost: light tracking of the upright state, small force penalty.
    let running = CartPole::new(
        params,
        StateControlCost {
            x_ref: vec![0.0; 4],
            x_weights: vec![1e-2, 1e-2, 1e-3, 1e-3],
            u_weight: 1e-2,
        },
    )?;
    // Terminal cost: be upright and at rest.
    let terminal = CartPole::new(
        params,
        StateControlCost {
            x_ref: vec![0.0; 4],
            x_weights: vec![100.0, 100.0, 10.0, 10.0],
            u_weight: 0.0,
        },
    )?;
    let dt = 0.02;
    let running = Arc::new(Euler::new(running, dt)?);
    let terminal = Arc::new(Euler::new(terminal, dt)?);
    let x0 = vec![0.0, std::f64::consts::PI, 0.0, 0.0]; // hanging down
    let problem = ShootingProblem::new(x0, vec![running; 100], terminal)?;

    // An infeasible guess: the angle goes linearly from π to 0; the states
    // are not a rollout of the (zero) controls, so the guess has gaps.
    let (mut xs, us) = problem.zero_trajectory();
    let n = xs.len();
    for (i, x) in xs.iter_mut().enumerate() {
        x[1] = std::f64::consts::PI * (1.0 - i as f64 / (n - 1) as f64);
    }

    let mut fddp = Fddp::new(problem);
    fddp.options_mut().max_iter = 200;
    fddp.add_callback(Box::new(Verbose::new()));
    let report = fddp.solve_from(&xs, &us, false)?;
    let xt = fddp.xs().last().unwrap();
    println!("final angle {:.4} rad, feasible: {}", xt[1], fddp.is_feasible());
    assert!(report.converged());
    Ok(())
}
