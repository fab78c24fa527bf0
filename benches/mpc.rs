//! One MPC tick on Solo12 (`crocus::mpc`): a window of 100 knots of the
//! tracking trot (`problems/solo12/trot_tracking.yaml`, 300 knots of 10 ms)
//! and of the FDDP trot of Table I (`problems/solo12/trot_3s.yaml`, 300
//! knots), one FDDP iteration, on one core (the knots evaluated serially),
//! warm-started from the previous tick's solution shifted.
//!
//! The measured state is the window's prediction with the base's vertical
//! velocity off by 1 cm/s, so every tick re-solves from a new state. The
//! ticks walk down the plan (0, 1, 2, …, wrapping to a fresh receding
//! horizon before the window runs past the plan's end; the set-up is not
//! timed). The real-time budget is one knot, 10 ms.
//!
//! `cargo bench --bench mpc`

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use crocus::mpc::{Mpc, MpcSettings};
use crocus::solver::{Fddp, Solver, SolverChoice, SolverOptions};

/// The receding horizon of `file` (N = 100, one iteration) warm-started
/// from FDDP's solution of the whole plan, and the number of ticks before
/// its window reaches the plan's end.
fn setup(file: &str) -> (impl Fn() -> Mpc, usize) {
    let mut plan = crocus::dsl::load(file).unwrap_or_else(|e| panic!("{e}"));
    plan.problem.set_parallel(false);
    let (xs, us) = plan.guess.clone().expect("a guess");
    let mut fddp = Fddp::new(plan.problem.clone());
    fddp.solve_from(&xs, &us, false).unwrap();
    let (xs, us) = (fddp.xs().to_vec(), fddp.us().to_vec());
    let problem = plan.problem;
    let settings = MpcSettings {
        horizon: 100,
        max_iter: 1,
        time_budget: None,
    };
    let ticks = problem.horizon() - settings.horizon + 1;
    let make = move || {
        Mpc::new(
            problem.clone(),
            (&xs, &us),
            SolverChoice::Fddp,
            SolverOptions::default(),
            &settings,
        )
        .unwrap()
    };
    (make, ticks)
}

fn tick(c: &mut Criterion, name: &str, file: &str) {
    let (make, ticks) = setup(file);
    let mut mpc = make();
    let mut x = mpc.policy().xs[0].to_vec();
    let nq = x.len() - 18;
    let mut t = 0;
    c.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut spent = Duration::ZERO;
            for _ in 0..iters {
                if t == ticks {
                    mpc = make();
                    x.copy_from_slice(&mpc.policy().xs[0]);
                    t = 0;
                }
                let start = Instant::now();
                let report = mpc.step(t, &x).unwrap();
                spent += start.elapsed();
                std::hint::black_box(report.cost);
                // The next measured state: the prediction, its base's vertical velocity off by 1 cm/s.
                x.copy_from_slice(&mpc.policy().xs[1]);
                x[nq + 2] += 0.01;
                t += 1;
            }
            spent
        })
    });
}

fn bench(c: &mut Criterion) {
    let root = env!("CARGO_MANIFEST_DIR");
    tick(
        c,
        "mpc/solo12_trot_tracking/N100_fddp_1iter",
        &format!("{root}/problems/solo12/trot_tracking.yaml"),
    );
    tick(
        c,
        "mpc/solo12_trot_3s/N100_fddp_1iter",
        &format!("{root}/problems/solo12/trot_3s.yaml"),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(10));
    targets = bench
}
criterion_main!(benches);
