//! The risk-sensitive backward pass on linear-quadratic problems, against
//! independent dense computations written here with plain matrix algebra
//! and explicit inverses (nalgebra):
//!
//! - the exact recursion on the EKF-augmented system in the paper's
//!   coordinates `(δx, δx̂)` (eq. 14 corrected, `W = (Ξ⁻¹ − σC̃ᵀS'C̃)⁻¹`),
//!   for both measurement forms, with gaps and initial-state uncertainty;
//! - classical discrete LEQG (Jacobson 1973) for process noise only;
//! - DDP at σ → 0;
//! - a seeded Monte Carlo estimate of `(1/σ) log E exp(σL)` of the closed
//!   loop (plant, estimator, policy).
#![allow(non_snake_case)]

use crocus::linalg::Mat;
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise};
use crocus::problem::ShootingProblem;
use crocus::solver::{Ddp, RiskSensitive, Solver, SolverError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::dense_lq::*;

/// A time-varying linear-quadratic problem and its noise, as plain matrices.
pub(super) struct Lq {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) A: Vec<M>,
    pub(super) B: Vec<M>,
    pub(super) f: Vec<V>,
    pub(super) Q: Vec<M>,
    pub(super) R: Vec<M>,
    pub(super) N: Vec<M>,
    pub(super) q: Vec<V>,
    pub(super) r: Vec<V>,
    pub(super) QT: M,
    pub(super) qT: V,
    pub(super) x0: V,
    // Noise: process C Ω Cᵀ, measurement jacobian J (F_t or H_{t+1}), D Γ Dᵀ, P0.
    pub(super) C: Vec<M>,
    pub(super) Om: Vec<M>,
    pub(super) J: Vec<M>,
    pub(super) D: Vec<M>,
    pub(super) Ga: Vec<M>,
    pub(super) P0: M,
}

pub(super) fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller.
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

impl Lq {
    pub(super) fn random(seed: u64, n: usize, m: usize, ny: usize, horizon: usize, noise_scale: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut lq = Lq {
            n,
            m,
            A: vec![],
            B: vec![],
            f: vec![],
            Q: vec![],
            R: vec![],
            N: vec![],
            q: vec![],
            r: vec![],
            QT: rand_pd(&mut rng, n, 1.0),
            qT: rand_vec(&mut rng, n, 0.3),
            x0: rand_vec(&mut rng, n, 0.5),
            C: vec![],
            Om: vec![],
            J: vec![],
            D: vec![],
            Ga: vec![],
            P0: rand_pd(&mut rng, n, 0.1 * noise_scale),
        };
        for _ in 0..horizon {
            lq.A.push(M::identity(n, n) + rand_mat(&mut rng, n, n, 0.2));
            lq.B.push(rand_mat(&mut rng, n, m, 0.5));
            lq.f.push(rand_vec(&mut rng, n, 0.1));
            lq.Q.push(rand_pd(&mut rng, n, 1.0));
            lq.R.push(rand_pd(&mut rng, m, 0.5));
            lq.N.push(rand_mat(&mut rng, n, m, 0.05));
            lq.q.push(rand_vec(&mut rng, n, 0.2));
            lq.r.push(rand_vec(&mut rng, m, 0.2));
            lq.C.push(M::identity(n, n) + rand_mat(&mut rng, n, n, 0.3));
            lq.Om.push(rand_pd(&mut rng, n, 0.05 * noise_scale));
            lq.J.push(rand_mat(&mut rng, ny, n, 1.0) + M::identity(ny, n));
            lq.D.push(M::identity(ny, ny) + rand_mat(&mut rng, ny, ny, 0.2));
            lq.Ga.push(rand_pd(&mut rng, ny, 0.1 * noise_scale));
        }
        lq
    }

    /// The paper's structure: the full state measured (`J = I`), identity
    /// maps and diagonal covariances (the solver's fast paths).
    pub(super) fn with_diagonal_noise(mut self, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = self.n;
        for t in 0..self.horizon() {
            self.C[t] = M::identity(n, n);
            self.Om[t] = M::from_diagonal(&V::from_fn(n, |_, _| 0.05 * (0.2 + rng.random::<f64>())));
            self.J[t] = M::identity(n, n);
            self.D[t] = M::identity(n, n);
            self.Ga[t] = M::from_diagonal(&V::from_fn(n, |_, _| 0.1 * (0.2 + rng.random::<f64>())));
        }
        self
    }

    pub(super) fn horizon(&self) -> usize {
        self.A.len()
    }

    pub(super) fn problem(&self) -> ShootingProblem {
        lq_problem(LqMatrices {
            A: &self.A,
            B: &self.B,
            f: Some(&self.f),
            Q: &self.Q,
            R: &self.R,
            N: &self.N,
            q: &self.q,
            r: &self.r,
            QT: &self.QT,
            qT: &self.qT,
            x0: &self.x0,
        })
    }

    pub(super) fn noise(&self, form: Option<MeasurementForm>, initial: bool) -> Noise {
        let t = self.horizon();
        let process: Vec<Channel> = (0..t)
            .map(|i| Channel::new("process", &to_mat(&self.C[i]), &to_mat(&self.Om[i])).unwrap())
            .collect();
        let measurement = form.map(|form| {
            let ms = (0..t)
                .map(|i| {
                    let ch = Channel::new("measurement", &to_mat(&self.D[i]), &to_mat(&self.Ga[i])).unwrap();
                    Measurement::new(to_mat(&self.J[i]), ch).unwrap()
                })
                .collect();
            (form, ms)
        });
        let initial = if initial {
            Channel::covariance("P0", &to_mat(&self.P0)).unwrap()
        } else {
            Channel::none(self.n)
        };
        Noise {
            process,
            measurement,
            initial,
        }
    }

