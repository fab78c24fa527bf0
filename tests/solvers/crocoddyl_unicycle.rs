//! DDP and FDDP on Crocoddyl's unicycle example, against the fixture that
//! `tools/gen_unicycle_fixture.py` produced with the PyPI `crocoddyl` 3.2.1.

use std::sync::Arc;

use crocus::action::toy::Unicycle;
use crocus::problem::ShootingProblem;
use crocus::solver::{Ddp, Fddp, Solver};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    crocoddyl_version: String,
    problem: ProblemDef,
    ddp: Run,
    fddp: Run,
}

#[derive(Deserialize)]
struct ProblemDef {
    #[serde(rename = "T")]
    horizon: usize,
    x0: Vec<f64>,
    dt: f64,
    cost_weights: Vec<f64>,
}

#[derive(Deserialize)]
struct Run {
    converged: bool,
    iterations: usize,
    final_cost: f64,
    history: Vec<Row>,
    xs: Vec<Vec<f64>>,
    us: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct Row {
    iter: usize,
    cost: f64,
    stop: f64,
    preg: f64,
    step: f64,
    ffeas: f64,
}

fn fixture() -> Fixture {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/unicycle_crocoddyl.json"
    ))
    .expect("fixture present");
    serde_json::from_str(&text).expect("fixture parses")
}

fn problem(f: &Fixture) -> ShootingProblem {
    let mut m = Unicycle::new();
    m.dt = f.problem.dt;
    m.cost_weights = [f.problem.cost_weights[0], f.problem.cost_weights[1]];
    let m = Arc::new(m);
    ShootingProblem::new(f.problem.x0.clone(), vec![m.clone(); f.problem.horizon], m).unwrap()
}

fn compare(name: &str, solver: &mut dyn Solver, run: &Run) {
    let report = solver.solve().unwrap();
    assert_eq!(report.converged(), run.converged, "{name}: convergence");
    assert_eq!(report.iter, run.iterations, "{name}: iterations");
    let rel = (report.cost - run.final_cost).abs() / run.final_cost.abs();
    assert!(
        rel < 1e-8,
        "{name}: final cost {} vs {} (rel {rel:e})",
        report.cost,
        run.final_cost
    );
    assert_eq!(report.history.len(), run.history.len(), "{name}: history length");
    for (ours, theirs) in report.history.iter().zip(&run.history) {
        assert_eq!(ours.iter, theirs.iter);
        assert!(
            (ours.cost - theirs.cost).abs() <= 1e-9 * theirs.cost.abs(),
            "{name} iter {}: cost",
            ours.iter
        );
        assert!(
            (ours.stop - theirs.stop).abs() <= 1e-6 * theirs.stop.abs() + 1e-12,
            "{name} iter {}: stop {} vs {}",
            ours.iter,
            ours.stop,
            theirs.stop
        );
        assert_eq!(ours.preg, theirs.preg, "{name} iter {}: preg", ours.iter);
        assert_eq!(ours.step, theirs.step, "{name} iter {}: step", ours.iter);
        assert!(
            (ours.ffeas - theirs.ffeas).abs() < 1e-12,
            "{name} iter {}: ffeas",
            ours.iter
        );
    }
    for (a, b) in solver.xs().iter().zip(&run.xs) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-7, "{name}: xs differ ({x} vs {y})");
        }
    }
    for (a, b) in solver.us().iter().zip(&run.us) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-7, "{name}: us differ ({x} vs {y})");
        }
    }
}

#[test]
fn fixture_is_from_crocoddyl_3_2_1() {
    assert_eq!(fixture().crocoddyl_version, "3.2.1");
}

#[test]
fn ddp_matches_crocoddyl_iteration_by_iteration() {
    let f = fixture();
    compare("DDP", &mut Ddp::new(problem(&f)), &f.ddp);
}

#[test]
fn fddp_matches_crocoddyl_iteration_by_iteration() {
    let f = fixture();
    compare("FDDP", &mut Fddp::new(problem(&f)), &f.fddp);
}
