//! Jacobians and frame kinematics: joint and frame Jacobians in the three
//! reference frames, frame velocities and accelerations, the centre-of-mass
//! Jacobian, and `M⁻¹`.
#![allow(non_snake_case)]

use nalgebra::Vector3;

use super::algorithms::{crba, forward_kinematics};
use super::{Data, Model};
use crate::linalg::{MatMut, NotPositiveDefinite};
use crate::spatial::{Motion, Se3};

/// In which frame a velocity, acceleration or Jacobian is expressed (Pinocchio's `ReferenceFrame`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// The frame itself: linear velocity of its origin and angular velocity, in its axes.
    Local,
    /// The world: spatial velocity at the world origin, in world axes.
    World,
    /// The frame's origin with the world's axes: linear velocity of the frame origin
    /// and angular velocity, both in world axes.
    LocalWorldAligned,
}

/// Joint Jacobians `J = [oMi_k · S_k]` in the world frame, into `data.J`
/// (after forward kinematics at `q`).
pub fn compute_joint_jacobians(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    joint_jacobians_placed(model, data);
}

/// [`compute_joint_jacobians`] at the placements of the last forward kinematics.
pub(crate) fn joint_jacobians_placed(model: &Model, data: &mut Data) {
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        for k in 0..j.nv() {
            let col = j.kind.subspace_act(k, &data.oMi[i]);
            let out = data.J.col_as_slice_mut(j.idx_v + k);
            out[..3].copy_from_slice(col.linear.as_slice());
            out[3..].copy_from_slice(col.angular.as_slice());
        }
    }
}

/// Joint Jacobians `J` and their time derivatives `J̇` in the world frame, into
/// `data.J`, `data.dJ`: `J̇_k = v_k ×ₘ J_k` with `v_k` the world spatial velocity
/// of joint k (Pinocchio's `computeJointJacobiansTimeVariation`); also leaves
/// `data.v` at `v`.
pub fn compute_joint_jacobians_time_variation(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    forward_kinematics(model, data, q);
    data.v[0] = Motion::zero();
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let vj = j.kind.motion(&v[j.idx_v..j.idx_v + j.nv()]);
        data.v[i] = data.v[j.parent].act_inv(&data.liMi[i]) + vj;
        let ov = data.v[i].act(&data.oMi[i]);
        for k in 0..j.nv() {
            let col = j.kind.subspace(k).act(&data.oMi[i]);
            let dcol = ov.cross(&col).to_vector();
            let col = col.to_vector();
            for r in 0..6 {
                data.J[(r, j.idx_v + k)] = col[r];
                data.dJ[(r, j.idx_v + k)] = dcol[r];
            }
        }
    }
}

/// The time derivative of the Jacobian of frame `frame` in `rf` (6 × nv), into
/// `out`, after [`compute_joint_jacobians_time_variation`]:
/// `World`: `J̇`; `Local`: `X_f⁻¹J̇ − v_f ×ₘ J_local`; `LocalWorldAligned`:
/// `J̇` shifted to the frame origin plus `(ω_k × ṗ_f, 0)`.
pub fn frame_jacobian_time_variation(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
    mut out: MatMut<'_, f64>,
) {
    let f = &model.frames[frame];
    let omf = data.oMi[f.parent_joint].compose(&f.placement);
    let vf_local = data.v[f.parent_joint].act_inv(&f.placement);
    let pdot = omf.rotation * vf_local.linear;
    out.fill(0.0);
    let col = |m: &crate::linalg::Mat<f64>, c: usize| {
        Motion::new(
            Vector3::new(m[(0, c)], m[(1, c)], m[(2, c)]),
            Vector3::new(m[(3, c)], m[(4, c)], m[(5, c)]),
        )
    };
    for k in 1..model.njoints() {
        if !supports(model, f.parent_joint, k) {
            continue;
        }
        let j = &model.joints[k];
        for c in j.idx_v..j.idx_v + j.nv() {
            let jw = col(&data.J, c);
            let djw = col(&data.dJ, c);
            let e = match rf {
                ReferenceFrame::World => djw,
                ReferenceFrame::Local => djw.act_inv(&omf) - vf_local.cross(&jw.act_inv(&omf)),
                ReferenceFrame::LocalWorldAligned => Motion::new(
                    djw.linear + djw.angular.cross(&omf.translation) + jw.angular.cross(&pdot),
                    djw.angular,
                ),
            }
            .to_vector();
            for r in 0..6 {
                out[(r, c)] = e[r];
            }
        }
    }
}

