//! Centroidal momentum: the momentum of the whole robot about its centre of
//! mass, `h_g = (l, k_g) = A_g(q) v` (world axes, linear part first), the
//! centroidal momentum matrix `A_g` (Pinocchio's `ccrba`), and the
//! momentum's configuration derivative `∂h_g/∂q` (Pinocchio's `dh_dq` of
//! `computeCentroidalDynamicsDerivatives`).
//!
//! In the world frame, about the world origin, with `Y_i` the world spatial
//! inertia of body `i`, `V_i` its world velocity, `Yc_k = Σ_{i ⪰ k} Y_i` the
//! composite inertia of joint `k`'s subtree and `S_k` its world motion
//! subspace (the columns of the world joint Jacobian):
//!
//! ```text
//! h_o = Σ_i Y_i V_i = Σ_k Yc_k S_k v_k                 (column k of A_o: Yc_k S_k)
//! ∂h_o/∂q_k = S_k ×* H_k − Yc_k (S_k × V_λ)            (H_k = Σ_{i ⪰ k} Y_i V_i, λ the parent of k)
//! ```
//!
//! The second line: a tangent step along `k` moves the subtree rigidly by
//! `S_k`, so `∂Y_i/∂q_k = S_k ×* Y_i − Y_i S_k ×` and
//! `∂V_i/∂q_k = S_k × (V_i − V_λ)`. About the CoM `c`:
//! `l = l_o`, `k_g = k_o − c × l`, with `∂c/∂q_k = (Yc_k S_k)_lin / m`.

use crate::linalg::Mat;
use crate::spatial::{Force, Inertia, Motion};

use super::algorithms::forward_kinematics_v;
use super::jacobians::joint_jacobians_placed;
use super::{Data, Model};

/// Buffers and results of the centroidal algorithms (sized for one model).
#[allow(non_snake_case)]
#[derive(Clone, Debug)]
pub struct CentroidalData {
    /// The centroidal momentum matrix `A_g` (6 × nv).
    pub Ag: Mat<f64>,
    /// The centroidal momentum `h_g = A_g v` (about the CoM, world axes).
    pub hg: Force<f64>,
    /// `∂h_g/∂q` (6 × nv, tangent columns), after
    /// [`centroidal_momentum_derivatives`].
    pub dh_dq: Mat<f64>,
    /// The centre of mass.
    pub com: nalgebra::Vector3<f64>,
    /// The total mass.
    pub mass: f64,
    composite: Vec<Inertia<f64>>,
    momentum: Vec<Force<f64>>,
    velocity: Vec<Motion<f64>>,
}

impl CentroidalData {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.njoints();
        Self {
            Ag: Mat::zeros(6, model.nv),
            hg: Force::zero(),
            dh_dq: Mat::zeros(6, model.nv),
            com: nalgebra::Vector3::zeros(),
            mass: 0.0,
            composite: vec![Inertia::zero(); n],
            momentum: vec![Force::zero(); n],
            velocity: vec![Motion::zero(); n],
        }
    }
}

/// `A_g(q)` and `h_g = A_g v` into `cd` (Pinocchio's `ccrba`); also runs the
/// forward kinematics with velocities and the joint Jacobians into `data`.
pub fn centroidal_momentum_matrix(model: &Model, data: &mut Data, cd: &mut CentroidalData, q: &[f64], v: &[f64]) {
    forward_kinematics_v(model, data, q, v);
    joint_jacobians_placed(model, data);
    centroidal_placed(model, data, cd, false);
}

/// [`centroidal_momentum_matrix`] and `∂h_g/∂q` into `cd.dh_dq`.
pub fn centroidal_momentum_derivatives(model: &Model, data: &mut Data, cd: &mut CentroidalData, q: &[f64], v: &[f64]) {
    forward_kinematics_v(model, data, q, v);
    joint_jacobians_placed(model, data);
    centroidal_placed(model, data, cd, true);
}

/// The centroidal quantities from the placements, velocities and world joint
/// Jacobians already in `data`.
pub(crate) fn centroidal_placed(model: &Model, data: &Data, cd: &mut CentroidalData, derivatives: bool) {
    let nj = model.njoints();
    for i in 1..nj {
        let vw = data.v[i].act(&data.oMi[i]);
        let y = model.inertias[i].act(&data.oMi[i]);
        cd.velocity[i] = vw;
        cd.momentum[i] = y.mul_motion(&vw);
        cd.composite[i] = y;
    }
    let mut total = Inertia::zero();
    let mut h_o = Force::zero();
    for i in (1..nj).rev() {
        let p = model.joints[i].parent;
        if p > 0 {
            cd.composite[p] = cd.composite[p].add(&cd.composite[i]);
            let mi = cd.momentum[i];
            cd.momentum[p] += mi;
        } else {
            total = total.add(&cd.composite[i]);
            h_o += cd.momentum[i];
        }
    }
    let c = total.lever;
    cd.mass = total.mass;
    cd.com = c;
    cd.hg = Force::new(h_o.linear, h_o.angular - c.cross(&h_o.linear));
    for k in 1..nj {
        let j = &model.joints[k];
        let v_parent = if j.parent > 0 {
            cd.velocity[j.parent]
        } else {
            Motion::zero()
        };
        for col in j.idx_v..j.idx_v + j.nv() {
            let s = Motion::from_slice(data.J.col_as_slice(col));
            let f = cd.composite[k].mul_motion(&s);
            let ag = cd.Ag.col_as_slice_mut(col);
            ag[..3].copy_from_slice(f.linear.as_slice());
            ag[3..].copy_from_slice((f.angular - c.cross(&f.linear)).as_slice());
            if derivatives {
                let dh_o = s.cross_force(&cd.momentum[k]) - cd.composite[k].mul_motion(&s.cross(&v_parent));
                let dc = if cd.mass > 0.0 {
                    f.linear / cd.mass
                } else {
                    f.linear * 0.0
                };
                let dk = dh_o.angular - dc.cross(&h_o.linear) - c.cross(&dh_o.linear);
                let d = cd.dh_dq.col_as_slice_mut(col);
                d[..3].copy_from_slice(dh_o.linear.as_slice());
                d[3..].copy_from_slice(dk.as_slice());
            }
        }
    }
}
