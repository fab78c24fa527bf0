//! Rigid contacts: constrained forward dynamics (KKT) and impulse dynamics,
//! with their analytical derivatives.
//!
//! Contacts are point (3D) or frame (6D) constraints expressed in the
//! contact frame (`LOCAL`). With `J` the stacked contact Jacobians, `γ` the
//! acceleration drift `J̇q̇` (classical for 3D, spatial for 6D) and damping `μ`:
//!
//! - dynamics: `[M Jᵀ; J −μI] [q̈; −λ] = [τ − b; −γ]`, solved through
//!   `S = J M⁻¹ Jᵀ + μI`: `λ = −S⁻¹(γ + J M⁻¹(τ − b))`, `q̈ = M⁻¹(τ − b + Jᵀλ)`;
//! - impulses: `[M Jᵀ; J −μI] [v⁺; −Λ] = [M v; −e J v]` with restitution `e`:
//!   `Λ = −(1 + e) S⁻¹ J v`, `v⁺ = v + M⁻¹ JᵀΛ`.
//!
//! Derivatives by the implicit function theorem on the KKT system, with the
//! RNEA derivatives (external forces `λ` held in the contact frames) and the
//! frame acceleration (velocity, for impulses) derivatives:
//! `[∂q̈; −∂λ] = −K⁻¹ [∂ID/∂x; ∂g/∂x]` (Crocoddyl's contact dynamics, eq. of
//! `DifferentialActionModelContactFwdDynamics::calcDiff`).
#![allow(non_snake_case)]

use super::algorithms::{crba_placed, forward_kinematics, forward_kinematics_va, rnea_placed};
use super::derivatives::{
    forward_kinematics_derivatives, frame_derivatives_from_rnea, frame_velocity_derivatives, rnea_derivatives_impl,
    rnea_derivatives_placed, DerivativeData,
};
use super::jacobians::{
    frame_acceleration, frame_classical_acceleration, frame_velocity, joint_jacobians_placed, ReferenceFrame,
};
use super::{ltdl, Data, Model};
use crate::linalg::{copy, gemm, gemv, zeros, Cholesky, Mat, Op};
use crate::spatial::{explog, skew, Force, Motion, Se3};
use nalgebra::Vector3;

/// The kind of a rigid contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactKind {
    /// A point contact: the frame origin does not accelerate (3 constraints).
    Point3D,
    /// A frame contact: the frame does not accelerate nor rotate (6 constraints).
    Frame6D,
}

/// A rigid contact on a frame of the model, with optional Baumgarte
/// stabilisation: the constraint is `J q̈ + γ = 0` with the drift
///
/// - 3D: `γ = a_f(q, v, 0) + Kp R_fᵀ(p_f − p_ref) + Kd v_f` (linear parts,
///   classical acceleration, contact axes);
/// - 6D: `γ = a_f(q, v, 0) + Kp log6(M_ref⁻¹ oMf) + Kd v_f` (spatial),
///
/// with `gains = [Kp, Kd]` (Crocoddyl's `ContactModel3D`/`6D`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The frame index.
    pub frame: usize,
    /// Its kind.
    pub kind: ContactKind,
    /// Baumgarte gains `[Kp, Kd]` (position, velocity).
    pub gains: [f64; 2],
    /// The reference placement of the position term (its translation for 3D).
    pub reference: Se3<f64>,
}

impl Contact {
    /// A contact of `kind` at `frame`, without stabilisation.
    pub fn new(frame: usize, kind: ContactKind) -> Self {
        Self {
            frame,
            kind,
            gains: [0.0, 0.0],
            reference: Se3::identity(),
        }
    }

    /// The same contact with Baumgarte gains `[Kp, Kd]` and reference `reference`.
    pub fn with_baumgarte(mut self, gains: [f64; 2], reference: Se3<f64>) -> Self {
        self.gains = gains;
        self.reference = reference;
        self
    }

