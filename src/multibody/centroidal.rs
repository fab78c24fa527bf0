//! Centroidal momentum: the momentum of the whole robot about its centre of
//! mass, `h_g = (l, k_g) = A_g(q) v` (world axes, linear part first), the
//! centroidal momentum matrix `A_g` (Pinocchio's `ccrba`), and the
//! momentum's configuration derivative `∂h_g/∂q` (Pinocchio's `dh_dq` of
//! `computeCentroidalDynamicsDerivatives`). The centroidal-momentum cost
//! residual and the planner's kinematic stage both use these functions.
//!
//! With `Y_i` the world (origin-form) inertia of body `i`, `V_i` its world
//! spatial velocity, `h_i = Y_i V_i`, and `S_k` the world motion subspace of
//! dof `k` (the columns of the world joint Jacobian): `h_o = Σ_i h_i` (about
//! the world origin) and `h_g = (h_lin, h_o,ang − c × h_lin)`.
//!
//! Derivatives. A tangent step along dof `k` (`λ` the parent body of its
//! joint) moves every body `i` of the subtree of its joint by `S_k`:
//! `∂Y_i/∂q_k · m = S_k ×* (Y_i m) − Y_i (S_k × m)` and
//! `∂V_i/∂q_k = S_k × (V_i − V_λ)`, hence
//!
//! - `∂h_o/∂q_k = Σ_{i ⪰ k} (S_k ×* h_i + Y_i (V_λ × S_k))`,
//! - `∂h_o/∂v_k = Σ_{i ⪰ k} Y_i S_k` (`A_o`, the momentum matrix at the origin),
//!
//! and with `∂c/∂q = J_com = (A_o)_lin / m`, `∂c/∂v = 0`:
//! `∂h_g,ang/∂q = ∂h_o,ang/∂q − J_com × h_lin − c × ∂h_lin/∂q`,
//! `∂h_g,ang/∂v = ∂h_o,ang/∂v − c × ∂h_lin/∂v` (so `∂h_g/∂v = A_g`).

use nalgebra::Vector3;

use crate::linalg::{Mat, MatMut};
use crate::spatial::{Force, Motion, OriginInertia};

use super::algorithms::{forward_kinematics_v, mass_and_com_placed};
use super::jacobians::joint_jacobians_placed;
use super::{Data, Model};

/// Results of the centroidal algorithms, and their scratch (sized for one model).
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
    pub com: Vector3<f64>,
    /// The total mass.
    pub mass: f64,
    scratch: Mat<f64>,
}

impl CentroidalData {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Self {
        Self {
            Ag: Mat::zeros(6, model.nv),
            hg: Force::zero(),
            dh_dq: Mat::zeros(6, model.nv),
            com: Vector3::zeros(),
            mass: 0.0,
            scratch: Mat::zeros(6, model.nv),
        }
    }
}

/// `A_g(q)` and `h_g = A_g v` into `cd` (Pinocchio's `ccrba`); also runs the
/// forward kinematics with velocities and the joint Jacobians into `data`.
pub fn centroidal_momentum_matrix(model: &Model, data: &mut Data, cd: &mut CentroidalData, q: &[f64], v: &[f64]) {
    prepare(model, data, cd, q, v);
    momentum_jacobians(model, data, &cd.com, cd.mass, None, cd.Ag.as_mut(), cd.scratch.as_mut());
}

/// [`centroidal_momentum_matrix`] and `∂h_g/∂q` into `cd.dh_dq`.
pub fn centroidal_momentum_derivatives(model: &Model, data: &mut Data, cd: &mut CentroidalData, q: &[f64], v: &[f64]) {
    prepare(model, data, cd, q, v);
    momentum_jacobians(
        model,
        data,
        &cd.com,
        cd.mass,
        Some(cd.dh_dq.as_mut()),
        cd.Ag.as_mut(),
        cd.scratch.as_mut(),
    );
}

