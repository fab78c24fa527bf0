//! The risk-sensitive solver on the Solo12 single-leg swing (the problem of
//! `problems/solo12/swing.yaml`): at σ → 0 it is DDP, whatever the noise.
#![allow(non_snake_case)]

use crocus::linalg::Mat;
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise};
use crocus::solver::{Ddp, RiskSensitive, Solver};

fn swing() -> crocus::dsl::Problem {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/swing.yaml");
    crocus::dsl::load(path).unwrap_or_else(|e| panic!("{e}"))
}

/// The paper's uniform model: Ω = 1e-6·I, full-state measurement with
/// Γ = 5e-3·I (predictor form).
fn uniform(horizon: usize, ndx: usize) -> Noise {
    let process = Channel::isotropic("Ω", ndx, 1e-6).unwrap();
    let measurement = Measurement::full_state(Channel::isotropic("Γ", ndx, 5e-3).unwrap());
    Noise::with_measurement(horizon, process, MeasurementForm::Predictor, measurement)
}

fn max_diff_mat(a: &[Mat<f64>], b: &[Mat<f64>]) -> f64 {
    let mut m: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        for j in 0..x.ncols() {
            for i in 0..x.nrows() {
                m = m.max((x[(i, j)] - y[(i, j)]).abs() / y[(i, j)].abs().max(1.0));
            }
        }
    }
    m
}

fn max_diff_vec(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs() / q.abs().max(1.0)))
        .fold(0.0, f64::max)
}

/// σ = 1e-8 with the uniform noise reproduces DDP's gains and trajectory to
/// 1e-6: warm-started at DDP's solution it stays there, and from DDP's own
/// initial guess it converges to the same solution.
#[test]
fn small_sigma_reproduces_ddp_on_the_swing() {
    let p = swing();
    let (xs0, us0) = p.guess.clone().expect("a quasi-static guess");
    let (T, ndx) = (p.problem.horizon(), p.problem.ndx());
    let mut ddp = Ddp::new(p.problem);
    // Without regularisation (DDP's adds μ to Vxx too), and with the gains
    // of the returned trajectory (a solve's last gains are those of the
    // iterate before its last step).
    ddp.options_mut().reg_min = 0.0;
    let r = ddp.solve_from(&xs0, &us0, false).unwrap();
    assert!(r.converged());
    ddp.calc_diff();
    ddp.backward_pass().unwrap();
    for (what, warm) in [("from DDP's solution", true), ("from the quasi-static guess", false)] {
        let mut rs = RiskSensitive::new(swing().problem, uniform(T, ndx), 1e-8).unwrap();
        rs.options_mut().reg_min = 0.0;
        let report = if warm {
            rs.solve_from(ddp.xs(), ddp.us(), true)
        } else {
            rs.solve_from(&xs0, &us0, false)
        }
        .unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(report.converged(), "{what}: {report:?}");
        // The gains of the returned trajectory, as for DDP.
        rs.calc_diff();
        rs.backward_pass().unwrap();
        let dk = max_diff_mat(rs.K(), ddp.K());
        let dx = max_diff_vec(rs.xs(), ddp.xs());
        let du = max_diff_vec(rs.us(), ddp.us());
        eprintln!(
            "{what}: {} iterations; |ΔK| {dk:e}, |Δx| {dx:e}, |Δu| {du:e}",
            report.iter
        );
        assert!(dk < 1e-6, "{what}: gains differ by {dk:e}");
        assert!(dx < 1e-6 && du < 1e-6, "{what}: trajectory differs by {dx:e} / {du:e}");
    }
}

/// At σ = ±5e-5 with the uniform noise (σ of the order where the
/// expectation still exists for these costs) the solver converges, from
/// DDP's solution and from the quasi-static guess, to a stationary point of
/// the risk-sensitive model (its feed-forward steps vanish), which the
/// warm and cold starts agree on; the line search's merit accounts for the
/// risk (with the deterministic cost alone, the warm start stalls at DDP's
/// solution, the risk-sensitive step raising the cost by rounding only).
#[test]
fn moderate_sigma_converges_to_a_stationary_point() {
    let p = swing();
    let (xs0, us0) = p.guess.clone().expect("a quasi-static guess");
    let (T, ndx) = (p.problem.horizon(), p.problem.ndx());
    let mut ddp = Ddp::new(p.problem);
    assert!(ddp.solve_from(&xs0, &us0, false).unwrap().converged());
    for sigma in [5e-5, -5e-5] {
        let mut solutions = vec![];
        for warm in [true, false] {
            let mut rs = RiskSensitive::new(swing().problem, uniform(T, ndx), sigma).unwrap();
            let report = if warm {
                rs.solve_from(ddp.xs(), ddp.us(), true)
            } else {
                rs.solve_from(&xs0, &us0, false)
            }
            .unwrap_or_else(|e| panic!("σ = {sigma}, warm {warm}: {e}"));
            assert!(report.converged(), "σ = {sigma}, warm {warm}: {report:?}");
            rs.calc_diff();
            rs.backward_pass().unwrap();
            let kmax = rs.k().iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(kmax < 1e-4, "σ = {sigma}, warm {warm}: |k| = {kmax:e} at the solution");
            solutions.push(rs.us().to_vec());
        }
        let du = max_diff_vec(&solutions[0], &solutions[1]);
        assert!(du < 1e-5, "σ = {sigma}: warm and cold solutions differ by {du:e}");
    }
}
