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
//! In the coordinates `z = (δx̂, e)` of the backward pass the augmented
//! system is `z⁺ = Ã z + B̃ δu + f̃ + L̃ ξ`, `ξ ~ N(0, I)`, with
//! `Ã = [[A, G Mx], [0, A − G Mx]]`, `B̃ = [B; 0]`, `f̃ = [f; 0]` and
//! `L̃ = [[G Mw_f, G D_f], [C_f − G Mw_f, −G D_f]]` (`C_f = C Ω^{1/2}`,
//! `D_f = D Γ^{1/2}`, `Mw_f = Mw Ω^{1/2}`): the corrected eq. (14) (the
//! estimate moves with the innovation, not with `A δx`), and for the
//! filtered form the process noise in the innovation (pitfalls §1–2).
#![allow(non_snake_case)]

use crate::linalg::{
    col_slice_mut, copy, copy_transpose, gemm, gemm_lower, mirror_lower, zeros, Cholesky, Mat, MatRef, Op, ReborrowMut,
};
use crate::noise::{MeasurementForm, Noise};
use crate::problem::ShootingProblem;

/// The estimator's quantities of one knot.
pub(crate) struct KnotFilter {
    /// Kalman gain `G_t` (`ndx × ny`).
    pub G: Mat<f64>,
    /// The `e` column of `Ã`, `[G Mx; A − G Mx]` (`2ndx × ndx`; the error
    /// dynamics `A − G Mx` below), stacked so that `ŜÃ` and `ÃᵀŜÃ` take it
    /// in one product each.
    pub Ge: Mat<f64>,
    /// The augmented noise factor `L̃` (`nz × nξ`, rows `δx̂` then `e`):
    /// `[[X₁, Y], [X₂, −Y]]` (`X₁ = G Mw_f`, `X₂ = C_f − G Mw_f`, `Y = G D_f`),
    /// or `C_f` without a measurement.
    pub L: Mat<f64>,
    /// The number of process-noise sources `nω` (the columns of `X₁`, `X₂`).
    pub nw: usize,
    /// Whether `X₁ = 0` (the predictor form, or no measurement).
    pub x1_zero: bool,
    /// `X₂` (`L̃` without a measurement) when it is diagonal: its diagonal.
    pub x2_diag: Option<Vec<f64>>,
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

/// Scratch of the filter (`ndx` square): a product, and the fast path's
/// (`KnotFilter::predict_full_state`) `S_y`, its factor and `Gᵀ`.
struct FastScratch {
    tmp: Mat<f64>,
    sy: Mat<f64>,
    chol: Cholesky,
    xt: Mat<f64>,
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
                let mut l = zeros(nz, nw + ng);
                let fast = predictor && jac_identity;
                if fast {
                    // The fast path's constant blocks X₁ = 0, X₂ = C_f, written once.
                    copy(l.as_mut().submatrix_mut(n, 0, n, nw), cw.as_ref());
                }
                KnotFilter {
                    nw,
                    x1_zero: predictor,
                    x2_diag: if predictor { diagonal_of(cw) } else { None },
                    jac_identity,
                    dg_diag,
                    G: zeros(n, ny),
                    Ge: zeros(2 * n, n),
                    L: l,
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
                sy: zeros(n, n),
                chol: Cholesky::new(n),
                xt: zeros(n, n),
            },
        }
    }

    /// Runs the estimator along the knots' current derivatives (`Fx`).
    pub(crate) fn run(&mut self, problem: &ShootingProblem, noise: &Noise) -> Result<(), SingularInnovation> {
        let n = problem.ndx();
        let Some((form, ms)) = &noise.measurement else {
            // The state is measured exactly: only the process noise remains.
            for (t, kf) in self.knots.iter_mut().enumerate() {
                copy(kf.L.as_mut(), noise.process[t].factor().as_ref());
            }
            return Ok(());
        };
        for t in 0..problem.horizon() {
            let A = &problem.node(t).data().Fx;
            let cw = noise.process[t].factor();
            let m = &ms[t];
            let dg = m.noise.factor();
            let (nw, ng) = (cw.ncols(), dg.ncols());
            let (sig, rest) = self.sigma.split_at_mut(t + 1);
            let sig = &sig[t];
            let kf = &mut self.knots[t];
            if *form == MeasurementForm::Predictor && kf.jac_identity {
                kf.predict_full_state(A, sig, cw, dg, &mut rest[0], &mut self.fast)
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
            gemm(
                kf.Ge.as_mut().submatrix_mut(0, 0, n, n),
                Op::Set,
                kf.G.as_ref(),
                kf.mx.as_ref(),
                1.0,
            );
            kf.error_dynamics(A);
            // L̃ = [[G Mw, G D], [C − G Mw, −G D]].
            let mut l = kf.L.as_mut();
            gemm(
                l.rb_mut().submatrix_mut(0, 0, n, nw),
                Op::Set,
                kf.G.as_ref(),
                kf.mw.as_ref(),
                1.0,
            );
            gemm(
                l.rb_mut().submatrix_mut(0, nw, n, ng),
                Op::Set,
                kf.G.as_ref(),
                dg.as_ref(),
                1.0,
            );
            copy(l.rb_mut().submatrix_mut(n, 0, n, nw), cw.as_ref());
            gemm(
                l.rb_mut().submatrix_mut(n, 0, n, nw),
                Op::Add,
                kf.G.as_ref(),
                kf.mw.as_ref(),
                -1.0,
            );
            gemm(
                l.rb_mut().submatrix_mut(n, nw, n, ng),
                Op::Set,
                kf.G.as_ref(),
                dg.as_ref(),
                -1.0,
            );
            // Σ⁺ = Ae Σ Aeᵀ + L̃_e L̃_eᵀ.
            let next = &mut rest[0];
            let ae = kf.ae();
            let tmp = &mut self.fast.tmp;
            gemm(tmp.as_mut(), Op::Set, ae, sig.as_ref(), 1.0);
            gemm_lower(next.as_mut(), Op::Set, tmp.as_ref(), ae.transpose(), 1.0);
            let le = kf.L.as_ref().submatrix(n, 0, n, nw + ng);
            gemm_lower(next.as_mut(), Op::Add, le, le.transpose(), 1.0);
            mirror_lower(next.as_mut());
        }
        Ok(())
    }
}

