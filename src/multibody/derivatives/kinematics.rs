//! Derivatives of joint and frame kinematics, propagated through the forward
//! recursion in local coordinates (a hand-derived tangent sweep, in the
//! spirit of Carpentier & Mansard, RSS 2018). For every supported joint, in
//! tangent coordinates, `∂(ⁱX_λ m)/∂q_i = −S_i × (ⁱX_λ m)`, hence
//!
//! - `∂v_i = ⁱX_λ ∂v_λ − [S_i × ⁱX_λ v_λ]_q + [S_i]_q̇`,
//! - `∂a_i = ⁱX_λ ∂a_λ − [S_i × ⁱX_λ a_λ]_q + ∂v_i × S_i q̇_i + [v_i × S_i]_q̇`,
//!
//! where `[·]_q` only appears in the columns of joint i's own dofs.

use super::super::algorithms::forward_kinematics;
use super::super::jacobians::ReferenceFrame;
use super::super::{Data, Model};
use super::DerivativeData;
use crate::linalg::MatMut;
use crate::spatial::Motion;

/// The forward tangent sweep: local velocities and accelerations (without
/// gravity) and their derivatives with respect to `q` and `v`.
fn forward_sweep(model: &Model, data: &mut Data, dd: &mut DerivativeData, q: &[f64], v: &[f64], a: &[f64]) {
    let n = model.njoints();
    dd.reserve_kinematics(model);
    forward_kinematics(model, data, q);
    data.v[0] = Motion::zero();
    data.a[0] = Motion::zero();
    // Only the columns of the support (ancestors, the joint itself) and of the
    // subtree are non-zero for a joint; the others are never read.
    for i in 1..n {
        let j = &model.joints[i];
        let (p, iv, nvj) = (j.parent, j.idx_v, j.nv());
        let lim = data.liMi[i];
        let vj = j.kind.motion(&v[iv..iv + nvj]);
        let aj = j.kind.motion(&a[iv..iv + nvj]);
        let xv = data.v[p].act_inv(&lim);
        let xa = data.a[p].act_inv(&lim);
        data.v[i] = xv + vj;
        data.a[i] = xa + aj + data.v[i].cross(&vj);
        let vi = data.v[i];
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
        };
        for_support(model, p, |c| column(c, None, dd));
        for k in 0..nvj {
            column(iv + k, Some(j.kind.subspace(k)), dd);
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
    forward_sweep(model, data, dd, q, v, a);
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
pub(super) fn for_support(model: &Model, mut i: usize, mut f: impl FnMut(usize)) {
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

/// The LOCAL velocity and acceleration derivatives of frame `frame` read
/// from the world-frame buffers of the RNEA derivatives pass
/// (`rnea_derivatives_impl` at the same `q`, `v`, `a`), without a kinematics
/// sweep of their own. With `S_k` the world column of dof `k`, `λ` the parent
/// body of its joint, `b` its own body, `i` the frame's body, `V`, `A` world
/// spatial velocities and accelerations (without gravity) and `X = oMf`:
///
/// - `∂v_f/∂q_k = X⁻¹(V_λ × S_k)`, `∂v_f/∂v_k = X⁻¹ S_k` (the LOCAL Jacobian);
/// - `∂a_f/∂q_k = X⁻¹(A_λ × S_k + (V_λ × S_k) × (V_i − V_λ))`;
/// - `∂a_f/∂v_k = X⁻¹(V_b × S_k + S_k × (V_i − V_λ))`,
///
/// which follow from `∂S_l/∂q_k = S_k × S_l` for every column `l` below
/// joint k, and the motion `−S_k ×` of the frame itself. With `classical`,
/// `a_dq`/`a_dv` are those of `a_f + ω_f × v_f` (linear part). Columns
/// outside the frame's support are left untouched (callers zero them once).
#[allow(clippy::too_many_arguments)]
pub(crate) fn frame_derivatives_from_rnea(
    model: &Model,
    data: &Data,
    dd: &DerivativeData,
    frame: usize,
    classical: bool,
    mut v_dq: MatMut<'_, f64>,
    mut a_dq: MatMut<'_, f64>,
    mut a_dv: MatMut<'_, f64>,
    mut jac: MatMut<'_, f64>,
) {
    let f = &model.frames[frame];
    let i = f.parent_joint;
    let omf = data.oMi[i].compose(&f.placement);
    let a0 = dd.oa[0];
    let vi = dd.ov[i];
    let vf = vi.act_inv(&omf);
    let mut k = i;
    while k != 0 {
        let j = &model.joints[k];
        let p = j.parent;
        let (vl, al) = (dd.ov[p], dd.oa[p] - a0);
        let dvi = vi - vl;
        let vb = dd.ov[k];
        for c in j.idx_v..j.idx_v + j.nv() {
            let s = dd.J[c];
            let vs = dd.dVdq[c];
            let dvq = vs.act_inv(&omf);
            let dvv = s.act_inv(&omf);
            let mut daq = (al.cross(&s) + vs.cross(&dvi)).act_inv(&omf);
            let mut dav = (vb.cross(&s) + s.cross(&dvi)).act_inv(&omf);
            if classical {
                daq.linear += dvq.angular.cross(&vf.linear) + vf.angular.cross(&dvq.linear);
                dav.linear += dvv.angular.cross(&vf.linear) + vf.angular.cross(&dvv.linear);
            }
            write_col(&mut v_dq, c, &dvq);
            write_col(&mut a_dq, c, &daq);
            write_col(&mut a_dv, c, &dav);
            write_col(&mut jac, c, &dvv);
        }
        k = p;
    }
}