    /// The solver after one filter pass and backward pass at the zero
    /// trajectory (gaps: `x0` and the `f_t`).
    fn solve(&self, form: Option<MeasurementForm>, initial: bool, sigma: f64) -> Result<RiskSensitive, SolverError> {
        let problem = self.problem();
        let (xs, us) = problem.zero_trajectory();
        let mut rs = RiskSensitive::new(problem, self.noise(form, initial), sigma).unwrap();
        assert!(rs.value_hessians().is_empty(), "kept only on request");
        rs.keep_value_hessians(true);
        rs.set_candidate(&xs, &us, false)?;
        rs.calc_diff();
        rs.backward_pass()?;
        Ok(rs)
    }
}

/// What the dense reference computes.
struct Dense {
    K: Vec<M>,
    k: Vec<V>,
    G: Vec<M>,
    Sigma: Vec<M>,
    S: Vec<M>,
    s: Vec<V>,
    c: Vec<f64>,
    J: f64,
}

/// `(1/σ) log E exp(σ(½ξᵀSξ + gᵀξ))`, `ξ = Lη`… written with `W = (Σ⁻¹ − σ S)⁻¹`
/// for `ξ ~ N(0, Σ)`: `(σ/2) gᵀWg + (1/2σ) log(det W / det Σ)` (σ → 0: `½ tr SΣ`).
fn gauss_term(sigma: f64, s: &M, g: &V, cov: &M) -> f64 {
    if sigma == 0.0 {
        return 0.5 * (s * cov).trace();
    }
    let w = inv(&(inv(cov) - s * sigma));
    0.5 * sigma * (g.transpose() * &w * g)[(0, 0)] + (w.determinant().ln() - cov.determinant().ln()) / (2.0 * sigma)
}

/// The exact recursion in the paper's coordinates `z = (δx, δx̂)`, with the
/// policy `δu = −k − K δx̂`, `K = Kˣ + Kˣ̂` (eq. 16); `use_k = false`
/// evaluates the same feedback without the feed-forward term.
fn dense(lq: &Lq, form: Option<MeasurementForm>, initial: bool, sigma: f64, use_k: bool) -> Dense {
    let (n, m, horizon) = (lq.n, lq.m, lq.horizon());
    let z = |r: usize, c: usize| M::zeros(r, c);
    let eye = |k: usize| M::identity(k, k);
    // The filter.
    let mut G = vec![];
    let mut Sigma = vec![if initial { lq.P0.clone() } else { z(n, n) }];
    let mut At = vec![];
    let mut Ct = vec![];
    let mut Xi = vec![];
    for t in 0..horizon {
        let (A, C, Om) = (&lq.A[t], &lq.C[t], &lq.Om[t]);
        let sig = &Sigma[t];
        match form {
            None => {
                At.push(A.clone());
                Ct.push(C.clone());
                Xi.push(Om.clone());
                Sigma.push(z(n, n));
                G.push(z(n, 0));
            }
            Some(form) => {
                let (J, D, Ga) = (&lq.J[t], &lq.D[t], &lq.Ga[t]);
                let dgd = D * Ga * D.transpose();
                let (g, next, a_aug, c_aug) = match form {
                    MeasurementForm::Predictor => {
                        let g = A * sig * J.transpose() * inv(&(J * sig * J.transpose() + &dgd));
                        let ae = A - &g * J;
                        let next = &ae * sig * ae.transpose() + C * Om * C.transpose() + &g * &dgd * g.transpose();
                        let a_aug = stack2(A, &z(n, n), &(&g * J), &ae);
                        let c_aug = blockdiag(C, &(&g * D));
                        (g, next, a_aug, c_aug)
                    }
                    MeasurementForm::Filtered => {
                        let pm = A * sig * A.transpose() + C * Om * C.transpose();
                        let g = &pm * J.transpose() * inv(&(J * &pm * J.transpose() + &dgd));
                        let next = (eye(n) - &g * J) * &pm;
                        let gha = &g * J * A;
                        let a_aug = stack2(A, &z(n, n), &gha, &(A - &gha));
                        let c_aug = stack2(C, &z(n, D.ncols()), &(&g * J * C), &(&g * D));
                        (g, next, a_aug, c_aug)
                    }
                };
                G.push(g);
                Sigma.push(0.5 * (&next + next.transpose()));
                At.push(a_aug);
                Ct.push(c_aug);
                Xi.push(blockdiag(Om, Ga));
            }
        }
    }
    let nz = if form.is_some() { 2 * n } else { n };
    // Embeddings: δx = Px z (first block); the estimate is the last block.
    let px = M::from_fn(n, nz, |i, j| if i == j { 1.0 } else { 0.0 });
    let pe = M::from_fn(n, nz, |i, j| if j == nz - n + i { 1.0 } else { 0.0 });
    let mut S = vec![z(nz, nz); horizon + 1];
    let mut s = vec![V::zeros(nz); horizon + 1];
    let mut c = vec![0.0; horizon + 1];
    let mut K = vec![z(m, n); horizon];
    let mut k = vec![V::zeros(m); horizon];
    S[horizon] = px.transpose() * &lq.QT * &px;
    s[horizon] = px.transpose() * &lq.qT;
    for t in (0..horizon).rev() {
        let (Sn, sn, cn) = (S[t + 1].clone(), s[t + 1].clone(), c[t + 1]);
        let (a, cm, xi) = (&At[t], &Ct[t], &Xi[t]);
        let b = if form.is_some() {
            let mut b = z(nz, m);
            b.view_mut((0, 0), (n, m)).copy_from(&lq.B[t]);
            b.view_mut((n, 0), (n, m)).copy_from(&lq.B[t]);
            b
        } else {
            lq.B[t].clone()
        };
        let f = if form.is_some() {
            let mut f = V::zeros(nz);
            f.rows_mut(0, n).copy_from(&lq.f[t]);
            f.rows_mut(n, n).copy_from(&lq.f[t]);
            f
        } else {
            lq.f[t].clone()
        };
        let (sh, shv, ch) = if sigma == 0.0 {
            (
                Sn.clone(),
                sn.clone(),
                cn + 0.5 * (cm.transpose() * &Sn * cm * xi).trace(),
            )
        } else {
            let w = inv(&(inv(xi) - cm.transpose() * &Sn * cm * sigma));
            let sh = &Sn + &Sn * cm * &w * cm.transpose() * &Sn * sigma;
            let shv = &sn + &Sn * cm * &w * cm.transpose() * &sn * sigma;
            let ch = cn
                + 0.5 * sigma * (sn.transpose() * cm * &w * cm.transpose() * &sn)[(0, 0)]
                + (w.determinant().ln() - xi.determinant().ln()) / (2.0 * sigma);
            (sh, shv, ch)
        };
        let shf = &shv + &sh * &f;
        let q0 = ch + (f.transpose() * &shv)[(0, 0)] + 0.5 * (f.transpose() * &sh * &f)[(0, 0)];
        let qzz = px.transpose() * &lq.Q[t] * &px + a.transpose() * &sh * a;
        let qz = px.transpose() * &lq.q[t] + a.transpose() * &shf;
        let quu = &lq.R[t] + b.transpose() * &sh * &b;
        let qu = &lq.r[t] + b.transpose() * &shf;
        let quz = lq.N[t].transpose() * &px + b.transpose() * &sh * a;
        let quu_inv = inv(&quu);
        let kt = &quu_inv * &quz; // [Kˣ, Kˣ̂] (or K without a measurement)
        let kk = if form.is_some() {
            kt.view((0, 0), (m, n)) + kt.view((0, n), (m, n))
        } else {
            kt.clone()
        };
        let kf = if use_k { &quu_inv * &qu } else { V::zeros(m) };
        let h = &kk * &pe; // δu = −k − H z
        S[t] = &qzz - h.transpose() * &quz - quz.transpose() * &h + h.transpose() * &quu * &h;
        s[t] = &qz - h.transpose() * &qu - quz.transpose() * &kf + h.transpose() * &quu * &kf;
        c[t] = q0 - (qu.transpose() * &kf)[(0, 0)] + 0.5 * (kf.transpose() * &quu * &kf)[(0, 0)];
        K[t] = kk;
        k[t] = if use_k { kf } else { &quu_inv * &qu };
    }
    // The initial state: δx₀ = f̄₀ + e₀, δx̂₀ = f̄₀.
    let zbar = if form.is_some() {
        let mut v = V::zeros(nz);
        v.rows_mut(0, n).copy_from(&lq.x0);
        v.rows_mut(n, n).copy_from(&lq.x0);
        v
    } else {
        lq.x0.clone()
    };
    let mut J = 0.5 * (zbar.transpose() * &S[0] * &zbar)[(0, 0)] + (s[0].transpose() * &zbar)[(0, 0)] + c[0];
    if initial {
        let g = &px * (&S[0] * &zbar + &s[0]);
        J += gauss_term(sigma, &(&px * &S[0] * px.transpose()), &g, &lq.P0);
    }
    Dense {
        K,
        k,
        G,
        Sigma,
        S,
        s,
        c,
        J,
    }
}

