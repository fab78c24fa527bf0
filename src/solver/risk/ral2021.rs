//! The `ral2021` variant: the first-order recursion of the code that
//! produced the results of Hammoud, Khadiv, Righetti, RA-L 2021, reproduced
//! as an option for comparison. It is **not** the exact risk-sensitive
//! solution; [`super::RiskSensitive`] is.
//!
//! **Filter** (once per iteration, on the accepted nominal trajectory):
//! the full state is measured, and the form of the [`Noise`] chooses the
//! original code's `F_t`: [`MeasurementForm::Filtered`] takes the
//! measurement to be the next state with `F_t = A_t` (the RA-L code's
//! shortcut, commit cab8a29), [`MeasurementForm::Predictor`] the current
//! state, `F_t = I` (its Risk-Contact model at 96ec64d, and every model
//! later). With `Ω̄_t = C_f C_fᵀ` (the process channel) and `Γ̄_t = D_f D_fᵀ`
//! (the measurement channel), from `Σ_0 = P_0` (the noise's initial
//! covariance):
//!
//! `G_t = A Σ_t Fᵀ (F Σ_t Fᵀ + Γ̄)⁻¹`, `H = G F`, `E = A − H`,
//! `Λ_t = G Γ̄ Gᵀ`, `Σ_{t+1} = E Σ_t Eᵀ + Ω̄ + Λ`.
//!
//! **Backward pass**, in the coordinates `(δx, δx̂)` of the system
//! `Ã = [[A, 0], [H, E]]`, `B̃ = [B; B]`, noise `blockdiag(Ω̄, Λ)`, value
//! `½ zᵀ [[Sˣˣ, Sˣˣ̂], [Sˣˣ̂, Sˣ̂ˣ̂]] z + [sˣ; sˣ̂]ᵀ z`: the Gaussian integral is
//! replaced by its first order in σ, `Ŝ = S̃' + σ S̃' blockdiag(Ω̄, Λ) S̃'`,
//! `ŝ = s̃' + σ S̃' blockdiag(Ω̄, Λ) s̃'`, which gives `Quu = Luu + B̃ᵀŜB̃ + μI`,
//! `Qu = Lu + B̃ᵀŝ`, `[Quˣ, Quˣ̂] = [Luxᵀ, 0] + B̃ᵀŜÃ`; the gains
//! `K = Quu⁻¹(Quˣ + Quˣ̂)`, `k = Quu⁻¹Qu` of the policy
//! `u = ū − αk − K (x̂ ⊖ x̄)` (Crocoddyl's signs, as the original code);
//! and the value of that policy (which acts on `x̂` only), with the three
//! blocks symmetrised afterwards:
//! `Sˣˣ = Lxx + (ÃᵀŜÃ)ˣˣ`, `Sˣ̂ˣ̂ = (ÃᵀŜÃ)ˣ̂ˣ̂ + sym Kᵀ(Quˣ − Quˣ̂)`,
//! `Sˣˣ̂ = sym[(ÃᵀŜÃ)ˣˣ̂ − QuˣᵀK]`, `sˣ = Lx + (Ãᵀŝ)ˣ − Quˣᵀk`,
//! `sˣ̂ = (Ãᵀŝ)ˣ̂ − Quˣ̂ᵀk`, from `Sˣˣ_T = Lxx_T`, `sˣ_T = Lx_T` (the rest 0).
//!
//! What is wrong with it (see the research notes on the original code):
//! - it is first order in σ (`W = (Ξ⁻¹ − σC̃ᵀS̃'C̃)⁻¹ ≈ Ξ`): there is no
//!   breakdown check (the exact expectation may not exist for the σ used)
//!   and no constant term, so no risk-sensitive objective is available;
//! - the cross block `Sˣˣ̂` is forced symmetric, which the exact recursion's
//!   is not; it is then no longer the derivative of `sˣ`, `sˣ̂` along a
//!   step, so that (with a measurement and σ ≠ 0) even on a
//!   linear-quadratic problem the recursion evaluated after its own full
//!   step still asks for a step (`k ≠ 0`): the iteration has no fixed point
//!   at the model's minimiser and ends on the little-improvement rule;
//! - `F = A_t` (filtered form) drops the process noise from the innovation (the exact
//!   filtered form has `S_y = AΣAᵀ + Ω̄ + Γ̄` and a process-noise term in the
//!   estimate's channel) and measures the next state *before* the process
//!   noise acts;
//! - no gaps (single shooting), regularisation on `Quu` only.
//!
//! [`Solver::Vxx`] and [`Solver::Vx`] are the value on `x̂ = x`,
//! `Sˣˣ + 2Sˣˣ̂ + Sˣ̂ˣ̂` and `sˣ + sˣ̂`. At σ = 0 the sum `K` is DDP's gain, and `Sˣˣ + 2Sˣˣ̂ + Sˣ̂ˣ̂`, `sˣ + sˣ̂`
//! (the value on `x̂ = x`, which the dynamics keep invariant) are DDP's
//! value; the split into `Kˣ`, `Kˣ̂` is not the separation principle's.
//!
//! Without a measurement the state is known and the recursion is the
//! first-order process-noise one on `δx`: `Ŝ = S' + σS'Ω̄S'`,
//! `ŝ = s' + σS'Ω̄s'`, `K = Quu⁻¹Qux`, `k = Quu⁻¹Qu`, `S = sym(Qxx − QuxᵀK)`,
//! `s = Qx − Quxᵀk`.
//!
//! **Iteration** (the original outer loop): a backward pass, retried with
//! `μ ×` `reg_inc_factor` while `Quu` is not positive definite; a line
//! search over `alphas` of closed-loop rollouts from `x0` accepting any
//! decrease of the *deterministic* cost (the first iteration's first finite
//! trial is accepted whatever its cost; a cost above 1e30 is a failed
//! trial); `μ ÷` `reg_dec_factor` after a step longer than `th_stepdec`,
//! `μ ×` `reg_inc_factor` when the line search ends at its last step
//! length (a "little improvement"). It stops (converged) when `Σ_t ‖k_t‖₂ <
//! th_stop` or after 6 little improvements (counted over the solve), and
//! fails when `μ` reaches `reg_max`.
#![allow(non_snake_case)]

