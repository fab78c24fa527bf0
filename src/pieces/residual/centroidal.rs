//! The centroidal momentum.

use nalgebra::{Vector3, Vector6};

use super::{Collector, Dependence, Residual, ResidualData};
use crate::spatial::{Force, Motion, OriginInertia};

/// `r = h_G(q, v) − h_ref` (nr = 6): the linear momentum and the angular
/// momentum about the centre of mass `c`, in world axes (Pinocchio's
/// `computeCentroidalMomentum`; Crocoddyl's `ResidualModelCentroidalMomentum`).
///
/// With `Y_i` the world (origin-form) inertia of body `i`, `V_i` its world
/// spatial velocity and `h_i = Y_i V_i`: `h_o = Σ_i h_i` (about the world
/// origin), `h_G = (h_lin, h_o,ang − c × h_lin)`.
///
/// Derivatives. A tangent step along dof `k` (world column `S_k`, `λ` the
/// parent body of its joint) moves every body `i` of the subtree of its joint
/// by `S_k`: `∂Y_i/∂q_k · m = S_k ×* (Y_i m) − Y_i (S_k × m)` and
/// `∂V_i/∂q_k = S_k × (V_i − V_λ)`, hence
///
/// - `∂h_o/∂q_k = Σ_{i ⪰ k} (S_k ×* h_i + Y_i (V_λ × S_k))`,
/// - `∂h_o/∂v_k = Σ_{i ⪰ k} Y_i S_k` (= `A_o`, the momentum matrix at the origin),
///
/// and with `∂c/∂q = J_com`, `∂c/∂v = 0`:
/// `∂h_G,ang/∂q = ∂h_o,ang/∂q − J_com × h_lin − c × ∂h_lin/∂q`,
/// `∂h_G,ang/∂v = ∂h_o,ang/∂v − c × ∂h_lin/∂v` (so `∂h_G/∂v = A_g`, the
/// centroidal momentum matrix).
#[derive(Clone, Debug)]
pub struct CentroidalMomentum {
    href: Vector6<f64>,
}

impl CentroidalMomentum {
    /// Tracking of the centroidal momentum towards `href` (linear, then angular).
    pub fn new(href: Vector6<f64>) -> Result<Self, String> {
        if !href.iter().all(|e| e.is_finite()) {
            return Err(format!("centroidal momentum: the reference {href:?} is not finite"));
        }
        Ok(Self { href })
    }

    /// The reference momentum.
    pub fn href(&self) -> &Vector6<f64> {
        &self.href
    }
}

/// The 3-vector in rows `row..row + 3` of column `col` of `m`.
#[inline]
fn col3(m: &crate::linalg::Mat<f64>, row: usize, col: usize) -> Vector3<f64> {
    Vector3::new(m[(row, col)], m[(row + 1, col)], m[(row + 2, col)])
}

impl Residual for CentroidalMomentum {
    fn nr(&self) -> usize {
        6
    }
    fn dependence(&self) -> Dependence {
        Dependence {
            q: true,
            v: true,
            u: false,
        }
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let (model, data) = (c.model, c.data);
        let mut h = Force::zero();
        for i in 1..model.njoints() {
            h += model.inertias[i].mul_motion(&data.v[i]).act(&data.oMi[i]);
        }
        let ang = h.angular - data.com.cross(&h.linear);
        for r in 0..3 {
            d.r[r] = h.linear[r] - self.href[r];
            d.r[3 + r] = ang[r] - self.href[3 + r];
        }
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let (model, data) = (c.model, c.data);
        let nv = model.nv;
        // d.J[:, k] = V_λ × S_k.
        for k in 1..model.njoints() {
            let j = &model.joints[k];
            let vl = c.world_velocity(j.parent);
            for col in j.idx_v..j.idx_v + j.nv() {
                let e = vl.cross(&Motion::from_slice(data.J.col_as_slice(col))).to_vector();
                d.J.col_as_slice_mut(col).copy_from_slice(e.as_slice());
            }
        }
        // ∂h_o/∂q, ∂h_o/∂v, accumulated body by body over the support.
        d.Rx.fill(0.0);
        let mut hlin = Vector3::zeros();
        for i in 1..model.njoints() {
            let y = OriginInertia::from_inertia(&model.inertias[i].act(&data.oMi[i]));
            let hi = y.mul_motion(&c.world_velocity(i));
            hlin += hi.linear;
            let mut k = i;
            while k != 0 {
                let j = &model.joints[k];
                for col in j.idx_v..j.idx_v + j.nv() {
                    let s = Motion::from_slice(data.J.col_as_slice(col));
                    let dq =
                        (s.cross_force(&hi) + y.mul_motion(&Motion::from_slice(d.J.col_as_slice(col)))).to_vector();
                    let dv = y.mul_motion(&s).to_vector();
                    for r in 0..6 {
                        d.Rx[(r, col)] += dq[r];
                        d.Rx[(r, nv + col)] += dv[r];
                    }
                }
                k = j.parent;
            }
        }
        // Shift the angular rows to the centre of mass.
        let com = data.com;
        for col in 0..2 * nv {
            let mut shift = com.cross(&col3(&d.Rx, 0, col));
            if col < nv {
                shift += col3(&data.Jcom, 0, col).cross(&hlin);
            }
            for r in 0..3 {
                d.Rx[(3 + r, col)] -= shift[r];
            }
        }
    }
    fn name(&self) -> &str {
        "ResidualModelCentroidalMomentum"
    }
}
