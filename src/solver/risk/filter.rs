//! The estimator on the nominal trajectory (paper §III-B, eqs. 19–20, with
//! the measurement forms of [`MeasurementForm`]), and the noise channels of
//! the augmented system it defines.
//!
//! With the innovation written `y − ŷ = Mx e_t + Mw ω_t + D γ_t` (`e_t =
//! δx_t − δx̂_t`; predictor: `Mx = F_t`, `Mw = 0`; filtered: `Mx = H A_t`,
//! `Mw = H C_t`), the gain and the error covariance are
//! `G = (A Σ Mxᵀ + C Ω Mwᵀ) S_y⁻¹`, `S_y = Mx Σ Mxᵀ + Mw Ω Mwᵀ + D Γ Dᵀ`,
//! `Σ⁺ = (A − G Mx) Σ (A − G Mx)ᵀ + (C − G Mw) Ω (C − G Mw)ᵀ + G DΓDᵀ Gᵀ`
//! (Joseph form; eq. 20 is the predictor case), from `Σ_0 = P_0`.
//!
//! In the coordinates `z = (δx, e)` of the backward pass the augmented
//! system is `z⁺ = Ã z + B̃ δu + f̃ + L̃ ξ`, `ξ ~ N(0, I)`, with
//! `Ã = [[A, 0], [0, A − G Mx]]` (block diagonal), `B̃ = [B; 0]`,
//! `f̃ = [f; 0]` and `L̃ = [[C_f, 0], [C_f − G Mw_f, −G D_f]]` (`C_f = C Ω^{1/2}`,
//! `D_f = D Γ^{1/2}`, `Mw_f = Mw Ω^{1/2}`): the state follows the plant and
//! its process noise; the error `e = δx − δx̂` follows `A − G Mx`, the
//! process noise the innovation did not see and the measurement noise. In
//! `(δx, δx̂)` this is the corrected eq. (14) (the estimate moves with the
//! innovation, not with `A δx`), and for the filtered form the process noise
//! in the innovation (pitfalls §1–2).
#![allow(non_snake_case)]

use crate::linalg::small::Prefetch;
use crate::linalg::{copy, gemm, gemm_lower, mirror_lower, zeros, Cholesky, Mat, MatRef, Op};
use crate::noise::{MeasurementForm, Noise};
use crate::problem::ShootingProblem;

/// The estimator's quantities of one knot.
pub(crate) struct KnotFilter {
    /// Kalman gain `G_t` (`ndx × ny`).
    pub G: Mat<f64>,
    /// The error dynamics `A − G Mx` (`ndx × ndx`; empty when `derived`).
    ae: Mat<f64>,
    /// The measurement-noise block `Y = G D_f` of `L̃` (`ndx × nγ`, entering
    /// `e` as `−Y`; empty when `derived`).
    y: Mat<f64>,
    /// Whether `A − G` and `Y = G D_f` are left to [`Self::error_blocks`]
    /// (the predictor with `H = I` and a diagonal `D_f`): a knot then keeps
    /// only `G`, and the sweep forms the two from `A` and `G` in its scratch
    /// (two matrices fewer to write and to read back per knot).
    derived: bool,
    /// The number of measurement-noise sources `nγ`.
    pub ng: usize,
    /// The error's process-noise block `X_e = C_f − G Mw_f` (`ndx × nω`);
    /// unused (empty) when `X_e = C_f` (predictor form, or no measurement).
    pub xe: Mat<f64>,
    /// The number of process-noise sources `nω`.
    pub nw: usize,
    /// Whether `X_e = C_f` (the predictor form, or no measurement).
    pub xe_is_cw: bool,
    /// The diagonal of `C_f` when it is diagonal.
    pub cw_diag: Option<Vec<f64>>,
    /// Whether the measurement Jacobian is the identity.
    jac_identity: bool,
    /// The diagonal of `D_f` when it is diagonal.
    dg_diag: Option<Vec<f64>>,
    chol: Cholesky,
    /// `Mx` and `Mw_f` (`ny × ndx`, `ny × nω`).
    mx: Mat<f64>,
    mw: Mat<f64>,
    /// `Σ Mxᵀ`, `S_y`, `(A Σ Mxᵀ + C_f Mw_fᵀ)ᵀ` scratch.
    sig_mxt: Mat<f64>,
    sy: Mat<f64>,
    xt: Mat<f64>,
}

/// The filter pass's storage: one [`KnotFilter`] per running knot and the
/// error covariances `Σ_0 … Σ_T`.
pub(crate) struct Filter {
    pub knots: Vec<KnotFilter>,
    pub sigma: Vec<Mat<f64>>,
    /// `nz`: `2·ndx` with a measurement, `ndx` without.
    pub nz: usize,
    /// Scratch shared by the knots (kept hot in cache instead of one cold
    /// copy per knot).
    fast: FastScratch,
}

