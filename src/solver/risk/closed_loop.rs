//! The exact risk-sensitive objective of an affine output-feedback policy
//! whose estimator is any linear filter, on the local linear-Gaussian model
//! (the policy evaluation of [`super::RiskSensitiveWhittle`]; pitfalls note
//! §5).
//!
//! Around a nominal `(x̄, ū)` with gaps `f̄`, the policy is
//! `δu_t = −K_t x̃_t` on the estimate `x̃_t` (of `δx_t`), which follows
//! `x̃_{t+1} = Â_t x̃_t + B̂_t δu_t + Ĝ_t δy_t + U_t f̄_{t+1}` from `x̃_0 = f̄_0`
//! (the prior mean), with the measurement `δy_t = H_t δx_t + D_f γ_t`
//! (predictor form; `U_t = I`) or `δy_t = H_t δx_{t+1} + D_f γ_t` (filtered
//! form). The plant is `δx_{t+1} = A δx_t + B δu_t + f̄_{t+1} + C_f ω_t` from
//! `δx_0 = f̄_0 + L_P ξ_0`. In `z = (δx, x̃)` the closed loop is
//! `z' = 𝒜z + 𝒷 + ℒξ`, `ξ = (ω, γ) ~ N(0, I)`:
//!
//! - predictor: `𝒜 = [[A, −BK], [ĜH, Â − B̂K]]`, `𝒷 = [f̄'; f̄']`,
//!   `ℒ = [[C_f, 0], [0, ĜD_f]]`;
//! - filtered: `𝒜 = [[A, −BK], [ĜHA, Â − (B̂ + ĜHB)K]]`,
//!   `𝒷 = [f̄'; (U + ĜH)f̄']`,
//!   `ℒ = [[C_f, 0], [ĜHC_f, ĜD_f]]`.
//!
//! The value `J_t(z) = (1/σ) log E exp(σ·cost from t) = ½zᵀS_tz + s_tᵀz + c_t`
//! follows, from `(S', s', c')` (the expectation taken over ω and then γ,
//! independent, with the blocks `ℒ_ω`, `ℒ_γ` of `ℒ`'s columns in turn): with
//! `W = (I − σℒᵀS'ℒ)⁻¹` (Cholesky; its
//! failure is the breakdown: `E exp(σL)` is infinite),
//! `Ŝ = S' + σS'ℒWℒᵀS'`, `ŝ = s' + σS'ℒWℒᵀs'`,
//! `ĉ = c' + (σ/2)s'ᵀℒWℒᵀs' − (1/2σ) log det(I − σℒᵀS'ℒ)` (at σ = 0,
//! `ĉ = c' + ½ tr ℒᵀS'ℒ`), then `S = Q_z + 𝒜ᵀŜ𝒜`, `s = q_z + 𝒜ᵀ(ŝ + Ŝ𝒷)`,
//! `c = ℓ₀ + ĉ + ŝᵀ𝒷 + ½𝒷ᵀŜ𝒷`, the stage cost in `z`
//! being `Q_z = [[Lxx, −LxuK], [·, KᵀLuuK]]`, `q_z = [Lx; −KᵀLu]`. For a
//! linear-quadratic problem it is exact.
#![allow(non_snake_case)]

use crate::linalg::{
    add_diagonal, copy, dot, gemm, gemm_lower, gemv, gemv_t, mirror_lower, zeros, Cholesky, Mat, MatMut, MatRef, Op,
};
use crate::noise::{MeasurementForm, Noise};
use crate::problem::ShootingProblem;

/// One knot of a linear estimator `x̃' = Â x̃ + B̂ δu + Ĝ δy + U f̄'`.
pub(crate) struct EstimatorKnot {
    /// `Â` (`ndx × ndx`).
    pub ahat: Mat<f64>,
    /// `B̂` (`ndx × nu`).
    pub bhat: Mat<f64>,
    /// `Ĝ` (`ndx × ny`).
    pub ghat: Mat<f64>,
    /// `U` (`ndx × ndx`) of the filtered form (the predictor's is `I`).
    pub uf: Mat<f64>,
}

impl EstimatorKnot {
    pub(crate) fn new(n: usize, nu: usize, ny: usize, form: MeasurementForm) -> Self {
        Self {
            ahat: zeros(n, n),
            bhat: zeros(n, nu),
            ghat: zeros(n, ny),
            uf: if form == MeasurementForm::Filtered {
                zeros(n, n)
            } else {
                zeros(0, 0)
            },
        }
    }
}