    /// Number of constraint rows.
    pub fn dim(&self) -> usize {
        match self.kind {
            ContactKind::Point3D => 3,
            ContactKind::Frame6D => 6,
        }
    }
}

/// Why a constrained dynamics could not be solved.
#[derive(Debug, thiserror::Error, Clone, Copy, PartialEq, Eq)]
pub enum ContactError {
    /// `M(q)` is not positive definite.
    #[error("the mass matrix is not positive definite")]
    MassMatrix,
    /// `J M⁻¹ Jᵀ + μI` is singular: redundant contacts need a positive damping.
    #[error("the contact Jacobians are rank deficient (redundant contacts): use a positive damping")]
    RankDeficient,
}

/// The blocks of the inverse of the KKT matrix `K = [M Jᵀ; J −μI]`:
/// `aa = M⁻¹ − (JM⁻¹)ᵀS⁻¹JM⁻¹` (nv × nv), `al = (JM⁻¹)ᵀS⁻¹` (nv × nc),
/// `la = S⁻¹JM⁻¹` (nc × nv), `ll = −S⁻¹` (nc × nc).
pub struct KktInverse {
    /// `K⁻¹_aa`.
    pub aa: Mat<f64>,
    /// `K⁻¹_aλ`.
    pub al: Mat<f64>,
    /// `K⁻¹_λa`.
    pub la: Mat<f64>,
    /// `K⁻¹_λλ`.
    pub ll: Mat<f64>,
}

impl KktInverse {
    /// The implicit-function step `[∂out; −∂λ] = −K⁻¹ [∂ID; ∂g]`:
    /// `∂out = −(K⁻¹_aa ∂ID + K⁻¹_aλ ∂g)`, `∂λ = K⁻¹_λa ∂ID + K⁻¹_λλ ∂g`.
    pub fn solve(&self, did: &Mat<f64>, dg: &Mat<f64>, dout: &mut Mat<f64>, dl: &mut Mat<f64>) {
        self.solve_acceleration(did, dg, dout);
        gemm(dl.as_mut(), Op::Set, self.la.as_ref(), did.as_ref(), 1.0);
        gemm(dl.as_mut(), Op::Add, self.ll.as_ref(), dg.as_ref(), 1.0);
    }

    /// Only the `∂out` part of [`KktInverse::solve`].
    pub fn solve_acceleration(&self, did: &Mat<f64>, dg: &Mat<f64>, dout: &mut Mat<f64>) {
        gemm(dout.as_mut(), Op::Set, self.aa.as_ref(), did.as_ref(), -1.0);
        gemm(dout.as_mut(), Op::Add, self.al.as_ref(), dg.as_ref(), -1.0);
    }
}

/// Buffers and results of the contact and impulse dynamics for one set of contacts.
pub struct ContactDynamicsData {
    contacts: Vec<Contact>,
    nc: usize,
    /// Stacked contact Jacobians (nc × nv, LOCAL).
    pub J: Mat<f64>,
    /// Acceleration drift `γ = J̇q̇` (nc).
    pub gamma: Vec<f64>,
    /// Contact forces `λ` (dynamics) or impulses `Λ` (impulse dynamics), in the contact frames.
    pub lambda: Vec<f64>,
    /// Joint accelerations (dynamics) or post-impact velocities (impulse dynamics).
    pub out: Vec<f64>,
    /// `∂q̈/∂q` or `∂v⁺/∂q` (nv × nv).
    pub dout_dq: Mat<f64>,
    /// `∂q̈/∂v` or `∂v⁺/∂v` (nv × nv).
    pub dout_dv: Mat<f64>,
    /// `∂q̈/∂τ` (nv × nv; dynamics only).
    pub dout_dtau: Mat<f64>,
    /// `∂λ/∂q` (nc × nv).
    pub dlambda_dq: Mat<f64>,
    /// `∂λ/∂v` (nc × nv).
    pub dlambda_dv: Mat<f64>,
    /// `∂λ/∂τ` (nc × nv; dynamics only).
    pub dlambda_dtau: Mat<f64>,
    /// The blocks of `K⁻¹`.
    pub kinv: KktInverse,
    dd: DerivativeData,
    jm: Mat<f64>,
    s: Mat<f64>,
    s_llt: Cholesky,
    fa: Mat<f64>,
    fb: Mat<f64>,
    fc: Mat<f64>,
    fv: Mat<f64>,
    dg_dq: Mat<f64>,
    dg_dv: Mat<f64>,
    fext: Vec<Force<f64>>,
    rhs: Vec<f64>,
    rhs_c: Vec<f64>,
    w: Vec<f64>,
    force_derivatives: bool,
}

