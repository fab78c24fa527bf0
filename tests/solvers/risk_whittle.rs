//! The `whittle` recursion on linear-quadratic problems against a
//! brute-force oracle written here with plain dense matrices: the exact
//! `J(σ) = (1/σ) log E exp(σL)` of **every causal affine output-feedback
//! policy** `u_t = k_t + Σ_{s<t} L_{t,s} y_s` (the measurements the policy has
//! seen), from the batch form (all signals as affine maps of the standard
//! normal sources), optimised over all its parameters by Newton's method.
//! The Whittle policy must be that optimum; the paper's policy (eq. 16), the
//! `ral2021` gains and LQR, as policies on the Kalman estimate, may not beat it.
#![allow(non_snake_case)]

use crocus::linalg::Mat;
use crocus::noise::MeasurementForm;
use crocus::solver::{
    Ddp, OutputFeedback, RiskCondition, RiskSensitive, RiskSensitiveRal2021, RiskSensitiveWhittle, Solver, SolverError,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::dense_lq::*;
use super::risk_lq::{batch_objective, monte_carlo, normal, BatchCost, Lq};

/// The parameters `θ = (k_t, L_{t,s})` of a causal affine policy.
#[derive(Clone, Debug)]
struct Affine {
    k: Vec<V>,
    /// `L[t][s]`, `s < t` (`nu × ny`).
    L: Vec<Vec<M>>,
}

impl Affine {
    fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::new();
        for (t, k) in self.k.iter().enumerate() {
            v.extend(k.iter());
            for s in 0..t {
                v.extend(self.L[t][s].iter());
            }
        }
        v
    }

    fn from_vec(shape: &Affine, v: &[f64]) -> Affine {
        let mut out = shape.clone();
        let mut i = 0;
        for t in 0..out.k.len() {
            for e in out.k[t].iter_mut() {
                *e = v[i];
                i += 1;
            }
            for s in 0..t {
                for e in out.L[t][s].iter_mut() {
                    *e = v[i];
                    i += 1;
                }
            }
        }
        out
    }
}

/// `L = ½ξᵀMξ + bᵀξ + c` of the plant under the causal affine policy `p`,
/// `ξ = (η₀, η_ω,0, η_γ,0, …)`: `x₀ = x0 + L_P η₀`, `w_t = C L_Ω η_ω`,
/// `y_t = J_t x_t + D L_Γ η_γ` (predictor) or `J_t x_{t+1} + D L_Γ η_γ`
/// (filtered).
fn affine_batch(lq: &Lq, form: MeasurementForm, p: &Affine) -> (M, V, f64) {
    let (n, horizon) = (lq.n, lq.horizon());
    let ny = lq.J[0].nrows();
    let per = n + ny;
    let dim = n + horizon * per;
    let chol = |a: &M| a.clone().cholesky().unwrap().l();
    let (mut ax, mut X) = (lq.x0.clone(), M::zeros(n, dim));
    X.view_mut((0, 0), (n, n)).copy_from(&chol(&lq.P0));
    let mut ys: Vec<(V, M)> = Vec::new();
    let mut cost = BatchCost::new(dim);
    for t in 0..horizon {
        let (A, B) = (&lq.A[t], &lq.B[t]);
        let mut au = p.k[t].clone();
        let mut U = M::zeros(lq.m, dim);
        for (s, (ay, Y)) in ys.iter().enumerate() {
            au += &p.L[t][s] * ay;
            U += &p.L[t][s] * Y;
        }
        cost.stage(lq, t, &ax, &X, &au, &U);
        let col = n + t * per;
        let mut W = M::zeros(n, dim);
        W.view_mut((0, col), (n, n)).copy_from(&(&lq.C[t] * chol(&lq.Om[t])));
        let mut Gm = M::zeros(ny, dim);
        Gm.view_mut((0, col + n), (ny, ny))
            .copy_from(&(&lq.D[t] * chol(&lq.Ga[t])));
        let an = A * &ax + B * &au + &lq.f[t];
        let Xn = A * &X + B * &U + W;
        ys.push(match form {
            MeasurementForm::Predictor => (&lq.J[t] * &ax, &lq.J[t] * &X + Gm),
            MeasurementForm::Filtered => (&lq.J[t] * &an, &lq.J[t] * &Xn + Gm),
        });
        ax = an;
        X = Xn;
    }
    cost.terminal(lq, &ax, &X)
}

