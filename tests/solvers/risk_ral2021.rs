//! The `ral2021` variant of the risk-sensitive solver (the original RA-L
//! 2021 code's first-order recursion with `F = A_t`):
//!
//! - against an independent dense computation written here on the
//!   augmented system in `(δx, δx̂)` (plain 2n-dimensional matrix algebra,
//!   explicit inverses): filter, gains and value blocks;
//! - σ = 0 gives DDP's gains and DDP's value on `x̂ = x`;
//! - typed errors for the measurements `F = A_t` cannot represent;
//! - its outer loop on a linear-quadratic problem and on the Solo12 swing.
#![allow(non_snake_case)]

use crocus::linalg::Mat;
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise, NoiseError};
use crocus::problem::ShootingProblem;
use crocus::solver::{Ddp, OnBreakdown, RiskSensitive, RiskSensitiveRal2021, SolveStatus, Solver, SolverError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::dense_lq::*;

/// A time-varying linear-quadratic problem and its noise as plain matrices.
struct Lq {
    n: usize,
    m: usize,
    A: Vec<M>,
    B: Vec<M>,
    Q: Vec<M>,
    R: Vec<M>,
    N: Vec<M>,
    q: Vec<V>,
    r: Vec<V>,
    QT: M,
    qT: V,
    x0: V,
    C: Vec<M>,
    Om: Vec<M>,
    D: Vec<M>,
    Ga: Vec<M>,
    P0: M,
}

/// The measurements the variant takes: the next state (`F = A_t`), the
/// current state (`F = I`), none.
const FORMS: [Option<MeasurementForm>; 3] = [Some(MeasurementForm::Filtered), Some(MeasurementForm::Predictor), None];
const FILTERED: Option<MeasurementForm> = Some(MeasurementForm::Filtered);

fn sym(a: &M) -> M {
    (a + a.transpose()) * 0.5
}

impl Lq {
    fn random(seed: u64, n: usize, m: usize, horizon: usize) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut lq = Lq {
            n,
            m,
            A: vec![],
            B: vec![],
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
            D: vec![],
            Ga: vec![],
            P0: rand_pd(&mut rng, n, 0.05),
        };
        for _ in 0..horizon {
            lq.A.push(M::identity(n, n) + rand_mat(&mut rng, n, n, 0.2));
            lq.B.push(rand_mat(&mut rng, n, m, 0.5));
            lq.Q.push(rand_pd(&mut rng, n, 1.0));
            lq.R.push(rand_pd(&mut rng, m, 0.5));
            lq.N.push(rand_mat(&mut rng, n, m, 0.05));
            lq.q.push(rand_vec(&mut rng, n, 0.2));
            lq.r.push(rand_vec(&mut rng, m, 0.2));
            lq.C.push(M::identity(n, n) + rand_mat(&mut rng, n, n, 0.3));
            lq.Om.push(rand_pd(&mut rng, n, 0.05));
            lq.D.push(M::identity(n, n) + rand_mat(&mut rng, n, n, 0.2));
            lq.Ga.push(rand_pd(&mut rng, n, 0.1));
        }
        lq
    }

    fn horizon(&self) -> usize {
        self.A.len()
    }

    fn problem(&self) -> ShootingProblem {
        lq_problem(LqMatrices {
            A: &self.A,
            B: &self.B,
            f: None,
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

    /// The noise: process `C Ω Cᵀ`, and (if `form`) the full state
    /// measured in that form with `D Γ Dᵀ`; `P_0` as initial covariance.
    fn noise(&self, form: Option<MeasurementForm>) -> Noise {
        let t = self.horizon();
        let process = (0..t)
            .map(|i| Channel::new("process", &to_mat(&self.C[i]), &to_mat(&self.Om[i])).unwrap())
            .collect();
        let measurement = form.map(|form| {
            let ms = (0..t)
                .map(|i| {
                    let ch = Channel::new("measurement", &to_mat(&self.D[i]), &to_mat(&self.Ga[i])).unwrap();
                    Measurement::full_state(ch)
                })
                .collect();
            (form, ms)
        });
        Noise {
            process,
            measurement,
            initial: Channel::covariance("P0", &to_mat(&self.P0)).unwrap(),
        }
    }

    /// The variant after one filter and backward pass at the zero trajectory.
    fn pass(&self, form: Option<MeasurementForm>, sigma: f64) -> RiskSensitiveRal2021 {
        let problem = self.problem();
        let (xs, us) = problem.zero_trajectory();
        let mut rs = RiskSensitive::ral2021(problem, self.noise(form), sigma).unwrap();
        rs.set_candidate(&xs, &us, true).unwrap();
        rs.calc_diff();
        rs.backward_pass().unwrap();
        rs
    }
}

/// What the dense reference computes (at the zero trajectory: `Lx = q`, `Lu = r`).
struct Dense {
    G: Vec<M>,
    Sigma: Vec<M>,
    K: Vec<M>,
    k: Vec<V>,
    S: Vec<M>,
    s: Vec<V>,
}

/// The research note's §1.2 filter with `F = A` and §1.4 recursion, written
/// on the augmented system: `Ã = [[A, 0], [GA, A − GA]]`, `B̃ = [B; B]`,
/// `N = blockdiag(Ω̄, GΓ̄Gᵀ)`, `Ŝ = S̃' + σS̃'NS̃'`, `ŝ = s̃' + σS̃'Ns̃'`, the
/// Q function of `(z, u)`, `K = Quu⁻¹(Quˣ + Quˣ̂)`, the value of `δu = −k −
/// Kδx̂` (`K̂ = [0, −K]`), then the cross block symmetrised. Without a
/// measurement the same on `δx` with `N = Ω̄` and the full-state policy.
fn dense(lq: &Lq, form: Option<MeasurementForm>, sigma: f64) -> Dense {
    let (xs, us) = (
        vec![V::zeros(lq.n); lq.horizon() + 1],
        vec![V::zeros(lq.m); lq.horizon()],
    );
    dense_at(lq, form, sigma, &xs, &us, true)
}

/// [`dense`] around the trajectory `(xs, us)` (`Lx = Qx + Nu + q`, `Lu =
/// Ru + Nᵀx + r`), with or without the symmetrisation of `Sˣˣ̂`.
fn dense_at(lq: &Lq, form: Option<MeasurementForm>, sigma: f64, xs: &[V], us: &[V], symmetrise: bool) -> Dense {
    let measured = form.is_some();
    let (n, m, horizon) = (lq.n, lq.m, lq.horizon());
    let z = |r: usize, c: usize| M::zeros(r, c);
    let mut G = vec![];
    let mut Sigma = vec![lq.P0.clone()];
    let mut Lam = vec![];
    for t in 0..horizon {
        let A = &lq.A[t];
        let om = &lq.C[t] * &lq.Om[t] * lq.C[t].transpose();
        if !measured {
            Sigma.push(z(n, n));
            continue;
        }
        let ga = &lq.D[t] * &lq.Ga[t] * lq.D[t].transpose();
        let sig = &Sigma[t];
        // The original code's shortcut F = A (filtered form), or F = I (predictor).
        let eye = M::identity(n, n);
        let F = if form == Some(MeasurementForm::Filtered) {
            A
        } else {
            &eye
        };
        let g = A * sig * F.transpose() * inv(&(F * sig * F.transpose() + &ga));
        let e = A - &g * F;
        let lam = &g * &ga * g.transpose();
        Sigma.push(&e * sig * e.transpose() + &om + &lam);
        G.push(g);
        Lam.push(lam);
    }
    let nz = if measured { 2 * n } else { n };
    let mut S = vec![z(nz, nz); horizon + 1];
    let mut s = vec![V::zeros(nz); horizon + 1];
    S[horizon].view_mut((0, 0), (n, n)).copy_from(&lq.QT);
    s[horizon].rows_mut(0, n).copy_from(&(&lq.qT + &lq.QT * &xs[horizon]));
    let mut K = vec![z(m, n); horizon];
    let mut k = vec![V::zeros(m); horizon];
    for t in (0..horizon).rev() {
        let (A, B) = (&lq.A[t], &lq.B[t]);
        let om = &lq.C[t] * &lq.Om[t] * lq.C[t].transpose();
        let (At, Bt, Nn, Lzz, Luz) = if measured {
            let h = if form == FILTERED { &G[t] * A } else { G[t].clone() };
            (
                stack2(A, &z(n, n), &h, &(A - &h)),
                stack2(B, &z(n, 0), B, &z(n, 0)),
                blockdiag(&om, &Lam[t]),
                blockdiag(&lq.Q[t], &z(n, n)),
                {
                    let mut u = z(m, 2 * n);
                    u.view_mut((0, 0), (m, n)).copy_from(&lq.N[t].transpose());
                    u
                },
            )
        } else {
            (A.clone(), B.clone(), om, lq.Q[t].clone(), lq.N[t].transpose())
        };
        let lx = &lq.q[t] + &lq.Q[t] * &xs[t] + &lq.N[t] * &us[t];
        let lu = &lq.r[t] + &lq.R[t] * &us[t] + lq.N[t].transpose() * &xs[t];
        let lz = if measured {
            let mut v = V::zeros(2 * n);
            v.rows_mut(0, n).copy_from(&lx);
            v
        } else {
            lx
        };
        let (Sn, sn) = (&S[t + 1], &s[t + 1]);
        let Sh = Sn + Sn * &Nn * Sn * sigma;
        let sh = sn + Sn * &Nn * sn * sigma;
        let Qzz = &Lzz + At.transpose() * &Sh * &At;
        let Quz = &Luz + Bt.transpose() * &Sh * &At;
        let Quu = &lq.R[t] + Bt.transpose() * &Sh * &Bt;
        let Qz = &lz + At.transpose() * &sh;
        let Qu = &lu + Bt.transpose() * &sh;
        let qi = inv(&Quu);
        let kt = &qi * &Qu;
        let (St, st) = if measured {
            let Kt = &qi * (Quz.columns(0, n) + Quz.columns(n, n));
            let mut Kh = z(m, 2 * n);
            Kh.view_mut((0, n), (m, n)).copy_from(&(-&Kt));
            let St = &Qzz + Kh.transpose() * &Quz + Quz.transpose() * &Kh + Kh.transpose() * &Quu * &Kh;
            let st = &Qz + Kh.transpose() * &Qu - Quz.transpose() * &kt - Kh.transpose() * &Quu * &kt;
            K[t] = Kt;
            // The original code's symmetrised cross block.
            let cross = if symmetrise {
                sym(&St.view((0, n), (n, n)).into_owned())
            } else {
                St.view((0, n), (n, n)).into_owned()
            };
            let mut St = St;
            St.view_mut((0, n), (n, n)).copy_from(&cross);
            St.view_mut((n, 0), (n, n)).copy_from(&cross.transpose());
            (St, st)
        } else {
            let Kt = &qi * &Quz;
            let St = sym(&(&Qzz - Quz.transpose() * &Kt));
            let st = &Qz - Quz.transpose() * &kt;
            K[t] = Kt;
            (St, st)
        };
        S[t] = St;
        s[t] = st;
        k[t] = kt;
    }
    Dense { G, Sigma, K, k, S, s }
}

fn assert_vec(what: &str, a: &[f64], b: &V, tol: f64) {
    let (a, b) = (
        M::from_column_slice(a.len(), 1, a),
        M::from_column_slice(b.len(), 1, b.as_slice()),
    );
    assert_mat(what, &a, &b, tol);
}

/// The variant's filter, gains and value blocks equal the dense augmented
/// computation to 1e-9, with and without a measurement, for both signs of σ.
#[test]
fn ral2021_equals_the_dense_first_order_recursion() {
    let lq = Lq::random(11, 4, 2, 8);
    for form in FORMS {
        let measured = form.is_some();
        for sigma in [0.0, 0.7, -0.7] {
            let what = format!("measurement {form:?}, σ = {sigma}");
            let rs = lq.pass(form, sigma);
            let d = dense(&lq, form, sigma);
            for t in 0..lq.horizon() {
                if measured {
                    assert_mat(&format!("{what}: G[{t}]"), &to_dm(&rs.filter_gains()[t]), &d.G[t], 1e-9);
                }
                assert_mat(&format!("{what}: K[{t}]"), &to_dm(&rs.K()[t]), &d.K[t], 1e-9);
                assert_vec(&format!("{what}: k[{t}]"), &rs.k()[t], &d.k[t], 1e-9);
            }
            for t in 0..=lq.horizon() {
                assert_mat(
                    &format!("{what}: Σ[{t}]"),
                    &to_dm(&rs.covariances()[t]),
                    &d.Sigma[t],
                    1e-9,
                );
                assert_mat(
                    &format!("{what}: S[{t}]"),
                    &to_dm(&rs.value_hessians()[t]),
                    &d.S[t],
                    1e-9,
                );
                assert_vec(&format!("{what}: s[{t}]"), &rs.value_gradients()[t], &d.s[t], 1e-9);
            }
        }
    }
}

/// σ = 0: the set `x̂ = x` is invariant (`x̂⁺ = GAx + (A − GA)x̂ + Bu = x⁺`)
/// and the Q function on it only sees the value there, so by induction
/// from `S_T = blockdiag(Lxx, 0)` the sum `K = Kˣ + Kˣ̂` and `k` are DDP's
/// exactly, and `Sˣˣ + 2Sˣˣ̂ + Sˣ̂ˣ̂`, `sˣ + sˣ̂` are DDP's `Vxx`, `Vx`
/// (symmetrising `Sˣˣ̂` does not change `Sˣˣ̂ + Sˣˣ̂ᵀ`). The split itself
/// is not the separation principle's (`Kˣ̂ ≠ 0` in general), so the
/// individual blocks differ from DDP's.
#[test]
fn zero_sigma_gives_the_ddp_gains_and_value() {
    let lq = Lq::random(5, 4, 2, 10);
    let problem = lq.problem();
    let (xs, us) = problem.zero_trajectory();
    let mut ddp = Ddp::new(problem);
    ddp.set_candidate(&xs, &us, true).unwrap();
    ddp.calc_diff();
    ddp.backward_pass().unwrap(); // μ = 0 before any solve
    for form in FORMS {
        let measured = form.is_some();
        let rs = lq.pass(form, 0.0);
        for t in 0..lq.horizon() {
            assert_mat(&format!("K[{t}]"), &to_dm(&rs.K()[t]), &to_dm(&ddp.K()[t]), 1e-10);
            assert_vec(
                &format!("k[{t}]"),
                &rs.k()[t],
                &V::from_column_slice(&ddp.k()[t]),
                1e-10,
            );
        }
        for t in 0..=lq.horizon() {
            assert_mat(&format!("Vxx[{t}]"), &to_dm(&rs.Vxx()[t]), &to_dm(&ddp.Vxx()[t]), 1e-10);
            assert_vec(
                &format!("Vx[{t}]"),
                &rs.Vx()[t],
                &V::from_column_slice(&ddp.Vx()[t]),
                1e-10,
            );
        }
        if measured {
            // The blocks are not DDP's: the estimate's block carries value.
            let n = lq.n;
            let s = to_dm(&rs.value_hessians()[0]);
            assert!(s.view((n, n), (n, n)).amax() > 1e-3, "Sˣ̂ˣ̂ is not zero");
        }
    }
}

/// The full step `u = ū − k − K(x ⊖ x̄)` of a linear-quadratic problem.
fn full_step(lq: &Lq, d: &Dense, xs: &[V], us: &[V]) -> (Vec<V>, Vec<V>) {
    let mut x = vec![lq.x0.clone()];
    let mut u = vec![];
    for t in 0..lq.horizon() {
        let ut = &us[t] - &d.k[t] - &d.K[t] * (&x[t] - &xs[t]);
        x.push(&lq.A[t] * &x[t] + &lq.B[t] * &ut);
        u.push(ut);
    }
    (x, u)
}

/// Why the variant does not converge on a linear-quadratic problem with a
/// measurement at σ ≠ 0 (see the loop test): the recursion evaluated again
/// after its own full step should find `k = 0` (the model is exact), and
/// does when the cross block `Sˣˣ̂` is kept whole; symmetrised, `Sˣˣ̂` is no
/// longer the derivative of `sˣ`, `sˣ̂` along the step (only their sum's is
/// kept), the noise weighs the two halves differently (`Ω̄` vs `Λ`), and a
/// residual `k` remains. At σ = 0 only the sum matters and both vanish.
#[test]
fn symmetrised_cross_block_leaves_a_residual_step() {
    let lq = Lq::random(7, 4, 2, 12);
    let (n, m, horizon) = (lq.n, lq.m, lq.horizon());
    let (x0, u0) = (vec![V::zeros(n); horizon + 1], vec![V::zeros(m); horizon]);
    let knorm = |d: &Dense| d.k.iter().map(|k| k.norm()).sum::<f64>();
    for sigma in [0.0, 0.5] {
        for symmetrise in [false, true] {
            let d = dense_at(&lq, FILTERED, sigma, &x0, &u0, symmetrise);
            let (x1, u1) = full_step(&lq, &d, &x0, &u0);
            let r = knorm(&dense_at(&lq, FILTERED, sigma, &x1, &u1, symmetrise));
            eprintln!("σ = {sigma}, symmetrised {symmetrise}: Σ‖k‖ after the full step {r:e}");
            if sigma == 0.0 || !symmetrise {
                assert!(r < 1e-12, "σ = {sigma}, symmetrised {symmetrise}: {r:e}");
            } else {
                assert!(r > 1e-5, "σ = {sigma}: {r:e}");
            }
        }
    }
    // The solver's recursion is the symmetrised one: the same residual.
    let mut rs = RiskSensitive::ral2021(lq.problem(), lq.noise(FILTERED), 0.5).unwrap();
    rs.options_mut().reg_min = 0.0;
    rs.options_mut().max_iter = 2;
    let r = rs.solve().unwrap();
    let d = dense_at(&lq, FILTERED, 0.5, &x0, &u0, true);
    let (x1, u1) = full_step(&lq, &d, &x0, &u0);
    let r1 = knorm(&dense_at(&lq, FILTERED, 0.5, &x1, &u1, true));
    assert!(close(r.history[1].stop, r1, 1e-6), "{} vs {r1}", r.history[1].stop);
}

/// Measurements the variant cannot represent (not the full state) are
/// refused with a typed error.
#[test]
fn unsupported_measurements_are_refused() {
    let lq = Lq::random(3, 4, 2, 5);
    let n = lq.n;
    // A partial measurement.
    let jac = Mat::from_fn(2, n, |i, j| if i == j { 1.0 } else { 0.0 });
    let m = Measurement::new(jac, Channel::isotropic("Γ", 2, 0.1).unwrap()).unwrap();
    let noise = Noise::with_measurement(
        5,
        Channel::isotropic("Ω", n, 0.1).unwrap(),
        MeasurementForm::Filtered,
        m,
    );
    let e = RiskSensitive::ral2021(lq.problem(), noise, 0.1).err().expect("refused");
    assert!(matches!(e, NoiseError::Unsupported { .. }), "{e}");
    // A full-size Jacobian that is not the identity.
    let jac = Mat::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.0 });
    let m = Measurement::new(jac, Channel::isotropic("Γ", n, 0.1).unwrap()).unwrap();
    let noise = Noise::with_measurement(
        5,
        Channel::isotropic("Ω", n, 0.1).unwrap(),
        MeasurementForm::Filtered,
        m,
    );
    let e = RiskSensitive::ral2021(lq.problem(), noise, 0.1).err().expect("refused");
    assert!(matches!(e, NoiseError::Unsupported { .. }), "{e}");
    // The full state in the filtered form is accepted, as is no measurement.
    assert!(RiskSensitive::ral2021(lq.problem(), lq.noise(FILTERED), 0.1).is_ok());
    assert!(RiskSensitive::ral2021(lq.problem(), lq.noise(None), 0.1).is_ok());
}

/// The outer loop on a linear-quadratic problem from the zero guess: the
/// first full step (accepted unconditionally) lands on the model's
/// minimiser; the result is feasible, and at σ = 0 it is DDP's optimum.
/// With the default `μ = 1e-9` on `Quu` the next directions are of order
/// 1e-8 (`Σ‖k‖ < th_stop` is practically unreachable, as in the original)
/// and no trial decreases the cost: the loop ends after 6 little
/// improvements. Without regularisation `Σ‖k‖` vanishes after the first
/// step — except with a measurement at σ ≠ 0, where the symmetrised cross
/// block leaves a residual step: here at σ = 0.5 the deterministic-cost
/// line search rejects it (the loop ends on the little-improvement rule,
/// `Σ‖k‖ ≈ 2.6e-4`), at σ = −0.5 it accepts it and converges in a few
/// more iterations.
#[test]
fn ral2021_loop_converges_on_a_linear_quadratic_problem() {
    let lq = Lq::random(7, 4, 2, 12);
    let mut ddp = Ddp::new(lq.problem());
    ddp.options_mut().reg_min = 0.0;
    let optimum = ddp.solve().unwrap().cost;
    for form in FORMS {
        let measured = form.is_some();
        for sigma in [0.0, 0.5, -0.5] {
            let what = format!("measurement {form:?}, σ = {sigma}");
            let mut rs = RiskSensitive::ral2021(lq.problem(), lq.noise(form), sigma).unwrap();
            assert_eq!(rs.name(), "RiskSensitiveRal2021");
            let r = rs.solve().unwrap();
            assert!(r.converged() && r.is_feasible, "{what}: {r:?}");
            assert!(r.history[0].accepted && r.history[0].step == 1.0);
            let little = r.history.iter().filter(|h| h.step == 0.5f64.powi(9)).count();
            assert!(r.stop < 1e-9 || little == 6, "{what}: {r:?}");
            // The residual of μ = 1e-9 (larger where σ < 0 lowers Quu), and
            // with a measurement at σ ≠ 0 the residual step (see
            // `symmetrised_cross_block_leaves_a_residual_step`).
            let residual = if sigma != 0.0 { 1e-3 } else { 1e-6 };
            assert!(r.stop < residual, "{what}: Σ‖k‖ = {:e}", r.stop);
            if sigma == 0.0 {
                assert!(
                    close(r.cost, optimum, 1e-12),
                    "{what}: cost {} vs DDP {optimum}",
                    r.cost
                );
            }
            rs.options_mut().reg_min = 0.0;
            let r = rs.solve().unwrap();
            if measured && sigma != 0.0 {
                assert!(r.converged(), "{what}, μ = 0: {r:?}");
            } else {
                assert!(r.converged() && r.iter <= 1 && r.stop < 1e-9, "{what}, μ = 0: {r:?}");
            }
        }
    }
}

/// `on_breakdown: keep_last_gains` when a backward pass fails at a middle
/// knot at every regularisation: a large process noise at knot 6 with
/// σ < 0 makes `Quu` there indefinite beyond `reg_max`. Failing, the solve
/// is the typed error; keeping, it ends with the guess (nothing was
/// accepted), the gains the failed passes wrote after knot 6 (those of the
/// last pass, at the last `μ`), zeros up to knot 6, and a record saying so.
#[test]
fn keep_last_gains_after_a_backward_pass_that_fails_at_every_regularisation() {
    let mut lq = Lq::random(3, 4, 2, 12);
    lq.Om[6] = &lq.Om[6] * 1e4;
    let (bad, sigma) = (6, -50.0);
    let options = |rs: &mut RiskSensitiveRal2021| {
        rs.options_mut().reg_max = 1e3;
    };
    let mut failing = RiskSensitive::ral2021(lq.problem(), lq.noise(None), sigma).unwrap();
    options(&mut failing);
    assert_eq!(failing.on_breakdown(), OnBreakdown::Fail);
    let e = failing.solve().unwrap_err();
    let SolverError::QuuNotPositiveDefinite { iter: 0, node, preg } = e.clone() else {
        panic!("expected Quu not positive definite at iteration 0: {e:?}")
    };
    assert_eq!(node, bad, "{e}");

    let mut keeping = RiskSensitive::ral2021(lq.problem(), lq.noise(None), sigma).unwrap();
    options(&mut keeping);
    keeping.set_on_breakdown(OnBreakdown::KeepLastGains);
    let (xs0, us0) = keeping.problem().zero_trajectory();
    let r = keeping.solve().unwrap();
    assert_eq!(r.status, SolveStatus::KeptLastGains);
    assert!(!r.converged());
    assert_eq!(keeping.xs(), &xs0[..], "no step was accepted");
    assert_eq!(keeping.us(), &us0[..]);
    let kept = keeping.kept_gains().expect("a record of the kept gains").clone();
    assert_eq!(kept.cause, e);
    // The last pass ran at μ = preg / 10 (the increase that reached the cap
    // followed it) and failed at knot 6, having written knots 7…11.
    let last = preg / 10.0;
    for t in 0..12 {
        if t <= bad {
            assert_eq!(kept.written[t], None, "knot {t}");
            assert!(keeping.K()[t].norm_l2() == 0.0, "knot {t}: never written");
        } else {
            assert_eq!(kept.written[t], Some((0, last)), "knot {t}");
            assert!(kept.from_failed_pass[t], "knot {t}");
            assert!(keeping.K()[t].norm_l2() > 0.0, "knot {t}");
        }
    }
    assert_eq!(kept.failed_knots(), (0..12).collect::<Vec<_>>());
    // Those gains are the failing solver's, which the same passes wrote.
    for t in bad + 1..12 {
        assert_eq!(keeping.K()[t], failing.K()[t], "knot {t}");
    }
    let risk = keeping.risk().expect("the risk part");
    assert_eq!(risk.kept_gains.as_ref(), Some(&kept));
    let summary = kept.summary();
    assert!(
        summary.contains("knots 0–6: no pass") && summary.contains("knots 7–11: a failed pass of iteration 0"),
        "{summary}"
    );
}

/// `keep_last_gains` when the schedule's cap is reached after little
/// improvements (a small `reg_max`): the gains are the last successful
/// pass's, at every knot.
#[test]
fn keep_last_gains_at_the_regularisation_cap_of_the_line_search() {
    let lq = Lq::random(7, 4, 2, 12);
    for keep in [false, true] {
        let mut rs = RiskSensitive::ral2021(lq.problem(), lq.noise(FILTERED), 0.5).unwrap();
        rs.options_mut().reg_max = 1e-7;
        if keep {
            rs.set_on_breakdown(OnBreakdown::KeepLastGains);
        }
        match rs.solve() {
            Err(e) => {
                assert!(!keep, "{e}");
                assert!(matches!(e, SolverError::RegularizationExhausted { .. }), "{e}");
            }
            Ok(r) => {
                assert!(keep, "{r:?}");
                assert_eq!(r.status, SolveStatus::KeptLastGains);
                let kept = rs.kept_gains().unwrap();
                assert!(matches!(kept.cause, SolverError::RegularizationExhausted { .. }));
                assert!(kept.failed_knots().is_empty(), "{kept:?}");
                let last = r.history.last().unwrap().iter;
                assert!(
                    kept.written.iter().all(|w| w.is_some_and(|(i, _)| i == last)),
                    "{kept:?}"
                );
            }
        }
    }
}

mod solo12 {
    use super::*;
    use crocus::noise::contact::{landing_window, ContactModel, ContactNoise, FootVariances, KnotContacts};
    use crocus::solver::Fddp;

    fn swing() -> crocus::dsl::Problem {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/swing.yaml");
        crocus::dsl::load(path).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The per-knot contacts of the plan and the knot of the planned touch-down.
    fn plan(p: &crocus::dsl::Problem) -> (Vec<KnotContacts>, usize) {
        let plan = p.contact_plan().expect("a multibody problem");
        (plan, p.first_touchdown().expect("the swing lands"))
    }

    /// `|Kp|`: Frobenius norm of the position columns.
    pub(super) fn kp(k: &Mat<f64>) -> f64 {
        let nv = k.ncols() / 2;
        (0..nv)
            .flat_map(|j| (0..k.nrows()).map(move |i| k[(i, j)] * k[(i, j)]))
            .sum::<f64>()
            .sqrt()
    }

    pub(super) struct Setup {
        pub fddp: Fddp,
        pub touchdown: usize,
        model: std::sync::Arc<crocus::multibody::Model>,
        schedule: Vec<KnotContacts>,
    }

    pub(super) fn setup() -> Setup {
        let p = swing();
        let (xs0, us0) = p.guess.clone().unwrap();
        let (plan, touchdown) = plan(&p);
        let schedule = landing_window(&plan, 4);
        let model = p.model.clone().unwrap();
        let mut fddp = Fddp::new(p.problem);
        assert!(fddp.solve_from(&xs0, &us0, false).unwrap().converged());
        // The gains at the returned trajectory.
        fddp.calc_diff();
        fddp.backward_pass().unwrap();
        Setup {
            fddp,
            touchdown,
            model,
            schedule,
        }
    }

    impl Setup {
        /// The paper's Exp 1 "Contact" effective covariances (§2.6 of the
        /// notes): Ω̄ = `omega`·I (1e-11), Γ̄_fs = 1e-7·I, contact term
        /// `gc`·(5e-5, 1e-5) on the landing window, projected off the stance
        /// feet; `Σ_0` = 1e-7·I (the original's unscaled `sn`).
        pub fn noise(&self, omega: f64, gc: f64) -> Noise {
            let (T, ndx) = (self.fddp.problem().horizon(), self.fddp.problem().ndx());
            let xs: Vec<Vec<f64>> = self.fddp.xs()[..T].to_vec();
            let full = Channel::isotropic("Γ_fs", ndx, 1e-7).unwrap();
            let foot = FootVariances::isotropic(5e-5 * gc, 1e-5 * gc);
            let ms = ContactNoise::new(full, ContactModel::Contact(foot))
                .measurements(&self.model, &xs, &self.schedule)
                .unwrap();
            Noise {
                process: vec![Channel::isotropic("Ω", ndx, omega).unwrap(); T],
                measurement: Some((MeasurementForm::Filtered, ms)),
                initial: Channel::isotropic("Σ0", ndx, 1e-7).unwrap(),
            }
        }

        /// `|Kp|` before touch-down: of one pass at FDDP's solution, and of
        /// the solve warm-started there (with its report).
        pub fn run(
            &self,
            omega: f64,
            gc: f64,
            sigma: f64,
        ) -> (Result<f64, String>, Result<(f64, SolveReportLite), String>) {
            let k = self.touchdown - 1;
            let mut rs = RiskSensitive::ral2021(swing().problem, self.noise(omega, gc), sigma).unwrap();
            rs.set_candidate(self.fddp.xs(), self.fddp.us(), true).unwrap();
            rs.calc_diff();
            let one = rs.backward_pass().map(|()| kp(&rs.K()[k])).map_err(|e| e.to_string());
            let mut rs = RiskSensitive::ral2021(swing().problem, self.noise(omega, gc), sigma).unwrap();
            rs.options_mut().max_iter = 100;
            let r = match rs.solve_from(self.fddp.xs(), self.fddp.us(), true) {
                Ok(r) => r,
                Err(e) => return (one, Err(e.to_string())),
            };
            let solved = kp(&rs.K()[k]);
            let du = rs
                .us()
                .iter()
                .zip(self.fddp.us())
                .flat_map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q).abs()))
                .fold(0.0, f64::max);
            (
                one,
                Ok((
                    solved,
                    SolveReportLite {
                        iter: r.iter,
                        converged: r.converged(),
                        cost: r.cost,
                        stop: r.stop,
                        du,
                    },
                )),
            )
        }
    }

    impl Setup {
        /// `max |G|`, `max |Λ|`, `max |Σ|` before touch-down (one filter pass at FDDP's solution).
        pub fn filter_scale(&self, omega: f64, gc: f64) -> (f64, f64, f64) {
            let mut rs = RiskSensitive::ral2021(swing().problem, self.noise(omega, gc), 10.0).unwrap();
            rs.set_candidate(self.fddp.xs(), self.fddp.us(), true).unwrap();
            rs.calc_diff();
            let _ = rs.backward_pass();
            let k = self.touchdown - 1;
            let amax = |m: &Mat<f64>| to_dm(m).amax();
            (
                amax(&rs.filter_gains()[k]),
                amax(&rs.estimate_noise()[k]),
                amax(&rs.covariances()[k]),
            )
        }
    }

    #[derive(Debug)]
    #[allow(dead_code)]
    pub(super) struct SolveReportLite {
        pub iter: usize,
        pub converged: bool,
        pub cost: f64,
        pub stop: f64,
        pub du: f64,
    }
}

