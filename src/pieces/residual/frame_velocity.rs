//! The spatial velocity of a frame relative to a reference.

use super::{Collector, Dependence, Residual, ResidualData};
use crate::multibody::jacobians::{frame_velocity, ReferenceFrame};
use crate::multibody::Model;
use crate::spatial::Motion;

/// `r = v_f(q, v) − v_ref` (nr = 6, linear then angular), the spatial
/// velocity of frame `f` in `Local`, `World` or `LocalWorldAligned`
/// (Crocoddyl's `ResidualModelFrameVelocity`).
///
/// With `S_k` the world column of dof `k` (`data.J`), `V_i` the world
/// velocity of the frame's body, `V_λ` that of the parent body of the joint
/// of `k`, `X_f = oMf` and `ω_k` the angular part of `S_k` (only the dofs
/// supporting the frame have non-zero columns):
///
/// - `World`: `V_i`; `∂/∂q_k = S_k × (V_i − V_λ)`, `∂/∂v_k = S_k`;
/// - `Local`: `X_f⁻¹ V_i`; `∂/∂q_k = X_f⁻¹(V_λ × S_k)`, `∂/∂v_k = X_f⁻¹ S_k`
///   (the LOCAL frame Jacobian);
/// - `LocalWorldAligned`: `v = R_f v_local` (both parts);
///   `∂/∂q_k = R_f ∂v_local/∂q_k + ω_k × v` (part by part, from
///   `∂R_f/∂q_k = [ω_k]× R_f`), `∂/∂v_k = R_f X_f⁻¹ S_k`.
#[derive(Clone, Debug)]
pub struct FrameVelocity {
    frame: usize,
    vref: Motion<f64>,
    rf: ReferenceFrame,
}

impl FrameVelocity {
    /// Tracking of the velocity of frame `frame` of `model`, expressed in
    /// `rf`, towards `vref` (in the same frame).
    pub fn new(model: &Model, frame: usize, vref: Motion<f64>, rf: ReferenceFrame) -> Result<Self, String> {
        if frame >= model.frames.len() {
            return Err(format!(
                "frame velocity: frame {frame} is not in the model ({} frames)",
                model.frames.len()
            ));
        }
        if !vref.to_vector().iter().all(|e| e.is_finite()) {
            return Err(format!("frame velocity: the reference {vref:?} is not finite"));
        }
        Ok(Self { frame, vref, rf })
    }

    /// The frame.
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The reference frame of the velocity.
    pub fn reference_frame(&self) -> ReferenceFrame {
        self.rf
    }
}

impl Residual for FrameVelocity {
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
        let r = (frame_velocity(c.model, c.data, self.frame, self.rf) - self.vref).to_vector();
        d.r.copy_from_slice(r.as_slice());
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let (model, data) = (c.model, c.data);
        let nv = model.nv;
        let body = model.frames[self.frame].parent_joint;
        let omf = data.oMf[self.frame];
        let vi = c.world_velocity(body);
        // R_f X_f⁻¹ m = (m_lin + m_ang × p_f, m_ang) for a world motion m.
        let at_frame = |m: Motion<f64>| Motion::new(m.linear + m.angular.cross(&omf.translation), m.angular);
        // The LOCAL_WORLD_ALIGNED velocity itself (for the rotation of its axes).
        let lwa = at_frame(vi);
        d.Rx.fill(0.0);
        let mut k = body;
        while k != 0 {
            let j = &model.joints[k];
            let vl = c.world_velocity(j.parent);
            for col in j.idx_v..j.idx_v + j.nv() {
                let s = Motion::from_slice(data.J.col_as_slice(col));
                let (dq, dv) = match self.rf {
                    ReferenceFrame::World => (s.cross(&(vi - vl)), s),
                    ReferenceFrame::Local => (vl.cross(&s).act_inv(&omf), s.act_inv(&omf)),
                    ReferenceFrame::LocalWorldAligned => {
                        let w = s.angular;
                        let dq = at_frame(vl.cross(&s));
                        (
                            Motion::new(dq.linear + w.cross(&lwa.linear), dq.angular + w.cross(&lwa.angular)),
                            at_frame(s),
                        )
                    }
                };
                let (dq, dv) = (dq.to_vector(), dv.to_vector());
                for r in 0..6 {
                    d.Rx[(r, col)] = dq[r];
                    d.Rx[(r, nv + col)] = dv[r];
                }
            }
            k = j.parent;
        }
    }
    fn name(&self) -> &str {
        "ResidualModelFrameVelocity"
    }
}
