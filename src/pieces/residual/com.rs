//! Centre-of-mass residuals.

use nalgebra::Vector3;

use super::{Collector, Dependence, Residual, ResidualData};

/// `r = c(q) − c_ref` (world), `Rq = Jcom` (Crocoddyl's `ResidualModelCoMPosition`).
#[derive(Clone, Debug)]
pub struct CoMPosition {
    cref: Vector3<f64>,
}

impl CoMPosition {
    /// Tracking of the centre of mass towards `cref`.
    pub fn new(cref: Vector3<f64>) -> Self {
        Self { cref }
    }
}

impl Residual for CoMPosition {
    fn nr(&self) -> usize {
        3
    }
    fn dependence(&self) -> Dependence {
        Dependence {
            q: true,
            v: false,
            u: false,
        }
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        d.r.copy_from_slice((c.data.com - self.cref).as_slice());
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        for k in 0..c.model.nv {
            for r in 0..3 {
                d.Rx[(r, k)] = c.data.Jcom[(r, k)];
            }
        }
    }
    fn name(&self) -> &str {
        "ResidualModelCoMPosition"
    }
}