/// Why an evaluation failed: `I − σℒᵀS'ℒ` is not positive definite at a
/// knot (`None`: at the initial-state uncertainty), or the value is not finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ClosedLoopFailure {
    Breakdown(Option<usize>),
    NonFinite(usize),
}

/// The evaluator's storage (`nz = 2ndx`), allocated once.
pub(crate) struct ClosedLoop {
    s_cur: Mat<f64>,
    s_next: Mat<f64>,
    /// The linear term of the value, at `t` and `t + 1`.
    v_cur: Vec<f64>,
    v_next: Vec<f64>,
    acl: Mat<f64>,
    bcl: Vec<f64>,
    lcl: Mat<f64>,
    p: Mat<f64>,
    x: Mat<f64>,
    chols: Vec<Cholesky>,
    chol_0: Cholesky,
    gh: Mat<f64>,
    ghb: Mat<f64>,
    bk: Mat<f64>,
    tmp: Mat<f64>,
    lxx: Mat<f64>,
    luu: Mat<f64>,
    lxuk: Mat<f64>,
    luuk: Mat<f64>,
    w: Vec<f64>,
    wv: Vec<f64>,
    diag: Vec<f64>,
    z2: Vec<f64>,
    z3: Vec<f64>,
    p0: Mat<f64>,
}

impl ClosedLoop {
    pub(crate) fn new(problem: &ShootingProblem, noise: &Noise) -> Self {
        let n = problem.ndx();
        let nz = 2 * n;
        let nu = problem.nu_max();
        let sizes: Vec<usize> = (0..problem.horizon())
            .flat_map(|t| {
                [
                    noise.process[t].sources(),
                    noise.measurement.as_ref().map_or(0, |(_, ms)| ms[t].noise.sources()),
                ]
            })
            .collect();
        let nb = (0..problem.horizon())
            .map(|t| sizes[2 * t] + sizes[2 * t + 1])
            .max()
            .unwrap_or(0);
        let mut chols: Vec<Cholesky> = Vec::new();
        for &k in &sizes {
            if !chols.iter().any(|c| c.dim() == k) {
                chols.push(Cholesky::new(k));
            }
        }
        let n0 = noise.initial.sources();
        Self {
            s_cur: zeros(nz, nz),
            s_next: zeros(nz, nz),
            v_cur: vec![0.0; nz],
            v_next: vec![0.0; nz],
            acl: zeros(nz, nz),
            bcl: vec![0.0; nz],
            lcl: zeros(nz, nb),
            p: zeros(nz, nb),
            x: zeros(nz, nb),
            chols,
            chol_0: Cholesky::new(n0),
            gh: zeros(n, n),
            ghb: zeros(n, nu),
            bk: zeros(n, n),
            tmp: zeros(nz, nz),
            lxx: zeros(n, n),
            luu: zeros(nu, nu),
            lxuk: zeros(n, n),
            luuk: zeros(nu, n),
            w: vec![0.0; nb.max(n0)],
            wv: vec![0.0; nb.max(n0)],
            diag: vec![0.0; nb.max(n0)],
            z2: vec![0.0; nz],
            z3: vec![0.0; nz],
            p0: zeros(n, n0),
        }
    }