use super::RiskSensitive;
use crate::linalg::{
    add_diagonal, copy, dot, gemm, gemv, gemv_t, identity, mat_finite, mirror_lower, slice_finite, symmetrize, zeros,
    Cholesky, Mat, MatRef, Op,
};
use crate::noise::{MeasurementForm, Noise, NoiseError};
use crate::problem::ShootingProblem;
use crate::solver::callback::Callback;
use crate::solver::engine::{Direction, DirectionFailure, Engine, LineSearch, Measures};
use crate::solver::gains::feedback_gains;
use crate::solver::options::SolverOptions;
use crate::solver::report::{KeptGains, RiskSummary, SolveReport, SolverError};
use crate::solver::workspace::{BackwardFailure, Workspace};
use crate::solver::Solver;

/// What the `ral2021` variant does when its regularisation reaches
/// `reg_max` (a backward pass that fails at every `μ`, or the schedule's
/// cap after little improvements).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OnBreakdown {
    /// Fail with the typed error ([`SolverError::RegularizationExhausted`],
    /// [`SolverError::QuuNotPositiveDefinite`], …), as every solver does.
    #[default]
    Fail,
    /// Do what the original code did (research note §1.6): end the solve
    /// with [`crate::solver::SolveStatus::KeptLastGains`] and keep the last
    /// accepted iterate and the gains as the backward passes left them. A
    /// failed pass at knot `t` (the passes run from `T − 1` down) has
    /// rewritten the gains of the knots after `t` at its `μ`; the knots up to
    /// `t` keep an earlier pass's. [`crate::solver::KeptGains`] records, per
    /// knot, the pass that wrote its gains.
    KeepLastGains,
}

/// Little-improvement iterations after which the original loop stops.
const LITTLE_IMPROVEMENTS: usize = 6;
/// A trial cost above this is a failed trial (the original's guard).
const COST_GUARD: f64 = 1e30;

/// The variant's noise, filter and recursion storage.
pub(crate) struct Ral2021Direction {
    noise: Noise,
    sigma: f64,
    measured: bool,
    /// `F_t = A_t` (filtered form) or `F_t = I` (predictor form).
    f_is_a: bool,
    /// `Ω̄_t`, `Γ̄_t` (`ndx` square; `Γ̄` empty without a measurement).
    omega: Vec<Mat<f64>>,
    gamma: Vec<Mat<f64>>,
    /// Filter: `G_t`, `H_t = G A`, `E_t = A − G A`, `Λ_t = G Γ̄ Gᵀ`, `Σ_0 … Σ_T`.
    G: Vec<Mat<f64>>,
    H: Vec<Mat<f64>>,
    E: Vec<Mat<f64>>,
    Lam: Vec<Mat<f64>>,
    cov: Vec<Mat<f64>>,
    chol_y: Cholesky,
    /// Value functions in `(δx, δx̂)` (`nz = 2ndx`, or `ndx` without a measurement).
    S: Vec<Mat<f64>>,
    s: Vec<Vec<f64>>,
    chol_u: Vec<Cholesky>,
    n_little: usize,
    on_breakdown: OnBreakdown,
    /// Per knot: the iteration and `μ` of the backward pass that last wrote
    /// its gains in this solve, and whether that pass failed.
    written: Vec<Option<(usize, f64)>>,
    from_failed: Vec<bool>,
    kept: Option<KeptGains>,
    // Scratch (`n × n`, `n × nu_max`, `nu_max × n`, `n`).
    m: [Mat<f64>; 11],
    b: [Mat<f64>; 4],
    q: [Mat<f64>; 3],
    v: [Vec<f64>; 2],
}

