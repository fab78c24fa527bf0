//! The kino-dynamic planner on the bundled 3 s Solo12 trot
//! (`problems/plans/solo12_trot.yaml`): the centroidal plan alone, and the
//! whole loop (centroidal plan, then whole-body motion).
//!
//! `cargo bench --bench plan`

use criterion::{criterion_group, criterion_main, Criterion};

use crocus::dsl::plan_file::read_plan;
use crocus::plan::kinodynamic;

fn bench(c: &mut Criterion) {
    let f = read_plan(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/plans/solo12_trot.yaml")).unwrap();
    let mut g = c.benchmark_group("plan");
    g.sample_size(10);
    g.bench_function("solo12_trot/centroidal", |b| b.iter(|| f.problem.solve().unwrap().cost));
    g.bench_function("solo12_trot/kinodynamic", |b| {
        b.iter(|| {
            kinodynamic(&f.problem, &f.robot, &f.q0, &f.settings)
                .unwrap()
                .rounds
                .len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
