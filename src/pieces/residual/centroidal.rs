//! The centroidal momentum.

use nalgebra::Vector6;

use super::{Collector, Dependence, Residual, ResidualData};
use crate::multibody::centroidal::{momentum_about, momentum_jacobians};

/// `r = h_G(q, v) − h_ref` (nr = 6): the linear momentum and the angular
/// momentum about the centre of mass, in world axes (Pinocchio's
/// `computeCentroidalMomentum`; Crocoddyl's `ResidualModelCentroidalMomentum`).
/// `Rx = (∂h_G/∂q, A_g)` by [`crate::multibody::centroidal`] (its maths there).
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
        let h = momentum_about(c.model, c.data, &c.data.com);
        for r in 0..3 {
            d.r[r] = h.linear[r] - self.href[r];
            d.r[3 + r] = h.angular[r] - self.href[3 + r];
        }
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let nv = c.model.nv;
        let mass: f64 = c.model.inertias[1..].iter().map(|y| y.mass).sum();
        let (rq, rv) = d.Rx.as_mut().split_at_col_mut(nv);
        momentum_jacobians(c.model, c.data, &c.data.com, mass, Some(rq), rv, d.J.as_mut());
    }
    fn name(&self) -> &str {
        "ResidualModelCentroidalMomentum"
    }
}
