//! One iteration of the risk-sensitive solver against one of FDDP on the
//! Solo12 trot (125 knots), one thread: the derivatives (`calc_diff`), the
//! backward pass (for the risk-sensitive solver: the filter and the
//! augmented sweep) and a full-step rollout, at the quasi-static guess,
//! with the paper's uniform noise (Ω = 1e-6·I, full-state predictor with
//! Γ = 5e-3·I). The backward passes are also timed alone.
//!
//! `cargo bench --bench risk`

use criterion::{criterion_group, criterion_main, Criterion};

use crocus::bundled::solo12_gait;
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise};
use crocus::solver::{Fddp, RiskSensitive};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("risk");
    let (gait, gp) = solo12_gait("trot");
    let (xs, us) = gp.initial_guess(&gait);
    let mut p = gp.build().unwrap();
    p.set_parallel(false);
    let mut fddp = Fddp::new(p);
    fddp.set_candidate(&xs, &us, false).unwrap();
    let mut p = gp.build().unwrap();
    p.set_parallel(false);
    let (t, ndx) = (p.horizon(), p.ndx());
    let noise = Noise::with_measurement(
        t,
        Channel::isotropic("Ω", ndx, 1e-6).unwrap(),
        MeasurementForm::Predictor,
        Measurement::full_state(Channel::isotropic("Γ", ndx, 5e-3).unwrap()),
    );
    let mut rs = RiskSensitive::new(p, noise, 1e-6).unwrap();
    rs.set_candidate(&xs, &us, false).unwrap();
    g.bench_function("trot/fddp_iteration/1t", |b| {
        b.iter(|| {
            fddp.calc_diff();
            fddp.backward_pass().unwrap();
            fddp.try_step(1.0)
        })
    });
    g.bench_function("trot/risk_iteration/1t", |b| {
        b.iter(|| {
            rs.calc_diff();
            rs.backward_pass().unwrap();
            rs.try_step(1.0)
        })
    });
    fddp.calc_diff();
    rs.calc_diff();
    g.bench_function("trot/fddp_backward/1t", |b| b.iter(|| fddp.backward_pass().unwrap()));
    g.bench_function("trot/risk_filter_backward/1t", |b| {
        b.iter(|| rs.backward_pass().unwrap())
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