/// `T` with `(δx, e) = T (δx, δx̂)` (`e = δx − δx̂`: the solver's coordinates).
fn to_error_coords(n: usize) -> M {
    let z = M::zeros(n, n);
    let i = M::identity(n, n);
    stack2(&i, &z, &i, &(-&i))
}

fn compare(lq: &Lq, form: Option<MeasurementForm>, initial: bool, sigma: f64) {
    let what = format!("{form:?}, initial {initial}, σ = {sigma}");
    let rs = lq.solve(form, initial, sigma).unwrap_or_else(|e| panic!("{what}: {e}"));
    let d = dense(lq, form, initial, sigma, true);
    let d0 = dense(lq, form, initial, sigma, false);
    let n = lq.n;
    let tm = if form.is_some() {
        to_error_coords(n)
    } else {
        M::identity(n, n)
    };
    for t in 0..lq.horizon() {
        assert_mat(&format!("{what}: K[{t}]"), &to_dm(&rs.K()[t]), &d.K[t], 1e-9);
        assert_mat(
            &format!("{what}: k[{t}]"),
            &M::from_column_slice(lq.m, 1, &rs.k()[t]),
            &M::from_column_slice(lq.m, 1, d.k[t].as_slice()),
            1e-9,
        );
        if form.is_some() {
            let g: Vec<&Mat<f64>> = rs.filter_gains().collect();
            assert_mat(&format!("{what}: G[{t}]"), &to_dm(g[t]), &d.G[t], 1e-9);
        }
    }
    for t in 0..=lq.horizon() {
        if form.is_some() {
            assert_mat(
                &format!("{what}: Σ[{t}]"),
                &to_dm(&rs.covariances()[t]),
                &d.Sigma[t],
                1e-9,
            );
        }
        let s_orig = tm.transpose() * to_dm(&rs.value_hessians()[t]) * &tm;
        assert_mat(&format!("{what}: S[{t}]"), &s_orig, &d.S[t], 1e-9);
        let sv = tm.transpose() * V::from_column_slice(&rs.value_gradients()[t]);
        assert_mat(
            &format!("{what}: s[{t}]"),
            &M::from_column_slice(sv.len(), 1, sv.as_slice()),
            &M::from_column_slice(d.s[t].len(), 1, d.s[t].as_slice()),
            1e-9,
        );
        assert!(
            close(rs.value_constants()[t], d.c[t], 1e-9),
            "{what}: c[{t}] {} vs {}",
            rs.value_constants()[t],
            d.c[t]
        );
    }
    assert!(
        close(rs.predicted_objective(), d.J, 1e-9),
        "{what}: predicted objective {} vs {}",
        rs.predicted_objective(),
        d.J
    );
    assert!(
        close(rs.objective(), d0.J, 1e-9),
        "{what}: objective of the nominal {} vs {}",
        rs.objective(),
        d0.J
    );
}