impl Ral2021Direction {
    fn new(problem: &ShootingProblem, noise: Noise, sigma: f64) -> Result<Self, NoiseError> {
        let n = problem.ndx();
        let horizon = problem.horizon();
        let measured = match &noise.measurement {
            None => false,
            Some((_, ms)) => {
                for (t, m) in ms.iter().enumerate() {
                    if m.jacobian.nrows() != n || m.jacobian != identity(n) {
                        return Err(NoiseError::Unsupported {
                            what: format!("ral2021 measurement at knot {t}"),
                            why: format!(
                                "the variant needs the full state measured (an identity {n}×{n} \
                                 Jacobian), got a {}×{} Jacobian{}",
                                m.jacobian.nrows(),
                                m.jacobian.ncols(),
                                if m.jacobian.nrows() == n {
                                    " that is not the identity"
                                } else {
                                    ""
                                }
                            ),
                        });
                    }
                }
                true
            }
        };
        // Filtered: the next state, taken as `F = A_t` (RA-L code at
        // cab8a29); Predictor: the current state, `F = I` (its Risk-Contact
        // model at 96ec64d, and every model later).
        let f_is_a = matches!(&noise.measurement, Some((MeasurementForm::Filtered, _)));
        let outer = |l: &Mat<f64>| {
            let mut c = zeros(l.nrows(), l.nrows());
            gemm(c.as_mut(), Op::Set, l.as_ref(), l.transpose(), 1.0);
            c
        };
        let omega = noise.process.iter().map(|c| outer(c.factor())).collect();
        let gamma = match &noise.measurement {
            Some((_, ms)) => ms.iter().map(|m| outer(m.noise.factor())).collect(),
            None => vec![zeros(0, 0); horizon],
        };
        let nk = if measured { n } else { 0 };
        let nz = if measured { 2 * n } else { n };
        let nu_max = problem.nu_max();
        let mut cov = vec![zeros(n, n); horizon + 1];
        cov[0] = outer(noise.initial.factor());
        Ok(Self {
            sigma,
            measured,
            f_is_a,
            omega,
            gamma,
            G: vec![zeros(n, nk); horizon],
            H: vec![zeros(nk, nk); horizon],
            E: vec![zeros(nk, nk); horizon],
            Lam: vec![zeros(nk, nk); horizon],
            cov,
            chol_y: Cholesky::new(nk),
            S: vec![zeros(nz, nz); horizon + 1],
            s: vec![vec![0.0; nz]; horizon + 1],
            chol_u: (0..horizon).map(|t| Cholesky::new(problem.node(t).nu())).collect(),
            n_little: 0,
            on_breakdown: OnBreakdown::Fail,
            written: vec![None; horizon],
            from_failed: vec![false; horizon],
            kept: None,
            m: std::array::from_fn(|_| zeros(n, n)),
            b: std::array::from_fn(|_| zeros(n, nu_max)),
            q: std::array::from_fn(|_| zeros(nu_max, n)),
            v: std::array::from_fn(|_| vec![0.0; n]),
            noise,
        })
    }

    /// The filter along the knots' current `Fx`; `Err(t)`: `AΣAᵀ + Γ̄` is not
    /// positive definite at knot `t`.
    fn filter(&mut self, problem: &ShootingProblem) -> Result<(), usize> {
        if !self.measured {
            return Ok(());
        }
        let [tmp, p, ..] = &mut self.m;
        for t in 0..problem.horizon() {
            let A = &problem.node(t).data().Fx;
            let (done, rest) = self.cov.split_at_mut(t + 1);
            let (sig, next) = (&done[t], &mut rest[0]);
            // F = A: P = FΣFᵀ = AΣAᵀ, and the cross term AΣFᵀ is P too;
            // F = I: P = Σ, cross term AΣ. S_y = P + Γ̄, G = (AΣFᵀ) S_y⁻¹.
            gemm(tmp.as_mut(), Op::Set, A.as_ref(), sig.as_ref(), 1.0);
            if self.f_is_a {
                gemm(p.as_mut(), Op::Set, tmp.as_ref(), A.transpose(), 1.0);
                symmetrize(p.as_mut());
                copy(next.as_mut(), p.as_ref());
            } else {
                copy(p.as_mut(), tmp.as_ref());
                copy(next.as_mut(), sig.as_ref());
            }
            add(next, &self.gamma[t], 1.0);
            self.chol_y.factor(next.as_ref()).map_err(|_| t)?;
            // Gᵀ = S_y⁻¹ (AΣFᵀ)ᵀ.
            let G = &mut self.G[t];
            copy(G.as_mut().transpose_mut(), p.transpose());
            self.chol_y.solve_in_place(G.as_mut().transpose_mut());
            // H = G F, E = A − H.
            let (H, E) = (&mut self.H[t], &mut self.E[t]);
            if self.f_is_a {
                gemm(H.as_mut(), Op::Set, G.as_ref(), A.as_ref(), 1.0);
            } else {
                copy(H.as_mut(), G.as_ref());
            }
            copy(E.as_mut(), A.as_ref());
            add(E, H, -1.0);
            // Λ = G Γ̄ Gᵀ; Σ⁺ = E Σ Eᵀ + Ω̄ + Λ.
            let lam = &mut self.Lam[t];
            gemm(tmp.as_mut(), Op::Set, G.as_ref(), self.gamma[t].as_ref(), 1.0);
            gemm(lam.as_mut(), Op::Set, tmp.as_ref(), G.transpose(), 1.0);
            symmetrize(lam.as_mut());
            gemm(tmp.as_mut(), Op::Set, E.as_ref(), sig.as_ref(), 1.0);
            gemm(next.as_mut(), Op::Set, tmp.as_ref(), E.transpose(), 1.0);
            add(next, &self.omega[t], 1.0);
            add(next, lam, 1.0);
            symmetrize(next.as_mut());
        }
        Ok(())
    }

