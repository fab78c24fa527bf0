//! Solo12 reference problems (Crocoddyl's `trot`, `trot_stock`, `jump`,
//! `swing`): problem `calc` + `calc_diff` at the initial guess and one FDDP
//! solve, on one and two threads, for the ratios against Crocoddyl's figures
//! in the shared reference `results.md`. The number of iterations of each
//! solve is printed once, for the time per iteration.
//!
//! `cargo bench --bench solo12`

use criterion::{criterion_group, criterion_main, Criterion};
use crocus::bundled::solo12_gait;
use crocus::solver::{Fddp, Solver};

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut g = c.benchmark_group("solo12");
    for name in ["trot", "trot_stock", "jump", "swing"] {
        let (gait, gp) = solo12_gait(name);
        let (xs, us) = gp.initial_guess(&gait);
        for (threads, parallel) in [(1, false), (2, true)] {
            let mut p = gp.build().unwrap();
            p.set_parallel(parallel);
            // Runs on a pool worker, as the solvers do (rayon never injects from outside).
            g.bench_function(format!("{name}/calc+calc_diff/{threads}t"), |b| {
                b.iter(|| {
                    pool.install(|| {
                        p.calc(&xs, &us);
                        p.calc_diff(&xs, &us)
                    })
                })
            });
            let mut p = gp.build().unwrap();
            p.set_parallel(parallel);
            let mut s = Fddp::new(p);
            let iters = pool.install(|| s.solve_from(&xs, &us, false).unwrap().iter);
            // Crocoddyl's `results.md` counts callback calls: iterations + 1.
            eprintln!(
                "solo12/{name}/fddp_solve/{threads}t: {iters} iterations, {} evaluations (Crocoddyl's count)",
                iters + 1
            );
            g.bench_function(format!("{name}/fddp_solve/{threads}t"), |b| {
                b.iter(|| pool.install(|| s.solve_from(&xs, &us, false).unwrap().iter))
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
