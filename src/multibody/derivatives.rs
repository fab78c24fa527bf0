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
//! `∂q̈/∂q = −M⁻¹ ∂τ/∂q`, `∂q̈/∂v = −M⁻¹ ∂τ/∂v` at `q̈ = M⁻¹(τ − b)` (the
//! forward dynamics, computed with the same `M⁻¹`), and `∂q̈/∂τ = M⁻¹`.
#![allow(non_snake_case)]

use super::algorithms::{forward_kinematics, nonlinear_effects};
use super::jacobians::compute_minverse;
use super::jacobians::ReferenceFrame;
use super::{Data, Model};
use crate::linalg::{gemm, gemv, zeros, Mat, MatMut, NotPositiveDefinite, Op};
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

/// The forward tangent sweep: velocities, accelerations (from `a0` at the
/// root: `−g` for dynamics, 0 for kinematics) and, if `forces`, body forces,
/// with their derivatives with respect to `q` and `v`.
#[allow(clippy::too_many_arguments)]
fn forward_sweep(
    model: &Model,
    data: &mut Data,
    dd: &mut DerivativeData,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    a0: Motion<f64>,
    forces: bool,
) {
    let n = model.njoints();
    forward_kinematics(model, data, q);
    data.v[0] = Motion::zero();
    data.a_gf[0] = a0;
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
            if forces {
                dd.df_dq[i][c] =
                    inertia.mul_motion(&daq) + dvq.cross_force(&iv_i) + vi.cross_force(&inertia.mul_motion(&dvq));
                dd.df_dv[i][c] =
                    inertia.mul_motion(&dav) + dvv.cross_force(&iv_i) + vi.cross_force(&inertia.mul_motion(&dvv));
            }
        };
        for_support(model, p, |c| column(c, None, dd));
        for k in 0..nvj {
            column(iv + k, Some(j.kind.subspace(k)), dd);
        }
        if forces {
            for c in iv + nvj..iv + j.nv_subtree {
                dd.df_dq[i][c] = Force::zero();
                dd.df_dv[i][c] = Force::zero();
            }
        }
    }
}

/// Derivatives of the joint velocities and accelerations (without gravity)
/// with respect to `q` and `v` (Pinocchio's `computeForwardKinematicsDerivatives`);
/// `data.v`, `data.a` hold the kinematics afterwards. Needed by the frame
/// velocity and acceleration derivatives.
pub fn forward_kinematics_derivatives(
    model: &Model,
    data: &mut Data,
    dd: &mut DerivativeData,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) {
    forward_sweep(model, data, dd, q, v, a, Motion::zero(), false);
    for i in 0..model.njoints() {
        data.a[i] = data.a_gf[i];
    }
}

/// Derivatives of the velocity of frame `frame` in `rf` (`Local` or
/// `LocalWorldAligned`) after [`forward_kinematics_derivatives`]:
/// `v_dq = ∂v_f/∂q`, `v_dv = ∂v_f/∂v` (the frame Jacobian), each 6 × nv.
pub fn frame_velocity_derivatives(
    model: &Model,
    data: &Data,
    dd: &DerivativeData,
    frame: usize,
    rf: ReferenceFrame,
    mut v_dq: MatMut<'_, f64>,
    mut v_dv: MatMut<'_, f64>,
) {
    let f = &model.frames[frame];
    let i = f.parent_joint;
    let vf = data.v[i].act_inv(&f.placement);
    let rot = data.oMi[i].rotation * f.placement.rotation;
    v_dq.fill(0.0);
    v_dv.fill(0.0);
    for_support(model, i, |c| {
        let dq = dd.dv_dq[i][c].act_inv(&f.placement);
        let dv = dd.dv_dv[i][c].act_inv(&f.placement);
        let (dq, dv) = match rf {
            ReferenceFrame::Local => (dq, dv),
            _ => (
                // ∂(R v)/∂q_c = R (∂v + ω_c × v) with ω_c the Jacobian's angular column.
                Motion::new(
                    rot * (dq.linear + dv.angular.cross(&vf.linear)),
                    rot * (dq.angular + dv.angular.cross(&vf.angular)),
                ),
                Motion::new(rot * dv.linear, rot * dv.angular),
            ),
        };
        write_col(&mut v_dq, c, &dq);
        write_col(&mut v_dv, c, &dv);
    });
}