    /// The backward pass at the knots' current derivatives and the filter's
    /// last pass, with `preg` on `Quu`; writes `K`, `k`, `Qu`, `Quu` (with
    /// `μ`) and the value on `x̂ = x` (`Vxx`, `Vx`) into `ws`.
    fn sweep(&mut self, problem: &ShootingProblem, ws: &mut Workspace, preg: f64) -> Result<(), BackwardFailure> {
        let n = problem.ndx();
        let horizon = problem.horizon();
        let sigma = self.sigma;
        let dt = problem.terminal().data();
        {
            let S = &mut self.S[horizon];
            S.fill(0.0);
            copy(S.as_mut().submatrix_mut(0, 0, n, n), dt.Lxx.as_ref());
            mirror_lower(S.as_mut().submatrix_mut(0, 0, n, n));
            let s = &mut self.s[horizon];
            s.fill(0.0);
            s[..n].copy_from_slice(&dt.Lx);
        }
        let [m1, m2, x, y, z, u, wx, wz, ly, lu, tmp] = &mut self.m;
        let [b1, b2, wb1, lb2] = &mut self.b;
        let [qux, quxh, dq] = &mut self.q;
        let [ws1, ls2] = &mut self.v;
        for t in (0..horizon).rev() {
            let d = problem.node(t).data();
            let nu = problem.node(t).nu();
            let (A, B) = (&d.Fx, &d.Fu);
            let om = self.omega[t].as_ref();
            let (cur, next) = self.S.split_at_mut(t + 1);
            let (S, Sn) = (&mut cur[t], &next[0]);
            let (cur, next) = self.s.split_at_mut(t + 1);
            let (s, sn) = (&mut cur[t], &next[0]);
            let mut b1 = b1.as_mut().submatrix_mut(0, 0, n, nu);
            let mut wb1 = wb1.as_mut().submatrix_mut(0, 0, n, nu);
            let mut qux = qux.as_mut().submatrix_mut(0, 0, nu, n);
            let Quu = &mut ws.Quu[t];
            let Qu = &mut ws.Qu[t];
            if !self.measured {
                // x = S'A, wx = Ω̄x, ws1 = Ω̄s'.
                gemm(x.as_mut(), Op::Set, Sn.as_ref(), A.as_ref(), 1.0);
                gemm(wx.as_mut(), Op::Set, om, x.as_ref(), 1.0);
                gemv(ws1, Op::Set, om, sn, 1.0);
                s.copy_from_slice(&d.Lx);
                gemv_t(s, Op::Add, A.as_ref(), sn, 1.0);
                gemv_t(s, Op::Add, x.as_ref(), ws1, sigma);
                copy(S.as_mut(), d.Lxx.as_ref());
                mirror_lower(S.as_mut());
                gemm(S.as_mut(), Op::Add, A.transpose(), x.as_ref(), 1.0);
                gemm(S.as_mut(), Op::Add, x.transpose(), wx.as_ref(), sigma);
                if nu > 0 {
                    gemm(b1.rb_mut(), Op::Set, Sn.as_ref(), B.as_ref(), 1.0);
                    gemm(wb1.rb_mut(), Op::Set, om, b1.as_ref(), 1.0);
                    copy(Quu.as_mut(), d.Luu.as_ref());
                    gemm(Quu.as_mut(), Op::Add, B.transpose(), b1.as_ref(), 1.0);
                    gemm(Quu.as_mut(), Op::Add, b1.as_ref().transpose(), wb1.as_ref(), sigma);
                    Qu.copy_from_slice(&d.Lu);
                    gemv_t(Qu, Op::Add, B.as_ref(), sn, 1.0);
                    gemv_t(Qu, Op::Add, b1.as_ref(), ws1, sigma);
                    copy(qux.rb_mut(), d.Lxu.transpose());
                    gemm(qux.rb_mut(), Op::Add, B.transpose(), x.as_ref(), 1.0);
                    gemm(qux.rb_mut(), Op::Add, wb1.as_ref().transpose(), x.as_ref(), sigma);
                    let (K, k) = gains(
                        &mut self.chol_u[t],
                        Quu,
                        Qu,
                        qux.as_ref(),
                        None,
                        &mut ws.K[t],
                        &mut ws.k[t],
                        preg,
                    )
                    .map_err(|_| BackwardFailure::NotPositiveDefinite(t))?;
                    gemv_t(s, Op::Add, qux.as_ref(), k, -1.0);
                    gemm(S.as_mut(), Op::Add, qux.as_ref().transpose(), K.as_ref(), -1.0);
                }
                symmetrize(S.as_mut());
                copy(ws.Vxx[t].as_mut(), S.as_ref());
                ws.Vx[t].copy_from_slice(s);
            } else {
                let (H, E, lam) = (&self.H[t], &self.E[t], self.Lam[t].as_ref());
                let sxx = Sn.as_ref().submatrix(0, 0, n, n);
                let sxh = Sn.as_ref().submatrix(0, n, n, n);
                let shh = Sn.as_ref().submatrix(n, n, n, n);
                let (sx, sh) = sn.split_at(n);
                // M1 = Sˣˣ' + Sˣˣ̂', M2 = Sˣˣ̂' + Sˣ̂ˣ̂'; X = Sˣˣ'A + Sˣˣ̂'H,
                // Y = Sˣˣ̂'A + Sˣ̂ˣ̂'H, Z = Sˣˣ̂'E, U = Sˣ̂ˣ̂'E and their noise products.
                copy(m1.as_mut(), sxx);
                add_ref(m1, sxh, 1.0);
                copy(m2.as_mut(), shh);
                add_ref(m2, sxh, 1.0);
                gemm(x.as_mut(), Op::Set, sxx, A.as_ref(), 1.0);
                gemm(x.as_mut(), Op::Add, sxh, H.as_ref(), 1.0);
                gemm(y.as_mut(), Op::Set, sxh, A.as_ref(), 1.0);
                gemm(y.as_mut(), Op::Add, shh, H.as_ref(), 1.0);
                gemm(z.as_mut(), Op::Set, sxh, E.as_ref(), 1.0);
                gemm(u.as_mut(), Op::Set, shh, E.as_ref(), 1.0);
                gemm(wx.as_mut(), Op::Set, om, x.as_ref(), 1.0);
                gemm(wz.as_mut(), Op::Set, om, z.as_ref(), 1.0);
                gemm(ly.as_mut(), Op::Set, lam, y.as_ref(), 1.0);
                gemm(lu.as_mut(), Op::Set, lam, u.as_ref(), 1.0);
                gemv(ws1, Op::Set, om, sx, 1.0);
                gemv(ls2, Op::Set, lam, sh, 1.0);
                // sˣ = Lx + Aᵀsˣ' + Hᵀsˣ̂' + σ(XᵀΩ̄sˣ' + YᵀΛsˣ̂'), sˣ̂ = Eᵀsˣ̂' + σ(ZᵀΩ̄sˣ' + UᵀΛsˣ̂').
                let (s1, s2) = s.split_at_mut(n);
                s1.copy_from_slice(&d.Lx);
                gemv_t(s1, Op::Add, A.as_ref(), sx, 1.0);
                gemv_t(s1, Op::Add, H.as_ref(), sh, 1.0);
                gemv_t(s1, Op::Add, x.as_ref(), ws1, sigma);
                gemv_t(s1, Op::Add, y.as_ref(), ls2, sigma);
                gemv_t(s2, Op::Set, E.as_ref(), sh, 1.0);
                gemv_t(s2, Op::Add, z.as_ref(), ws1, sigma);
                gemv_t(s2, Op::Add, u.as_ref(), ls2, sigma);
                // Sˣˣ = Lxx + AᵀX + HᵀY + σ(XᵀΩ̄X + YᵀΛY).
                let mut Sm = S.as_mut();
                let mut s11 = Sm.rb_mut().submatrix_mut(0, 0, n, n);
                copy(s11.rb_mut(), d.Lxx.as_ref());
                mirror_lower(s11.rb_mut());
                gemm(s11.rb_mut(), Op::Add, A.transpose(), x.as_ref(), 1.0);
                gemm(s11.rb_mut(), Op::Add, H.transpose(), y.as_ref(), 1.0);
                gemm(s11.rb_mut(), Op::Add, x.transpose(), wx.as_ref(), sigma);
                gemm(s11.rb_mut(), Op::Add, y.transpose(), ly.as_ref(), sigma);
                // Sˣ̂ˣ̂ = EᵀU + σ(ZᵀΩ̄Z + UᵀΛU) (+ the control term below).
                let mut s22 = Sm.rb_mut().submatrix_mut(n, n, n, n);
                gemm(s22.rb_mut(), Op::Set, E.transpose(), u.as_ref(), 1.0);
                gemm(s22.rb_mut(), Op::Add, z.transpose(), wz.as_ref(), sigma);
                gemm(s22.rb_mut(), Op::Add, u.transpose(), lu.as_ref(), sigma);
                // Sˣˣ̂ = AᵀZ + HᵀU + σ(XᵀΩ̄Z + YᵀΛU) (+ the control term below).
                let mut s12 = Sm.rb_mut().submatrix_mut(0, n, n, n);
                gemm(s12.rb_mut(), Op::Set, A.transpose(), z.as_ref(), 1.0);
                gemm(s12.rb_mut(), Op::Add, H.transpose(), u.as_ref(), 1.0);
                gemm(s12.rb_mut(), Op::Add, x.transpose(), wz.as_ref(), sigma);
                gemm(s12.rb_mut(), Op::Add, y.transpose(), lu.as_ref(), sigma);
                if nu > 0 {
                    let mut b2 = b2.as_mut().submatrix_mut(0, 0, n, nu);
                    let mut lb2 = lb2.as_mut().submatrix_mut(0, 0, n, nu);
                    let mut quxh = quxh.as_mut().submatrix_mut(0, 0, nu, n);
                    let mut dq = dq.as_mut().submatrix_mut(0, 0, nu, n);
                    gemm(b1.rb_mut(), Op::Set, m1.as_ref(), B.as_ref(), 1.0);
                    gemm(b2.rb_mut(), Op::Set, m2.as_ref(), B.as_ref(), 1.0);
                    gemm(wb1.rb_mut(), Op::Set, om, b1.as_ref(), 1.0);
                    gemm(lb2.rb_mut(), Op::Set, lam, b2.as_ref(), 1.0);
                    // Quu = Luu + Bᵀ(M1 + M2)B + σ((M1B)ᵀΩ̄M1B + (M2B)ᵀΛM2B).
                    copy(Quu.as_mut(), d.Luu.as_ref());
                    gemm(Quu.as_mut(), Op::Add, B.transpose(), b1.as_ref(), 1.0);
                    gemm(Quu.as_mut(), Op::Add, B.transpose(), b2.as_ref(), 1.0);
                    gemm(Quu.as_mut(), Op::Add, b1.as_ref().transpose(), wb1.as_ref(), sigma);
                    gemm(Quu.as_mut(), Op::Add, b2.as_ref().transpose(), lb2.as_ref(), sigma);
                    // Qu = Lu + Bᵀ(sˣ' + sˣ̂') + σ((M1B)ᵀΩ̄sˣ' + (M2B)ᵀΛsˣ̂').
                    Qu.copy_from_slice(&d.Lu);
                    gemv_t(Qu, Op::Add, B.as_ref(), sx, 1.0);
                    gemv_t(Qu, Op::Add, B.as_ref(), sh, 1.0);
                    gemv_t(Qu, Op::Add, b1.as_ref(), ws1, sigma);
                    gemv_t(Qu, Op::Add, b2.as_ref(), ls2, sigma);
                    // Quˣ = Luxᵀ + Bᵀ(X + Y) + σ((M1B)ᵀΩ̄X + (M2B)ᵀΛY),
                    // Quˣ̂ = Bᵀ(Z + U) + σ((M1B)ᵀΩ̄Z + (M2B)ᵀΛU).
                    copy(qux.rb_mut(), d.Lxu.transpose());
                    for (q, a, b, c) in [(qux.rb_mut(), &*x, &*y, true), (quxh.rb_mut(), &*z, &*u, false)] {
                        let mut q = q;
                        let op = if c { Op::Add } else { Op::Set };
                        gemm(q.rb_mut(), op, B.transpose(), a.as_ref(), 1.0);
                        gemm(q.rb_mut(), Op::Add, B.transpose(), b.as_ref(), 1.0);
                        gemm(q.rb_mut(), Op::Add, wb1.as_ref().transpose(), a.as_ref(), sigma);
                        gemm(q.rb_mut(), Op::Add, lb2.as_ref().transpose(), b.as_ref(), sigma);
                    }
                    let (K, k) = gains(
                        &mut self.chol_u[t],
                        Quu,
                        Qu,
                        qux.as_ref(),
                        Some(quxh.as_ref()),
                        &mut ws.K[t],
                        &mut ws.k[t],
                        preg,
                    )
                    .map_err(|_| BackwardFailure::NotPositiveDefinite(t))?;
                    // The policy's terms: sˣ −= Quˣᵀk, sˣ̂ −= Quˣ̂ᵀk,
                    // Sˣ̂ˣ̂ += Kᵀ(Quˣ − Quˣ̂), Sˣˣ̂ −= QuˣᵀK.
                    gemv_t(s1, Op::Add, qux.as_ref(), k, -1.0);
                    gemv_t(s2, Op::Add, quxh.as_ref(), k, -1.0);
                    copy(dq.rb_mut(), qux.as_ref());
                    for j in 0..n {
                        for i in 0..nu {
                            dq[(i, j)] -= quxh[(i, j)];
                        }
                    }
                    gemm(
                        Sm.rb_mut().submatrix_mut(n, n, n, n),
                        Op::Add,
                        K.transpose(),
                        dq.as_ref(),
                        1.0,
                    );
                    gemm(
                        Sm.rb_mut().submatrix_mut(0, n, n, n),
                        Op::Add,
                        qux.as_ref().transpose(),
                        K.as_ref(),
                        -1.0,
                    );
                }
                for o in [(0, 0), (n, n), (0, n)] {
                    symmetrize(Sm.rb_mut().submatrix_mut(o.0, o.1, n, n));
                }
                copy(tmp.as_mut(), Sm.as_ref().submatrix(0, n, n, n));
                copy(Sm.rb_mut().submatrix_mut(n, 0, n, n), tmp.as_ref());
                // The value on x̂ = x: Sˣˣ + 2Sˣˣ̂ + Sˣ̂ˣ̂, sˣ + sˣ̂.
                let vxx = &mut ws.Vxx[t];
                copy(vxx.as_mut(), Sm.as_ref().submatrix(0, 0, n, n));
                add(vxx, tmp, 2.0);
                add_ref(vxx, Sm.as_ref().submatrix(n, n, n, n), 1.0);
                for (v, (a, b)) in ws.Vx[t].iter_mut().zip(s1.iter().zip(s2.iter())) {
                    *v = a + b;
                }
            }
            if !slice_finite(s) || !mat_finite(S) {
                return Err(BackwardFailure::NonFinite(t));
            }
        }
        copy(ws.Vxx[horizon].as_mut(), self.S[horizon].as_ref().submatrix(0, 0, n, n));
        ws.Vx[horizon].copy_from_slice(&self.s[horizon][..n]);
        Ok(())
    }
}

