//! Frame residuals: translation, placement and rotation of a frame relative
//! to a reference, in the world.

use nalgebra::{Matrix3, Vector3};

use super::{Collector, Dependence, Residual, ResidualData};
use crate::multibody::jacobians::{get_frame_jacobian, ReferenceFrame};
use crate::spatial::{explog, Se3};

const Q_ONLY: Dependence = Dependence {
    q: true,
    v: false,
    u: false,
};

/// `r = p_f(q) − p_ref` (world), `Rq` = the linear rows of the frame's
/// LOCAL_WORLD_ALIGNED Jacobian (Crocoddyl's `ResidualModelFrameTranslation`).
#[derive(Clone, Debug)]
pub struct FrameTranslation {
    frame: usize,
    pref: Vector3<f64>,
}

impl FrameTranslation {
    /// Tracking of frame `frame`'s origin towards `pref`.
    pub fn new(frame: usize, pref: Vector3<f64>) -> Self {
        Self { frame, pref }
    }
    /// The frame.
    pub fn frame(&self) -> usize {
        self.frame
    }
}

impl Residual for FrameTranslation {
    fn nr(&self) -> usize {
        3
    }
    fn dependence(&self) -> Dependence {
        Q_ONLY
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let p = c.data.oMf[self.frame].translation - self.pref;
        d.r.copy_from_slice(p.as_slice());
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let nv = c.model.nv;
        get_frame_jacobian(
            c.model,
            c.data,
            self.frame,
            ReferenceFrame::LocalWorldAligned,
            d.J.as_mut(),
        );
        for k in 0..nv {
            for r in 0..3 {
                d.Rx[(r, k)] = d.J[(r, k)];
            }
        }
    }
    fn name(&self) -> &str {
        "ResidualModelFrameTranslation"
    }
}

/// `r = log6(M_ref⁻¹ oMf)`, `Rq = Jlog6 · J_local` (Crocoddyl's `ResidualModelFramePlacement`).
#[derive(Clone, Debug)]
pub struct FramePlacement {
    frame: usize,
    mref: Se3<f64>,
}

impl FramePlacement {
    /// Tracking of frame `frame`'s placement towards `mref`.
    pub fn new(frame: usize, mref: Se3<f64>) -> Self {
        Self { frame, mref }
    }
}

impl Residual for FramePlacement {
    fn nr(&self) -> usize {
        6
    }
    fn dependence(&self) -> Dependence {
        Q_ONLY
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let m = self.mref.inverse_compose(&c.data.oMf[self.frame]);
        let e = explog::log6(&m).to_vector();
        d.r.copy_from_slice(e.as_slice());
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let nv = c.model.nv;
        let m = self.mref.inverse_compose(&c.data.oMf[self.frame]);
        let jl = explog::jlog6(&m);
        get_frame_jacobian(c.model, c.data, self.frame, ReferenceFrame::Local, d.J.as_mut());
        for k in 0..nv {
            for r in 0..6 {
                let mut s = 0.0;
                for i in 0..6 {
                    s += jl[(r, i)] * d.J[(i, k)];
                }
                d.Rx[(r, k)] = s;
            }
        }
    }
    fn name(&self) -> &str {
        "ResidualModelFramePlacement"
    }
}

/// `r = log3(R_refᵀ oRf)`, `Rq = Jlog3 · J_local[3..6]` (Crocoddyl's `ResidualModelFrameRotation`).
#[derive(Clone, Debug)]
pub struct FrameRotation {
    frame: usize,
    rref: Matrix3<f64>,
}

impl FrameRotation {
    /// Tracking of frame `frame`'s orientation towards `rref`.
    pub fn new(frame: usize, rref: Matrix3<f64>) -> Self {
        Self { frame, rref }
    }
}

impl Residual for FrameRotation {
    fn nr(&self) -> usize {
        3
    }
    fn dependence(&self) -> Dependence {
        Q_ONLY
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let r = self.rref.transpose() * c.data.oMf[self.frame].rotation;
        d.r.copy_from_slice(explog::log3(&r).as_slice());
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let nv = c.model.nv;
        let r = self.rref.transpose() * c.data.oMf[self.frame].rotation;
        let jl = explog::jlog3(&r);
        get_frame_jacobian(c.model, c.data, self.frame, ReferenceFrame::Local, d.J.as_mut());
        for k in 0..nv {
            for row in 0..3 {
                let mut s = 0.0;
                for i in 0..3 {
                    s += jl[(row, i)] * d.J[(3 + i, k)];
                }
                d.Rx[(row, k)] = s;
            }
        }
    }
    fn name(&self) -> &str {
        "ResidualModelFrameRotation"
    }
}