/// Kinematics, Jacobians, CoM and momentum at `(q, v)`.
fn prepare(model: &Model, data: &mut Data, cd: &mut CentroidalData, q: &[f64], v: &[f64]) {
    forward_kinematics_v(model, data, q, v);
    joint_jacobians_placed(model, data);
    let (mass, com) = mass_and_com_placed(model, data);
    cd.mass = mass;
    cd.com = com;
    cd.hg = momentum_about(model, data, &com);
}

/// `h_g` about the point `com` (world axes), from the placements and local
/// velocities in `data`.
pub(crate) fn momentum_about(model: &Model, data: &Data, com: &Vector3<f64>) -> Force<f64> {
    let mut h = Force::zero();
    for i in 1..model.njoints() {
        h += model.inertias[i].mul_motion(&data.v[i]).act(&data.oMi[i]);
    }
    Force::new(h.linear, h.angular - com.cross(&h.linear))
}

/// The world spatial velocity of joint `i` (zero for the universe).
#[inline]
fn world_velocity(data: &Data, i: usize) -> Motion<f64> {
    if i == 0 {
        Motion::zero()
    } else {
        data.v[i].act(&data.oMi[i])
    }
}

/// `∂h_g/∂q` into `dq` (if given) and `A_g = ∂h_g/∂v` into `dv` (both
/// 6 × nv), from the placements, local velocities and world joint Jacobians
/// in `data`, the CoM `com` and the total `mass`; `tmp` (6 × nv) is scratch.
pub(crate) fn momentum_jacobians(
    model: &Model,
    data: &Data,
    com: &Vector3<f64>,
    mass: f64,
    mut dq: Option<MatMut<'_, f64>>,
    mut dv: MatMut<'_, f64>,
    mut tmp: MatMut<'_, f64>,
) {
    let nv = model.nv;
    // tmp[:, k] = V_λ × S_k.
    if dq.is_some() {
        for k in 1..model.njoints() {
            let j = &model.joints[k];
            let vl = world_velocity(data, j.parent);
            for col in j.idx_v..j.idx_v + j.nv() {
                let e = vl.cross(&Motion::from_slice(data.J.col_as_slice(col))).to_vector();
                tmp.rb_mut().col_as_slice_mut(col).copy_from_slice(e.as_slice());
            }
        }
    }
    // ∂h_o/∂q, ∂h_o/∂v, accumulated body by body over the support.
    if let Some(dq) = dq.as_mut() {
        dq.fill(0.0);
    }
    dv.fill(0.0);
    let mut hlin = Vector3::zeros();
    for i in 1..model.njoints() {
        let y = OriginInertia::from_inertia(&model.inertias[i].act(&data.oMi[i]));
        let hi = y.mul_motion(&world_velocity(data, i));
        hlin += hi.linear;
        let mut k = i;
        while k != 0 {
            let j = &model.joints[k];
            for col in j.idx_v..j.idx_v + j.nv() {
                let s = Motion::from_slice(data.J.col_as_slice(col));
                let a = y.mul_motion(&s).to_vector();
                for r in 0..6 {
                    dv[(r, col)] += a[r];
                }
                if let Some(dq) = dq.as_mut() {
                    let t = Motion::from_slice(tmp.rb().col_as_slice(col));
                    let e = (s.cross_force(&hi) + y.mul_motion(&t)).to_vector();
                    for r in 0..6 {
                        dq[(r, col)] += e[r];
                    }
                }
            }
            k = j.parent;
        }
    }
    // Shift the angular rows to the centre of mass.
    let col3 = |m: &MatMut<'_, f64>, c: usize| Vector3::new(m[(0, c)], m[(1, c)], m[(2, c)]);
    for col in 0..nv {
        let lin_v = col3(&dv, col);
        if let Some(dq) = dq.as_mut() {
            let jcom = if mass > 0.0 { lin_v / mass } else { Vector3::zeros() };
            let shift = com.cross(&col3(dq, col)) + jcom.cross(&hlin);
            for r in 0..3 {
                dq[(3 + r, col)] -= shift[r];
            }
        }
        let shift = com.cross(&lin_v);
        for r in 0..3 {
            dv[(3 + r, col)] -= shift[r];
        }
    }
}