impl ContactDynamicsData {
    /// Buffers for `contacts` on `model`, for the contact and the impulse
    /// dynamics and their derivatives.
    pub fn new(model: &Model, contacts: &[Contact]) -> Self {
        let mut cd = Self::for_contact_dynamics(model, contacts);
        cd.dd.reserve_kinematics(model);
        cd
    }

    /// Buffers for the contact dynamics and their derivatives only: without
    /// the kinematics-derivative buffers that only
    /// [`impulse_dynamics_derivatives`] uses (it makes them on its first call).
    pub fn for_contact_dynamics(model: &Model, contacts: &[Contact]) -> Self {
        let nv = model.nv;
        let nc: usize = contacts.iter().map(Contact::dim).sum();
        Self {
            contacts: contacts.to_vec(),
            nc,
            J: zeros(nc, nv),
            gamma: vec![0.0; nc],
            lambda: vec![0.0; nc],
            out: vec![0.0; nv],
            dout_dq: zeros(nv, nv),
            dout_dv: zeros(nv, nv),
            dout_dtau: zeros(nv, nv),
            dlambda_dq: zeros(nc, nv),
            dlambda_dv: zeros(nc, nv),
            dlambda_dtau: zeros(nc, nv),
            kinv: KktInverse {
                aa: zeros(nv, nv),
                al: zeros(nv, nc),
                la: zeros(nc, nv),
                ll: zeros(nc, nc),
            },
            dd: DerivativeData::for_dynamics(model),
            jm: zeros(nc, nv),
            s: zeros(nc, nc),
            s_llt: Cholesky::new(nc),
            fa: zeros(6, nv),
            fb: zeros(6, nv),
            fc: zeros(6, nv),
            fv: zeros(6, nv),
            dg_dq: zeros(nc, nv),
            dg_dv: zeros(nc, nv),
            fext: vec![Force::zero(); model.njoints()],
            rhs: vec![0.0; nv],
            rhs_c: vec![0.0; nc],
            w: vec![0.0; nv],
            force_derivatives: true,
        }
    }

    /// Whether [`contact_dynamics_derivatives`] computes `∂λ/∂(q, v, τ)`
    /// (default: yes; Crocoddyl's `enable_force`). Without them only the
    /// acceleration derivatives are formed, and the `dlambda_*` buffers keep
    /// their previous values.
    pub fn set_force_derivatives(&mut self, on: bool) {
        self.force_derivatives = on;
    }

    /// Total number of constraint rows.
    pub fn nc(&self) -> usize {
        self.nc
    }