/// Scratch of the filter (`ndx` square): a product, `A − G` of a `derived`
/// knot, and the fast path's (`KnotFilter::predict_full_state`) factor of
/// `S_y`.
struct FastScratch {
    tmp: Mat<f64>,
    ae: Mat<f64>,
    chol: Cholesky,
}

/// The innovation covariance `S_y` of a knot is not positive definite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SingularInnovation(pub usize);

impl Filter {
    pub(crate) fn new(problem: &ShootingProblem, noise: &Noise) -> Self {
        let n = problem.ndx();
        let horizon = problem.horizon();
        let nz = if noise.measurement.is_some() { 2 * n } else { n };
        let knots = (0..horizon)
            .map(|t| {
                let nw = noise.process[t].sources();
                let (ny, ng) = match &noise.measurement {
                    Some((_, ms)) => (ms[t].jacobian.nrows(), ms[t].noise.sources()),
                    None => (0, 0),
                };
                let cw = noise.process[t].factor();
                let predictor = !matches!(noise.measurement, Some((MeasurementForm::Filtered, _)));
                let (jac_identity, dg_diag) = match &noise.measurement {
                    Some((_, ms)) => (is_identity(&ms[t].jacobian), diagonal_of(ms[t].noise.factor())),
                    None => (false, None),
                };
                let fast = predictor && jac_identity;
                let derived = fast && dg_diag.as_ref().is_some_and(|d| d.len() == n);
                KnotFilter {
                    derived,
                    ng,
                    nw,
                    xe_is_cw: predictor,
                    cw_diag: diagonal_of(cw),
                    jac_identity,
                    dg_diag,
                    G: zeros(n, ny),
                    ae: if derived { zeros(0, 0) } else { zeros(n, n) },
                    y: if derived { zeros(0, 0) } else { zeros(n, ng) },
                    xe: if predictor { zeros(0, 0) } else { zeros(n, nw) },
                    chol: Cholesky::new(if fast { 0 } else { ny }),
                    mx: zeros(ny, n),
                    mw: zeros(ny, nw),
                    sig_mxt: if fast { zeros(0, 0) } else { zeros(n, ny) },
                    sy: if fast { zeros(0, 0) } else { zeros(ny, ny) },
                    xt: if fast { zeros(0, 0) } else { zeros(ny, n) },
                }
            })
            .collect();
        let mut sigma = vec![zeros(n, n); horizon + 1];
        let l0 = noise.initial.factor();
        gemm(sigma[0].as_mut(), Op::Set, l0.as_ref(), l0.transpose(), 1.0);
        Self {
            knots,
            sigma,
            nz,
            fast: FastScratch {
                tmp: zeros(n, n),
                ae: zeros(n, n),
                chol: Cholesky::new(n),
            },
        }
    }