/// `J(σ)` of the policy (`+∞` past its breakdown) and `E[L]`.
fn objective(lq: &Lq, form: MeasurementForm, p: &Affine, sigma: f64) -> (f64, f64) {
    let (Mq, b, c) = affine_batch(lq, form, p);
    let (j, e) = batch_objective(&Mq, &b, c, sigma);
    (j.unwrap_or(f64::INFINITY), e)
}

/// A policy of the library as its causal affine map `y ↦ u`, read from its
/// responses to no measurement and to unit measurements.
fn as_affine(lq: &Lq, form: MeasurementForm, policy: &OutputFeedback) -> Affine {
    let (horizon, ny) = (lq.horizon(), lq.J[0].nrows());
    let xs: Vec<V> = policy.xs.iter().map(|x| V::from_column_slice(x)).collect();
    // The measurements on the nominal.
    let ybar: Vec<V> = (0..horizon)
        .map(|s| match form {
            MeasurementForm::Predictor => &lq.J[s] * &xs[s],
            MeasurementForm::Filtered => &lq.J[s] * &xs[s + 1],
        })
        .collect();
    let zero = vec![vec![0.0; ny]; horizon];
    let u0 = policy.controls(&zero);
    let mut L = vec![vec![M::zeros(lq.m, ny); horizon]; horizon];
    for s in 0..horizon {
        for j in 0..ny {
            let mut dy = zero.clone();
            dy[s][j] = 1.0;
            let u = policy.controls(&dy);
            for t in 0..horizon {
                for i in 0..lq.m {
                    L[t][s][(i, j)] = u[t][i] - u0[t][i];
                }
                if s >= t {
                    let moved = (0..lq.m).map(|i| L[t][s][(i, j)].abs()).fold(0.0, f64::max);
                    assert!(moved == 0.0, "u_{t} reads the measurement of knot {s}");
                }
            }
        }
    }
    let k = (0..horizon)
        .map(|t| {
            let mut k = V::from_column_slice(&u0[t]);
            for s in 0..t {
                k -= &L[t][s] * &ybar[s];
            }
            k
        })
        .collect();
    Affine { k, L }
}

/// The Kalman estimator of the solver's filter gains `G` as a linear estimator
/// (`x̂⁺ = A x̂ + B u + G(y − ŷ)` in deviations): the policy `u = ū − K x̂` of
/// the paper, `ral2021`, LQR.
fn kalman_policy(
    lq: &Lq,
    form: MeasurementForm,
    G: &[Mat<f64>],
    xs: &[Vec<f64>],
    us: &[Vec<f64>],
    K: &[Mat<f64>],
) -> OutputFeedback {
    let n = lq.n;
    let (mut ea, mut eb, mut eg) = (vec![], vec![], vec![]);
    for t in 0..lq.horizon() {
        let g = to_dm(&G[t]);
        let (a, b) = match form {
            MeasurementForm::Predictor => (&lq.A[t] - &g * &lq.J[t], lq.B[t].clone()),
            MeasurementForm::Filtered => {
                let u = M::identity(n, n) - &g * &lq.J[t];
                (&u * &lq.A[t], &u * &lq.B[t])
            }
        };
        ea.push(to_mat(&a));
        eb.push(to_mat(&b));
        eg.push(G[t].clone());
    }
    OutputFeedback {
        form,
        xs: xs.to_vec(),
        us: us.to_vec(),
        gains: K.to_vec(),
        estimator_a: ea,
        estimator_b: eb,
        estimator_g: eg,
    }
}

