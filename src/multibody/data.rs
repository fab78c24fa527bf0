//! Per-evaluation storage of the multibody algorithms.
#![allow(non_snake_case)]

use nalgebra::{Matrix6, Vector3};

use super::Model;
use crate::linalg::{zeros, Mat};
use crate::spatial::{Force, Inertia, Motion, OriginInertia, Se3};

/// Everything the algorithms compute, preallocated for one [`Model`]
/// (Pinocchio's `Data`). Quantities indexed by joint are in the joint's local frame.
pub struct Data {
    /// Placement of each joint in the world.
    pub oMi: Vec<Se3<f64>>,
    /// Placement of each joint in its parent joint.
    pub liMi: Vec<Se3<f64>>,
    /// Placement of each frame in the world (after `update_frame_placements`).
    pub oMf: Vec<Se3<f64>>,
    /// Spatial velocity of each joint (local).
    pub v: Vec<Motion<f64>>,
    /// Spatial acceleration of each joint, without gravity (local).
    pub a: Vec<Motion<f64>>,
    /// Spatial acceleration of each joint, gravity included (`a − g`, local).
    pub a_gf: Vec<Motion<f64>>,
    /// Spatial force transmitted by each joint (local).
    pub f: Vec<Force<f64>>,
    /// Joint torques of the last RNEA.
    pub tau: Vec<f64>,
    /// Joint accelerations of the last ABA.
    pub ddq: Vec<f64>,
    /// Joint-space inertia matrix of the last CRBA (full, symmetric).
    pub M: Mat<f64>,
    /// Composite rigid-body inertias of the last CRBA (local, origin form).
    pub Ycrb: Vec<OriginInertia<f64>>,
    /// Centre of mass of the last `center_of_mass`.
    pub com: Vector3<f64>,
    /// Joint Jacobians in the world frame (6 × nv) of the last `compute_joint_jacobians`.
    pub J: Mat<f64>,
    /// Time derivative of `J` (6 × nv, world) of the last `compute_joint_jacobians_time_variation`.
    pub dJ: Mat<f64>,
    /// Centre-of-mass Jacobian (3 × nv) of the last `com_jacobian`.
    pub Jcom: Mat<f64>,
    /// `M⁻¹` of the last `compute_minverse`.
    pub Minv: Mat<f64>,
    pub(crate) shape: Vec<super::link::LinkShape>,
    pub(crate) tree: super::ltdl::TreeFactor,
    pub(crate) c: Vec<Motion<f64>>,
    pub(crate) IA: Vec<Matrix6<f64>>,
    pub(crate) pA: Vec<Force<f64>>,
    pub(crate) U: Vec<Matrix6<f64>>,
    pub(crate) Dinv: Vec<Matrix6<f64>>,
    pub(crate) u: Vec<[f64; 6]>,
}

impl Data {
    /// Storage for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.njoints();
        Self {
            oMi: vec![Se3::identity(); n],
            liMi: vec![Se3::identity(); n],
            oMf: vec![Se3::identity(); model.frames.len()],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            a_gf: vec![Motion::zero(); n],
            f: vec![Force::zero(); n],
            tau: vec![0.0; model.nv],
            ddq: vec![0.0; model.nv],
            M: zeros(model.nv, model.nv),
            Ycrb: vec![OriginInertia::from_inertia(&Inertia::zero()); n],
            com: Vector3::zeros(),
            J: zeros(6, model.nv),
            dJ: zeros(6, model.nv),
            Jcom: zeros(3, model.nv),
            Minv: zeros(model.nv, model.nv),
            shape: vec![super::link::LinkShape::General; n],
            tree: super::ltdl::TreeFactor::new(model),
            c: vec![Motion::zero(); n],
            IA: vec![Matrix6::zeros(); n],
            pA: vec![Force::zero(); n],
            U: vec![Matrix6::zeros(); n],
            Dinv: vec![Matrix6::zeros(); n],
            u: vec![[0.0; 6]; n],
        }
    }
}