    /// At the placements of the last forward kinematics: the joint and stacked
    /// contact Jacobians, `M` (CRBA) and `M⁻¹`, `J M⁻¹`, and `S = J M⁻¹ Jᵀ + μI`
    /// factorised (the `K⁻¹` blocks wait for [`Self::kkt_blocks`]).
    fn factor(&mut self, model: &Model, data: &mut Data, damping: f64) -> Result<(), ContactError> {
        joint_jacobians_placed(model, data);
        // The LOCAL contact Jacobian rows, `X_f⁻¹ S_k` on the support columns
        // (the other entries of J stay at their initial zeros).
        let mut row = 0;
        for c in &self.contacts {
            let f = &model.frames[c.frame];
            let omf = data.oMi[f.parent_joint].compose(&f.placement);
            let mut i = f.parent_joint;
            while i != 0 {
                let j = &model.joints[i];
                for col in j.idx_v..j.idx_v + j.nv() {
                    let s = data.J.col_as_slice(col);
                    let m = Motion::new(Vector3::new(s[0], s[1], s[2]), Vector3::new(s[3], s[4], s[5])).act_inv(&omf);
                    let jc = self.J.col_as_slice_mut(col);
                    jc[row..row + 3].copy_from_slice(m.linear.as_slice());
                    if c.kind == ContactKind::Frame6D {
                        jc[row + 3..row + 6].copy_from_slice(m.angular.as_slice());
                    }
                }
                i = j.parent;
            }
            row += c.dim();
        }
        crba_placed(model, data);
        ltdl::inverse(&mut data.tree, &data.M, &mut data.Minv).map_err(|_| ContactError::MassMatrix)?;
        gemm(self.jm.as_mut(), Op::Set, self.J.as_ref(), data.Minv.as_ref(), 1.0);
        gemm(self.s.as_mut(), Op::Set, self.jm.as_ref(), self.J.transpose(), 1.0);
        for i in 0..self.nc {
            self.s[(i, i)] += damping;
        }
        self.s_llt
            .factor(self.s.as_ref())
            .map_err(|_| ContactError::RankDeficient)?;
        Ok(())
    }

    /// The `K⁻¹` blocks from the factors of the last [`Self::factor`] (only
    /// the derivatives need them): `K⁻¹_λa = S⁻¹ J M⁻¹`, `K⁻¹_aλ` its
    /// transpose, `K⁻¹_λλ = −S⁻¹`, `K⁻¹_aa = M⁻¹ − (JM⁻¹)ᵀ S⁻¹ JM⁻¹`.
    fn kkt_blocks(&mut self, data: &Data) {
        copy(self.kinv.la.as_mut(), self.jm.as_ref());
        self.s_llt.solve_in_place(self.kinv.la.as_mut());
        copy(self.kinv.al.as_mut(), self.kinv.la.transpose());
        self.kinv.ll.fill(0.0);
        for i in 0..self.nc {
            self.kinv.ll[(i, i)] = -1.0;
        }
        self.s_llt.solve_in_place(self.kinv.ll.as_mut());
        copy(self.kinv.aa.as_mut(), data.Minv.as_ref());
        gemm(
            self.kinv.aa.as_mut(),
            Op::Add,
            self.jm.transpose(),
            self.kinv.la.as_ref(),
            -1.0,
        );
    }
}

