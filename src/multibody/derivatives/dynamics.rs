//! Derivatives of inverse and forward dynamics, in world coordinates.
//!
//! Notation (everything in the world frame): `J_k` the motion of dof `k`
//! (column k of the joint Jacobian), `p(k)` the parent of the joint owning
//! `k`, `v_i`, `a_i` the velocity and the acceleration (gravity included) of
//! body `i`, `I_i` its inertia, `f_i = I_i a_i + v_i ×* I_i v_i − f_ext,i`.
//! A tangent step along dof `k` moves every body of the subtree of `k` by
//! `J_k`: `∂(ᵒX_i m)/∂q_k = J_k × ᵒX_i m` for any body-fixed `m`. Carried
//! through the recursion (the Jacobi identity does the bookkeeping), for a
//! body `i` in the subtree of `k`:
//!
//! - `∂v_i/∂q_k = J_k × v_i + V_k`, `V_k = v_{p(k)} × J_k`;
//! - `∂a_i/∂q_k = J_k × a_i + A_k + V_k × v_i`, `A_k = a_{p(k)} × J_k + v_{p(k)} × V_k`;
//! - `∂a_i/∂q̇_k = Ȧ_k + J_k × v_i`, `Ȧ_k = v_{j(k)} × J_k + V_k`;
//! - `∂f_i/∂q_k = J_k ×* f_i + I_i A_k + B_i V_k`, `∂f_i/∂q̇_k = I_i Ȧ_k + B_i J_k`,
//!
//! where `B_i δ = I_i(δ × v_i) + δ ×* (I_i v_i) + v_i ×* (I_i δ)`. In origin
//! form `I = (m, h, I_o)`, with `v_i = (v, ω)` and the linear momentum
//! `p = m v − h × ω`, this operator only reads the angular part `η` of `δ`:
//! `B δ = (−2 p × η, W η)`, `W = [ω]× I_o − I_o [ω]× − [I_o ω]× + 2((v·h) 1 − v hᵀ)`.
//! Composite sums over a subtree (`Iᶜ`, `Bᶜ` by `(Σp, ΣW)`, `Fᶜ`) then give, for
//! the rows `m` of joint `j` (`τ_m = J_mᵀ Fᶜ_j`):
//!
//! - `k` in the support of `j` (ancestors and `j` itself; the derivative of
//!   `J_m` cancels the `J_k ×*` term): `∂τ_m/∂q_k = (Iᶜ J_m)·A_k + (Bᶜᵀ J_m)·V_k`,
//!   `∂τ_m/∂q̇_k = (Iᶜ J_m)·Ȧ_k + (Bᶜᵀ J_m)·J_k`, with `Bᵀ x = (0, 2 p × x_lin + Wᵀ x_ang)`;
//! - `k` below `j`: `∂τ_m/∂q_k = J_m·∂Fᶜ_{j(k)}/∂q_k`, the force derivative
//!   formed once at the joint of `k` (world coordinates need no transport).
//!
//! This is the world-frame organisation of Carpentier & Mansard (RSS 2018):
//! O(n d) work with small constant blocks instead of re-expressing every
//! ancestor column at every level. ABA derivatives follow from it
//! (Carpentier & Mansard, eq. 11): `∂q̈/∂q = −M⁻¹ ∂τ/∂q`, `∂q̈/∂v = −M⁻¹ ∂τ/∂v` at
//! `q̈ = M⁻¹(τ − b)` (the forward dynamics, computed with the same `M⁻¹`),
//! and `∂q̈/∂τ = M⁻¹`.
#![allow(non_snake_case)]

use nalgebra::{Matrix3, Vector3};

use super::super::algorithms::{crba_placed, forward_kinematics, rnea_placed};
use super::super::{ltdl, Data, Model};
use super::DerivativeData;
use crate::linalg::{copy, gemv, NotPositiveDefinite, Op};
use crate::spatial::{skew, Force, Motion, OriginInertia};