/// The exact augmented recursion equals the dense one in the paper's
/// coordinates: gains, filter, value functions (the non-symmetric cross
/// block included) and objective, for both measurement forms, risk-averse,
/// risk-seeking and risk-neutral; with general noise maps and with the
/// paper's structure (full-state measurement, diagonal noise), which the
/// solver computes by other paths.
#[test]
fn output_feedback_equals_the_dense_augmented_recursion() {
    let general = Lq::random(7, 4, 2, 3, 6, 1.0);
    let diagonal = Lq::random(8, 5, 2, 5, 6, 1.0).with_diagonal_noise(3);
    for lq in [&general, &diagonal] {
        for form in [MeasurementForm::Predictor, MeasurementForm::Filtered] {
            for initial in [false, true] {
                for sigma in [0.7, -0.7, 0.0] {
                    compare(lq, Some(form), initial, sigma);
                }
            }
        }
    }
}

/// Without a measurement (perfect state information) the recursion is
/// iterative LEQG; it equals the dense recursion on `δx` alone.
#[test]
fn process_noise_only_equals_the_dense_recursion() {
    let general = Lq::random(11, 5, 2, 5, 7, 1.0);
    let diagonal = Lq::random(12, 5, 2, 5, 7, 1.0).with_diagonal_noise(4);
    for lq in [&general, &diagonal] {
        for initial in [false, true] {
            for sigma in [1.3, -0.9, 0.0] {
                compare(lq, None, initial, sigma);
            }
        }
    }
}

/// Classical discrete LEQG (Jacobson 1973) for `x⁺ = Ax + Bu + Cω`, cost
/// `½xᵀQx + ½uᵀRu`: `P̃ = (P'⁻¹ − σCΩCᵀ)⁻¹`, `K = (R + BᵀP̃B)⁻¹BᵀP̃A`,
/// `P = Q + AᵀP̃(A − BK)`, and the objective `½x₀ᵀP₀x₀ − Σ (1/2σ) log det(I −
/// σCΩCᵀP')`, computed here with explicit inverses.
#[test]
fn process_noise_only_is_jacobson_leqg() {
    let mut lq = Lq::random(3, 4, 3, 4, 8, 2.0);
    for t in 0..lq.horizon() {
        lq.f[t].fill(0.0);
        lq.q[t].fill(0.0);
        lq.r[t].fill(0.0);
        lq.N[t].fill(0.0);
    }
    lq.qT.fill(0.0);
    for sigma in [0.5, -0.5] {
        let rs = lq.solve(None, false, sigma).unwrap();
        let mut p = lq.QT.clone();
        let mut constant = 0.0;
        let mut gains = vec![];
        for t in (0..lq.horizon()).rev() {
            let (a, b, c) = (&lq.A[t], &lq.B[t], &lq.C[t]);
            let noise = c * &lq.Om[t] * c.transpose();
            constant -= (M::identity(lq.n, lq.n) - &noise * &p * sigma).determinant().ln() / (2.0 * sigma);
            let pt = inv(&(inv(&p) - &noise * sigma));
            let k = inv(&(&lq.R[t] + b.transpose() * &pt * b)) * b.transpose() * &pt * a;
            p = &lq.Q[t] + a.transpose() * &pt * (a - b * &k);
            p = 0.5 * (&p + p.transpose());
            gains.push(k);
        }
        gains.reverse();
        for (t, k) in gains.iter().enumerate() {
            assert_mat(&format!("σ = {sigma}: K[{t}]"), &to_dm(&rs.K()[t]), k, 1e-9);
        }
        assert_mat(&format!("σ = {sigma}: P[0]"), &to_dm(&rs.value_hessians()[0]), &p, 1e-9);
        let x0 = &lq.x0;
        let j = 0.5 * (x0.transpose() * &p * x0)[(0, 0)] + constant;
        assert!(
            close(rs.predicted_objective(), j, 1e-9),
            "σ = {sigma}: objective {} vs Jacobson {j}",
            rs.predicted_objective()
        );
    }
}

/// At σ = 0 the gains are DDP's whatever the noise (certainty equivalence,
/// separation); at σ = 1e-8 they differ from them by O(σ).
#[test]
fn small_sigma_gives_the_ddp_gains() {
    let lq = Lq::random(5, 4, 2, 4, 10, 1.0);
    let problem = lq.problem();
    let mut ddp = Ddp::new(problem);
    // Without regularisation, which DDP also adds to Vxx.
    ddp.options_mut().reg_min = 0.0;
    ddp.solve().unwrap();
    let (xs, us) = (ddp.xs().to_vec(), ddp.us().to_vec());
    for (form, sigma, tol) in [
        (Some(MeasurementForm::Predictor), 0.0, 1e-12),
        (Some(MeasurementForm::Filtered), 0.0, 1e-12),
        (None, 0.0, 1e-12),
        (Some(MeasurementForm::Predictor), 1e-8, 1e-6),
        (Some(MeasurementForm::Filtered), 1e-8, 1e-6),
        (None, 1e-8, 1e-6),
    ] {
        let mut rs = RiskSensitive::new(lq.problem(), lq.noise(form, true), sigma).unwrap();
        rs.set_candidate(&xs, &us, true).unwrap();
        rs.calc_diff();
        rs.backward_pass().unwrap();
        for t in 0..lq.horizon() {
            assert_mat(
                &format!("{form:?} σ = {sigma}: K[{t}]"),
                &to_dm(&rs.K()[t]),
                &to_dm(&ddp.K()[t]),
                tol,
            );
            let k = V::from_column_slice(&rs.k()[t]);
            assert!(k.amax() < 1e-9, "{form:?} σ = {sigma}: k[{t}] = {k} at DDP's optimum");
        }
    }
}

