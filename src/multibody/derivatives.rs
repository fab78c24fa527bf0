//! Analytical derivatives of inverse and forward dynamics.
//!
//! RNEA derivatives are propagated through the recursion itself (a
//! hand-derived tangent sweep, in the spirit of Carpentier & Mansard,
//! RSS 2018), using, in tangent coordinates and for every supported joint,
//! `∂(ⁱX_λ m)/∂q_i = −S_i × (ⁱX_λ m)` and `∂(λX*_i f)/∂q_i = λX*_i (S_i ×* f)`:
//!
//! - `∂v_i = ⁱX_λ ∂v_λ − [S_i × ⁱX_λ v_λ]_q + [S_i]_q̇`
//! - `∂a_i = ⁱX_λ ∂a_λ − [S_i × ⁱX_λ a_λ]_q + ∂v_i × S_i q̇_i + [v_i × S_i]_q̇`
//! - `∂f_i = I_i ∂a_i + ∂v_i ×* I_i v_i + v_i ×* I_i ∂v_i`, accumulated up the tree,
//! - `∂τ_i = S_iᵀ ∂F_i`.
//!
//! ABA derivatives follow from them (Carpentier & Mansard, eq. 11):
//! `∂q̈/∂q = −M⁻¹ ∂τ/∂q`, `∂q̈/∂v = −M⁻¹ ∂τ/∂v` at `q̈ = ABA(q, v, τ)`, and
//! `∂q̈/∂τ = M⁻¹`.
#![allow(non_snake_case)]

use super::algorithms::{aba, forward_kinematics};
use super::jacobians::compute_minverse;
use super::{Data, Model};
use crate::linalg::{gemm, zeros, Mat, NotPositiveDefinite, Op};
use crate::spatial::{Force, Motion};

/// Buffers of the dynamics derivatives (one per model, reused).
pub struct DerivativeData {
    dv_dq: Vec<Vec<Motion<f64>>>,
    dv_dv: Vec<Vec<Motion<f64>>>,
    da_dq: Vec<Vec<Motion<f64>>>,
    da_dv: Vec<Vec<Motion<f64>>>,
    df_dq: Vec<Vec<Force<f64>>>,
    df_dv: Vec<Vec<Force<f64>>>,
    /// `∂τ/∂q` (nv × nv).
    pub dtau_dq: Mat<f64>,
    /// `∂τ/∂v` (nv × nv).
    pub dtau_dv: Mat<f64>,
    /// `∂q̈/∂q` (nv × nv).
    pub ddq_dq: Mat<f64>,
    /// `∂q̈/∂v` (nv × nv).
    pub ddq_dv: Mat<f64>,
    /// `∂q̈/∂τ = M⁻¹` (nv × nv).
    pub ddq_dtau: Mat<f64>,
    acc: Vec<f64>,
}

impl DerivativeData {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let (n, nv) = (model.njoints(), model.nv);
        let m = || vec![vec![Motion::zero(); nv]; n];
        let f = || vec![vec![Force::zero(); nv]; n];
        Self {
            dv_dq: m(),
            dv_dv: m(),
            da_dq: m(),
            da_dv: m(),
            df_dq: f(),
            df_dv: f(),
            dtau_dq: zeros(nv, nv),
            dtau_dv: zeros(nv, nv),
            ddq_dq: zeros(nv, nv),
            ddq_dv: zeros(nv, nv),
            ddq_dtau: zeros(nv, nv),
            acc: vec![0.0; nv],
        }
    }
}