/// Constrained forward dynamics: `q̈` into `cd.out`, contact forces `λ` into
/// `cd.lambda`, drift into `cd.gamma`.
#[allow(clippy::too_many_arguments)]
pub fn contact_dynamics(
    model: &Model,
    data: &mut Data,
    cd: &mut ContactDynamicsData,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    damping: f64,
) -> Result<(), ContactError> {
    // One kinematics pass: placements, velocities and the drift (q̈ = 0).
    cd.w.fill(0.0);
    forward_kinematics_va(model, data, q, v, &cd.w);
    cd.factor(model, data, damping)?;
    let mut row = 0;
    for c in &cd.contacts {
        let mut g = match c.kind {
            ContactKind::Point3D => frame_classical_acceleration(model, data, c.frame, ReferenceFrame::Local),
            ContactKind::Frame6D => frame_acceleration(model, data, c.frame, ReferenceFrame::Local),
        };
        let [kp, kd] = c.gains;
        if kp != 0.0 || kd != 0.0 {
            let fr = &model.frames[c.frame];
            let omf = data.oMi[fr.parent_joint].compose(&fr.placement);
            let vf = frame_velocity(model, data, c.frame, ReferenceFrame::Local);
            match c.kind {
                ContactKind::Point3D => {
                    let e = omf.rotation.transpose() * (omf.translation - c.reference.translation);
                    g.linear += e * kp + vf.linear * kd;
                }
                ContactKind::Frame6D => {
                    g += explog::log6(&c.reference.inverse_compose(&omf)) * kp + vf * kd;
                }
            }
        }
        let g = g.to_vector();
        for r in 0..c.dim() {
            cd.gamma[row + r] = g[r];
        }
        row += c.dim();
    }
    // rhs = τ − b; λ = −S⁻¹(γ + J M⁻¹ rhs); q̈ = M⁻¹(rhs + Jᵀλ).
    let b = rnea_placed(model, data, v, None);
    for k in 0..model.nv {
        cd.rhs[k] = tau[k] - b[k];
    }
    cd.rhs_c.copy_from_slice(&cd.gamma);
    gemv(&mut cd.rhs_c, Op::Add, cd.jm.as_ref(), &cd.rhs, 1.0);
    solve_s(cd, -1.0);
    gemv(&mut cd.rhs, Op::Add, cd.J.transpose(), &cd.lambda, 1.0);
    gemv(&mut cd.out, Op::Set, data.Minv.as_ref(), &cd.rhs, 1.0);
    data.ddq.copy_from_slice(&cd.out);
    Ok(())
}

/// `λ = α S⁻¹ rhs_c`.
fn solve_s(cd: &mut ContactDynamicsData, alpha: f64) {
    for (l, r) in cd.lambda.iter_mut().zip(&cd.rhs_c) {
        *l = alpha * r;
    }
    let n = cd.nc;
    cd.s_llt
        .solve_in_place(crate::linalg::MatMut::from_column_major_slice_mut(&mut cd.lambda, n, 1));
}

/// Derivatives of [`contact_dynamics`] at the point of its last call (its
/// placements, velocities, forces and `K⁻¹` are reused; nothing else may
/// touch `data` in between).
pub fn contact_dynamics_derivatives(model: &Model, data: &mut Data, cd: &mut ContactDynamicsData, v: &[f64]) {
    cd.kkt_blocks(data);
    // ∂ID/∂x with the contact forces held in their frames.
    fill_fext(model, cd);
    let a = std::mem::take(&mut cd.out);
    // The placements are those of `contact_dynamics` at this `q`.
    rnea_derivatives_placed(model, data, &mut cd.dd, v, &a, Some(&cd.fext), -model.gravity);
    cd.out = a;
    // ∂g/∂x: the contact accelerations at the solution, from the same world-frame pass.
    let mut row = 0;
    for ci in 0..cd.contacts.len() {
        let c = cd.contacts[ci];
        let classical = c.kind == ContactKind::Point3D;
        for m in [&mut cd.fa, &mut cd.fb, &mut cd.fc, &mut cd.fv] {
            m.fill(0.0);
        }
        frame_derivatives_from_rnea(
            model,
            data,
            &cd.dd,
            c.frame,
            classical,
            cd.fv.as_mut(),
            cd.fa.as_mut(),
            cd.fb.as_mut(),
            cd.fc.as_mut(),
        );
        add_baumgarte_derivatives(model, data, cd, &c);
        for r in 0..c.dim() {
            for k in 0..model.nv {
                cd.dg_dq[(row + r, k)] = cd.fa[(r, k)];
                cd.dg_dv[(row + r, k)] = cd.fb[(r, k)];
            }
        }
        row += c.dim();
    }
    if !cd.force_derivatives {
        cd.kinv.solve_acceleration(&cd.dd.dtau_dq, &cd.dg_dq, &mut cd.dout_dq);
        cd.kinv.solve_acceleration(&cd.dd.dtau_dv, &cd.dg_dv, &mut cd.dout_dv);
        copy(cd.dout_dtau.as_mut(), cd.kinv.aa.as_ref());
        return;
    }
    cd.kinv
        .solve(&cd.dd.dtau_dq, &cd.dg_dq, &mut cd.dout_dq, &mut cd.dlambda_dq);
    cd.kinv
        .solve(&cd.dd.dtau_dv, &cd.dg_dv, &mut cd.dout_dv, &mut cd.dlambda_dv);
    copy(cd.dout_dtau.as_mut(), cd.kinv.aa.as_ref());
    copy(cd.dlambda_dtau.as_mut(), cd.kinv.la.as_ref());
    for j in 0..model.nv {
        for i in 0..cd.nc {
            cd.dlambda_dtau[(i, j)] = -cd.dlambda_dtau[(i, j)];
        }
    }
}