/// A σ large enough makes `I − σL̃ᵀS'L̃` indefinite: a `RiskBreakdown`
/// naming the knot, never NaN or a panic; and with a large initial-state
/// uncertainty the breakdown can come from the initial state alone.
#[test]
fn large_sigma_is_a_risk_breakdown() {
    let lq = Lq::random(9, 4, 2, 3, 6, 1.0);
    for form in [Some(MeasurementForm::Predictor), Some(MeasurementForm::Filtered), None] {
        match lq.solve(form, false, 1e4) {
            Err(SolverError::RiskBreakdown {
                knot: Some(k), sigma, ..
            }) => {
                assert!(k < lq.horizon());
                assert_eq!(sigma, 1e4);
            }
            Err(e) => panic!("{form:?}: {e}"),
            Ok(_) => panic!("{form:?}: no breakdown at σ = 1e4"),
        }
    }
    let mut lq = Lq::random(9, 4, 2, 3, 6, 1e-6);
    lq.P0 *= 1e8;
    // Knots: noise ~1e-7, fine at σ = 2; the initial state: P0 ~ 10.
    let e = lq.solve(Some(MeasurementForm::Predictor), true, 2.0).err();
    assert!(
        matches!(e, Some(SolverError::RiskBreakdown { knot: None, .. })),
        "{e:?}"
    );
    let msg = e.unwrap().to_string();
    assert!(msg.contains("initial-state uncertainty"), "{msg}");
    assert!(lq.solve(Some(MeasurementForm::Predictor), false, 2.0).is_ok());
}

/// The objective the solver predicts for its policy, `(1/σ) log E
/// exp(σL)` of the closed loop — the plant with its noise, the estimator
/// with its gains, `u = −k − K x̂` — agrees with a seeded Monte Carlo
/// estimate within its statistical error (σ kept well below the breakdown,
/// pitfalls §10), for both measurement forms and for perfect state
/// information.
/// The closed loop around the zero nominal: the plant, the Kalman
/// estimator with gains `G` in `form` (`None`: the state is known), the
/// policy `u = −k − K x̂`, with the noise factors computed once.
struct ClosedLoop<'a> {
    lq: &'a Lq,
    form: Option<MeasurementForm>,
    lp0: M,
    lom: Vec<M>,
    lga: Vec<M>,
}

impl<'a> ClosedLoop<'a> {
    fn new(lq: &'a Lq, form: Option<MeasurementForm>) -> Self {
        let chol = |a: &M| a.clone().cholesky().unwrap().l();
        Self {
            lq,
            form,
            lp0: chol(&lq.P0),
            lom: lq.Om.iter().map(chol).collect(),
            lga: lq.Ga.iter().map(chol).collect(),
        }
    }

    /// One draw of the cost.
    fn cost(&self, G: &[M], K: &[M], k: &[V], rng: &mut ChaCha8Rng) -> f64 {
        let lq = self.lq;
        let draw = |rng: &mut ChaCha8Rng, l: &M| l * V::from_fn(l.ncols(), |_, _| normal(rng));
        let mut x = &lq.x0 + draw(rng, &self.lp0);
        let mut xh = lq.x0.clone();
        let mut cost = 0.0;
        for t in 0..lq.horizon() {
            let est = if self.form.is_some() { &xh } else { &x };
            let u = -&k[t] - &K[t] * est;
            cost += 0.5 * (x.transpose() * &lq.Q[t] * &x)[(0, 0)]
                + 0.5 * (u.transpose() * &lq.R[t] * &u)[(0, 0)]
                + (x.transpose() * &lq.N[t] * &u)[(0, 0)]
                + lq.q[t].dot(&x)
                + lq.r[t].dot(&u);
            let w = &lq.C[t] * draw(rng, &self.lom[t]);
            let g = &lq.D[t] * draw(rng, &self.lga[t]);
            let xn = &lq.A[t] * &x + &lq.B[t] * &u + &lq.f[t] + &w;
            if let Some(form) = self.form {
                let prior = &lq.A[t] * &xh + &lq.B[t] * &u + &lq.f[t];
                let innovation = match form {
                    MeasurementForm::Predictor => &lq.J[t] * (&x - &xh) + &g,
                    MeasurementForm::Filtered => &lq.J[t] * (&xn - &prior) + &g,
                };
                xh = prior + &G[t] * innovation;
            }
            x = xn;
        }
        cost + 0.5 * (x.transpose() * &lq.QT * &x)[(0, 0)] + lq.qT.dot(&x)
    }
}

/// A seeded Monte Carlo estimate of `(1/σ) log E exp(σL)` from draws of
/// `L` (shifted by `shift` for range): `(estimate, standard error, relative
/// sd of exp(σ(L − shift)))`.
pub(super) fn monte_carlo(samples: usize, sigma: f64, shift: f64, mut draw: impl FnMut() -> f64) -> (f64, f64, f64) {
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..samples {
        let e = (sigma * (draw() - shift)).exp();
        sum += e;
        sum2 += e * e;
    }
    let mean = sum / samples as f64;
    let rel_sd = (sum2 / samples as f64 - mean * mean).sqrt() / mean;
    (
        shift + mean.ln() / sigma,
        rel_sd / (samples as f64).sqrt() / sigma.abs(),
        rel_sd,
    )
}