/// The numbers of the investigation (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn solo12_investigation() {
    let s = solo12::setup();
    let k = s.touchdown - 1;
    eprintln!(
        "touchdown knot {}; FDDP |Kp| {:.9e}, cost {}",
        s.touchdown,
        solo12::kp(&s.fddp.K()[k]),
        s.fddp.problem().horizon()
    );
    for gc in [0.0, 1.0, 10.0] {
        eprintln!(
            "Γc ×{gc}: max |G|, |Λ|, |Σ| before touch-down {:?}",
            s.filter_scale(1e-11, gc)
        );
    }
    for sigma in [10.0, -7.5] {
        for (omega, gc) in [
            (1e-11, 0.0),
            (1e-11, 1.0),
            (1e-11, 10.0),
            (1e-11, 100.0),
            (3e-11, 1.0),
            (1e-10, 1.0),
            (3e-10, 1.0),
            (1e-9, 1.0),
        ] {
            let (one, solved) = s.run(omega, gc, sigma);
            eprintln!("σ {sigma:>5}, Ω̄ {omega:e}, Γc ×{gc:>4}: one pass |Kp| {one:.12?}; solved {solved:.12?}");
        }
    }
}

/// The Solo12 swing with the paper's code-level Exp 1 "Contact" covariances
/// (Ω̄ = 1e-11·I, Γ̄_fs = 1e-7·I, contact term 5e-5 / 1e-5 on the landing
/// window) and σ = 10, warm-started from FDDP: the variant runs and
/// stops; `|Kp|` before the planned touch-down is within 1 % of FDDP's
/// (122.18 vs 122.06). Raising Ω̄ raises it (one pass at FDDP's solution:
/// 122.18, 123.30, 125.78 for Ω̄ = 1e-11, 1e-10, 3e-10; likewise after the
/// solve). Raising Γ_c (×0, ×1, ×10) lowers it in one pass, but only by
/// ~2e-9 relative: with `F = A_t` the measurement noise enters through
/// `Λ = GΓ̄Gᵀ` alone, which a larger Γ̄ *shrinks* (less weight on the
/// measurement), and `Λ` weighs the estimate's value blocks, which are
/// small; after the solve the ordering is lost in the iteration's own
/// changes (see the issue notes). σ = −7.5 (the original single-step
/// script's sign, risk-seeking) runs too and lowers `|Kp|` below FDDP's;
/// at Ω̄ = 3e-11 its `Quu` is indefinite and the regularised gains are more
/// than 10× softer than FDDP's.
#[test]
fn solo12_swing_ral2021() {
    let s = solo12::setup();
    let ddp_kp = solo12::kp(&s.fddp.K()[s.touchdown - 1]);
    let (one, solved) = s.run(1e-11, 1.0, 10.0);
    let (one, (solved, r)) = (one.unwrap(), solved.unwrap());
    assert!(r.converged, "{r:?}");
    for v in [one, solved] {
        assert!(v > ddp_kp && v < 1.01 * ddp_kp, "|Kp| {v} vs FDDP {ddp_kp}");
    }
    // Process noise stiffens the landing.
    let mut last = (one, solved);
    for omega in [1e-10, 3e-10] {
        let (o, sv) = s.run(omega, 1.0, 10.0);
        let (o, sv) = (o.unwrap(), sv.unwrap().0);
        assert!(
            o > last.0 * 1.001 && sv > last.1 * 1.001,
            "Ω̄ = {omega}: {o} / {sv} after {last:?}"
        );
        last = (o, sv);
    }
    // Contact noise: the right direction in one pass, but negligibly.
    let kp_gc: Vec<f64> = [0.0, 1.0, 10.0]
        .iter()
        .map(|&g| s.run(1e-11, g, 10.0).0.unwrap())
        .collect();
    assert!(kp_gc[0] > kp_gc[1] && kp_gc[1] > kp_gc[2], "{kp_gc:?}");
    assert!((kp_gc[0] - kp_gc[2]) / kp_gc[0] < 1e-6, "{kp_gc:?}");
    // The original script's sign.
    let (one, solved) = s.run(1e-11, 1.0, -7.5);
    let (one, (solved, r)) = (one.unwrap(), solved.unwrap());
    assert!(r.converged, "{r:?}");
    assert!(
        one < ddp_kp && solved < ddp_kp,
        "σ = −7.5: {one} / {solved} vs FDDP {ddp_kp}"
    );
    // With a little more process noise the first-order terms, negative at
    // σ < 0, make Quu indefinite without regularisation; the loop raises μ
    // until it is positive definite, and the gains it returns are those of
    // a heavily regularised Quu: "soft" by a factor above 10, an artefact
    // of the regularisation rather than of the noise model.
    let (one, solved) = s.run(3e-11, 1.0, -7.5);
    assert!(one.is_err(), "σ = −7.5, Ω̄ = 3e-11, μ = 0: {one:?}");
    let (solved, r) = solved.unwrap();
    assert!(
        r.converged && solved < 0.1 * ddp_kp,
        "σ = −7.5, Ω̄ = 3e-11: |Kp| {solved} vs FDDP {ddp_kp}"
    );
}
