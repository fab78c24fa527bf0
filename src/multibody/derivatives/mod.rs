//! Analytical derivatives of kinematics and dynamics.
//!
//! - `kinematics`: joint velocities and accelerations and the frame
//!   velocity and acceleration derivatives (local coordinates);
//! - `dynamics`: `∂τ/∂q`, `∂τ/∂v` of the RNEA and `∂q̈/∂(q, v, τ)` of the
//!   forward dynamics (world coordinates).
//!
//! Derivatives with respect to `q` are taken in the tangent space, as in
//! Pinocchio: column `k` is `d/dε f(q ⊕ ε e_k)` at `ε = 0`.
#![allow(non_snake_case)]

mod dynamics;
mod kinematics;

pub use dynamics::{aba_derivatives, rnea_derivatives, rnea_derivatives_with_forces};
pub(crate) use dynamics::{rnea_derivatives_impl, rnea_derivatives_placed};
pub(crate) use kinematics::frame_derivatives_from_rnea;
pub use kinematics::{forward_kinematics_derivatives, frame_acceleration_derivatives, frame_velocity_derivatives};

use nalgebra::{Matrix3, Vector3};

use super::Model;
use crate::linalg::{zeros, Mat};
use crate::spatial::{Force, Inertia, Motion, OriginInertia};

/// Buffers of the kinematics and dynamics derivatives (one per model, reused).
pub struct DerivativeData {
    // Kinematics (local), per joint and dof column.
    pub(super) dv_dq: Vec<Vec<Motion<f64>>>,
    pub(super) dv_dv: Vec<Vec<Motion<f64>>>,
    pub(super) da_dq: Vec<Vec<Motion<f64>>>,
    pub(super) da_dv: Vec<Vec<Motion<f64>>>,
    // Dynamics (world), per dof column.
    pub(super) J: Vec<Motion<f64>>,
    pub(super) dVdq: Vec<Motion<f64>>,
    pub(super) dAdq: Vec<Motion<f64>>,
    pub(super) dAdv: Vec<Motion<f64>>,
    pub(super) dFdq: Vec<Force<f64>>,
    pub(super) dFdv: Vec<Force<f64>>,
    // Dynamics (world), per joint.
    pub(super) ov: Vec<Motion<f64>>,
    pub(super) oa: Vec<Motion<f64>>,
    pub(super) oYcrb: Vec<OriginInertia<f64>>,
    pub(super) oF: Vec<Force<f64>>,
    pub(super) Pc: Vec<Vector3<f64>>,
    pub(super) Wc: Vec<Matrix3<f64>>,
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
    pub(super) acc: Vec<f64>,
}

impl DerivativeData {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let mut d = Self::for_dynamics(model);
        d.reserve_kinematics(model);
        d
    }

    /// Buffers for `model`'s dynamics derivatives (RNEA, ABA) only: without
    /// the per-joint buffers of [`forward_kinematics_derivatives`] (four
    /// `njoints × nv` motions), which that function then makes on its first
    /// call ([`Self::reserve_kinematics`] makes them beforehand).
    pub fn for_dynamics(model: &Model) -> Self {
        let (n, nv) = (model.njoints(), model.nv);
        Self {
            dv_dq: Vec::new(),
            dv_dv: Vec::new(),
            da_dq: Vec::new(),
            da_dv: Vec::new(),
            J: vec![Motion::zero(); nv],
            dVdq: vec![Motion::zero(); nv],
            dAdq: vec![Motion::zero(); nv],
            dAdv: vec![Motion::zero(); nv],
            dFdq: vec![Force::zero(); nv],
            dFdv: vec![Force::zero(); nv],
            ov: vec![Motion::zero(); n],
            oa: vec![Motion::zero(); n],
            oYcrb: vec![OriginInertia::from_inertia(&Inertia::zero()); n],
            oF: vec![Force::zero(); n],
            Pc: vec![Vector3::zeros(); n],
            Wc: vec![Matrix3::zeros(); n],
            dtau_dq: zeros(nv, nv),
            dtau_dv: zeros(nv, nv),
            ddq_dq: zeros(nv, nv),
            ddq_dv: zeros(nv, nv),
            ddq_dtau: zeros(nv, nv),
            acc: vec![0.0; nv],
        }
    }

    /// Makes the buffers of [`forward_kinematics_derivatives`] if they are
    /// not there yet (a no-op otherwise).
    pub fn reserve_kinematics(&mut self, model: &Model) {
        let (n, nv) = (model.njoints(), model.nv);
        if self.dv_dq.len() != n {
            let m = || vec![vec![Motion::zero(); nv]; n];
            self.dv_dq = m();
            self.dv_dv = m();
            self.da_dq = m();
            self.da_dv = m();
        }
    }
}