#[test]
fn predicted_objective_matches_monte_carlo() {
    let lq = Lq::random(21, 3, 1, 2, 8, 1.0);
    let samples = 200_000;
    for (form, sigma) in [
        (Some(MeasurementForm::Predictor), 0.3),
        (Some(MeasurementForm::Filtered), 0.3),
        (None, 0.3),
        (Some(MeasurementForm::Predictor), -0.3),
    ] {
        let rs = lq.solve(form, true, sigma).unwrap();
        let predicted = rs.predicted_objective();
        let gains: Vec<M> = rs.filter_gains().map(to_dm).collect();
        let K: Vec<M> = rs.K().iter().map(to_dm).collect();
        let k: Vec<V> = rs.k().iter().map(|v| V::from_column_slice(v)).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(1234);
        let cl = ClosedLoop::new(&lq, form);
        let (estimate, se, rel_sd) = monte_carlo(samples, sigma, predicted, || cl.cost(&gains, &K, &k, &mut rng));
        assert!(
            rel_sd < 3.0,
            "{form:?}: exp(σL) too spread (relative sd {rel_sd}) for a Monte Carlo check"
        );
        eprintln!(
            "{form:?} σ = {sigma}: Monte Carlo {estimate} ± {se} vs predicted {predicted} (relative sd {rel_sd})"
        );
        assert!(
            (estimate - predicted).abs() < 4.0 * se,
            "{form:?} σ = {sigma}: Monte Carlo {estimate} ± {se} vs predicted {predicted}"
        );
        // The check is sharp: the risk-neutral objective of the same policy
        // (its expected cost) is many standard errors away.
        let expected = lq.solve(form, true, 0.0).unwrap().predicted_objective();
        assert!(
            (expected - predicted).abs() > 10.0 * se,
            "{form:?} σ = {sigma}: the risk term {} is within 10 standard errors ({se})",
            predicted - expected
        );
    }
}

/// The whole solver on a linear-quadratic problem from an infeasible zero
/// guess: it converges to a feasible trajectory whose feed-forward steps
/// vanish, with a lower risk-sensitive objective than the guess's.
#[test]
fn solve_converges_on_a_linear_quadratic_problem() {
    let lq = Lq::random(13, 4, 2, 3, 12, 1.0);
    for (form, sigma) in [
        (Some(MeasurementForm::Predictor), 0.5),
        (Some(MeasurementForm::Filtered), -0.5),
        (None, 1.0),
    ] {
        let start = lq.solve(form, true, sigma).unwrap().objective();
        let mut rs = RiskSensitive::new(lq.problem(), lq.noise(form, true), sigma).unwrap();
        let report = rs.solve().unwrap_or_else(|e| panic!("{form:?}: {e}"));
        assert!(report.converged(), "{form:?}: {report:?}");
        assert!(report.is_feasible);
        assert!(report.iter <= 10, "{form:?}: {} iterations", report.iter);
        // On a linear-quadratic problem the local model is exact: every
        // trial's merit change (the deterministic cost's actual change plus
        // the predicted risk part) is the predicted improvement, from the
        // gaps of the cold start on (so the deterministic prediction equals
        // the actual change of the cost).
        assert!(report.history[0].ffeas > 1e-3, "{form:?}: the cold start has gaps");
        for (i, h) in report.history.iter().enumerate() {
            assert!(
                (h.dv - h.dv_exp).abs() <= 1e-9 * (1.0 + h.dv_exp.abs()),
                "{form:?}, iteration {i}: dv {} vs dv_exp {}",
                h.dv,
                h.dv_exp
            );
        }
        // The objective at the solution, with its own gains.
        rs.calc_diff();
        rs.backward_pass().unwrap();
        for (t, k) in rs.k().iter().enumerate() {
            assert!(k.iter().all(|v| v.abs() < 1e-6), "{form:?}: k[{t}] = {k:?}");
        }
        assert!(
            rs.objective() < start,
            "{form:?}: objective {} at the solution, {start} at the guess",
            rs.objective()
        );
    }
}

/// The batch form's cost `L = ½ξᵀMξ + bᵀξ + c`, accumulated knot by knot
/// from the state `x = a_x + Xξ` and control `u = a_u + Uξ` as affine maps
/// of the sources.
pub(super) struct BatchCost {
    m: M,
    b: V,
    c: f64,
}

impl BatchCost {
    pub(super) fn new(dim: usize) -> Self {
        Self {
            m: M::zeros(dim, dim),
            b: V::zeros(dim),
            c: 0.0,
        }
    }

    fn add(&mut self, (Q, R, N, q, r): (&M, &M, &M, &V, &V), ax: &V, X: &M, au: &V, U: &M) {
        self.m +=
            X.transpose() * Q * X + U.transpose() * R * U + X.transpose() * N * U + U.transpose() * N.transpose() * X;
        self.b += X.transpose() * (Q * ax + N * au + q) + U.transpose() * (R * au + N.transpose() * ax + r);
        self.c += 0.5 * ax.dot(&(Q * ax)) + 0.5 * au.dot(&(R * au)) + ax.dot(&(N * au)) + q.dot(ax) + r.dot(au);
    }

    /// The running cost of knot `t`.
    pub(super) fn stage(&mut self, lq: &Lq, t: usize, ax: &V, X: &M, au: &V, U: &M) {
        self.add((&lq.Q[t], &lq.R[t], &lq.N[t], &lq.q[t], &lq.r[t]), ax, X, au, U);
    }

