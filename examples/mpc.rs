//! Model-predictive control over Solo12's tracking trot (the paper's Table I
//! setting, 300 knots of 10 ms): a window of 100 knots re-solved at every
//! knot from the state reached, one FDDP iteration per tick, warm-started
//! from the previous tick's solution shifted. The plant is the plan's own
//! knot dynamics, with no disturbance: MPC should then follow FDDP's
//! solution of the whole plan. Prints the time per tick and the distance to
//! that solution.
//!
//!     cargo run --release --example mpc

use crocus::mpc::{Mpc, MpcSettings};
use crocus::solver::{Fddp, Solver, SolverChoice, SolverOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // ANCHOR: setup
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/trot_tracking.yaml");
    let mut plan = crocus::dsl::load(file)?;
    plan.problem.set_parallel(false); // one core
    let (xs, us) = plan.guess.clone().ok_or("the file has a guess")?;
    // FDDP over the whole plan: the fixed policy, and the first window's warm start.
    let mut fddp = Fddp::new(plan.problem.clone());
    fddp.solve_from(&xs, &us, false)?;
    let mut plant = plan.problem.clone(); // the plan's knots, data of their own
    let settings = MpcSettings {
        horizon: 100,
        max_iter: 1,
        time_budget: None,
    };
    let (fx, fu) = (fddp.xs(), fddp.us());
    let mut mpc = Mpc::new(
        plan.problem,
        (fx, fu),
        SolverChoice::Fddp,
        SolverOptions::default(),
        &settings,
    )?;
    // ANCHOR_END: setup

    // ANCHOR: loop
    let horizon = plant.horizon();
    let mut x = plant.x0().to_vec();
    let (mut ms, mut converged, mut error) = (Vec::new(), 0, 0.0f64);
    let mut dx = vec![0.0; plant.ndx()];
    for t in 0..horizon {
        let tick = mpc.step(t, &x)?;
        ms.push(tick.seconds * 1e3);
        converged += usize::from(tick.converged);
        // The plant: x_{t+1} = f_t(x_t, u) with the policy's control at x_t.
        let knot = plant.node_mut(t);
        knot.calc(&x, &mpc.policy().us[0]);
        x.copy_from_slice(&knot.data().xnext);
        knot.state().diff(&fx[t + 1], &x, &mut dx);
        error = error.max(dx.iter().map(|v| v * v).sum::<f64>().sqrt());
    }
    // ANCHOR_END: loop

    ms.sort_by(f64::total_cmp);
    let at = |q: f64| ms[((ms.len() - 1) as f64 * q).round() as usize];
    println!(
        "{horizon} ticks of {} knots, {} FDDP iteration each: {:.2} ms per tick (median), {:.2} ms (p99); \
         {converged} ticks met the stopping test; largest distance to FDDP's plan ‖x ⊖ x̄‖ = {error:.2e}",
        settings.horizon,
        settings.max_iter,
        at(0.5),
        at(0.99),
    );
    Ok(())
}
