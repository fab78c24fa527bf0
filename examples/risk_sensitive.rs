//! The Solo12 single-leg swing (`problems/solo12/swing.yaml`) solved by DDP
//! and the risk-sensitive gains around DDP's solution with the paper's
//! uniform noise model (Ω = 1e-6·I process noise, the full state measured
//! with Γ = 5e-3·I, predictor form): one filter pass and one backward pass
//! at the trajectory, as a warm-started solve begins. Prints the impedance
//! schedules `|Kp|`, `|Kd|` (Frobenius norms of the position and velocity
//! columns of the gains) along the motion.
//!
//! `cargo run --release --example risk_sensitive [SIGMA]`

use crocus::linalg::Mat;
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise};
use crocus::solver::{Ddp, RiskSensitive, Solver};

/// `(|Kp|, |Kd|)`: Frobenius norms of `K[:, :nv]` and `K[:, nv:]`.
fn impedance(k: &Mat<f64>) -> (f64, f64) {
    crocus::report::impedance(k, k.ncols() / 2)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sigma: f64 = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(5e-5);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/swing.yaml");
    let p = crocus::dsl::load(path)?;
    let (xs, us) = p.guess.clone().ok_or("the swing has a quasi-static guess")?;
    let (horizon, ndx) = (p.problem.horizon(), p.problem.ndx());

    let mut ddp = Ddp::new(p.problem);
    let r = ddp.solve_from(&xs, &us, false)?;
    println!("DDP: {} iterations, cost {:.6e}", r.iter, r.cost);

    // The paper's uniform model (§IV).
    let noise = Noise::with_measurement(
        horizon,
        Channel::isotropic("Ω", ndx, 1e-6)?,
        MeasurementForm::Predictor,
        Measurement::full_state(Channel::isotropic("Γ", ndx, 5e-3)?),
    );
    let mut rs = RiskSensitive::new(crocus::dsl::load(path)?.problem, noise, sigma)?;
    rs.set_candidate(ddp.xs(), ddp.us(), true)?;
    rs.calc_diff();
    rs.backward_pass()?;
    println!(
        "risk-sensitive gains (σ = {sigma:e}): objective {:.6e} (deterministic cost {:.6e})",
        rs.objective(),
        rs.calc_diff()
    );
    println!(
        "{:>5} {:>10} {:>10} {:>10} {:>10}",
        "knot", "DDP |Kp|", "|Kd|", "risk |Kp|", "|Kd|"
    );
    for t in (0..horizon).step_by(5) {
        let (dp, dd) = impedance(&ddp.K()[t]);
        let (rp, rd) = impedance(&rs.K()[t]);
        if ddp.K()[t].nrows() > 0 {
            println!("{t:>5} {dp:>10.2} {dd:>10.2} {rp:>10.2} {rd:>10.2}");
        }
    }
    Ok(())
}
