//! The constrained SQP against mim-solvers' `SolverCSQP` (0.3.0, on
//! crocoddyl 3.2.1) on the same constrained Solo12 jump: Crocoddyl's `jump`
//! with ±2.7 N·m torque limits and the gait's linearised friction cones as
//! hard constraints (`tools/gen_csqp_fixture.py` →
//! `tests/fixtures/mim_csqp_solo12_jump.json`; ours:
//! `problems/solo12/jump_csqp.yaml`). The two methods stop differently
//! (CSQP's ADMM subproblems are inexact), so the test asks for the same
//! constraint satisfaction and the same final cost to 1e-4 relative.

use crocus::solver::{Solver, Sqp};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    final_cost: f64,
    max_abs_torque: f64,
    max_cone_row: f64,
    iterations: usize,
    seconds_per_iteration: f64,
}

/// The largest |τ| and the largest friction-cone facet row (`A f ≤ 0`) of the
/// problem's last evaluation, from the knots' constraint values.
fn margins(p: &crocus::problem::ShootingProblem) -> (f64, f64) {
    let (mut tau, mut cone) = (0.0f64, f64::NEG_INFINITY);
    for t in 0..p.horizon() {
        let n = p.node(t);
        let Some(l) = n.constraints() else { continue };
        for b in l.blocks() {
            let g = &n.data().g[b.rows()];
            if b.name.ends_with("_cone") {
                cone = cone.max(g[..4].iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v)));
            } else {
                tau = tau.max(g.iter().fold(0.0, |m, v| m.max(v.abs())));
            }
        }
    }
    (tau, cone)
}

#[test]
fn same_constraint_satisfaction_and_cost_as_mim_solvers_csqp() {
    let f: Fixture = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/mim_csqp_solo12_jump.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let p = crocus::dsl::load(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/jump_csqp.yaml")).unwrap();
    let (options, settings) = (p.solver_options(), p.sqp_settings());
    let (xs0, us0) = p.guess.clone().unwrap();
    let mut sqp = Sqp::with_settings(p.problem, options, settings);
    let start = std::time::Instant::now();
    let r = sqp.solve_from(&xs0, &us0, false).unwrap();
    let per_iteration = start.elapsed().as_secs_f64() / r.history.len() as f64;
    assert!(r.converged(), "{r:?}");
    let (xs, us) = (sqp.xs().to_vec(), sqp.us().to_vec());
    sqp.problem_mut().calc(&xs, &us);
    let (tau, cone) = margins(sqp.problem());
    eprintln!(
        "crocus SQP: cost {:.9}, {} iterations, max |τ| {tau:.9}, max cone row {cone:.2e}, {:.3} s/iteration\n\
         mim CSQP:   cost {:.9}, {} iterations, max |τ| {:.9}, max cone row {:.2e}, {:.3} s/iteration (recorded)",
        r.cost,
        r.history.len(),
        per_iteration,
        f.final_cost,
        f.iterations,
        f.max_abs_torque,
        f.max_cone_row,
        f.seconds_per_iteration
    );
    // Both satisfy the constraints (CSQP to its ADMM tolerance).
    assert!(tau <= 2.7 + 1e-7 && cone <= 1e-7, "crocus: |τ| {tau}, cone {cone}");
    assert!(f.max_abs_torque <= 2.7 + 1e-4 && f.max_cone_row <= 1e-4);
    // Both have active torque limits: the constraints matter.
    assert!(tau > 2.7 - 1e-6 && f.max_abs_torque > 2.7 - 1e-4);
    let rel = (r.cost - f.final_cost).abs() / f.final_cost.abs();
    assert!(rel <= 1e-4, "final costs differ by {rel:e} (relative)");
}