/// Whether joint `k` supports joint `i` (is `i` or one of its ancestors).
fn supports(model: &Model, mut i: usize, k: usize) -> bool {
    while i != 0 {
        if i == k {
            return true;
        }
        i = model.joints[i].parent;
    }
    false
}

fn express(m: &Motion<f64>, frame: &Se3<f64>, rf: ReferenceFrame) -> Motion<f64> {
    match rf {
        ReferenceFrame::World => *m,
        ReferenceFrame::Local => m.act_inv(frame),
        ReferenceFrame::LocalWorldAligned => {
            // Linear velocity of the frame origin: v₀ + ω × p.
            Motion::new(m.linear + m.angular.cross(&frame.translation), m.angular)
        }
    }
}

/// The Jacobian (6 × nv) of frame `frame` in `rf`, into `out`, from the joint
/// Jacobians and placements of the last `compute_joint_jacobians`.
pub fn frame_jacobian(model: &Model, data: &mut Data, frame: usize, rf: ReferenceFrame, out: MatMut<'_, f64>) {
    let f = &model.frames[frame];
    data.oMf[frame] = data.oMi[f.parent_joint].compose(&f.placement);
    get_frame_jacobian(model, data, frame, rf, out);
}

/// [`frame_jacobian`] without updating `data.oMf` (Pinocchio's
/// `getFrameJacobian`): reads the joint Jacobians and placements only.
pub fn get_frame_jacobian(model: &Model, data: &Data, frame: usize, rf: ReferenceFrame, mut out: MatMut<'_, f64>) {
    let f = &model.frames[frame];
    let omf = if f.at_joint {
        data.oMi[f.parent_joint]
    } else {
        data.oMi[f.parent_joint].compose(&f.placement)
    };
    out.fill(0.0);
    let mut k = f.parent_joint;
    while k != 0 {
        let j = &model.joints[k];
        for col in j.idx_v..j.idx_v + j.nv() {
            let c = data.J.col_as_slice(col);
            let m = Motion::new(Vector3::new(c[0], c[1], c[2]), Vector3::new(c[3], c[4], c[5]));
            let e = express(&m, &omf, rf).to_vector();
            for r in 0..6 {
                out[(r, col)] = e[r];
            }
        }
        k = j.parent;
    }
}

/// The spatial velocity of frame `frame` in `rf` (after `forward_kinematics_va`).
pub fn frame_velocity(model: &Model, data: &Data, frame: usize, rf: ReferenceFrame) -> Motion<f64> {
    let f = &model.frames[frame];
    let local = data.v[f.parent_joint].act_inv(&f.placement);
    from_local(&local, &data.oMi[f.parent_joint].compose(&f.placement), rf)
}

/// The spatial acceleration of frame `frame` in `rf` (after `forward_kinematics_va`).
pub fn frame_acceleration(model: &Model, data: &Data, frame: usize, rf: ReferenceFrame) -> Motion<f64> {
    let f = &model.frames[frame];
    let local = data.a[f.parent_joint].act_inv(&f.placement);
    from_local(&local, &data.oMi[f.parent_joint].compose(&f.placement), rf)
}

/// The classical acceleration of the frame origin (`a + ω × v`, the second
/// time derivative of its position) and the angular acceleration, in `Local`
/// or `LocalWorldAligned` axes (in `World` it is given in world axes too).
pub fn frame_classical_acceleration(model: &Model, data: &Data, frame: usize, rf: ReferenceFrame) -> Motion<f64> {
    let f = &model.frames[frame];
    let v = data.v[f.parent_joint].act_inv(&f.placement);
    let a = data.a[f.parent_joint].act_inv(&f.placement);
    let local = Motion::new(a.linear + v.angular.cross(&v.linear), a.angular);
    let omf = data.oMi[f.parent_joint].compose(&f.placement);
    match rf {
        ReferenceFrame::Local => local,
        _ => Motion::new(omf.rotation * local.linear, omf.rotation * local.angular),
    }
}

fn from_local(local: &Motion<f64>, omf: &Se3<f64>, rf: ReferenceFrame) -> Motion<f64> {
    match rf {
        ReferenceFrame::Local => *local,
        ReferenceFrame::World => local.act(omf),
        ReferenceFrame::LocalWorldAligned => Motion::new(omf.rotation * local.linear, omf.rotation * local.angular),
    }
}

/// The centre-of-mass Jacobian (3 × nv, world axes) into `data.Jcom`, and the
/// centre of mass into `data.com`.
pub fn com_jacobian(model: &Model, data: &mut Data, q: &[f64]) {
    compute_joint_jacobians(model, data, q);
    com_jacobian_placed(model, data);
}