/// `∂τ/∂q` and `∂τ/∂v` of `τ = RNEA(q, v, a)` into `dd.dtau_dq`, `dd.dtau_dv`
/// (`∂τ/∂a = M`, see [`crate::multibody::algorithms::crba`]); `data.tau` holds τ
/// and `data.oMi`, `data.liMi` the placements afterwards.
pub fn rnea_derivatives(model: &Model, data: &mut Data, dd: &mut DerivativeData, q: &[f64], v: &[f64], a: &[f64]) {
    rnea_derivatives_impl(model, data, dd, q, v, a, None, -model.gravity)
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

/// `W = [ω]× I_o − I_o [ω]× − [I_o ω]× + 2((v·h) 1 − v hᵀ)`, the angular block of
/// the momentum variation `B` of inertia `y` moving with velocity `vel` (module doc).
#[inline]
fn momentum_variation(y: &OriginInertia<f64>, vel: &Motion<f64>) -> Matrix3<f64> {
    let (v, w) = (vel.linear, vel.angular);
    let a = skew(&w) * y.inertia;
    let mut out = a + a.transpose() - skew(&(y.inertia * w)) - v * y.h.transpose() * 2.0;
    let vh = 2.0 * v.dot(&y.h);
    for d in 0..3 {
        out[(d, d)] += vh;
    }
    out
}

/// `B δ = (−2 p × η, W η)` with `η` the angular part of `δ`.
#[inline]
fn b_mul(p: &Vector3<f64>, w: &Matrix3<f64>, d: &Motion<f64>) -> Force<f64> {
    Force::new(-2.0 * p.cross(&d.angular), w * d.angular)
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
    forward_kinematics(model, data, q);
    rnea_derivatives_placed(model, data, dd, v, a, fext, a0);
}

/// The RNEA derivatives at the placements of the last forward kinematics.
pub(crate) fn rnea_derivatives_placed(
    model: &Model,
    data: &mut Data,
    dd: &mut DerivativeData,
    v: &[f64],
    a: &[f64],
    fext: Option<&[Force<f64>]>,
    a0: Motion<f64>,
) {
    let n = model.njoints();
    dd.ov[0] = Motion::zero();
    dd.oa[0] = a0;
    for i in 1..n {
        let j = &model.joints[i];
        let (p, iv, nvj) = (j.parent, j.idx_v, j.nv());
        let omi = data.oMi[i];
        let (ovp, oap) = (dd.ov[p], dd.oa[p]);
        // v_i = v_p + Σ J_k q̇_k, a_i = a_p + Σ J_k q̈_k + v_i × (v_i − v_p).
        let mut ov = ovp;
        let mut jqdd = Motion::zero();
        for k in 0..nvj {
            let jk = j.kind.subspace_act(k, &omi);
            dd.J[iv + k] = jk;
            ov += jk * v[iv + k];
            jqdd += jk * a[iv + k];
        }
        let oa = oap + jqdd + ovp.cross(&ov);
        for c in iv..iv + nvj {
            let jc = dd.J[c];
            let vc = ovp.cross(&jc);
            dd.dVdq[c] = vc;
            dd.dAdq[c] = oap.cross(&jc) + ovp.cross(&vc);
            dd.dAdv[c] = ov.cross(&jc) + vc;
        }
        let y = OriginInertia::placed(&model.inertias[i], &omi);
        let h = y.mul_motion(&ov);
        let mut f = y.mul_motion(&oa) + ov.cross_force(&h);
        if let Some(fext) = fext {
            f -= fext[i].act(&omi);
        }
        dd.ov[i] = ov;
        dd.oa[i] = oa;
        dd.Wc[i] = momentum_variation(&y, &ov);
        dd.oYcrb[i] = y;
        dd.Pc[i] = h.linear;
        dd.oF[i] = f;
    }

    // Entries outside the tree pattern (support and subtree columns of each
    // row) are never written: they keep the zeros of `DerivativeData::new`.
    for i in (1..n).rev() {
        let j = &model.joints[i];
        let (p, iv, nvj) = (j.parent, j.idx_v, j.nv());
        let (y, f, pc, wc) = (dd.oYcrb[i], dd.oF[i], dd.Pc[i], dd.Wc[i]);
        let wct = wc.transpose();
        // The force derivatives of this joint's columns, for the ancestors' rows.
        for c in iv..iv + nvj {
            let jc = dd.J[c];
            dd.dFdq[c] = jc.cross_force(&f) + y.mul_motion(&dd.dAdq[c]) + b_mul(&pc, &wc, &dd.dVdq[c]);
            dd.dFdv[c] = y.mul_motion(&dd.dAdv[c]) + b_mul(&pc, &wc, &jc);
        }
        for m in iv..iv + nvj {
            let jm = dd.J[m];
            data.tau[m] = jm.dot(&f) + j.armature[m - iv] * a[m];
            let yj = y.mul_motion(&jm);
            let bj = pc.cross(&jm.linear) * 2.0 + wct * jm.angular;
            // Support columns (this joint and its ancestors).
            let mut k = i;
            while k != 0 {
                let jk = &model.joints[k];
                for c in jk.idx_v..jk.idx_v + jk.nv() {
                    dd.dtau_dq[(m, c)] = dd.dAdq[c].dot(&yj) + bj.dot(&dd.dVdq[c].angular);
                    dd.dtau_dv[(m, c)] = dd.dAdv[c].dot(&yj) + bj.dot(&dd.J[c].angular);
                }
                k = jk.parent;
            }
            // Subtree columns.
            for c in iv + nvj..iv + j.nv_subtree {
                dd.dtau_dq[(m, c)] = jm.dot(&dd.dFdq[c]);
                dd.dtau_dv[(m, c)] = jm.dot(&dd.dFdv[c]);
            }
        }
        if p > 0 {
            dd.oYcrb[p] = dd.oYcrb[p].add(&y);
            dd.oF[p] += f;
            dd.Pc[p] += pc;
            dd.Wc[p] += wc;
        }
    }
}

/// `∂q̈/∂q`, `∂q̈/∂v`, `∂q̈/∂τ` of `q̈ = ABA(q, v, τ)` into `dd`; `data.ddq`
/// holds `q̈` and `data.Minv` holds `M⁻¹` afterwards.
pub fn aba_derivatives(
    model: &Model,
    data: &mut Data,
    dd: &mut DerivativeData,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<(), NotPositiveDefinite> {
    // One forward kinematics for M, b and the derivatives.
    forward_kinematics(model, data, q);
    crba_placed(model, data);
    ltdl::inverse(&mut data.tree, &data.M, &mut data.Minv)?;
    // q̈ = M⁻¹(τ − b).
    let mut acc = std::mem::take(&mut dd.acc);
    let b = rnea_placed(model, data, v, None);
    for k in 0..model.nv {
        acc[k] = tau[k] - b[k];
    }
    gemv(&mut data.ddq, Op::Set, data.Minv.as_ref(), &acc, 1.0);
    acc.copy_from_slice(&data.ddq);
    rnea_derivatives_placed(model, data, dd, v, &acc, None, -model.gravity);
    dd.acc = acc;
    copy(dd.ddq_dtau.as_mut(), data.Minv.as_ref());
    ltdl::times_tree_sparse(&data.tree, &data.Minv, &dd.dtau_dq, -1.0, &mut dd.ddq_dq);
    ltdl::times_tree_sparse(&data.tree, &data.Minv, &dd.dtau_dv, -1.0, &mut dd.ddq_dv);
    Ok(())
}