/// Newton's method on `J(θ)` with central-difference derivatives and a
/// backtracking step; returns the optimum found and its `J`.
fn newton(lq: &Lq, form: MeasurementForm, start: &Affine, sigma: f64) -> (Affine, f64) {
    let f = |v: &[f64]| objective(lq, form, &Affine::from_vec(start, v), sigma).0;
    let mut x = start.to_vec();
    let p = x.len();
    let mut fx = f(&x);
    assert!(fx.is_finite(), "the start exists");
    for _ in 0..30 {
        let (hg, hh) = (1e-5, 1e-4);
        let mut g = V::zeros(p);
        let mut H = M::zeros(p, p);
        let at = |d: &[(usize, f64)]| {
            let mut y = x.clone();
            for &(i, s) in d {
                y[i] += s;
            }
            f(&y)
        };
        for i in 0..p {
            g[i] = (at(&[(i, hg)]) - at(&[(i, -hg)])) / (2.0 * hg);
            for j in 0..=i {
                let v = if i == j {
                    (at(&[(i, hh)]) - 2.0 * fx + at(&[(i, -hh)])) / (hh * hh)
                } else {
                    (at(&[(i, hh), (j, hh)]) - at(&[(i, hh), (j, -hh)]) - at(&[(i, -hh), (j, hh)])
                        + at(&[(i, -hh), (j, -hh)]))
                        / (4.0 * hh * hh)
                };
                H[(i, j)] = v;
                H[(j, i)] = v;
            }
        }
        // A Levenberg shift keeps the step a descent direction.
        let mut shift = 0.0;
        let step = loop {
            let Hs = &H + M::identity(p, p) * shift;
            if let Some(ch) = Hs.cholesky() {
                break ch.solve(&(-&g));
            }
            shift = if shift == 0.0 { 1e-8 } else { shift * 10.0 };
        };
        let mut alpha = 1.0;
        let mut moved = false;
        for _ in 0..30 {
            let y: Vec<f64> = x.iter().zip(step.iter()).map(|(a, d)| a + alpha * d).collect();
            let fy = f(&y);
            if fy <= fx {
                moved = fx - fy > 0.0;
                x = y;
                fx = fy;
                break;
            }
            alpha *= 0.5;
        }
        if !moved || g.norm() < 1e-11 {
            break;
        }
    }
    (Affine::from_vec(start, &x), fx)
}

/// The three problems: generic partial measurements (`ny = 1 < n = 2`), a
/// second seed with `ny = 2`, and the paper's structure (the full state
/// measured, diagonal noise); all time-varying, with gaps, linear terms and
/// an uncertain initial state.
fn problems() -> Vec<(&'static str, Lq)> {
    vec![
        ("partial", Lq::random(41, 2, 1, 1, 4, 1.0)),
        ("generic", Lq::random(42, 2, 1, 2, 4, 1.0)),
        ("full-state", Lq::random(43, 2, 1, 2, 4, 1.0).with_diagonal_noise(44)),
    ]
}

fn solve_whittle(lq: &Lq, form: MeasurementForm, sigma: f64) -> RiskSensitiveWhittle {
    let mut w = RiskSensitiveWhittle::new(lq.problem(), lq.noise(Some(form), true), sigma).unwrap();
    let report = w.solve().unwrap_or_else(|e| panic!("{form:?}, σ = {sigma}: {e}"));
    assert!(report.converged(), "{form:?}, σ = {sigma}: {report:?}");
    assert!(report.iter <= 3, "one full step reaches the optimum: {report:?}");
    // The policy at the final iterate.
    w.calc_diff();
    w.backward_pass().unwrap();
    w
}

