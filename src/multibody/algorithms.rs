//! Kinematics and dynamics: forward kinematics, frame placements, RNEA, CRBA,
//! ABA, centre of mass (Featherstone, *Rigid Body Dynamics Algorithms*, 2008;
//! Pinocchio's conventions: local frames, `a_0 = −g`).
#![allow(non_snake_case)]

use nalgebra::{Matrix6, Vector6};

use super::{Data, Model};
use crate::spatial::{Force, Motion, OriginInertia};

/// Joint placements `oMi`, `liMi = jMi · M_J(q)` for configuration `q`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let (li, o, shape) = j
            .kind
            .placements(&j.placement, &data.oMi[j.parent], &q[j.idx_q..j.idx_q + j.nq()]);
        data.liMi[i] = li;
        data.oMi[i] = o;
        data.shape[i] = shape;
    }
}

/// Placements, velocities `v_i = ⁱX_λ v_λ + S_i q̇_i` and accelerations
/// `a_i = ⁱX_λ a_λ + S_i q̈_i + v_i × S_i q̇_i` (without gravity).
pub fn forward_kinematics_va(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64]) {
    forward_kinematics(model, data, q);
    data.v[0] = Motion::zero();
    data.a[0] = Motion::zero();
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let vj = j.kind.motion(&v[j.idx_v..j.idx_v + j.nv()]);
        let aj = j.kind.motion(&a[j.idx_v..j.idx_v + j.nv()]);
        let lim = data.liMi[i];
        data.v[i] = data.v[j.parent].act_inv(&lim) + vj;
        data.a[i] = data.a[j.parent].act_inv(&lim) + aj + data.v[i].cross(&vj);
    }
}

/// Placements and velocities `v_i = ⁱX_λ v_λ + S_i q̇_i` (local) for `(q, v)`
/// (Pinocchio's `forwardKinematics(model, data, q, v)`).
pub fn forward_kinematics_v(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    forward_kinematics(model, data, q);
    velocities_placed(model, data, v);
}

/// The joint velocities `data.v` at `v`, from the placements of the last
/// forward kinematics (one cheap forward pass).
pub(crate) fn velocities_placed(model: &Model, data: &mut Data, v: &[f64]) {
    data.v[0] = Motion::zero();
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let vj = j.kind.motion(&v[j.idx_v..j.idx_v + j.nv()]);
        data.v[i] = data.shape[i].motion_act_inv(&data.liMi[i], &data.v[j.parent]) + vj;
    }
}

/// Frame placements `oMf = oMi · iMf` (after a forward kinematics).
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (k, f) in model.frames.iter().enumerate() {
        // Joint and body frames of moving joints sit at the joint: no product.
        data.oMf[k] = if f.at_joint {
            data.oMi[f.parent_joint]
        } else {
            data.oMi[f.parent_joint].compose(&f.placement)
        };
    }
}

/// Inverse dynamics `τ = M(q) q̈ + b(q, q̇)` by the recursive Newton–Euler
/// algorithm (with the armature's `diag(a) q̈`); the result is in `data.tau`
/// (and returned).
pub fn rnea<'a>(model: &Model, data: &'a mut Data, q: &[f64], v: &[f64], a: &[f64]) -> &'a [f64] {
    rnea_impl(model, data, q, v, Some(a))
}

fn rnea_impl<'a>(model: &Model, data: &'a mut Data, q: &[f64], v: &[f64], a: Option<&[f64]>) -> &'a [f64] {
    forward_kinematics(model, data, q);
    rnea_placed(model, data, v, a)
}

/// The RNEA (`a = None`: with `q̈ = 0`) at the placements of the last forward kinematics.
pub(crate) fn rnea_placed<'a>(model: &Model, data: &'a mut Data, v: &[f64], a: Option<&[f64]>) -> &'a [f64] {
    data.v[0] = Motion::zero();
    data.a_gf[0] = -model.gravity;
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let vj = j.kind.motion(&v[j.idx_v..j.idx_v + j.nv()]);
        let aj = a.map_or(Motion::zero(), |a| j.kind.motion(&a[j.idx_v..j.idx_v + j.nv()]));
        let (lim, shape) = (&data.liMi[i], data.shape[i]);
        data.v[i] = shape.motion_act_inv(lim, &data.v[j.parent]) + vj;
        data.a_gf[i] = shape.motion_act_inv(lim, &data.a_gf[j.parent]) + aj + data.v[i].cross(&vj);
        let iv = model.inertias[i].mul_motion(&data.v[i]);
        data.f[i] = model.inertias[i].mul_motion(&data.a_gf[i]) + data.v[i].cross_force(&iv);
    }
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        for k in 0..j.nv() {
            let r = j.idx_v + k;
            data.tau[r] = j.kind.subspace(k).dot(&data.f[i]) + a.map_or(0.0, |a| j.armature[k] * a[r]);
        }
        if j.parent > 0 {
            let fp = data.shape[i].force_act(&data.liMi[i], &data.f[i]);
            data.f[j.parent] += fp;
        }
    }
    &data.tau
}

