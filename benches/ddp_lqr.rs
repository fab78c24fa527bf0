//! One DDP iteration on an LQR of Solo12's size (ndx = 36, nu = 12, T = 100),
//! split into its parts: derivatives, backward pass, forward pass.
//!
//! `cargo bench --bench ddp_lqr`; the per-knot figures are the reported time / 100.

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use crocus::action::toy::Lqr;
use crocus::problem::ShootingProblem;
use crocus::solver::{Ddp, Solver};

const NX: usize = 36;
const NU: usize = 12;
const T: usize = 100;

fn solver() -> Ddp {
    let m = Arc::new(Lqr::random(NX, NU, 42));
    let mut p = ShootingProblem::new(vec![0.1; NX], vec![m.clone(); T], m).unwrap();
    p.set_parallel(false);
    let (mut xs, us) = p.zero_trajectory();
    p.rollout(&us, &mut xs);
    let mut s = Ddp::new(p);
    s.set_candidate(&xs, &us, true).unwrap();
    s.calc_diff();
    s.backward_pass().unwrap();
    s
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("lqr_ndx36_nu12_T100");
    let mut s = solver();
    g.bench_function("backward_pass", |b| b.iter(|| s.backward_pass().unwrap()));
    g.bench_function("forward_pass", |b| b.iter(|| s.try_step(1.0)));
    g.bench_function("calc_diff", |b| b.iter(|| s.calc_diff()));
    let (xs, us) = (s.xs().to_vec(), s.us().to_vec());
    s.options_mut().max_iter = 1;
    g.bench_function("ddp_iteration", |b| b.iter(|| s.solve_from(&xs, &us, true).unwrap()));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