/// The Whittle policy is the optimum over all causal affine output-feedback
/// policies: Newton from it finds no better `J` (within 1e-8), nor does
/// Newton from LQR's or the paper's policy; its gradient in `θ` vanishes;
/// the library's closed-loop evaluation equals the oracle's `J` and `E[L]`;
/// and the paper's policy, the `ral2021` gains and LQR do worse or equal
/// (the differences are printed). Three problems, both timings, σ of both
/// signs.
#[test]
fn whittle_is_the_optimal_causal_affine_policy() {
    for (name, lq) in problems() {
        for form in [MeasurementForm::Predictor, MeasurementForm::Filtered] {
            for sigma in [0.4, -0.4] {
                let case = format!("{name}, {form:?}, σ = {sigma}");
                let mut w = solve_whittle(&lq, form, sigma);
                let pw = w.policy();
                let aw = as_affine(&lq, form, &pw);
                let (jw, ew) = objective(&lq, form, &aw, sigma);
                // The library's evaluation of its own policy.
                assert!(
                    (w.objective() - jw).abs() <= 1e-9 * (1.0 + jw.abs()),
                    "{case}: objective {} vs the batch form {jw}",
                    w.objective()
                );
                let ev = w.evaluate_policy(&pw.xs, &pw.us, &pw.gains).unwrap();
                assert!(
                    (ev.objective - jw).abs() <= 1e-9 * (1.0 + jw.abs()),
                    "{case}: {ev:?} vs {jw}"
                );
                assert!(
                    (ev.expected - ew).abs() <= 1e-9 * (1.0 + ew.abs()),
                    "{case}: {ev:?} vs E[L] {ew}"
                );

                // The brute-force optimum, from the Whittle policy and from others.
                let (_, jopt) = newton(&lq, form, &aw, sigma);
                assert!(
                    jopt >= jw - 1e-8,
                    "{case}: Newton found J = {jopt} below Whittle's {jw}"
                );
                assert!((jw - jopt).abs() <= 1e-8, "{case}: {jw} vs optimum {jopt}");

                // The other controllers, as policies on the Kalman estimate.
                let noise = lq.noise(Some(form), true);
                let mut ddp = Ddp::new(lq.problem());
                ddp.solve().unwrap();
                let mut exact = RiskSensitive::new(lq.problem(), noise.clone(), sigma).unwrap();
                exact.solve().unwrap();
                exact.calc_diff();
                exact.backward_pass().unwrap();
                let G: Vec<Mat<f64>> = exact.filter_gains().cloned().collect();
                let mut others = vec![
                    ("LQR", kalman_policy(&lq, form, &G, ddp.xs(), ddp.us(), ddp.K())),
                    ("paper", kalman_policy(&lq, form, &G, exact.xs(), exact.us(), exact.K())),
                ];
                if name == "full-state" {
                    let mut ral = RiskSensitiveRal2021::new(lq.problem(), noise.clone(), sigma).unwrap();
                    ral.solve().unwrap();
                    others.push(("ral2021", kalman_policy(&lq, form, &G, ral.xs(), ral.us(), ral.K())));
                }
                for (label, p) in &others {
                    let a = as_affine(&lq, form, p);
                    let (j, _) = objective(&lq, form, &a, sigma);
                    eprintln!("{case}: J({label}) − J(whittle) = {:.3e}", j - jw);
                    assert!(j >= jw - 1e-9, "{case}: {label} beats Whittle: {j} < {jw}");
                    if *label != "ral2021" {
                        // The oracle finds the optimum on its own: from
                        // another policy, Newton reaches Whittle's J.
                        let (_, jo) = newton(&lq, form, &a, sigma);
                        assert!(
                            (jo - jw).abs() <= 1e-8,
                            "{case}: Newton from {label} ends at {jo}, Whittle {jw}"
                        );
                    }
                }
            }
        }
    }
}