/// Coriolis, centrifugal and gravity terms `b(q, q̇) = rnea(q, q̇, 0)`.
pub fn nonlinear_effects<'a>(model: &Model, data: &'a mut Data, q: &[f64], v: &[f64]) -> &'a [f64] {
    rnea_impl(model, data, q, v, None)
}

/// The joint-space inertia matrix `M(q)` by the composite rigid-body
/// algorithm, the armature on its diagonal, into `data.M` (both triangles).
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a crate::linalg::Mat<f64> {
    forward_kinematics(model, data, q);
    crba_placed(model, data);
    &data.M
}

/// [`crba`] at the placements of the last forward kinematics.
pub(crate) fn crba_placed(model: &Model, data: &mut Data) {
    for i in 0..model.njoints() {
        data.Ycrb[i] = OriginInertia::from_inertia(&model.inertias[i]);
    }
    let nv = model.nv;
    for i in (1..model.njoints()).rev() {
        let ji = &model.joints[i];
        for k in 0..ji.nv() {
            // F = Ycrb_i S_k, carried up the tree: M[r, col] = S_rᵀ F.
            let mut f = data.Ycrb[i].mul_motion(&ji.kind.subspace(k));
            let col = ji.idx_v + k;
            let mut j = i;
            loop {
                let jj = &model.joints[j];
                let m = data.M.as_mut_slice();
                for r in 0..jj.nv() {
                    let val = jj.kind.project(r, &f);
                    let row = jj.idx_v + r;
                    m[col * nv + row] = val;
                    m[row * nv + col] = val;
                }
                if jj.parent == 0 {
                    break;
                }
                f = data.shape[j].force_act(&data.liMi[j], &f);
                j = jj.parent;
            }
        }
        for (k, a) in ji.armature.iter().enumerate() {
            let d = ji.idx_v + k;
            data.M.as_mut_slice()[d * nv + d] += a;
        }
        if ji.parent > 0 {
            let y = data.shape[i].inertia_act(&data.liMi[i], &data.Ycrb[i]);
            data.Ycrb[ji.parent] = data.Ycrb[ji.parent].add(&y);
        }
    }
}

/// Forward dynamics `q̈ = M⁻¹(τ − b)` by the articulated-body algorithm,
/// into `data.ddq`.
pub fn aba<'a>(model: &Model, data: &'a mut Data, q: &[f64], v: &[f64], tau: &[f64]) -> &'a [f64] {
    forward_kinematics(model, data, q);
    aba_placed(model, data, v, tau, None)
}

/// Forward dynamics under external forces, `q̈ = M⁻¹(τ + Σ_i J_iᵀ f_i − b)`
/// (Featherstone's ABA with the bias `p_i = v_i ×* I_i v_i − f_i`), into
/// `data.ddq`. `fext[i]` acts on the body of joint `i`, expressed in that
/// joint's frame (Pinocchio's convention); one entry per joint, the
/// universe's ignored.
pub fn aba_with_forces<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: &[Force<f64>],
) -> &'a [f64] {
    assert_eq!(fext.len(), model.njoints(), "aba_with_forces: one force per joint");
    forward_kinematics(model, data, q);
    aba_placed(model, data, v, tau, Some(fext))
}

/// [`aba`] (with `fext` as in [`aba_with_forces`]) at the placements of the
/// last forward kinematics.
pub(crate) fn aba_placed<'a>(
    model: &Model,
    data: &'a mut Data,
    v: &[f64],
    tau: &[f64],
    fext: Option<&[Force<f64>]>,
) -> &'a [f64] {
    aba_velocity_pass(model, data, v);
    aba_solve(model, data, tau, fext)
}

/// The ABA's first pass at the placements of the last forward kinematics:
/// the joint velocities `data.v` (as [`forward_kinematics_v`]), the bias
/// accelerations `c_i = v_i × S_i q̇_i`, `I^A_i = I_i`, `p^A_i = v_i ×* I_i v_i`.
pub(crate) fn aba_velocity_pass(model: &Model, data: &mut Data, v: &[f64]) {
    data.v[0] = Motion::zero();
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let vj = j.kind.motion(&v[j.idx_v..j.idx_v + j.nv()]);
        let lim = data.liMi[i];
        data.v[i] = data.v[j.parent].act_inv(&lim) + vj;
        data.c[i] = data.v[i].cross(&vj);
        data.IA[i] = model.inertias[i].matrix();
        let iv = model.inertias[i].mul_motion(&data.v[i]);
        data.pA[i] = data.v[i].cross_force(&iv);
    }
}