/// `Quu ← sym(Quu) + μI` (Cholesky-factored), `K = Quu⁻¹(Quˣ [+ Quˣ̂])`, `k = Quu⁻¹Qu`.
#[allow(clippy::too_many_arguments)]
fn gains<'a>(
    chol: &mut Cholesky,
    Quu: &mut Mat<f64>,
    Qu: &[f64],
    qux: MatRef<'_, f64>,
    quxh: Option<MatRef<'_, f64>>,
    K: &'a mut Mat<f64>,
    k: &'a mut [f64],
    preg: f64,
) -> Result<(&'a Mat<f64>, &'a [f64]), crate::linalg::NotPositiveDefinite> {
    symmetrize(Quu.as_mut());
    add_diagonal(Quu.as_mut(), preg);
    feedback_gains(chol, Quu.as_ref(), qux, quxh, Qu, K.as_mut(), k)?;
    Ok((K, k))
}

/// `a += c·b` (same shape).
fn add(a: &mut Mat<f64>, b: &Mat<f64>, c: f64) {
    add_ref(a, b.as_ref(), c);
}

fn add_ref(a: &mut Mat<f64>, b: MatRef<'_, f64>, c: f64) {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            a[(i, j)] += c * b[(i, j)];
        }
    }
}

/// The risk-sensitive solver's `ral2021` variant (see the module
/// documentation of `risk::ral2021`): the first-order recursion and the
/// single-shooting loop of the code behind the RA-L 2021 paper, for
/// comparison with the exact [`RiskSensitive`]. Built by
/// [`RiskSensitive::ral2021`].
pub struct RiskSensitiveRal2021(Engine<Ral2021Direction>);