/// `∂τ/∂q` and `∂τ/∂v` of `τ = RNEA(q, v, a)` into `dd.dtau_dq`, `dd.dtau_dv`
/// (`∂τ/∂a = M`, see [`super::algorithms::crba`]); `data` holds the RNEA
/// results afterwards.
pub fn rnea_derivatives(model: &Model, data: &mut Data, dd: &mut DerivativeData, q: &[f64], v: &[f64], a: &[f64]) {
    let n = model.njoints();
    forward_kinematics(model, data, q);
    data.v[0] = Motion::zero();
    data.a_gf[0] = -model.gravity;
    dd.dtau_dq.fill(0.0);
    dd.dtau_dv.fill(0.0);
    // Only the columns of the support (ancestors, the joint itself) and of the
    // subtree are non-zero for a joint; the others are never read.
    for i in 1..n {
        let j = &model.joints[i];
        let (p, iv, nvj) = (j.parent, j.idx_v, j.nv());
        let lim = data.liMi[i];
        let vj = j.kind.motion(&v[iv..iv + nvj]);
        let aj = j.kind.motion(&a[iv..iv + nvj]);
        let xv = data.v[p].act_inv(&lim);
        let xa = data.a_gf[p].act_inv(&lim);
        data.v[i] = xv + vj;
        data.a_gf[i] = xa + aj + data.v[i].cross(&vj);
        let vi = data.v[i];
        let inertia = &model.inertias[i];
        let iv_i = inertia.mul_motion(&vi);
        data.f[i] = inertia.mul_motion(&data.a_gf[i]) + vi.cross_force(&iv_i);
        let column = |c: usize, own: Option<Motion<f64>>, dd: &mut DerivativeData| {
            let (mut dvq, mut dvv, mut daq, mut dav) = match own {
                Some(_) => (Motion::zero(), Motion::zero(), Motion::zero(), Motion::zero()),
                None => (
                    dd.dv_dq[p][c].act_inv(&lim),
                    dd.dv_dv[p][c].act_inv(&lim),
                    dd.da_dq[p][c].act_inv(&lim),
                    dd.da_dv[p][c].act_inv(&lim),
                ),
            };
            if let Some(s) = own {
                dvq -= s.cross(&xv);
                dvv += s;
                daq -= s.cross(&xa);
                dav += vi.cross(&s);
            }
            daq += dvq.cross(&vj);
            dav += dvv.cross(&vj);
            dd.dv_dq[i][c] = dvq;
            dd.dv_dv[i][c] = dvv;
            dd.da_dq[i][c] = daq;
            dd.da_dv[i][c] = dav;
            dd.df_dq[i][c] =
                inertia.mul_motion(&daq) + dvq.cross_force(&iv_i) + vi.cross_force(&inertia.mul_motion(&dvq));
            dd.df_dv[i][c] =
                inertia.mul_motion(&dav) + dvv.cross_force(&iv_i) + vi.cross_force(&inertia.mul_motion(&dvv));
        };
        let mut anc = p;
        while anc != 0 {
            let ja = &model.joints[anc];
            for c in ja.idx_v..ja.idx_v + ja.nv() {
                column(c, None, dd);
            }
            anc = ja.parent;
        }
        for k in 0..nvj {
            column(iv + k, Some(j.kind.subspace(k)), dd);
        }
        for c in iv + nvj..iv + j.nv_subtree {
            dd.df_dq[i][c] = Force::zero();
            dd.df_dv[i][c] = Force::zero();
        }
    }
    for i in (1..n).rev() {
        let j = &model.joints[i];
        let (p, iv, nvj) = (j.parent, j.idx_v, j.nv());
        let lim = data.liMi[i];
        let fi = data.f[i];
        let column = |c: usize, own: Option<Motion<f64>>, dd: &mut DerivativeData| {
            for k in 0..nvj {
                let s = j.kind.subspace(k);
                dd.dtau_dq[(iv + k, c)] = s.dot(&dd.df_dq[i][c]);
                dd.dtau_dv[(iv + k, c)] = s.dot(&dd.df_dv[i][c]);
            }
            if p > 0 {
                let mut gq = dd.df_dq[i][c];
                if let Some(s) = own {
                    gq += s.cross_force(&fi);
                }
                let gq = gq.act(&lim);
                let gv = dd.df_dv[i][c].act(&lim);
                dd.df_dq[p][c] += gq;
                dd.df_dv[p][c] += gv;
            }
        };
        let mut anc = p;
        while anc != 0 {
            let ja = &model.joints[anc];
            for c in ja.idx_v..ja.idx_v + ja.nv() {
                column(c, None, dd);
            }
            anc = ja.parent;
        }
        for k in 0..nvj {
            column(iv + k, Some(j.kind.subspace(k)), dd);
        }
        for c in iv + nvj..iv + j.nv_subtree {
            column(c, None, dd);
        }
        for k in 0..nvj {
            data.tau[iv + k] = j.kind.subspace(k).dot(&fi);
        }
        if p > 0 {
            data.f[p] += fi.act(&lim);
        }
    }
}

/// `∂q̈/∂q`, `∂q̈/∂v`, `∂q̈/∂τ` of `q̈ = ABA(q, v, τ)` into `dd`; `data.ddq`
/// holds `q̈` afterwards.
pub fn aba_derivatives(
    model: &Model,
    data: &mut Data,
    dd: &mut DerivativeData,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<(), NotPositiveDefinite> {
    aba(model, data, q, v, tau);
    let mut acc = std::mem::take(&mut dd.acc);
    acc.copy_from_slice(&data.ddq);
    rnea_derivatives(model, data, dd, q, v, &acc);
    dd.acc = acc;
    compute_minverse(model, data, q)?;
    dd.ddq_dtau.copy_from(&data.Minv);
    gemm(
        dd.ddq_dq.as_mut(),
        Op::Set,
        data.Minv.as_ref(),
        dd.dtau_dq.as_ref(),
        -1.0,
    );
    gemm(
        dd.ddq_dv.as_mut(),
        Op::Set,
        data.Minv.as_ref(),
        dd.dtau_dv.as_ref(),
        -1.0,
    );
    Ok(())
}