/// [`com_jacobian`] from the placements and joint Jacobians already in `data`.
pub(crate) fn com_jacobian_placed(model: &Model, data: &mut Data) {
    let (total, com) = super::algorithms::mass_and_com_placed(model, data);
    data.com = com;
    data.Jcom.fill(0.0);
    // ∂c/∂q̇_k = Σ_{i supported by k} m_i (v_k + ω_k × c_i) / M.
    for i in 1..model.njoints() {
        let y = &model.inertias[i];
        if y.mass == 0.0 {
            continue;
        }
        let ci = data.oMi[i].act_point(&y.lever);
        let mut k = i;
        while k != 0 {
            let j = &model.joints[k];
            for c in 0..j.nv() {
                let col = j.idx_v + c;
                let v = Vector3::new(data.J[(0, col)], data.J[(1, col)], data.J[(2, col)]);
                let w = Vector3::new(data.J[(3, col)], data.J[(4, col)], data.J[(5, col)]);
                let d = (v + w.cross(&ci)) * (y.mass / total);
                for r in 0..3 {
                    data.Jcom[(r, col)] += d[r];
                }
            }
            k = j.parent;
        }
    }
}

/// Column `c` of the world joint Jacobian `data.J` as a motion.
#[inline]
fn jacobian_column(data: &Data, c: usize) -> Motion<f64> {
    Motion::from_slice(data.J.col_as_slice(c))
}

/// `∂(J_com(q) w)/∂q` (3 × nv, world axes) for a joint velocity `w` held
/// fixed, into `out`, from the placements and joint Jacobians in `data`
/// (Pinocchio's `getCenterOfMassVelocityDerivatives`, at `v = w`).
///
/// With `W_i = Σ_{l ⪯ i} S_l w_l` the world velocity of body `i` at `w`,
/// `c_i` its centre of mass, `X(p) = X_lin + X_ang × p` the velocity of the
/// point `p` under the motion `X` and `M` the total mass,
/// `ċ = Σ_i m_i W_i(c_i) / M`. A tangent step along dof `k` moves the subtree
/// of its joint by `S_k`: `∂c_i/∂q_k = S_k(c_i)`, `∂W_i/∂q_k = S_k × (W_i − W_λ)`
/// (`λ` the parent of the joint of `k`). With `(A × B)(p) = ω_A × B(p) − ω_B × A(p)`:
///
/// `∂ċ/∂q_k = Σ_{i ⪰ k} m_i (ω_k × (W_i − W_λ)(c_i) + ω_λ × S_k(c_i)) / M`.
pub fn com_velocity_derivatives(model: &Model, data: &Data, w: &[f64], mut out: MatMut<'_, f64>) {
    out.fill(0.0);
    let total: f64 = model.inertias[1..].iter().map(|y| y.mass).sum();
    if total <= 0.0 {
        return;
    }
    for i in 1..model.njoints() {
        let y = &model.inertias[i];
        if y.mass == 0.0 {
            continue;
        }
        let ci = data.oMi[i].act_point(&y.lever);
        let mut wi = Motion::zero();
        let mut k = i;
        while k != 0 {
            let j = &model.joints[k];
            for c in j.idx_v..j.idx_v + j.nv() {
                wi += jacobian_column(data, c) * w[c];
            }
            k = j.parent;
        }
        let scale = y.mass / total;
        // `rel` = W_i − W_λ for the joint being visited.
        let mut rel = Motion::zero();
        let mut k = i;
        while k != 0 {
            let j = &model.joints[k];
            for c in j.idx_v..j.idx_v + j.nv() {
                rel += jacobian_column(data, c) * w[c];
            }
            let w_parent = (wi - rel).angular;
            let rel_at_c = rel.linear + rel.angular.cross(&ci);
            for c in j.idx_v..j.idx_v + j.nv() {
                let s = jacobian_column(data, c);
                let s_at_c = s.linear + s.angular.cross(&ci);
                let d = (s.angular.cross(&rel_at_c) + w_parent.cross(&s_at_c)) * scale;
                for r in 0..3 {
                    out[(r, c)] += d[r];
                }
            }
            k = j.parent;
        }
    }
}

/// `M(q)⁻¹` into `data.Minv` (CRBA and the tree-sparse `M = LᵀDL`, see `ltdl`).
pub fn compute_minverse(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), NotPositiveDefinite> {
    crba(model, data, q);
    super::ltdl::inverse(&mut data.tree, &data.M, &mut data.Minv)
}