impl RiskSensitive {
    /// The `ral2021` variant ([`RiskSensitiveRal2021`]): the original code's
    /// first-order recursion. The measurement, if any, must be the full
    /// state (identity Jacobian, `ny = ndx`; else [`NoiseError::Unsupported`]):
    /// in the [`MeasurementForm::Filtered`] form it is the next state with
    /// `F = A_t`, in the [`MeasurementForm::Predictor`] form the current
    /// state, `F = I` (see the module documentation); the noise's
    /// initial covariance is the filter's `Σ_0` (the original code used its
    /// unscaled process covariance there).
    pub fn ral2021(problem: ShootingProblem, noise: Noise, sigma: f64) -> Result<RiskSensitiveRal2021, NoiseError> {
        RiskSensitiveRal2021::new(problem, noise, sigma)
    }
}

impl RiskSensitiveRal2021 {
    /// See [`RiskSensitive::ral2021`].
    pub fn new(problem: ShootingProblem, noise: Noise, sigma: f64) -> Result<Self, NoiseError> {
        super::check(&problem, &noise, sigma)?;
        let dir = Ral2021Direction::new(&problem, noise, sigma)?;
        let ws = Workspace::new(&problem);
        Ok(Self(Engine::new(dir, problem, ws, SolverOptions::default())))
    }

