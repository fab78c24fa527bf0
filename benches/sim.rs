//! The simulator's step on Solo12 (four penalty contacts, ABA with the
//! contact forces, dt = 1e-4 s): 1 000 steps of a PD stance from the
//! standing posture per iteration (the Monte Carlo of the trot takes
//! 2 × 2 × 500 runs of 30 000 steps).
//!
//! One sample of the trot study: DDP's policy for the 3 s trot
//! (`problems/solo12/trot_3s.yaml`) played back at 1 kHz on flat ground
//! to the end (30 000 steps; samples that fail stop early and cost less).
//!
//! `cargo bench --bench sim`

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use crocus::multibody::{from_urdf_file, RootJoint};
use crocus::report::Solution;
use crocus::sim::{play, PlaybackOptions, SimParams, Simulator, Terrain};
use crocus::solver::{Fddp, Solver};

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

    let p = crocus::dsl::load(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/trot_3s.yaml")).unwrap();
    let durations = p.knot_durations().unwrap();
    let (xs, us) = p.guess.clone().unwrap();
    let mut fddp = Fddp::new(p.problem);
    let report = fddp.solve_from(&xs, &us, false).unwrap();
    let solution = Solution::from_solver("trot_3s", &fddp, &report);
    let policy = solution.policy(&durations);
    sim.reset(&solution.xs[0][..model.nq], &solution.xs[0][model.nq..])
        .unwrap();
    let floor = sim.frame_position(model.frame_id("FL_FOOT").unwrap()).z;
    let terrain = Terrain { floor, blocks: vec![] };
    let options = PlaybackOptions {
        log_every: 0,
        ..PlaybackOptions::default()
    };
    let mut group = c.benchmark_group("sim/trot_sample");
    group.sample_size(10);
    group.bench_function("ddp_flat_3s", |b| {
        b.iter(|| {
            let mut sim = Simulator::new(model.clone(), &feet, terrain.clone(), SimParams::default()).unwrap();
            let log = play(&mut sim, &policy, &options).unwrap();
            assert!(log.diverged_at.is_none());
            log.knots_played()
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