/// At σ → 0 the Whittle controller is LQG: its gains are DDP's (certainty
/// equivalence) to 1e-6, for both timings.
#[test]
fn small_sigma_gives_the_ddp_gains() {
    let lq = Lq::random(7, 3, 2, 2, 8, 1.0);
    let mut ddp = Ddp::new(lq.problem());
    ddp.solve().unwrap();
    for form in [MeasurementForm::Predictor, MeasurementForm::Filtered] {
        let w = solve_whittle(&lq, form, 1e-8);
        for (t, (a, b)) in w.K().iter().zip(ddp.K()).enumerate() {
            let d = (to_dm(a) - to_dm(b)).abs().max();
            assert!(
                d <= 1e-6 * (1.0 + to_dm(b).abs().max()),
                "{form:?}, knot {t}: |ΔK| = {d:e}"
            );
        }
    }
}

/// The exact evaluation of a Whittle policy agrees with a seeded Monte
/// Carlo of its closed loop (plant, the policy's own estimator) within the
/// statistical error.
#[test]
fn whittle_objective_matches_monte_carlo() {
    let lq = Lq::random(42, 2, 1, 2, 4, 1.0);
    for (form, sigma) in [(MeasurementForm::Predictor, 0.3), (MeasurementForm::Filtered, -0.3)] {
        let w = solve_whittle(&lq, form, sigma);
        let p = w.policy();
        let chol = |a: &M| a.clone().cholesky().unwrap().l();
        let lp0 = chol(&lq.P0);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let xs: Vec<V> = p.xs.iter().map(|x| V::from_column_slice(x)).collect();
        let mut draw = || {
            let gauss = |rng: &mut ChaCha8Rng, l: &M| l * V::from_fn(l.ncols(), |_, _| normal(rng));
            let mut x = &lq.x0 + gauss(&mut rng, &lp0);
            let mut cost = 0.0;
            let mut dys = Vec::new();
            let mut xs_run = Vec::new();
            // Controls are causal: run the plant knot by knot, feeding the
            // measurements seen so far (later ones are zero and unread).
            let horizon = lq.horizon();
            let mut us = Vec::new();
            for t in 0..horizon {
                let mut padded = dys.clone();
                padded.resize(horizon, vec![0.0; lq.J[0].nrows()]);
                let u = V::from_column_slice(&p.controls(&padded)[t]);
                cost += 0.5 * x.dot(&(&lq.Q[t] * &x))
                    + 0.5 * u.dot(&(&lq.R[t] * &u))
                    + x.dot(&(&lq.N[t] * &u))
                    + lq.q[t].dot(&x)
                    + lq.r[t].dot(&u);
                let xn = &lq.A[t] * &x + &lq.B[t] * &u + &lq.f[t] + &lq.C[t] * gauss(&mut rng, &chol(&lq.Om[t]));
                let g = &lq.D[t] * gauss(&mut rng, &chol(&lq.Ga[t]));
                let dy = match form {
                    MeasurementForm::Predictor => &lq.J[t] * (&x - &xs[t]) + g,
                    MeasurementForm::Filtered => &lq.J[t] * (&xn - &xs[t + 1]) + g,
                };
                dys.push(dy.as_slice().to_vec());
                xs_run.push(x.clone());
                us.push(u);
                x = xn;
            }
            cost + 0.5 * x.dot(&(&lq.QT * &x)) + lq.qT.dot(&x)
        };
        let j = w.objective();
        let (est, se, _) = monte_carlo(40_000, sigma, j, &mut draw);
        assert!(
            (est - j).abs() <= 4.0 * se,
            "{form:?}: Monte Carlo {est} ± {se}, exact {j}"
        );
    }
}

/// A σ past the breakdown is a typed error naming its condition.
#[test]
fn large_sigma_is_a_typed_breakdown() {
    let lq = Lq::random(42, 2, 1, 2, 4, 1.0);
    for form in [MeasurementForm::Predictor, MeasurementForm::Filtered] {
        let mut w = RiskSensitiveWhittle::new(lq.problem(), lq.noise(Some(form), true), 1e3).unwrap();
        match w.solve() {
            Err(SolverError::RiskBreakdown { condition, sigma, .. }) => {
                assert_eq!(sigma, 1e3);
                let msg = SolverError::RiskBreakdown {
                    iter: 0,
                    knot: Some(0),
                    sigma,
                    condition,
                }
                .to_string();
                assert!(msg.contains("too large for the noise"), "{msg}");
                eprintln!("{form:?}: {msg}");
                assert_ne!(condition, RiskCondition::Expectation, "whittle's own conditions");
            }
            other => panic!("{form:?}: {other:?}"),
        }
    }
}