    fn part(&self) -> &Ral2021Direction {
        &self.0.dir
    }

    /// What the solve does when the regularisation reaches `reg_max`
    /// ([`OnBreakdown::Fail`] by default).
    pub fn set_on_breakdown(&mut self, on_breakdown: OnBreakdown) {
        self.0.dir.on_breakdown = on_breakdown;
    }

    /// See [`Self::set_on_breakdown`].
    pub fn on_breakdown(&self) -> OnBreakdown {
        self.part().on_breakdown
    }

    /// After a solve that ended with
    /// [`crate::solver::SolveStatus::KeptLastGains`]: why, and which pass
    /// wrote each knot's gains.
    pub fn kept_gains(&self) -> Option<&KeptGains> {
        self.part().kept.as_ref()
    }

    /// The Kalman gains `G_t` of the last filter pass (`ndx × ndx`; empty without a measurement).
    pub fn filter_gains(&self) -> &[Mat<f64>] {
        &self.part().G
    }

    /// The covariances `Σ_0 … Σ_T` of the last filter pass (without a
    /// measurement no filter runs: `Σ_0 = P_0`, the others zero).
    pub fn covariances(&self) -> &[Mat<f64>] {
        &self.part().cov
    }

    /// `Λ_t = G_t Γ̄_t G_tᵀ`, the estimate's noise of the last filter pass.
    pub fn estimate_noise(&self) -> &[Mat<f64>] {
        &self.part().Lam
    }

    /// The value Hessians `[[Sˣˣ, Sˣˣ̂], [Sˣˣ̂, Sˣ̂ˣ̂]]` in `(δx, δx̂)` (`2ndx`
    /// square; `ndx` without a measurement) of the last backward pass.
    pub fn value_hessians(&self) -> &[Mat<f64>] {
        &self.part().S
    }

    /// Their linear terms `[sˣ; sˣ̂]`.
    pub fn value_gradients(&self) -> &[Vec<f64>] {
        &self.part().s
    }
}

engine_solver!(RiskSensitiveRal2021);
risk_solver_common!(RiskSensitiveRal2021);

