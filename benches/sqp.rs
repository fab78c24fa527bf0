//! The constrained SQP on the Solo12 jump with ±2.7 N·m torque limits and
//! linearised friction cones (`problems/solo12/jump_csqp.yaml`), the problem
//! of the mim-solvers comparison (`tests/solvers/sqp_csqp.rs`): one full solve from
//! the quasi-static start, one thread. The number of iterations is printed
//! once, for the time per iteration, next to mim-solvers' `SolverCSQP`
//! figure recorded by `tools/gen_csqp_fixture.py`.
//!
//! `cargo bench --bench sqp`

use criterion::{criterion_group, criterion_main, Criterion};

use crocus::solver::{Solver, Sqp};

fn bench(c: &mut Criterion) {
    let p = crocus::dsl::load(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/jump_csqp.yaml")).unwrap();
    let (options, settings) = (p.solver_options(), p.sqp_settings());
    let (xs, us) = p.guess.clone().unwrap();
    let mut problem = p.problem;
    problem.set_parallel(false);
    let mut sqp = Sqp::with_settings(problem, options, settings);
    let iters = sqp.solve_from(&xs, &us, false).unwrap().history.len();
    let fixture: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/mim_csqp_solo12_jump.json"
        ))
        .unwrap(),
    )
    .unwrap();
    eprintln!(
        "sqp/solo12_jump_csqp/solve: {iters} iterations (QPs: {:?}); mim-solvers CSQP: {} iterations, {:.3} s per iteration",
        sqp.qp_iterations(),
        fixture["iterations"],
        fixture["seconds_per_iteration"].as_f64().unwrap_or(f64::NAN)
    );
    let mut g = c.benchmark_group("sqp");
    g.sample_size(10);
    g.bench_function("solo12_jump_csqp/solve", |b| {
        b.iter(|| sqp.solve_from(&xs, &us, false).unwrap().iter)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