/// The linear "uncertain contact": a double integrator (`p, v`, force `u`)
/// whose full-state measurement noise grows `scale`-fold in a window of knots
/// (knots 8–11 of 20, where a contact would be), with process noise and an
/// uncertain start.
fn uncertain_contact(scale: f64) -> Lq {
    let (n, m, horizon, dt) = (2, 1, 20, 0.1);
    let a = M::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]);
    let b = M::from_row_slice(2, 1, &[0.5 * dt * dt, dt]);
    let gamma = |t: usize| if (8..12).contains(&t) { 1e-3 * scale } else { 1e-3 };
    Lq {
        n,
        m,
        A: vec![a; horizon],
        B: vec![b; horizon],
        f: vec![V::zeros(n); horizon],
        Q: vec![M::from_diagonal(&V::from_row_slice(&[1.0, 0.1])); horizon],
        R: vec![M::from_element(1, 1, 0.01); horizon],
        N: vec![M::zeros(n, m); horizon],
        q: vec![V::zeros(n); horizon],
        r: vec![V::zeros(m); horizon],
        QT: M::identity(n, n) * 10.0,
        qT: V::zeros(n),
        x0: V::from_row_slice(&[0.3, 0.0]),
        C: vec![M::identity(n, n); horizon],
        Om: vec![M::identity(n, n) * 1e-3; horizon],
        J: vec![M::identity(n, n); horizon],
        D: vec![M::identity(n, n); horizon],
        Ga: (0..horizon).map(|t| M::identity(n, n) * gamma(t)).collect(),
        P0: M::identity(n, n) * 1e-3,
    }
}

/// `Σ_t ‖K_t‖` over the window of the uncertain contact and the knots up to
/// 4 after it.
fn window_gain(K: &[Mat<f64>]) -> f64 {
    (8..16).map(|t| to_dm(&K[t]).norm()).sum()
}

/// Direction on the linear uncertain contact: raising the measurement noise
/// in the window ×100 changes Whittle's gains at **first order** in σ, odd in
/// σ: stiffer for σ > 0 (risk-averse), softer for σ < 0 (theory: the factor
/// `(I − σVΠ)⁻¹` amplifies for σ > 0 and attenuates for σ < 0, and `V` grows
/// with the noise). The change over σ is the same at σ and σ/2 to 10 %
/// (linear), and both timings agree in sign. The paper's exact policy moves
/// at O(σ²) only: its change divided by σ halves with σ.
#[test]
fn uncertain_contact_moves_the_gains_at_first_order() {
    let (low, high) = (uncertain_contact(1.0), uncertain_contact(100.0));
    for form in [MeasurementForm::Predictor, MeasurementForm::Filtered] {
        let change = |sigma: f64| {
            let a = solve_whittle(&low, form, sigma);
            let b = solve_whittle(&high, form, sigma);
            window_gain(b.K()) - window_gain(a.K())
        };
        let base = {
            let mut ddp = Ddp::new(low.problem());
            ddp.solve().unwrap();
            window_gain(ddp.K())
        };
        for sigma in [0.2, -0.2] {
            let (d1, d2) = (change(sigma), change(sigma / 2.0));
            eprintln!(
                "{form:?}, σ = {sigma}: Δ Σ‖K‖ = {d1:.4e} ({:.2} % of DDP's), at σ/2 {d2:.4e}",
                100.0 * d1 / base
            );
            assert_eq!(d1.signum(), sigma.signum(), "{form:?}, σ = {sigma}: Δ = {d1}");
            assert!(
                d1.abs() > 1e-3 * base,
                "{form:?}, σ = {sigma}: Δ = {d1} is not a visible change"
            );
            let ratio = (d1 / sigma) / (d2 / (sigma / 2.0));
            assert!(
                (ratio - 1.0).abs() < 0.1,
                "{form:?}, σ = {sigma}: not first order (ratio {ratio})"
            );
        }
        // The paper's policy: O(σ²).
        let exact_change = |sigma: f64| {
            let gain = |lq: &Lq| {
                let mut rs = RiskSensitive::new(lq.problem(), lq.noise(Some(form), true), sigma).unwrap();
                rs.solve().unwrap();
                window_gain(rs.K())
            };
            gain(&high) - gain(&low)
        };
        let (e1, e2) = (exact_change(0.2), exact_change(0.1));
        eprintln!("{form:?}: the paper's policy, Δ Σ‖K‖ = {e1:.3e} at σ = 0.2, {e2:.3e} at 0.1");
        assert!(
            ((e1 / 0.2) / (e2 / 0.1) - 2.0).abs() < 0.3,
            "{form:?}: {e1}, {e2}: not O(σ²)"
        );
    }
}

