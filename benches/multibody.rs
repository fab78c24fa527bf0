//! Multibody algorithms on Solo12 (free-flyer, nq = 19, nv = 18), for the
//! ratios against Pinocchio's figures in the shared reference `results.md`.
//!
//! `cargo bench --bench multibody`

use criterion::{criterion_group, criterion_main, Criterion};
use crocus::multibody::algorithms::{aba, crba, forward_kinematics, rnea, update_frame_placements};
use crocus::multibody::configuration;
use crocus::multibody::derivatives::{aba_derivatives, rnea_derivatives, DerivativeData};
use crocus::multibody::jacobians::{compute_joint_jacobians, compute_minverse};
use crocus::multibody::{from_urdf_file, Data, RootJoint};

fn bench(c: &mut Criterion) {
    let m = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::FreeFlyer,
    )
    .unwrap();
    let mut d = Data::new(&m);
    let mut dd = DerivativeData::new(&m);
    let dv: Vec<f64> = (0..m.nv).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut q = vec![0.0; m.nq];
    configuration::integrate(&m, &m.neutral(), &dv, &mut q);
    let v: Vec<f64> = (0..m.nv).map(|i| (i as f64 * 0.71).cos()).collect();
    let a: Vec<f64> = (0..m.nv).map(|i| (i as f64 * 1.3).sin()).collect();
    let mut g = c.benchmark_group("solo12");
    g.bench_function("rnea", |b| b.iter(|| rnea(&m, &mut d, &q, &v, &a)[0]));
    g.bench_function("aba", |b| b.iter(|| aba(&m, &mut d, &q, &v, &a)[0]));
    g.bench_function("crba", |b| b.iter(|| crba(&m, &mut d, &q)[(0, 0)]));
    g.bench_function("rnea_derivatives", |b| {
        b.iter(|| rnea_derivatives(&m, &mut d, &mut dd, &q, &v, &a))
    });
    g.bench_function("aba_derivatives", |b| {
        b.iter(|| aba_derivatives(&m, &mut d, &mut dd, &q, &v, &a).unwrap())
    });
    g.bench_function("minverse", |b| b.iter(|| compute_minverse(&m, &mut d, &q).unwrap()));
    g.bench_function("fk", |b| b.iter(|| forward_kinematics(&m, &mut d, &q)));
    g.bench_function("fk_and_frames", |b| {
        b.iter(|| {
            forward_kinematics(&m, &mut d, &q);
            update_frame_placements(&m, &mut d);
        })
    });
    g.bench_function("joint_jacobians", |b| {
        b.iter(|| compute_joint_jacobians(&m, &mut d, &q))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