/// The ABA's backward and forward passes after [`aba_velocity_pass`], with
/// the external forces `fext` (as [`aba_with_forces`]) subtracted from the
/// biases: `q̈` into `data.ddq`.
pub(crate) fn aba_solve<'a>(model: &Model, data: &'a mut Data, tau: &[f64], fext: Option<&[Force<f64>]>) -> &'a [f64] {
    let n = model.njoints();
    if let Some(f) = fext {
        for i in 1..n {
            data.pA[i] -= f[i];
        }
    }
    for i in (1..n).rev() {
        let j = &model.joints[i];
        let nv = j.nv();
        let ia = data.IA[i];
        let pa = data.pA[i].to_vector();
        // U = IA S, D = Sᵀ U + diag(armature), u = τ − Sᵀ pA.
        let mut u_mat = Matrix6::zeros();
        let mut uu = [0.0; 6];
        let dinv = if nv == 1 {
            let s = j.kind.subspace(0).to_vector();
            let u0 = ia * s;
            u_mat.set_column(0, &u0);
            uu[0] = tau[j.idx_v] - s.dot(&pa);
            let mut m = Matrix6::zeros();
            m[(0, 0)] = 1.0 / (s.dot(&u0) + j.armature[0]);
            m
        } else {
            let mut d = Matrix6::identity();
            for k in 0..nv {
                u_mat.set_column(k, &(ia * j.kind.subspace(k).to_vector()));
            }
            for r in 0..nv {
                let sr = j.kind.subspace(r).to_vector();
                for k in 0..nv {
                    d[(r, k)] = sr.dot(&u_mat.column(k));
                }
                d[(r, r)] += j.armature[r];
                uu[r] = tau[j.idx_v + r] - sr.dot(&pa);
            }
            d.try_inverse().unwrap_or_else(|| Matrix6::from_element(f64::NAN))
        };
        data.U[i] = u_mat;
        data.Dinv[i] = dinv;
        data.u[i] = uu;
        if j.parent > 0 {
            // Ia = IA − U D⁻¹ Uᵀ, pa = pA + Ia c + U D⁻¹ u (1-dof: rank-one update).
            let (ia_art, udu) = if nv == 1 {
                let u0 = u_mat.column(0).into_owned();
                let d = dinv[(0, 0)];
                (ia - u0 * u0.transpose() * d, u0 * (d * uu[0]))
            } else {
                let udinv = u_mat * dinv;
                (ia - udinv * u_mat.transpose(), udinv * Vector6::from_column_slice(&uu))
            };
            let pa_art = pa + ia_art * data.c[i].to_vector() + udu;
            let x = data.liMi[i];
            let xd = x.dual_action_matrix();
            let xi = x.action_matrix_inverse();
            data.IA[j.parent] += xd * ia_art * xi;
            let pf = Force::from_slice(pa_art.as_slice()).act(&x);
            data.pA[j.parent] += pf;
        }
    }
    data.a[0] = -model.gravity;
    for i in 1..n {
        let j = &model.joints[i];
        let nv = j.nv();
        let ap = data.a[j.parent].act_inv(&data.liMi[i]) + data.c[i];
        let apv = ap.to_vector();
        let mut rhs = Vector6::zeros();
        for r in 0..nv {
            rhs[r] = data.u[i][r] - data.U[i].column(r).dot(&apv);
        }
        let qdd = if nv == 1 {
            Vector6::new(data.Dinv[i][(0, 0)] * rhs[0], 0.0, 0.0, 0.0, 0.0, 0.0)
        } else {
            data.Dinv[i] * rhs
        };
        let mut acc = ap;
        for k in 0..nv {
            data.ddq[j.idx_v + k] = qdd[k];
            acc += j.kind.subspace(k) * qdd[k];
        }
        data.a[i] = acc;
    }
    &data.ddq
}

/// Centre of mass `Σ m_i c_i / Σ m_i` of the moving bodies (joints 1…, as
/// Pinocchio: bodies fixed to the universe are excluded), in the world frame,
/// into `data.com`. Without a moving mass (a fixed robot without joints, or
/// massless moving bodies) the sum is `0/0`: this returns zero where
/// Pinocchio returns NaN, and the problem builder refuses a CoM cost on
/// such a robot.
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> nalgebra::Vector3<f64> {
    forward_kinematics(model, data, q);
    data.com = mass_and_com_placed(model, data).1;
    data.com
}

/// The total mass `M` of the moving bodies and their centre of mass
/// `Σ mᵢ cᵢ / M`, from the placements in `data` (Pinocchio's convention:
/// bodies fixed to the universe are excluded).
pub(crate) fn mass_and_com_placed(model: &Model, data: &Data) -> (f64, nalgebra::Vector3<f64>) {
    let mut s = nalgebra::Vector3::zeros();
    let mut m = 0.0;
    for i in 1..model.njoints() {
        let y = &model.inertias[i];
        s += data.oMi[i].act_point(&y.lever) * y.mass;
        m += y.mass;
    }
    (m, if m > 0.0 { s / m } else { s })
}