/// The solver's closed-loop condition (`E = I − σLᵀK_σVccK_σᵀL ≻ 0` at every
/// knot, from the information state's Q function) is the exact
/// evaluation's (`I − σℒᵀS'ℒ ≻ 0` on the closed loop of plant, estimator and
/// policy): bracketing the solver's breakdown σ* to 1e-6, the policy just
/// below it has a finite exact `J`, and the policy just above it (completed
/// by the solver before it reports the breakdown) has none. Where another
/// condition binds first, the bracket is that condition's.
#[test]
fn closed_loop_condition_is_the_exact_evaluations() {
    let first_iteration = |lq: &Lq, form: MeasurementForm, sigma: f64| {
        let mut w = RiskSensitiveWhittle::new(lq.problem(), lq.noise(Some(form), true), sigma).unwrap();
        w.calc_diff();
        let r = w.backward_pass();
        let p = w.policy();
        (w, r, p.xs, p.us)
    };
    let mut closed_loop_bound = 0;
    for (name, lq) in problems() {
        for form in [MeasurementForm::Predictor, MeasurementForm::Filtered] {
            let fails = |sigma: f64| first_iteration(&lq, form, sigma).1.is_err();
            let (mut lo, mut hi) = (0.0, 1.0);
            while !fails(hi) {
                lo = hi;
                hi *= 2.0;
                assert!(hi < 1e9, "{name}, {form:?}: no breakdown");
            }
            while hi - lo > 1e-6 * hi {
                let mid = 0.5 * (lo + hi);
                if fails(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let (mut w, r, xs, us) = first_iteration(&lq, form, lo);
            r.unwrap();
            let below = w.evaluate_policy(&xs, &us, &w.policy().gains);
            assert!(below.is_ok(), "{name}, {form:?}, σ = {lo}: {below:?}");
            let (mut w, r, xs, us) = first_iteration(&lq, form, hi);
            let condition = match r {
                Err(SolverError::RiskBreakdown { condition, .. }) => condition,
                other => panic!("{name}, {form:?}, σ = {hi}: {other:?}"),
            };
            eprintln!("{name}, {form:?}: σ* ∈ [{lo:.9}, {hi:.9}], {condition:?}");
            if condition == RiskCondition::ClosedLoop {
                closed_loop_bound += 1;
                let gains = w.policy().gains;
                match w.evaluate_policy(&xs, &us, &gains) {
                    Err(SolverError::RiskBreakdown {
                        condition: RiskCondition::ClosedLoop,
                        ..
                    }) => {}
                    other => panic!("{name}, {form:?}, σ = {hi}: the exact evaluation gives {other:?}"),
                }
            }
        }
    }
    assert!(closed_loop_bound > 0, "the closed-loop condition binds somewhere");
}