    /// `J(σ)` of the policy `δu = −K x̃` with the estimator `est` around the
    /// knots' current derivatives and the gaps `fs`.
    pub(crate) fn objective(
        &mut self,
        problem: &ShootingProblem,
        noise: &Noise,
        est: &[EstimatorKnot],
        gains: &[Mat<f64>],
        fs: &[Vec<f64>],
        sigma: f64,
    ) -> Result<f64, ClosedLoopFailure> {
        let n = problem.ndx();
        let horizon = problem.horizon();
        let Some((form, ms)) = &noise.measurement else {
            unreachable!("the closed loop is evaluated with a measurement (checked at construction)");
        };
        let filtered = *form == MeasurementForm::Filtered;
        // Terminal value.
        let dt = problem.terminal().data();
        self.s_next.fill(0.0);
        sym_into(self.s_next.as_mut().submatrix_mut(0, 0, n, n), dt.Lxx.as_ref());
        self.v_next.fill(0.0);
        self.v_next[..n].copy_from_slice(&dt.Lx);
        let mut c_next = dt.cost;
        for t in (0..horizon).rev() {
            let node = problem.node(t);
            let d = node.data();
            let nu = node.nu();
            let (A, B) = (&d.Fx, &d.Fu);
            let K = &gains[t];
            let e = &est[t];
            let m = &ms[t];
            let H = &m.jacobian;
            let cw = noise.process[t].factor();
            let dg = m.noise.factor();
            let (nw, ng) = (cw.ncols(), dg.ncols());
            let nb = nw + ng;
            let f1 = &fs[t + 1];

            // 𝒜, ℒ, and 𝒷 without the feed-forward.
            gemm(self.gh.as_mut(), Op::Set, e.ghat.as_ref(), H.as_ref(), 1.0);
            let mut acl = self.acl.as_mut();
            copy(acl.rb_mut().submatrix_mut(0, 0, n, n), A.as_ref());
            if nu > 0 {
                gemm(self.bk.as_mut(), Op::Set, B.as_ref(), K.as_ref(), -1.0);
            } else {
                self.bk.fill(0.0);
            }
            copy(acl.rb_mut().submatrix_mut(0, n, n, n), self.bk.as_ref());
            // B̂ + ĜHB (filtered) or B̂.
            let mut ghb = self.ghb.as_mut().submatrix_mut(0, 0, n, nu);
            copy(ghb.rb_mut(), e.bhat.as_ref());
            if filtered {
                gemm(ghb.rb_mut(), Op::Add, self.gh.as_ref(), B.as_ref(), 1.0);
                gemm(
                    acl.rb_mut().submatrix_mut(n, 0, n, n),
                    Op::Set,
                    self.gh.as_ref(),
                    A.as_ref(),
                    1.0,
                );
            } else {
                copy(acl.rb_mut().submatrix_mut(n, 0, n, n), self.gh.as_ref());
            }
            copy(acl.rb_mut().submatrix_mut(n, n, n, n), e.ahat.as_ref());
            if nu > 0 {
                gemm(
                    acl.rb_mut().submatrix_mut(n, n, n, n),
                    Op::Add,
                    ghb.rb(),
                    K.as_ref(),
                    -1.0,
                );
            }
            let bcl = &mut self.bcl;
            bcl[..n].copy_from_slice(f1);
            if filtered {
                // (U + ĜH) f̄'.
                gemv(&mut bcl[n..], Op::Set, e.uf.as_ref(), f1, 1.0);
                gemv(&mut bcl[n..], Op::Add, self.gh.as_ref(), f1, 1.0);
            } else {
                bcl[n..].copy_from_slice(f1);
            }
            let mut lcl = self.lcl.as_mut().submatrix_mut(0, 0, 2 * n, nb);
            lcl.fill(0.0);
            copy(lcl.rb_mut().submatrix_mut(0, 0, n, nw), cw.as_ref());
            if filtered {
                gemm(
                    lcl.rb_mut().submatrix_mut(n, 0, n, nw),
                    Op::Set,
                    self.gh.as_ref(),
                    cw.as_ref(),
                    1.0,
                );
            }
            gemm(
                lcl.rb_mut().submatrix_mut(n, nw, n, ng),
                Op::Set,
                e.ghat.as_ref(),
                dg.as_ref(),
                1.0,
            );

            // The expectation over ξ, in place on (S', s', c'): the sources
            // ω and γ are independent, E = E_γ E_ω exactly, one block of ℒ's
            // columns after the other (ℒ_ω = [C_f; X_e], X_e = 0 in the
            // predictor form; ℒ_γ = [0; ĜD_f]), skipping the zero blocks.
            let mut chat = c_next;
            for (c0, nbb, top, bottom) in [(0, nw, true, filtered), (nw, ng, false, true)] {
                if nbb == 0 {
                    continue;
                }
                let lb = self.lcl.as_ref().submatrix(0, c0, 2 * n, nbb);
                let mut p = self.p.as_mut().submatrix_mut(0, 0, 2 * n, nbb);
                let sn = self.s_next.as_ref();
                let mut op = Op::Set;
                if top {
                    gemm(
                        p.rb_mut(),
                        op,
                        sn.submatrix(0, 0, 2 * n, n),
                        lb.submatrix(0, 0, n, nbb),
                        1.0,
                    );
                    op = Op::Add;
                }
                if bottom {
                    gemm(
                        p.rb_mut(),
                        op,
                        sn.submatrix(0, n, 2 * n, n),
                        lb.submatrix(n, 0, n, nbb),
                        1.0,
                    );
                }
                if sigma == 0.0 {
                    let mut tr = 0.0;
                    for j in 0..nbb {
                        tr += dot(lb.col_as_slice(j), p.rb().col_as_slice(j));
                    }
                    chat += 0.5 * tr;
                    continue;
                }
                let i = self
                    .chols
                    .iter()
                    .position(|c| c.dim() == nbb)
                    .expect("sized at construction");
                let chol = &mut self.chols[i];
                let mut cm = chol.storage_mut();
                let mut op = Op::Set;
                if top {
                    gemm_lower(
                        cm.rb_mut(),
                        op,
                        lb.submatrix(0, 0, n, nbb).transpose(),
                        p.rb().submatrix(0, 0, n, nbb),
                        -sigma,
                    );
                    op = Op::Add;
                }
                if bottom {
                    gemm_lower(
                        cm.rb_mut(),
                        op,
                        lb.submatrix(n, 0, n, nbb).transpose(),
                        p.rb().submatrix(n, 0, n, nbb),
                        -sigma,
                    );
                }
                let diag = &mut self.diag[..nbb];
                for (k, dk) in diag.iter_mut().enumerate() {
                    *dk = cm[(k, k)];
                }
                add_diagonal(cm.rb_mut(), 1.0);
                chol.factor_in_place()
                    .map_err(|_| ClosedLoopFailure::Breakdown(Some(t)))?;
                let ld = chol.log_det_identity_plus(diag);
                // X = P (I − σℒ_bᵀS'ℒ_b)⁻¹; Ŝ = S' + σXPᵀ; ŝ = s' + σX(ℒ_bᵀs').
                let mut x = self.x.as_mut().submatrix_mut(0, 0, 2 * n, nbb);
                copy(x.rb_mut(), p.rb());
                chol.solve_right_in_place(x.rb_mut());
                let w = &mut self.w[..nbb];
                gemv_t(w, Op::Set, lb, &self.v_next, 1.0);
                let wv = &mut self.wv[..nbb];
                wv.copy_from_slice(w);
                chol.solve_vec_in_place(wv);
                chat += 0.5 * sigma * dot(w, wv) - ld / (2.0 * sigma);
                gemv(&mut self.v_next, Op::Add, x.rb(), w, sigma);
                gemm(self.s_next.as_mut(), Op::Add, x.rb(), p.rb().transpose(), sigma);
            }

            // S = Q_z + 𝒜ᵀŜ𝒜, s = q_z + 𝒜ᵀ(ŝ + Ŝ𝒷), c.
            gemm(self.tmp.as_mut(), Op::Set, self.s_next.as_ref(), self.acl.as_ref(), 1.0);
            gemm(
                self.s_cur.as_mut(),
                Op::Set,
                self.acl.transpose(),
                self.tmp.as_ref(),
                1.0,
            );
            sym_into(self.lxx.as_mut(), d.Lxx.as_ref());
            add_into(self.s_cur.as_mut().submatrix_mut(0, 0, n, n), self.lxx.as_ref());
            if nu > 0 {
                let mut luu = self.luu.as_mut().submatrix_mut(0, 0, nu, nu);
                sym_into(luu.rb_mut(), d.Luu.as_ref());
                // −Lxu K and KᵀLuu K.
                gemm(self.lxuk.as_mut(), Op::Set, d.Lxu.as_ref(), K.as_ref(), -1.0);
                let mut luuk = self.luuk.as_mut().submatrix_mut(0, 0, nu, n);
                gemm(luuk.rb_mut(), Op::Set, luu.rb(), K.as_ref(), 1.0);
                let mut sc = self.s_cur.as_mut();
                add_into(sc.rb_mut().submatrix_mut(0, n, n, n), self.lxuk.as_ref());
                add_into(sc.rb_mut().submatrix_mut(n, 0, n, n), self.lxuk.transpose());
                gemm(
                    sc.rb_mut().submatrix_mut(n, n, n, n),
                    Op::Add,
                    K.transpose(),
                    luuk.rb(),
                    1.0,
                );
            }
            symmetrize_full(self.s_cur.as_mut());
            let bcl = &self.bcl;
            gemv(&mut self.z2, Op::Set, self.s_next.as_ref(), bcl, 1.0);
            let quad_b = 0.5 * dot(bcl, &self.z2);
            let lin_b = dot(&self.v_next, bcl);
            self.z2.iter_mut().zip(&self.v_next).for_each(|(a, b)| *a += b);
            let v = &mut self.v_cur;
            gemv_t(v, Op::Set, self.acl.as_ref(), &self.z2, 1.0);
            let c = d.cost + chat + lin_b + quad_b;
            // The stage cost's linear terms: q_x = Lx, q_e = −KᵀLu.
            v[..n].iter_mut().zip(&d.Lx).for_each(|(a, b)| *a += b);
            if nu > 0 {
                gemv_t(&mut v[n..], Op::Add, K.as_ref(), &d.Lu, -1.0);
            }
            if !c.is_finite() || v.iter().any(|x| !x.is_finite()) {
                return Err(ClosedLoopFailure::NonFinite(t));
            }
            c_next = c;
            std::mem::swap(&mut self.s_cur, &mut self.s_next);
            std::mem::swap(&mut self.v_cur, &mut self.v_next);
        }

        // The initial state: z₀ = (f̄₀, f̄₀) + [L_P; 0]ξ₀.
        let f0 = &fs[0];
        let S = self.s_next.as_ref();
        let z = &mut self.z3;
        z[..n].copy_from_slice(f0);
        z[n..].copy_from_slice(f0);
        let l0 = noise.initial.factor();
        let n0 = l0.ncols();
        // M = L_PᵀS_xx L_P and its factor.
        let mut ld = 0.0;
        let mut tr = 0.0;
        if n0 > 0 {
            gemm(self.p0.as_mut(), Op::Set, S.submatrix(0, 0, n, n), l0.as_ref(), 1.0);
            if sigma == 0.0 {
                for k in 0..n0 {
                    tr += dot(l0.col_as_slice(k), self.p0.col_as_slice(k));
                }
            } else {
                let mut cm = self.chol_0.storage_mut();
                gemm_lower(cm.rb_mut(), Op::Set, l0.transpose(), self.p0.as_ref(), -sigma);
                let diag = &mut self.diag[..n0];
                for (k, dk) in diag.iter_mut().enumerate() {
                    *dk = cm[(k, k)];
                }
                add_diagonal(cm.rb_mut(), 1.0);
                self.chol_0
                    .factor_in_place()
                    .map_err(|_| ClosedLoopFailure::Breakdown(None))?;
                ld = self.chol_0.log_det_identity_plus(diag);
            }
        }
        {
            let s = &self.v_next;
            gemv(&mut self.z2, Op::Set, S, z, 1.0);
            let mut j = c_next + dot(s, z) + 0.5 * dot(z, &self.z2);
            if n0 > 0 {
                // g = L_Pᵀ(s + S z̄)_x.
                self.z2.iter_mut().zip(s).for_each(|(a, b)| *a += b);
                let g = &mut self.w[..n0];
                gemv_t(g, Op::Set, l0.as_ref(), &self.z2[..n], 1.0);
                if sigma == 0.0 {
                    j += 0.5 * tr;
                } else {
                    let wv = &mut self.wv[..n0];
                    wv.copy_from_slice(g);
                    self.chol_0.solve_vec_in_place(wv);
                    j += 0.5 * sigma * dot(g, wv) - ld / (2.0 * sigma);
                }
            }
            Ok(j)
        }
    }
}

/// `dst = a` with `a` symmetric from its lower triangle.
pub(crate) fn sym_into(mut dst: MatMut<'_, f64>, a: MatRef<'_, f64>) {
    copy(dst.rb_mut(), a);
    mirror_lower(dst);
}

/// `dst += a`.
fn add_into(mut dst: MatMut<'_, f64>, a: MatRef<'_, f64>) {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            dst[(i, j)] += a[(i, j)];
        }
    }
}

/// Replaces `a` by `½(a + aᵀ)`.
fn symmetrize_full(a: MatMut<'_, f64>) {
    crate::linalg::symmetrize(a);
}