    /// Runs the estimator along the knots' current derivatives (`Fx`).
    pub(crate) fn run(&mut self, problem: &ShootingProblem, noise: &Noise) -> Result<(), SingularInnovation> {
        let n = problem.ndx();
        let Some((form, ms)) = &noise.measurement else {
            // The state is measured exactly: only the process noise remains
            // (the sweep reads C_f from the noise).
            return Ok(());
        };
        for t in 0..problem.horizon() {
            let A = &problem.node(t).data().Fx;
            let cw = noise.process[t].factor();
            let m = &ms[t];
            let dg = m.noise.factor();
            let (sig, rest) = self.sigma.split_at_mut(t + 1);
            let sig = &sig[t];
            let (kc, next_knots) = self.knots.split_at_mut(t + 1);
            let kf = &mut kc[t];
            if *form == MeasurementForm::Predictor && kf.jac_identity {
                // The next knot's matrices, brought into L2 during this one.
                let mut pf = Prefetch::new();
                if t + 1 < problem.horizon() {
                    pf.push(problem.node(t + 1).data().Fx.as_ref());
                    let kn = &next_knots[0];
                    for m in [&kn.G, &kn.ae, &kn.y] {
                        if m.nrows() > 0 {
                            pf.push(m.as_ref());
                        }
                    }
                    if rest.len() > 1 {
                        pf.push(rest[1].as_ref());
                    }
                }
                kf.predict_full_state(A, sig, cw, dg, &mut rest[0], &mut self.fast, &mut pf)
                    .map_err(|_| SingularInnovation(t))?;
                continue;
            }
            match form {
                MeasurementForm::Predictor => {
                    copy(kf.mx.as_mut(), m.jacobian.as_ref());
                    kf.mw.fill(0.0);
                }
                MeasurementForm::Filtered => {
                    gemm(kf.mx.as_mut(), Op::Set, m.jacobian.as_ref(), A.as_ref(), 1.0);
                    gemm(kf.mw.as_mut(), Op::Set, m.jacobian.as_ref(), cw.as_ref(), 1.0);
                }
            }
            // S_y = Mx Σ Mxᵀ + Mw Mwᵀ + D Dᵀ (lower triangle).
            gemm(kf.sig_mxt.as_mut(), Op::Set, sig.as_ref(), kf.mx.transpose(), 1.0);
            gemm_lower(kf.sy.as_mut(), Op::Set, kf.mx.as_ref(), kf.sig_mxt.as_ref(), 1.0);
            gemm_lower(kf.sy.as_mut(), Op::Add, kf.mw.as_ref(), kf.mw.transpose(), 1.0);
            gemm_lower(kf.sy.as_mut(), Op::Add, dg.as_ref(), dg.transpose(), 1.0);
            kf.chol.factor(kf.sy.as_ref()).map_err(|_| SingularInnovation(t))?;
            // Gᵀ = S_y⁻¹ (A Σ Mxᵀ + C Mwᵀ)ᵀ.
            gemm(kf.xt.as_mut(), Op::Set, kf.sig_mxt.transpose(), A.transpose(), 1.0);
            gemm(kf.xt.as_mut(), Op::Add, kf.mw.as_ref(), cw.transpose(), 1.0);
            kf.chol.solve_in_place(kf.xt.as_mut());
            copy(kf.G.as_mut(), kf.xt.transpose());
            // A − G Mx.
            gemm(kf.ae.as_mut(), Op::Set, kf.G.as_ref(), kf.mx.as_ref(), -1.0);
            for j in 0..n {
                kf.ae
                    .col_as_slice_mut(j)
                    .iter_mut()
                    .zip(A.col_as_slice(j))
                    .for_each(|(e, a)| *e += a);
            }
            // Y = G D_f, X_e = C_f − G Mw_f.
            gemm(kf.y.as_mut(), Op::Set, kf.G.as_ref(), dg.as_ref(), 1.0);
            if !kf.xe_is_cw {
                copy(kf.xe.as_mut(), cw.as_ref());
                gemm(kf.xe.as_mut(), Op::Add, kf.G.as_ref(), kf.mw.as_ref(), -1.0);
            }
            // Σ⁺ = Ae Σ Aeᵀ + X_e X_eᵀ + Y Yᵀ.
            let next = &mut rest[0];
            let tmp = &mut self.fast.tmp;
            gemm(tmp.as_mut(), Op::Set, kf.ae.as_ref(), sig.as_ref(), 1.0);
            gemm_lower(next.as_mut(), Op::Set, tmp.as_ref(), kf.ae.transpose(), 1.0);
            let xe = if kf.xe_is_cw { cw.as_ref() } else { kf.xe.as_ref() };
            gemm_lower(next.as_mut(), Op::Add, xe, xe.transpose(), 1.0);
            gemm_lower(next.as_mut(), Op::Add, kf.y.as_ref(), kf.y.transpose(), 1.0);
            mirror_lower(next.as_mut());
        }
        Ok(())
    }
}

