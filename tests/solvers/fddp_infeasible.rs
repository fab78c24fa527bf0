//! FDDP from an infeasible guess on the nonlinear cart-pole: it closes the gaps,
//! converges, and reaches the cost DDP reaches from a feasible guess.

use crocus::bundled;
use crocus::solver::{Ddp, Fddp, Solver};

#[test]
fn fddp_closes_the_gaps_and_agrees_with_ddp() {
    let problem = bundled::cartpole();
    let (xs, us, feasible) = bundled::cartpole_guess(&problem);
    assert!(!feasible);
    let mut fddp = Fddp::new(problem);
    fddp.options_mut().max_iter = 300;
    let rf = fddp.solve_from(&xs, &us, false).unwrap();
    assert!(rf.converged(), "FDDP did not converge: {:?}", rf.status);
    assert!(
        rf.history[0].ffeas > 1e-2,
        "the guess has gaps: {}",
        rf.history[0].ffeas
    );
    assert!(fddp.is_feasible());
    // The final iterate is a rollout of its controls.
    let mut xr = fddp.xs().to_vec();
    let us_opt = fddp.us().to_vec();
    let mut p = fddp.into_problem();
    p.rollout(&us_opt, &mut xr);
    let xs_opt = {
        let mut fd = Fddp::new(bundled::cartpole());
        fd.options_mut().max_iter = 300;
        fd.solve_from(&xs, &us, false).unwrap();
        fd.xs().to_vec()
    };
    for (a, b) in xr.iter().zip(&xs_opt) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-9, "gaps remain: {x} vs {y}");
        }
    }
    // The pole is up at the end.
    let xt = xs_opt.last().unwrap();
    assert!(xt[1].abs() < 0.01, "final angle {}", xt[1]);

    // DDP from the feasible rollout of zero controls.
    let mut problem = bundled::cartpole();
    let (mut x0s, u0s) = problem.zero_trajectory();
    problem.rollout(&u0s, &mut x0s);
    let mut ddp = Ddp::new(problem);
    ddp.options_mut().max_iter = 300;
    let rd = ddp.solve_from(&x0s, &u0s, true).unwrap();
    assert!(rd.converged());
    let rel = (rd.cost - rf.cost).abs() / rd.cost;
    assert!(rel < 1e-7, "DDP {} vs FDDP {} (rel {rel:e})", rd.cost, rf.cost);
}
