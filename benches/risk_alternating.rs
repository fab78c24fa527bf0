//! The iterations of `benches/risk.rs` (FDDP, the exact risk-sensitive
//! recursion and the `whittle` one, Solo12 trot, one thread, the paper's
//! uniform noise, σ = 1e-6) measured alternately in one loop, so that each
//! starts with the others' data in cache, as after any change of solver:
//! prints the quartiles of each phase and the ratios of the medians of the
//! whole iterations to FDDP's. On a noisy machine this ratio is
//! steadier than the one of two separate criterion runs.
//!
//! `cargo bench --bench risk_alternating [-- ITERATIONS] [--block=B]`
//! (default 600 iterations, blocks of 1: strict alternation). With blocks of
//! tens of iterations each solver runs with its own data warm, as in a
//! solve and as in separate criterion runs; the blocks still interleave.

use std::time::Instant;

use crocus::bundled::solo12_gait;
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise};
use crocus::solver::{Fddp, RiskSensitive, RiskSensitiveWhittle};

fn quartiles(v: &mut [f64]) -> [f64; 3] {
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |f: f64| v[((v.len() - 1) as f64 * f) as usize];
    [q(0.25), q(0.5), q(0.75)]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let iterations: usize = args.iter().find_map(|a| a.parse().ok()).unwrap_or(600);
    let block: usize = args
        .iter()
        .find_map(|a| a.strip_prefix("--block=").and_then(|b| b.parse().ok()))
        .unwrap_or(1)
        .max(1);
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
    let mut rs = RiskSensitive::new(p, noise.clone(), 1e-6).expect("the noise fits");
    rs.set_candidate(&xs, &us, false).expect("the guess fits");
    let mut p = gp.build().expect("the bundled trot builds");
    p.set_parallel(false);
    let mut wh = RiskSensitiveWhittle::new(p, noise, 1e-6).expect("the noise fits");
    wh.set_candidate(&xs, &us, false).expect("the guess fits");
    // Blocks of `block` iterations of each solver in turn: 1 alternates
    // iteration by iteration (each starts with the other's data in cache);
    // a larger block lets each run warm, as in a solve, while the blocks
    // still interleave against the machine's drift.
    let warm = 20.min(iterations);
    let mut ms: [Vec<f64>; 12] = Default::default();
    let mut done = 0;
    while done < warm + iterations {
        let b = block.min(warm + iterations - done);
        for _ in 0..b {
            let t0 = Instant::now();
            fddp.calc_diff();
            let t1 = Instant::now();
            fddp.backward_pass().expect("FDDP's backward pass");
            let t2 = Instant::now();
            std::hint::black_box(fddp.try_step(1.0));
            let t3 = Instant::now();
            if done >= warm {
                for (k, (a, z)) in [(t0, t1), (t1, t2), (t2, t3), (t0, t3)].into_iter().enumerate() {
                    ms[[0, 1, 2, 6][k]].push((z - a).as_secs_f64() * 1e3);
                }
            }
        }
        for _ in 0..b {
            let t0 = Instant::now();
            rs.calc_diff();
            let t1 = Instant::now();
            rs.backward_pass().expect("the risk-sensitive backward pass");
            let t2 = Instant::now();
            std::hint::black_box(rs.try_step(1.0));
            let t3 = Instant::now();
            if done >= warm {
                for (k, (a, z)) in [(t0, t1), (t1, t2), (t2, t3), (t0, t3)].into_iter().enumerate() {
                    ms[[3, 4, 5, 7][k]].push((z - a).as_secs_f64() * 1e3);
                }
            }
        }
        for _ in 0..b {
            let t0 = Instant::now();
            wh.calc_diff();
            let t1 = Instant::now();
            wh.backward_pass().expect("the whittle backward pass");
            let t2 = Instant::now();
            std::hint::black_box(wh.try_step(1.0));
            let t3 = Instant::now();
            if done >= warm {
                for (k, (a, z)) in [(t0, t1), (t1, t2), (t2, t3), (t0, t3)].into_iter().enumerate() {
                    ms[[8, 9, 10, 11][k]].push((z - a).as_secs_f64() * 1e3);
                }
            }
        }
        done += b;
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
        "whittle calc_diff",
        "whittle filter+backward",
        "whittle try_step",
        "whittle iteration",
    ];
    println!("{iterations} iterations of each in alternating blocks of {block}, Solo12 trot, one thread (ms: p25 median p75)");
    let mut med = [0.0; 12];
    for (k, v) in ms.iter_mut().enumerate() {
        let [a, m, b] = quartiles(v);
        med[k] = m;
        println!("{:22} {a:8.3} {m:8.3} {b:8.3}", names[k]);
    }
    println!("ratio of the medians (risk / FDDP iteration): {:.3}", med[7] / med[6]);
    println!(
        "ratio of the medians (whittle / FDDP iteration): {:.3}",
        med[11] / med[6]
    );
}
