//! The jump of the centre-of-mass velocity at an impulse.

use super::{Collector, Dependence, Residual, ResidualData};
use crate::multibody::jacobians::com_velocity_derivatives;

/// `r = J_com(q) (v⁺ − v)` (nr = 3, world axes): the jump of the
/// centre-of-mass velocity across the impulse of an impulse knot, `v⁺` the
/// post-impact velocity of [`super::ImpulseView`] (Crocoddyl's
/// `ResidualModelImpulseCoM`).
///
/// With `δv = v⁺ − v` and `∂(J_com δv)/∂q` at `δv` held fixed (see
/// [`com_velocity_derivatives`]):
/// `Rx = [∂(J_com δv)/∂q + J_com ∂v⁺/∂q, J_com (∂v⁺/∂v − I)]`.
///
/// On a knot without impulse (running, terminal) the residual is zero, with
/// zero Jacobians.
#[derive(Clone, Debug, Default)]
pub struct ImpulseCoM;

impl ImpulseCoM {
    /// The residual.
    pub fn new() -> Self {
        Self
    }
}

impl Residual for ImpulseCoM {
    fn nr(&self) -> usize {
        3
    }
    fn dependence(&self) -> Dependence {
        Dependence {
            q: true,
            v: true,
            u: false,
        }
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        d.r.fill(0.0);
        let Some(imp) = c.impulse else {
            return;
        };
        let nq = c.model.nq;
        for k in 0..c.model.nv {
            let dv = imp.vnext[k] - c.x[nq + k];
            for r in 0..3 {
                d.r[r] += c.data.Jcom[(r, k)] * dv;
            }
        }
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        let Some(imp) = c.impulse else {
            d.Rx.fill(0.0);
            return;
        };
        let (model, data) = (c.model, c.data);
        let (nq, nv) = (model.nq, model.nv);
        for k in 0..nv {
            d.w[k] = imp.vnext[k] - c.x[nq + k];
        }
        com_velocity_derivatives(model, data, &d.w, d.Rx.as_mut().subcols_mut(0, nv));
        let jcom = &data.Jcom;
        for col in 0..nv {
            for r in 0..3 {
                let (mut sq, mut sv) = (0.0, -jcom[(r, col)]);
                for k in 0..nv {
                    sq += jcom[(r, k)] * imp.dvnext_dq[(k, col)];
                    sv += jcom[(r, k)] * imp.dvnext_dv[(k, col)];
                }
                d.Rx[(r, col)] += sq;
                d.Rx[(r, nv + col)] = sv;
            }
        }
    }
    fn name(&self) -> &str {
        "ResidualModelImpulseCoM"
    }
}