    /// The terminal cost, and the form `(M, b, c)`.
    pub(super) fn terminal(mut self, lq: &Lq, ax: &V, X: &M) -> (M, V, f64) {
        let dim = X.ncols();
        let (none_m, none_n, none_v) = (M::zeros(0, 0), M::zeros(lq.n, 0), V::zeros(0));
        self.add(
            (&lq.QT, &none_m, &none_n, &lq.qT, &none_v),
            ax,
            X,
            &V::zeros(0),
            &M::zeros(0, dim),
        );
        (self.m, self.b, self.c)
    }
}

/// `L = ½ξᵀMξ + bᵀξ + c` of the closed loop (plant, Kalman estimator with
/// gains `G`, policy `u_t = ū_t − K_t (x̂_t − x̄_t)`) as a function of all the
/// standard normal sources `ξ = (η₀, η_ω,0, η_γ,0, …)` (`x₀ = x0 + L_P η₀`,
/// `w_t = C L_Ω η_ω`, `g_t = D L_Γ η_γ`): the batch form, built by carrying
/// every signal as an affine map of `ξ`.
fn batch_form(lq: &Lq, form: Option<MeasurementForm>, G: &[M], K: &[M], xs: &[V], us: &[V]) -> (M, V, f64) {
    let (n, horizon) = (lq.n, lq.horizon());
    let ny = lq.J[0].nrows();
    let per = n + if form.is_some() { ny } else { 0 };
    let dim = n + horizon * per;
    let chol = |a: &M| a.clone().cholesky().unwrap().l();
    let (mut ax, mut X) = (lq.x0.clone(), M::zeros(n, dim));
    X.view_mut((0, 0), (n, n)).copy_from(&chol(&lq.P0));
    let (mut ah, mut H) = (lq.x0.clone(), M::zeros(n, dim));
    let mut cost = BatchCost::new(dim);
    for t in 0..horizon {
        let (A, B) = (&lq.A[t], &lq.B[t]);
        // The policy sees the estimate (the state itself without a measurement).
        let (ae, E) = if form.is_some() { (&ah, &H) } else { (&ax, &X) };
        let au = &us[t] - &K[t] * (ae - &xs[t]);
        let U = -&K[t] * E;
        cost.stage(lq, t, &ax, &X, &au, &U);
        let col = n + t * per;
        let mut W = M::zeros(n, dim);
        W.view_mut((0, col), (n, n)).copy_from(&(&lq.C[t] * chol(&lq.Om[t])));
        let an = A * &ax + B * &au + &lq.f[t];
        let Xn = A * &X + B * &U + W;
        if let Some(form) = form {
            let mut Gm = M::zeros(ny, dim);
            Gm.view_mut((0, col + n), (ny, ny))
                .copy_from(&(&lq.D[t] * chol(&lq.Ga[t])));
            let ap = A * &ah + B * &au + &lq.f[t];
            let P = A * &H + B * &U;
            let (ai, I) = match form {
                MeasurementForm::Predictor => (&lq.J[t] * (&ax - &ah), &lq.J[t] * (&X - &H) + Gm),
                MeasurementForm::Filtered => (&lq.J[t] * (&an - &ap), &lq.J[t] * (&Xn - &P) + Gm),
            };
            ah = &ap + &G[t] * ai;
            H = &P + &G[t] * I;
        }
        ax = an;
        X = Xn;
    }
    cost.terminal(lq, &ax, &X)
}

/// `(1/σ) log E exp(σL)` and `E[L]` of `L = ½ξᵀMξ + bᵀξ + c`, `ξ ~ N(0, I)`;
/// `None` where the expectation is infinite (`I − σM` not positive definite).
pub(super) fn batch_objective(Mq: &M, b: &V, c: f64, sigma: f64) -> (Option<f64>, f64) {
    let expected = c + 0.5 * Mq.trace();
    let a = M::identity(Mq.nrows(), Mq.nrows()) - Mq * sigma;
    let j = a.clone().cholesky().map(|ch| {
        let logdet: f64 = 2.0 * ch.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        c - logdet / (2.0 * sigma) + 0.5 * sigma * b.dot(&ch.solve(b))
    });
    (j, expected)
}

