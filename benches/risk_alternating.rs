//! The iterations of `benches/risk.rs` (FDDP and risk-sensitive, Solo12
//! trot, one thread, the paper's uniform noise) measured alternately in one
//! loop, so that each starts with the other's data in cache, as after any
//! change of solver: prints the quartiles of each phase and the ratio of
//! the medians of the whole iterations. On a noisy machine this ratio is
//! steadier than the one of two separate criterion runs.
//!
//! `cargo bench --bench risk_alternating [-- ITERATIONS]` (default 600)

use std::time::Instant;

use crocus::bundled::solo12_gait;
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise};
use crocus::solver::{Fddp, RiskSensitive};

fn quartiles(v: &mut [f64]) -> [f64; 3] {
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |f: f64| v[((v.len() - 1) as f64 * f) as usize];
    [q(0.25), q(0.5), q(0.75)]
}

fn main() {
    let iterations: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(600);
    let (gait, gp) = solo12_gait("trot");
    let (xs, us) = gp.initial_guess(&gait);
    let mut p = gp.build().expect("the bundled trot builds");
    p.set_parallel(false);
    let mut fddp = Fddp::new(p);
    fddp.set_candidate(&xs, &us, false).expect("the guess fits");
    let mut p = gp.build().expect("the bundled trot builds");
    p.set_parallel(false);
    let (t, ndx) = (p.horizon(), p.ndx());
    let noise = Noise::with_measurement(
        t,
        Channel::isotropic("Ω", ndx, 1e-6).expect("a covariance"),
        MeasurementForm::Predictor,
        Measurement::full_state(Channel::isotropic("Γ", ndx, 5e-3).expect("a covariance")),
    );
    let mut rs = RiskSensitive::new(p, noise, 1e-6).expect("the noise fits");
    rs.set_candidate(&xs, &us, false).expect("the guess fits");
    let warm = 20.min(iterations);
    let mut ms: [Vec<f64>; 8] = Default::default();
    for i in 0..warm + iterations {
        let t0 = Instant::now();
        fddp.calc_diff();
        let t1 = Instant::now();
        fddp.backward_pass().expect("FDDP's backward pass");
        let t2 = Instant::now();
        std::hint::black_box(fddp.try_step(1.0));
        let t3 = Instant::now();
        rs.calc_diff();
        let t4 = Instant::now();
        rs.backward_pass().expect("the risk-sensitive backward pass");
        let t5 = Instant::now();
        std::hint::black_box(rs.try_step(1.0));
        let t6 = Instant::now();
        if i < warm {
            continue;
        }
        let ts = [t0, t1, t2, t3, t4, t5, t6];
        for k in 0..6 {
            ms[k].push((ts[k + 1] - ts[k]).as_secs_f64() * 1e3);
        }
        ms[6].push((t3 - t0).as_secs_f64() * 1e3);
        ms[7].push((t6 - t3).as_secs_f64() * 1e3);
    }
    let names = [
        "fddp calc_diff",
        "fddp backward",
        "fddp try_step",
        "risk calc_diff",
        "risk filter+backward",
        "risk try_step",
        "fddp iteration",
        "risk iteration",
    ];
    println!("{iterations} alternating iterations, Solo12 trot, one thread (ms: p25 median p75)");
    let mut med = [0.0; 8];
    for (k, v) in ms.iter_mut().enumerate() {
        let [a, m, b] = quartiles(v);
        med[k] = m;
        println!("{:22} {a:8.3} {m:8.3} {b:8.3}", names[k]);
    }
    println!("ratio of the medians (risk / FDDP iteration): {:.3}", med[7] / med[6]);
}
