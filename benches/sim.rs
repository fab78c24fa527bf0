//! The simulator's step on Solo12 (four penalty contacts, ABA with the
//! contact forces, dt = 1e-4 s): 1 000 steps of a PD stance from the
//! standing posture per iteration (the Monte Carlo of the trot takes
//! 2 × 2 × 500 runs of 30 000 steps).
//!
//! `cargo bench --bench sim`

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use crocus::multibody::{from_urdf_file, RootJoint};
use crocus::sim::{SimParams, Simulator, Terrain};

fn bench(c: &mut Criterion) {
    let model = Arc::new(
        from_urdf_file(
            concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
            RootJoint::FreeFlyer,
        )
        .unwrap(),
    );
    let (_, x0) = crocus::bundled::solo12();
    let q0 = x0[..model.nq].to_vec();
    let v0 = vec![0.0; model.nv];
    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let mut sim = Simulator::new(model.clone(), &feet, Terrain::flat(), SimParams::default()).unwrap();
    let mut tau = vec![0.0; model.nv];
    c.bench_function("sim/solo12_stance/1000_steps", |b| {
        b.iter(|| {
            sim.reset(&q0, &v0).unwrap();
            for _ in 0..1000 {
                for j in 0..12 {
                    tau[6 + j] = 3.0 * (q0[7 + j] - sim.q()[7 + j]) - 0.1 * sim.v()[6 + j];
                }
                sim.step(&tau).unwrap();
            }
            sim.q()[2]
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