/// `RiskSensitive::evaluate_policy` against the batch form, for any gains
/// (DDP's, the solver's own, random ones), around feasible and infeasible
/// nominals, both measurement forms and none, σ of both signs: the
/// objective and the expected cost to 1e-9 relative; the existence
/// condition exactly where the batch form's `I − σM` stops being positive
/// definite (σ* = 1/λ_max(M): 0.95σ* evaluates, 1.05σ* is the breakdown);
/// and at the solver's own iterate its own objective.
#[test]
fn policy_evaluation_equals_the_batch_form() {
    let lq = Lq::random(31, 3, 2, 2, 6, 1.0);
    let horizon = lq.horizon();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // A feasible nominal: the rollout of random controls.
    let us_f: Vec<V> = (0..horizon).map(|_| rand_vec(&mut rng, lq.m, 0.3)).collect();
    let mut xs_f = vec![lq.x0.clone()];
    for t in 0..horizon {
        let next = &lq.A[t] * &xs_f[t] + &lq.B[t] * &us_f[t] + &lq.f[t];
        xs_f.push(next);
    }
    let (xs_z, us_z) = (vec![V::zeros(lq.n); horizon + 1], vec![V::zeros(lq.m); horizon]);
    let mut ddp = Ddp::new(lq.problem());
    ddp.solve().unwrap();
    let ddp_K: Vec<M> = ddp.K().iter().map(to_dm).collect();
    let random_K: Vec<M> = (0..horizon).map(|_| rand_mat(&mut rng, lq.m, lq.n, 0.3)).collect();
    let vecs = |v: &[V]| v.iter().map(|x| x.as_slice().to_vec()).collect::<Vec<_>>();
    for form in [Some(MeasurementForm::Predictor), Some(MeasurementForm::Filtered), None] {
        let G = dense(&lq, form, true, 0.0, false).G;
        for (gains, what) in [(&ddp_K, "DDP"), (&random_K, "random")] {
            for (xs, us, nominal) in [(&xs_f, &us_f, "feasible"), (&xs_z, &us_z, "zero")] {
                let (Mq, b, c) = batch_form(&lq, form, &G, gains, xs, us);
                for sigma in [0.4, -0.4, 1e-6] {
                    let what = format!("{form:?}, {what} gains, {nominal} nominal, σ = {sigma}");
                    let (want, expected) = batch_objective(&Mq, &b, c, sigma);
                    let mut rs = RiskSensitive::new(lq.problem(), lq.noise(form, true), sigma).unwrap();
                    let k: Vec<Mat<f64>> = gains.iter().map(to_mat).collect();
                    let e = rs.evaluate_policy(&vecs(xs), &vecs(us), &k).unwrap();
                    let want = want.expect("within the existence region");
                    assert!(
                        close(e.objective, want, 1e-9),
                        "{what}: J {} vs batch {want}",
                        e.objective
                    );
                    assert!(
                        close(e.expected, expected, 1e-9),
                        "{what}: E[L] {} vs batch {expected}",
                        e.expected
                    );
                    assert_eq!(e.sigma, sigma);
                }
                // The existence condition, from the batch form's spectrum.
                let lmax = Mq.symmetric_eigenvalues().max();
                let star = 1.0 / lmax;
                for (scale, exists) in [(0.95, true), (1.05, false)] {
                    let sigma = scale * star;
                    let mut rs = RiskSensitive::new(lq.problem(), lq.noise(form, true), sigma).unwrap();
                    let k: Vec<Mat<f64>> = gains.iter().map(to_mat).collect();
                    let r = rs.evaluate_policy(&vecs(xs), &vecs(us), &k);
                    assert_eq!(batch_objective(&Mq, &b, c, sigma).0.is_some(), exists);
                    match r {
                        Ok(e) => assert!(exists, "{form:?} {what}: σ = {sigma} > σ* = {star} evaluated to {e:?}"),
                        Err(SolverError::RiskBreakdown { .. }) => {
                            assert!(!exists, "{form:?} {what}: σ = {sigma} < σ* = {star} broke down")
                        }
                        Err(e) => panic!("{form:?} {what}: {e}"),
                    }
                }
            }
        }
        // The solver's own policy at its own iterate: its objective.
        let sigma = 0.3;
        let mut rs = lq.solve(form, true, sigma).unwrap();
        let (xs, us) = lq.problem().zero_trajectory();
        let own = rs.objective();
        let K: Vec<Mat<f64>> = rs.K().to_vec();
        let e = rs.evaluate_policy(&xs, &us, &K).unwrap();
        assert!(
            close(e.objective, own, 1e-10),
            "{form:?}: {} vs the sweep's {own}",
            e.objective
        );
    }
    // Gains of the wrong shape are an error, not a panic.
    let mut rs = RiskSensitive::new(lq.problem(), lq.noise(None, true), 0.1).unwrap();
    let bad: Vec<Mat<f64>> = (0..horizon).map(|_| Mat::zeros(lq.m, lq.n + 1)).collect();
    assert!(rs.evaluate_policy(&vecs(&xs_f), &vecs(&us_f), &bad).is_err());
    assert!(rs.evaluate_policy(&vecs(&xs_f), &vecs(&us_f), &bad[1..]).is_err());
}

/// `evaluate_policy` of DDP's gains (a policy no risk-sensitive solver
/// computed) against a seeded Monte Carlo of the closed loop (plant,
/// Kalman estimator, policy), within four standard errors, σ of both signs
/// and both measurement forms; the risk-neutral value is far outside.
#[test]
fn policy_evaluation_matches_monte_carlo() {
    let lq = Lq::random(23, 3, 1, 2, 8, 1.0);
    let samples = 100_000;
    let mut ddp = Ddp::new(lq.problem());
    ddp.solve().unwrap();
    let K: Vec<M> = ddp.K().iter().map(to_dm).collect();
    let (xs0, us0) = lq.problem().zero_trajectory();
    for (form, sigma) in [
        (MeasurementForm::Predictor, 0.3),
        (MeasurementForm::Filtered, 0.3),
        (MeasurementForm::Predictor, -0.3),
    ] {
        let mut rs = RiskSensitive::new(lq.problem(), lq.noise(Some(form), true), sigma).unwrap();
        let e = rs.evaluate_policy(&xs0, &us0, ddp.K()).unwrap();
        let gains: Vec<M> = rs.filter_gains().map(to_dm).collect();
        let zero = vec![V::zeros(lq.m); lq.horizon()];
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let cl = ClosedLoop::new(&lq, Some(form));
        let (estimate, se, rel_sd) = monte_carlo(samples, sigma, e.objective, || cl.cost(&gains, &K, &zero, &mut rng));
        assert!(rel_sd < 3.0, "{form:?}: exp(σL) too spread ({rel_sd})");
        assert!(
            (estimate - e.objective).abs() < 4.0 * se,
            "{form:?} σ = {sigma}: Monte Carlo {estimate} ± {se} vs evaluated {}",
            e.objective
        );
        assert!(
            (e.expected - e.objective).abs() > 10.0 * se,
            "{form:?} σ = {sigma}: the risk term {} is within 10 standard errors ({se})",
            e.objective - e.expected
        );
    }
}