impl KnotFilter {
    /// `A − G Mx`, the lower block of [`Self::Ge`].
    pub fn ae(&self) -> MatRef<'_, f64> {
        let n = self.Ge.ncols();
        self.Ge.as_ref().submatrix(n, 0, n, n)
    }

    /// The lower block of [`Self::Ge`], `A − G Mx`, from its upper block.
    fn error_dynamics(&mut self, a: &Mat<f64>) {
        let n = a.nrows();
        for j in 0..n {
            let (top, bottom) = self.Ge.col_as_slice_mut(j).split_at_mut(n);
            for ((e, gm), aij) in bottom.iter_mut().zip(top.iter()).zip(a.col_as_slice(j)) {
                *e = aij - gm;
            }
        }
    }

    /// The predictor with the full state measured (`F = I`, `Mw = 0`),
    /// without the products by the identity and by zero: `S_y = Σ + D_fD_fᵀ`,
    /// `G = AΣS_y⁻¹`, `G Mx = G`, `X₁ = 0`, `X₂ = C_f`, `Y = G D_f`.
    ///
    /// With this optimal gain (`G S_y = AΣ`) the Joseph form collapses:
    /// `(A−G)Σ(A−G)ᵀ + G D_fD_fᵀGᵀ = AΣAᵀ − GΣAᵀ − AΣGᵀ + G S_y Gᵀ =
    /// (A − G)ΣAᵀ`, so `Σ⁺ = (A − G)·(ΣAᵀ) + C_fC_fᵀ`, one product on the
    /// `ΣAᵀ` the gain is solved from (its lower triangle, mirrored: exactly
    /// symmetric).
    fn predict_full_state(
        &mut self,
        A: &Mat<f64>,
        sig: &Mat<f64>,
        cw: &Mat<f64>,
        dg: &Mat<f64>,
        next: &mut Mat<f64>,
        fs: &mut FastScratch,
    ) -> Result<(), crate::linalg::NotPositiveDefinite> {
        let n = A.nrows();
        let (nw, ng) = (self.nw, dg.ncols());
        copy(fs.sy.as_mut(), sig.as_ref());
        match &self.dg_diag {
            Some(d) => {
                for (i, di) in d.iter().enumerate() {
                    fs.sy[(i, i)] += di * di;
                }
            }
            None => gemm_lower(fs.sy.as_mut(), Op::Add, dg.as_ref(), dg.transpose(), 1.0),
        }
        fs.chol.factor(fs.sy.as_ref())?;
        // Gᵀ = S_y⁻¹ (AΣ)ᵀ = S_y⁻¹ Σ Aᵀ, solved column-major in xt and
        // transposed into G; ΣAᵀ is kept in tmp for Σ⁺.
        gemm(fs.tmp.as_mut(), Op::Set, sig.as_ref(), A.transpose(), 1.0);
        copy(fs.xt.as_mut(), fs.tmp.as_ref());
        fs.chol.solve_in_place(fs.xt.as_mut());
        copy_transpose(self.G.as_mut(), fs.xt.as_ref());
        copy(self.Ge.as_mut().submatrix_mut(0, 0, n, n), self.G.as_ref());
        self.error_dynamics(A);
        // X₁ = 0 and X₂ = C_f are in L̃ from the construction.
        let mut l = self.L.as_mut();
        match &self.dg_diag {
            Some(d) => {
                // Y = G D_f by columns, stored as [Y; −Y].
                for (j, dj) in d.iter().enumerate() {
                    let g = self.G.col_as_slice(j);
                    let col = col_slice_mut(l.rb_mut(), nw + j);
                    let (top, bottom) = col.split_at_mut(n);
                    for ((y, my), gi) in top.iter_mut().zip(bottom.iter_mut()).zip(g) {
                        *y = gi * dj;
                        *my = -*y;
                    }
                }
            }
            None => {
                gemm(
                    l.rb_mut().submatrix_mut(0, nw, n, ng),
                    Op::Set,
                    self.G.as_ref(),
                    dg.as_ref(),
                    1.0,
                );
                gemm(
                    l.rb_mut().submatrix_mut(n, nw, n, ng),
                    Op::Set,
                    self.G.as_ref(),
                    dg.as_ref(),
                    -1.0,
                );
            }
        }
        // Σ⁺ = Ae (ΣAᵀ) + X₂X₂ᵀ (= Ae Σ Aeᵀ + X₂X₂ᵀ + YYᵀ, see above).
        let ae = self.Ge.as_ref().submatrix(n, 0, n, n);
        gemm_lower(next.as_mut(), Op::Set, ae, fs.tmp.as_ref(), 1.0);
        match &self.x2_diag {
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