/// The original code's outer loop (see the module documentation) as the
/// engine's hooks: acceptance of any decrease of the deterministic cost,
/// its regularisation schedule and its stopping rules.
impl Direction for Ral2021Direction {
    fn name(&self) -> &'static str {
        "RiskSensitiveRal2021"
    }

    /// Single-shooting rollouts from `x0`.
    fn feasibility_driven(&self) -> bool {
        false
    }

    /// The noise replaced: the direction rebuilt for it, its
    /// `on_breakdown` kept.
    fn set_noise(&mut self, problem: &ShootingProblem, noise: Noise) -> Result<(), NoiseError> {
        super::check(problem, &noise, self.sigma)?;
        let on_breakdown = self.on_breakdown;
        *self = Self::new(problem, noise, self.sigma)?;
        self.on_breakdown = on_breakdown;
        Ok(())
    }

    fn start(&mut self) {
        self.n_little = 0;
        self.written.fill(None);
        self.from_failed.fill(false);
        self.kept = None;
    }

    /// The filter at the knots' current derivatives.
    fn prepare(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), SolverError> {
        let iter = ws.iter;
        self.filter(problem)
            .map_err(|knot| SolverError::SingularInnovation { iter, knot })
    }

    fn backward(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), DirectionFailure> {
        let (iter, preg) = (ws.iter, ws.preg);
        let result = self.sweep(problem, ws, preg);
        // The pass runs from T − 1 down: the knots it wrote before failing.
        let (first, failed) = match result {
            Ok(()) => (0, false),
            Err(BackwardFailure::NotPositiveDefinite(t)) => (t + 1, true),
            Err(BackwardFailure::NonFinite(t)) => (t, true),
        };
        for t in first..problem.horizon() {
            self.written[t] = Some((iter, preg));
            self.from_failed[t] = failed;
        }
        result.map_err(DirectionFailure::Backward)
    }

    /// [`OnBreakdown::KeepLastGains`]: record where each knot's gains come
    /// from and end the solve; [`OnBreakdown::Fail`]: the error.
    fn on_exhausted(&mut self, _ws: &Workspace, error: SolverError) -> Result<(), SolverError> {
        match self.on_breakdown {
            OnBreakdown::Fail => Err(error),
            OnBreakdown::KeepLastGains => {
                self.kept = Some(KeptGains {
                    cause: error,
                    written: self.written.clone(),
                    from_failed_pass: self.from_failed.clone(),
                });
                Ok(())
            }
        }
    }

    /// The original loop has no expected improvement.
    fn expected_improvement(&mut self, _problem: &ShootingProblem, _ws: &mut Workspace) {}

    /// Any decrease of the deterministic cost (anything finite at iteration
    /// 0); a cost above the guard is a failed trial.
    fn accepts(&mut self, _problem: &ShootingProblem, ws: &mut Workspace, _alpha: f64, _o: &SolverOptions) -> bool {
        let reference = if ws.iter == 0 { f64::INFINITY } else { ws.cost };
        ws.cost_try <= COST_GUARD && ws.cost_try < reference
    }

    fn take_trial(&mut self, ws: &mut Workspace, _alpha: f64) {
        ws.accept_trial(true);
        ws.was_feasible = true;
        ws.cost = ws.cost_try;
    }

    /// `μ ÷ reg_dec_factor` after an accepted step longer than `th_stepdec`;
    /// `μ × reg_inc_factor` when the search ended at its last step length
    /// (a little improvement); failure at `reg_max`.
    fn regularize(&mut self, ws: &mut Workspace, o: &SolverOptions, search: &LineSearch) -> Result<(), SolverError> {
        if search.accepted && ws.steplength > o.th_stepdec {
            ws.decrease_regularization(o.reg_dec_factor, o.reg_min);
        }
        if search.last + 1 == o.alphas.len() {
            self.n_little += 1;
            ws.increase_regularization(o.reg_inc_factor, o.reg_min, o.reg_max);
            if ws.preg >= o.reg_max {
                return Err(SolverError::RegularizationExhausted {
                    iter: ws.iter,
                    preg: ws.preg,
                });
            }
        }
        Ok(())
    }

    /// `Σ_t ‖k_t‖₂`, `|Σ_t k_tᵀQu_t|`, and no expected improvement.
    fn measures(&self, ws: &Workspace) -> Measures {
        Measures {
            stop: ws.k.iter().map(|k| dot(k, k).sqrt()).sum(),
            grad: ws.k.iter().zip(&ws.Qu).map(|(k, q)| dot(k, q)).sum::<f64>().abs(),
            dv_exp: 0.0,
        }
    }

    /// `Σ_t ‖k_t‖₂ < th_stop`, or after six little improvements.
    fn converged(&self, ws: &Workspace, o: &SolverOptions) -> bool {
        ws.stop < o.th_stop || self.n_little >= LITTLE_IMPROVEMENTS
    }

    fn solution_extras(&self, _problem: &ShootingProblem) -> Option<RiskSummary> {
        Some(RiskSummary {
            sigma: self.sigma,
            recursion: "ral2021",
            objective: None,
            covariances: self.cov.to_vec(),
            filter_gains: self.G.to_vec(),
            kept_gains: self.kept.clone(),
        })
    }
}