impl KnotFilter {
    /// The predictor with the full state measured (`F = I`, `Mw = 0`),
    /// without the products by the identity and by zero: `S_y = Σ + D_fD_fᵀ`,
    /// `G = AΣS_y⁻¹`, `A − G Mx = A − G`, `X_e = C_f`, `Y = G D_f`.
    ///
    /// With this optimal gain (`G S_y = AΣ`) the Joseph form collapses:
    /// `(A−G)Σ(A−G)ᵀ + G D_fD_fᵀGᵀ = AΣAᵀ − GΣAᵀ − AΣGᵀ + G S_y Gᵀ =
    /// (A − G)ΣAᵀ`, so `Σ⁺ = (A − G)·(ΣAᵀ) + C_fC_fᵀ`, one product on the
    /// `ΣAᵀ` the gain is solved from (its lower triangle, mirrored: exactly
    /// symmetric).
    #[allow(clippy::too_many_arguments)] // the knot's inputs, outputs and scratch
    fn predict_full_state(
        &mut self,
        A: &Mat<f64>,
        sig: &Mat<f64>,
        cw: &Mat<f64>,
        dg: &Mat<f64>,
        next: &mut Mat<f64>,
        fs: &mut FastScratch,
        pf: &mut Prefetch,
    ) -> Result<(), crate::linalg::NotPositiveDefinite> {
        let n = A.nrows();
        pf.issue(1);
        // S_y = Σ + D_fD_fᵀ, written where it is factorised.
        copy(fs.chol.storage_mut(), sig.as_ref());
        match &self.dg_diag {
            Some(d) => {
                let mut sy = fs.chol.storage_mut();
                for (i, di) in d.iter().enumerate() {
                    sy[(i, i)] += di * di;
                }
            }
            None => gemm_lower(fs.chol.storage_mut(), Op::Add, dg.as_ref(), dg.transpose(), 1.0),
        }
        fs.chol.factor_in_place()?;
        // G = (AΣ) S_y⁻¹, solved from the right in place; AΣ is kept in tmp
        // for Σ⁺ (its transpose is ΣAᵀ).
        gemm(fs.tmp.as_mut(), Op::Set, A.as_ref(), sig.as_ref(), 1.0);
        copy(self.G.as_mut(), fs.tmp.as_ref());
        fs.chol.solve_right_in_place(self.G.as_mut());
        pf.issue(2);
        // A − G (in the scratch when the knot does not keep it), and
        // Y = G D_f when it keeps it.
        let ae = if self.derived { &mut fs.ae } else { &mut self.ae };
        for j in 0..n {
            ae.col_as_slice_mut(j)
                .iter_mut()
                .zip(A.col_as_slice(j))
                .zip(self.G.col_as_slice(j))
                .for_each(|((e, a), gi)| *e = a - gi);
        }
        if !self.derived {
            gemm(self.y.as_mut(), Op::Set, self.G.as_ref(), dg.as_ref(), 1.0);
        }
        pf.issue(2);
        // Σ⁺ = Ae (ΣAᵀ) + C_fC_fᵀ (= Ae Σ Aeᵀ + C_fC_fᵀ + YYᵀ, see above).
        let ae = if self.derived { &fs.ae } else { &self.ae };
        gemm_lower(next.as_mut(), Op::Set, ae.as_ref(), fs.tmp.transpose(), 1.0);
        match &self.cw_diag {
            Some(c) => {
                for (i, ci) in c.iter().enumerate() {
                    next[(i, i)] += ci * ci;
                }
            }
            None => gemm_lower(next.as_mut(), Op::Add, cw.as_ref(), cw.transpose(), 1.0),
        }
        mirror_lower(next.as_mut());
        Ok(())
    }
}

impl KnotFilter {
    /// `A − G Mx` and `Y = G D_f`: the knot's own, or, for a `derived` knot,
    /// formed from `A` and `G` into `ae` and `y` (`ndx` square scratch) by
    /// the same operations as the filter's (`a − g`, `g · d`).
    pub(crate) fn error_blocks<'a>(
        &'a self,
        A: &Mat<f64>,
        ae: &'a mut Mat<f64>,
        y: &'a mut Mat<f64>,
    ) -> (MatRef<'a, f64>, MatRef<'a, f64>) {
        let Some(d) = self.dg_diag.as_deref().filter(|_| self.derived) else {
            return (self.ae.as_ref(), self.y.as_ref());
        };
        for (j, dj) in d.iter().enumerate() {
            let g = self.G.col_as_slice(j);
            ae.col_as_slice_mut(j)
                .iter_mut()
                .zip(A.col_as_slice(j))
                .zip(g)
                .for_each(|((e, a), gi)| *e = a - gi);
            y.col_as_slice_mut(j)
                .iter_mut()
                .zip(g)
                .for_each(|(yi, gi)| *yi = gi * dj);
        }
        let n = d.len();
        (ae.as_ref(), y.as_ref().submatrix(0, 0, n, n))
    }

    /// The matrices of the knot the sweep reads (for prefetching).
    pub(crate) fn stored(&self) -> impl Iterator<Item = MatRef<'_, f64>> {
        let own: [&Mat<f64>; 2] = if self.derived {
            [&self.G, &self.G]
        } else {
            [&self.y, &self.ae]
        };
        own.into_iter()
            .take(if self.derived { 1 } else { 2 })
            .map(|m| m.as_ref())
    }
}

/// Whether `a` is the identity.
fn is_identity(a: &Mat<f64>) -> bool {
    a.nrows() == a.ncols()
        && (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)] == if i == j { 1.0 } else { 0.0 }))
}

/// The diagonal of a square matrix whose off-diagonal entries are all zero.
pub(crate) fn diagonal_of(a: &Mat<f64>) -> Option<Vec<f64>> {
    let n = a.nrows();
    if a.ncols() != n || !(0..n).all(|j| (0..n).all(|i| i == j || a[(i, j)] == 0.0)) {
        return None;
    }
    Some((0..n).map(|i| a[(i, i)]).collect())
}