/// Adds the derivatives of the Baumgarte terms of `c` to `cd.fa` (∂/∂q) and
/// `cd.fb` (∂/∂v), with `cd.fc` the contact's LOCAL Jacobian (= `∂v_f/∂v`) and
/// `cd.fv` = `∂v_f/∂q`:
/// `Kd ∂v_f/∂(q, v)`; 3D: `Kp (J_lin + [e]× J_ang)` with `e = R_fᵀ(p_f − p_ref)`;
/// 6D: `Kp Jlog6(M_ref⁻¹ oMf) J`.
fn add_baumgarte_derivatives(model: &Model, data: &Data, cd: &mut ContactDynamicsData, c: &Contact) {
    let [kp, kd] = c.gains;
    let nv = model.nv;
    if kd != 0.0 {
        for k in 0..nv {
            for r in 0..6 {
                cd.fa[(r, k)] += kd * cd.fv[(r, k)];
                cd.fb[(r, k)] += kd * cd.fc[(r, k)];
            }
        }
    }
    if kp != 0.0 {
        let fr = &model.frames[c.frame];
        let omf = data.oMi[fr.parent_joint].compose(&fr.placement);
        match c.kind {
            ContactKind::Point3D => {
                let e = omf.rotation.transpose() * (omf.translation - c.reference.translation);
                let ex = skew(&e);
                for k in 0..nv {
                    let jl = nalgebra::Vector3::new(cd.fc[(0, k)], cd.fc[(1, k)], cd.fc[(2, k)]);
                    let ja = nalgebra::Vector3::new(cd.fc[(3, k)], cd.fc[(4, k)], cd.fc[(5, k)]);
                    let d = (jl + ex * ja) * kp;
                    for r in 0..3 {
                        cd.fa[(r, k)] += d[r];
                    }
                }
            }
            ContactKind::Frame6D => {
                let jl = explog::jlog6(&c.reference.inverse_compose(&omf));
                for k in 0..nv {
                    for r in 0..6 {
                        let mut s = 0.0;
                        for i in 0..6 {
                            s += jl[(r, i)] * cd.fc[(i, k)];
                        }
                        cd.fa[(r, k)] += kp * s;
                    }
                }
            }
        }
    }
}

/// The contact forces (or impulses) as external forces in the joint frames.
fn fill_fext(model: &Model, cd: &mut ContactDynamicsData) {
    for f in cd.fext.iter_mut() {
        *f = Force::zero();
    }
    let mut row = 0;
    for c in &cd.contacts {
        let fr = &model.frames[c.frame];
        let l = &cd.lambda[row..row + c.dim()];
        let local = match c.kind {
            ContactKind::Point3D => Force::new(nalgebra::Vector3::new(l[0], l[1], l[2]), nalgebra::Vector3::zeros()),
            ContactKind::Frame6D => Force::from_slice(l),
        };
        cd.fext[fr.parent_joint] += local.act(&fr.placement);
        row += c.dim();
    }
}

