//! The constrained SQP on Solo12: the trot and the jump with exact friction
//! cones (μ = 0.7) and ±2.7 N·m torque limits (`problems/solo12/*_constrained.yaml`).
//! The SQP's solution satisfies every constraint to its tolerance; FDDP on
//! the same problem (penalty costs only: it ignores constraints) violates
//! at least one of them, by the margin printed.

use crocus::solver::{Fddp, Solver, Sqp};

fn load(name: &str) -> crocus::dsl::Problem {
    let path = format!("{}/problems/solo12/{name}", env!("CARGO_MANIFEST_DIR"));
    crocus::dsl::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The largest torque and the largest friction-cone violation of a
/// solution, from the knots' constraint values.
fn margins(p: &mut crocus::problem::ShootingProblem, xs: &[Vec<f64>], us: &[Vec<f64>]) -> (f64, f64) {
    p.calc(xs, us);
    let (mut tau, mut cone) = (0.0f64, 0.0f64);
    for t in 0..p.horizon() {
        let n = p.node(t);
        let Some(l) = n.constraints() else { continue };
        for b in l.blocks() {
            let g = &n.data().g[b.rows()];
            match &b.kind {
                crocus::pieces::constraint::ConstraintKind::Bounds { .. } => {
                    tau = tau.max(g.iter().fold(0.0, |m, v| m.max(v.abs())));
                }
                k => cone = cone.max(k.violation(g)),
            }
        }
    }
    (tau, cone)
}

fn check(name: &str) {
    let p = load(name);
    let (options, settings) = (p.solver_options(), p.sqp_settings());
    let (xs0, us0) = p.guess.clone().expect("quasi-static guess");
    let mut sqp = Sqp::with_settings(p.problem, options, settings);
    let r = sqp
        .solve_from(&xs0, &us0, false)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(r.converged(), "{name}: {r:?}");
    let worst = sqp.constraint_violations().into_iter().fold(0.0, f64::max);
    assert!(
        worst <= 1e-7,
        "{name}: the SQP's solution violates a constraint by {worst:e}"
    );
    let (xs, us) = (sqp.xs().to_vec(), sqp.us().to_vec());
    let (tau, cone) = margins(sqp.problem_mut(), &xs, &us);
    assert!(
        tau <= 2.7 + 1e-7 && cone <= 1e-7,
        "{name}: SQP max |τ| = {tau}, cone violation {cone:e}"
    );

    let p = load(name);
    let mut fddp = Fddp::with_options(p.problem, crocus::solver::SolverOptions::default());
    let rf = fddp.solve_from(&xs0, &us0, false).unwrap();
    assert!(rf.converged());
    let (xs, us) = (fddp.xs().to_vec(), fddp.us().to_vec());
    let (tau_f, cone_f) = margins(fddp.problem_mut(), &xs, &us);
    eprintln!(
        "{name}: SQP cost {:.6} (max |τ| {tau:.4} N·m), FDDP cost {:.6} (max |τ| {tau_f:.4} N·m, cone violation {cone_f:.3e} N)",
        r.cost, rf.cost
    );
    assert!(
        tau_f > 2.7 + 1e-3 || cone_f > 1e-3,
        "{name}: FDDP with penalties satisfies the constraints too (max |τ| {tau_f}, cone violation {cone_f})"
    );
    // Enforcing them costs something: the constrained optimum is no better.
    assert!(r.cost >= rf.cost - 1e-6 * rf.cost.abs());
}

#[test]
fn jump_satisfies_cones_and_torque_limits_where_fddp_does_not() {
    check("jump_constrained.yaml");
}

#[test]
fn trot_satisfies_cones_and_torque_limits_where_fddp_does_not() {
    check("trot_constrained.yaml");
}