/// Derivatives of the acceleration of frame `frame` in `rf` (`Local` or
/// `LocalWorldAligned`; spatial, or classical `a + ω × v` if `classical`) after
/// [`forward_kinematics_derivatives`]: `a_dq`, `a_dv`, `a_da` (6 × nv each;
/// `a_da` is the frame Jacobian).
#[allow(clippy::too_many_arguments)]
pub fn frame_acceleration_derivatives(
    model: &Model,
    data: &Data,
    dd: &DerivativeData,
    frame: usize,
    rf: ReferenceFrame,
    classical: bool,
    mut a_dq: MatMut<'_, f64>,
    mut a_dv: MatMut<'_, f64>,
    mut a_da: MatMut<'_, f64>,
) {
    let f = &model.frames[frame];
    let i = f.parent_joint;
    let vf = data.v[i].act_inv(&f.placement);
    let af = data.a[i].act_inv(&f.placement);
    let rot = data.oMi[i].rotation * f.placement.rotation;
    // The local quantity whose derivatives are taken.
    let val = if classical {
        Motion::new(af.linear + vf.angular.cross(&vf.linear), af.angular)
    } else {
        af
    };
    a_dq.fill(0.0);
    a_dv.fill(0.0);
    a_da.fill(0.0);
    for_support(model, i, |c| {
        let dvq = dd.dv_dq[i][c].act_inv(&f.placement);
        let dvv = dd.dv_dv[i][c].act_inv(&f.placement);
        let mut daq = dd.da_dq[i][c].act_inv(&f.placement);
        let mut dav = dd.da_dv[i][c].act_inv(&f.placement);
        let daa = dvv; // ∂a/∂a = ∂v/∂v = J.
        if classical {
            daq.linear += dvq.angular.cross(&vf.linear) + vf.angular.cross(&dvq.linear);
            dav.linear += dvv.angular.cross(&vf.linear) + vf.angular.cross(&dvv.linear);
        }
        let (daq, dav, daa) = match rf {
            ReferenceFrame::Local => (daq, dav, daa),
            _ => {
                let w = dvv.angular;
                (
                    Motion::new(
                        rot * (daq.linear + w.cross(&val.linear)),
                        rot * (daq.angular + w.cross(&val.angular)),
                    ),
                    Motion::new(rot * dav.linear, rot * dav.angular),
                    Motion::new(rot * daa.linear, rot * daa.angular),
                )
            }
        };
        write_col(&mut a_dq, c, &daq);
        write_col(&mut a_dv, c, &dav);
        write_col(&mut a_da, c, &daa);
    });
}

/// Calls `f` for every velocity dof of joint `i` and its ancestors.
fn for_support(model: &Model, mut i: usize, mut f: impl FnMut(usize)) {
    while i != 0 {
        let j = &model.joints[i];
        for c in j.idx_v..j.idx_v + j.nv() {
            f(c);
        }
        i = j.parent;
    }
}

fn write_col(m: &mut MatMut<'_, f64>, c: usize, x: &Motion<f64>) {
    let v = x.to_vector();
    for r in 0..6 {
        m[(r, c)] = v[r];
    }
}

/// `∂τ/∂q` and `∂τ/∂v` of `τ = RNEA(q, v, a)` into `dd.dtau_dq`, `dd.dtau_dv`
/// (`∂τ/∂a = M`, see [`super::algorithms::crba`]); `data` holds the RNEA
/// results afterwards.
pub fn rnea_derivatives(model: &Model, data: &mut Data, dd: &mut DerivativeData, q: &[f64], v: &[f64], a: &[f64]) {
    rnea_derivatives_with_forces(model, data, dd, q, v, a, None)
}

/// [`rnea_derivatives`] with external forces `fext` (one per joint, in the
/// joint's local frame, held constant in that frame): `τ = RNEA(q, v, a) − Σ Jᵢᵀ fextᵢ`.
pub fn rnea_derivatives_with_forces(
    model: &Model,
    data: &mut Data,
    dd: &mut DerivativeData,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: Option<&[Force<f64>]>,
) {
    rnea_derivatives_impl(model, data, dd, q, v, a, fext, -model.gravity)
}

/// The RNEA derivatives with the root acceleration `a0` (`−g`, or 0 for
/// impulse dynamics, where gravity plays no role).
#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea_derivatives_impl(
    model: &Model,
    data: &mut Data,
    dd: &mut DerivativeData,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: Option<&[Force<f64>]>,
    a0: Motion<f64>,
) {
    let n = model.njoints();
    forward_sweep(model, data, dd, q, v, a, a0, true);
    if let Some(fext) = fext {
        for i in 1..n {
            data.f[i] -= fext[i];
        }
    }
    dd.dtau_dq.fill(0.0);
    dd.dtau_dv.fill(0.0);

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
        for_support(model, p, |c| column(c, None, dd));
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
    // q̈ = M⁻¹(τ − b), with the M⁻¹ the derivatives need anyway.
    compute_minverse(model, data, q)?;
    let mut acc = std::mem::take(&mut dd.acc);
    let b = nonlinear_effects(model, data, q, v);
    for k in 0..model.nv {
        acc[k] = tau[k] - b[k];
    }
    gemv(&mut data.ddq, Op::Set, data.Minv.as_ref(), &acc, 1.0);
    acc.copy_from_slice(&data.ddq);
    rnea_derivatives(model, data, dd, q, v, &acc);
    dd.acc = acc;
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