/// Impulse dynamics with restitution `e`: post-impact velocities `v⁺` into
/// `cd.out` and impulses `Λ` into `cd.lambda`.
#[allow(clippy::too_many_arguments)]
pub fn impulse_dynamics(
    model: &Model,
    data: &mut Data,
    cd: &mut ContactDynamicsData,
    q: &[f64],
    v: &[f64],
    restitution: f64,
    damping: f64,
) -> Result<(), ContactError> {
    forward_kinematics(model, data, q);
    cd.factor(model, data, damping)?;
    // Λ = −(1 + e) S⁻¹ J v = (1 + e) K⁻¹_λλ J v; v⁺ = v + M⁻¹JᵀΛ.
    gemv(&mut cd.rhs_c, Op::Set, cd.J.as_ref(), v, 1.0 + restitution);
    solve_s(cd, -1.0);
    gemv(&mut cd.rhs, Op::Set, cd.J.transpose(), &cd.lambda, 1.0);
    cd.out.copy_from_slice(v);
    gemv(&mut cd.out, Op::Add, data.Minv.as_ref(), &cd.rhs, 1.0);
    Ok(())
}

/// Derivatives of [`impulse_dynamics`] (call it first with the same arguments):
/// `∂v⁺/∂q`, `∂v⁺/∂v`, `∂Λ/∂q`, `∂Λ/∂v`.
pub fn impulse_dynamics_derivatives(
    model: &Model,
    data: &mut Data,
    cd: &mut ContactDynamicsData,
    q: &[f64],
    v: &[f64],
    restitution: f64,
) {
    let nv = model.nv;
    cd.kkt_blocks(data);
    // ∂/∂q of M(q)(v⁺ − v) − J(q)ᵀΛ: RNEA(q, 0, v⁺ − v) without gravity, impulses as forces.
    fill_fext(model, cd);
    for k in 0..nv {
        cd.w[k] = cd.out[k] - v[k];
    }
    cd.rhs.fill(0.0);
    let dv = std::mem::take(&mut cd.w);
    let zero_v = std::mem::take(&mut cd.rhs);
    rnea_derivatives_impl(model, data, &mut cd.dd, q, &zero_v, &dv, Some(&cd.fext), Motion::zero());
    // ∂/∂q of J(q)(v⁺ + e v): frame velocity derivatives at that velocity.
    let mut w = dv;
    for k in 0..nv {
        w[k] = cd.out[k] + restitution * v[k];
    }
    forward_kinematics_derivatives(model, data, &mut cd.dd, q, &w, &zero_v);
    cd.w = w;
    cd.rhs = zero_v;
    let mut row = 0;
    for c in &cd.contacts {
        frame_velocity_derivatives(
            model,
            data,
            &cd.dd,
            c.frame,
            ReferenceFrame::Local,
            cd.fa.as_mut(),
            cd.fb.as_mut(),
        );
        for r in 0..c.dim() {
            for k in 0..nv {
                cd.dg_dq[(row + r, k)] = cd.fa[(r, k)];
            }
        }
        row += c.dim();
    }
    cd.kinv
        .solve(&cd.dd.dtau_dq, &cd.dg_dq, &mut cd.dout_dq, &mut cd.dlambda_dq);
    // ∂v⁺/∂v = K⁻¹_aa M − e K⁻¹_aλ J, ∂Λ/∂v = −(K⁻¹_λa M − e K⁻¹_λλ J).
    gemm(cd.dout_dv.as_mut(), Op::Set, cd.kinv.aa.as_ref(), data.M.as_ref(), 1.0);
    gemm(
        cd.dout_dv.as_mut(),
        Op::Add,
        cd.kinv.al.as_ref(),
        cd.J.as_ref(),
        -restitution,
    );
    gemm(
        cd.dlambda_dv.as_mut(),
        Op::Set,
        cd.kinv.la.as_ref(),
        data.M.as_ref(),
        -1.0,
    );
    gemm(
        cd.dlambda_dv.as_mut(),
        Op::Add,
        cd.kinv.ll.as_ref(),
        cd.J.as_ref(),
        restitution,
    );
}
