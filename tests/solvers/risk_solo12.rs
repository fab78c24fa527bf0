//! The risk-sensitive solver on the Solo12 single-leg swing (the problem of
//! `problems/solo12/swing.yaml`): at σ → 0 it is DDP, whatever the noise.
#![allow(non_snake_case)]

use crocus::linalg::Mat;
use crocus::noise::contact::{landing_window, ContactModel, ContactNoise, FootVariances, KnotContacts};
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

/// The per-knot contacts of a built problem and the knot of the planned touch-down.
fn plan(p: &crocus::dsl::Problem) -> (Vec<KnotContacts>, usize) {
    let plan = p.contact_plan().expect("a multibody problem");
    assert_eq!(plan.len(), p.problem.horizon());
    (plan, p.first_touchdown().expect("the swing lands"))
}

/// `|Kp|` (Frobenius norm of the position columns) at a knot.
fn kp(k: &Mat<f64>) -> f64 {
    let nv = k.ncols() / 2;
    (0..nv)
        .flat_map(|j| (0..k.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| k[(i, j)] * k[(i, j)])
        .sum::<f64>()
        .sqrt()
}

/// Process noise `omega`·I and the full state measured with Γ_fs = 5e-3·I
/// plus the Contact model of eq. (24) with `foot` on `schedule` (predictor
/// form), along DDP's solution.
fn contact_noise(
    ddp: &Ddp,
    model: &crocus::multibody::Model,
    schedule: &[KnotContacts],
    omega: f64,
    foot: FootVariances,
) -> Noise {
    let (T, ndx) = (ddp.problem().horizon(), ddp.problem().ndx());
    let full = Channel::isotropic("Γ_fs", ndx, 5e-3).unwrap();
    let ms = ContactNoise::new(full, ContactModel::Contact(foot))
        .measurements(model, &ddp.xs()[..T], schedule)
        .unwrap();
    Noise {
        process: vec![Channel::isotropic("Ω", ndx, omega).unwrap(); T],
        measurement: Some((MeasurementForm::Predictor, ms)),
        initial: Channel::none(ndx),
    }
}

/// DDP's solution of the swing, the multibody model, the landing window
/// (from the apex to 4 knots after touch-down) and the touch-down knot.
fn landing_at_ddp() -> (Ddp, std::sync::Arc<crocus::multibody::Model>, Vec<KnotContacts>, usize) {
    let p = swing();
    let (xs0, us0) = p.guess.clone().unwrap();
    let (plan, touchdown) = plan(&p);
    let schedule = landing_window(&plan, 4);
    let model = p.model.clone().unwrap();
    let mut ddp = Ddp::new(p.problem);
    assert!(ddp.solve_from(&xs0, &us0, false).unwrap().converged());
    (ddp, model, schedule, touchdown)
}

/// One risk-sensitive pass (filter and backward) at DDP's solution with
/// risk sensitivity `sigma`, process noise `omega`·I and the full state
/// measured with Γ_fs = 5e-3·I plus the Contact model of eq. (24) with
/// `foot` on `schedule` (predictor form): `|Kp|` at the knot before
/// `touchdown`, and the objective.
fn contact_pass(
    ddp: &Ddp,
    model: &crocus::multibody::Model,
    schedule: &[KnotContacts],
    touchdown: usize,
    omega: f64,
    sigma: f64,
    foot: FootVariances,
) -> (f64, f64) {
    let noise = contact_noise(ddp, model, schedule, omega, foot);
    let mut rs = RiskSensitive::new(swing().problem, noise, sigma).unwrap();
    rs.set_candidate(ddp.xs(), ddp.us(), true).unwrap();
    rs.calc_diff();
    rs.backward_pass().unwrap();
    (kp(&rs.K()[touchdown - 1]), rs.objective())
}

/// The paper's sign test for process noise on the swing (Ponton et al.;
/// paper §IV): more process noise raises the stiffness `|Kp|` at the
/// planned touch-down. Gains of one risk-sensitive backward pass around
/// DDP's solution, σ = 5e-5, full-state predictor with Γ = 5e-3·I, and the
/// Contact model of eq. (24) active from the swing's apex to 4 knots after
/// touch-down (its schedule and measurements built from the problem's
/// phases).
#[test]
fn process_noise_stiffens_the_landing() {
    let p = swing();
    let (xs0, us0) = p.guess.clone().unwrap();
    let (plan, touchdown) = plan(&p);
    let schedule = landing_window(&plan, 4);
    // The swing foot is uncertain from the apex (knot 30) through touch-down.
    let fl = p.model.as_ref().unwrap().frame_id("FL_FOOT").unwrap();
    assert!(schedule[30..touchdown].iter().all(|k| k.swing == [fl]));
    assert!(
        schedule[..29].iter().all(|k| k.swing.is_empty()),
        "nothing during lift-off"
    );
    let model = p.model.clone().unwrap();
    let mut ddp = Ddp::new(p.problem);
    assert!(ddp.solve_from(&xs0, &us0, false).unwrap().converged());
    let gains = |omega: f64| contact_pass(&ddp, &model, &schedule, touchdown, omega, 5e-5, FootVariances::paper()).0;
    let (base, stiff) = (gains(1e-6), gains(1e-4));
    let ddp_kp = kp(&ddp.K()[touchdown - 1]);
    assert!(
        stiff > base * 1.01,
        "process noise: |Kp| {base} → {stiff} (DDP {ddp_kp})"
    );
}

/// The sign of σ decides the direction (paper eq. 8: the objective is the
/// mean plus σ/2 times the variance of the cost, to first order): with the
/// paper's uniform noise, a risk-seeking solve (σ = −0.1, converged from
/// DDP's solution) softens the landing, `|Kp|` at the knot before the
/// planned touch-down halved, while a risk-averse one (σ = 1e-3, near the
/// breakdown) stiffens it by about 1 %.
#[test]
fn risk_seeking_softens_the_landing() {
    let p = swing();
    let (xs0, us0) = p.guess.clone().unwrap();
    let (_, touchdown) = plan(&p);
    let (T, ndx) = (p.problem.horizon(), p.problem.ndx());
    let mut ddp = Ddp::new(p.problem);
    assert!(ddp.solve_from(&xs0, &us0, false).unwrap().converged());
    let ddp_kp = kp(&ddp.K()[touchdown - 1]);
    let solve = |sigma: f64| {
        let mut rs = RiskSensitive::new(swing().problem, uniform(T, ndx), sigma).unwrap();
        let r = rs.solve_from(ddp.xs(), ddp.us(), true).unwrap();
        assert!(r.converged(), "σ = {sigma}: {r:?}");
        kp(&rs.K()[touchdown - 1])
    };
    let (seeking, averse) = (solve(-0.1), solve(1e-3));
    assert!(seeking < 0.6 * ddp_kp, "σ = −0.1: |Kp| {seeking} vs DDP {ddp_kp}");
    assert!(averse > ddp_kp * 1.005, "σ = 1e-3: |Kp| {averse} vs DDP {ddp_kp}");
}

/// The contact uncertainty (Γ_c, a measurement noise) moves the gains
/// only at second order in σ at a stationary, feasible nominal (DDP's
/// solution). In `z = (δx, e)` the measurement noise enters as
/// `L_γ = [0; −Y]`, moving the estimate but not the true state, and at
/// σ = 0 an error of the estimate alone costs nothing to first order
/// (`Qu = 0`): `S_{xe} = 0`, `s_e = 0`, so `S'L_γ = [0; −NY]` and the
/// first-order term of the expectation reaches only the e–e block, which
/// the gains `K = Quu⁻¹Qux` do not read.
///
/// One pass with Ω = 1e-4·I, Γ_fs = 5e-3·I, the Contact model of eq. (24)
/// from the apex to 4 knots after touch-down, Γ_c × 0 against × 1e6 of the
/// paper's: (a) at σ = 0 `|Kp|` before touch-down (122.058) does not see
/// Γ_c (the separation principle; measured: bit-identical); (b) the change
/// is even in σ (measured 1.744e-6 at σ = 2.5e-6 against 1.709e-6 at
/// −2.5e-6, 7.049e-6 against 6.765e-6 at ±5e-6: 2.1 % and 4.1 % apart,
/// the σ³ term), where a first-order term would split them apart;
/// (c) doubling σ multiplies it by 4 (measured 4.04 and 3.96), not 2; the
/// changes are 1.4e-8 relative or more, 10⁴ times the 1e-12 allowed in (a)
/// (the round-off measured by perturbing Ω and Γ_fs by an ulp is 3e-14).
/// (d) The objective does see Γ_c: it rises by 3 % at every σ.
#[test]
fn contact_uncertainty_moves_the_gains_at_second_order() {
    let (ddp, model, schedule, touchdown) = landing_at_ddp();
    // `|Kp|` without contact uncertainty and its change with Γ_c × 1e6.
    let change = |sigma: f64| {
        let pass = |scale: f64| {
            let foot = FootVariances::isotropic(5e-4 * scale, 1e-4 * scale);
            contact_pass(&ddp, &model, &schedule, touchdown, 1e-4, sigma, foot)
        };
        let ((k0, j0), (k, j)) = (pass(0.0), pass(1e6));
        assert!(j > j0 * 1.02, "σ = {sigma}: objective {j0} → {j} with Γ_c × 1e6");
        (k0, k - k0)
    };
    let (k0, d0) = change(0.0);
    assert!(d0.abs() <= 1e-12 * k0, "σ = 0: Γ_c moves |Kp| {k0} by {d0:e}");
    let (s1, s2) = (2.5e-6, 5e-6);
    let [p1, m1, p2, m2] = [s1, -s1, s2, -s2].map(|sigma| change(sigma).1);
    let report = format!("Γ_c changes |Kp| by {p1:e}, {m1:e} at σ = ±{s1:e} and {p2:e}, {m2:e} at ±{s2:e}");
    // Well above round-off: 10⁴ times the tolerance of (a).
    assert!([p1, m1, p2, m2].iter().all(|&d| d > 1e-8 * k0), "{report}");
    // Even in σ.
    for (p, m) in [(p1, m1), (p2, m2)] {
        assert!((p - m).abs() < 0.06 * (p + m) / 2.0, "{report}");
    }
    // Second order: ×4 for twice the σ.
    for (d1, d2) in [(p1, p2), (m1, m2)] {
        assert!((3.6..4.4).contains(&(d2 / d1)), "{report}");
    }
}

/// Whittle's optimal output feedback on the same pass: the contact
/// uncertainty moves its gains at **first order** in σ, with the sign of σ
/// (theory: `K_w = K_σ(I − σVΠ)⁻¹`, and Γ_c grows `V` in the landing
/// window). Same setting as above (Ω = 1e-4·I, Γ_fs = 5e-3·I, Γ_c × 0
/// against × 1e6, one pass at DDP's solution): at σ = 0 `|Kp|` before
/// touch-down does not see Γ_c; at σ = ±2.5e-6 and ±5e-6 the change is
/// positive for σ > 0 (stiffer) and negative for σ < 0 (softer), its odd
/// part doubles with σ and dominates (measured +0.114 / −0.105 at ±2.5e-6,
/// +0.239 / −0.201 at ±5e-6 on |Kp| = 122.06), 6·10⁴ times the paper's
/// recursion's change.
#[test]
fn contact_uncertainty_moves_whittle_gains_at_first_order() {
    use crocus::solver::RiskSensitiveWhittle;
    let (ddp, model, schedule, touchdown) = landing_at_ddp();
    let pass = |sigma: f64, scale: f64| {
        let foot = FootVariances::isotropic(5e-4 * scale, 1e-4 * scale);
        let noise = contact_noise(&ddp, &model, &schedule, 1e-4, foot);
        let mut w = RiskSensitiveWhittle::new(swing().problem, noise, sigma).unwrap();
        w.set_candidate(ddp.xs(), ddp.us(), true).unwrap();
        w.calc_diff();
        w.backward_pass().unwrap();
        kp(&w.K()[touchdown - 1])
    };
    let change = |sigma: f64| pass(sigma, 1e6) - pass(sigma, 0.0);
    let k0 = pass(0.0, 0.0);
    let d0 = change(0.0);
    assert!(d0.abs() <= 1e-12 * k0, "σ = 0: Γ_c moves |Kp| {k0} by {d0:e}");
    let (s1, s2) = (2.5e-6, 5e-6);
    let [p1, m1, p2, m2] = [s1, -s1, s2, -s2].map(change);
    let report = format!("Γ_c changes |Kp| {k0} by {p1:e}, {m1:e} at σ = ±{s1:e} and {p2:e}, {m2:e} at ±{s2:e}");
    eprintln!("{report}");
    assert!(p1 > 1e-6 * k0 && p2 > 0.0, "stiffer for σ > 0: {report}");
    assert!(m1 < -1e-6 * k0 && m2 < 0.0, "softer for σ < 0: {report}");
    // The odd part (first order) doubles with σ and dominates the even part
    // (the O(σ²) term, measured 4 % and 9 % of it).
    let (odd1, odd2) = ((p1 - m1) / 2.0, (p2 - m2) / 2.0);
    assert!((1.9..2.1).contains(&(odd2 / odd1)), "first order: {report}");
    for (p, m) in [(p1, m1), (p2, m2)] {
        assert!((p + m).abs() / 2.0 < 0.15 * (p - m) / 2.0, "mostly odd in σ: {report}");
    }
    // The paper's recursion moves at 1.7e-6 here (the test above): 10⁵ times less.
    assert!(odd1 > 1e4 * 1.744e-6, "{report}");
}
