//! The kinematic action model: the configuration is the state, the joint
//! velocity the control, `q⁺ = q ⊕ v·dt`, and the cost any [`CostSum`] of
//! residuals on `(q, v)` (CoM, frames, centroidal momentum, posture, …),
//! evaluated as at a multibody knot with that velocity. The planner's
//! whole-body stage solves it with FDDP.
//!
//! With `x = q`, `u = v` and the cost sum's derivatives on `(q, v)`
//! (`ℓ_q, ℓ_v, ℓ_qq, ℓ_qv, ℓ_vv`): `Lx = ℓ_q`, `Lu = ℓ_v`, `Lxx = ℓ_qq`,
//! `Lxu = ℓ_qv`, `Luu = ℓ_vv`; `Fx = ∂(q ⊕ dt v)/∂q`, `Fu = dt·∂(q ⊕ dt v)/∂(dt v)`.

use std::sync::Arc;

use super::{terminal_cost, terminal_cost_diff, MultibodyModelError};
use crate::action::{ActionData, ActionModel};
use crate::linalg::copy;
use crate::multibody::configuration::{d_integrate, integrate, Argument};
use crate::multibody::{Data, Model};
use crate::pieces::cost::{CostSum, CostSumData};
use crate::state::{State, StateMultibody};

/// See the module documentation.
#[derive(Debug)]
pub struct KinematicModel {
    state: Arc<StateMultibody>,
    costs: CostSum,
    dt: f64,
}

/// The workspace of one kinematic knot.
pub struct KinematicWorkspace {
    data: Data,
    costs: CostSumData,
    /// `(q, v)`.
    x: Vec<f64>,
    /// `dt·v`.
    step: Vec<f64>,
}

impl KinematicModel {
    /// The model of `robot` with the cost sum `costs` (built with
    /// `CostSum::new(nv, 0)`: its residuals see `(q, v)` and no control) and
    /// the knot duration `dt`.
    ///
    /// # Errors
    /// [`MultibodyModelError::Dimension`] when the cost sum is not on `nv`
    /// velocities and no control, or `dt` is not positive.
    pub fn new(robot: Arc<Model>, costs: CostSum, dt: f64) -> Result<Self, MultibodyModelError> {
        if costs.nu() != 0 {
            return Err(MultibodyModelError::Dimension(format!(
                "a kinematic model's cost sum has no control (its velocity is the state's), not {}",
                costs.nu()
            )));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MultibodyModelError::Dimension(format!(
                "the knot duration dt = {dt} must be positive"
            )));
        }
        Ok(Self {
            state: Arc::new(StateMultibody::configuration(robot)),
            costs,
            dt,
        })
    }

    /// The rigid-body model.
    pub fn model(&self) -> &Model {
        self.state.model()
    }

    /// The knot duration.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The cost sum.
    pub fn costs(&self) -> &CostSum {
        &self.costs
    }

    fn load(&self, w: &mut KinematicWorkspace, q: &[f64], v: &[f64]) {
        let nq = self.model().nq;
        w.x[..nq].copy_from_slice(q);
        w.x[nq..].copy_from_slice(v);
        for (s, vi) in w.step.iter_mut().zip(v) {
            *s = self.dt * vi;
        }
    }
}

impl ActionModel for KinematicModel {
    type Workspace = KinematicWorkspace;

    fn state(&self) -> &dyn State {
        self.state.as_ref()
    }

    fn nu(&self) -> usize {
        self.model().nv
    }

    fn create_workspace(&self) -> KinematicWorkspace {
        let m = self.model();
        KinematicWorkspace {
            data: Data::new(m),
            costs: self.costs.create_data(),
            x: vec![0.0; m.nq + m.nv],
            step: vec![0.0; m.nv],
        }
    }

    fn calc(&self, d: &mut ActionData, w: &mut KinematicWorkspace, x: &[f64], u: &[f64]) {
        self.load(w, x, u);
        integrate(self.model(), x, &w.step, &mut d.xnext);
        d.cost = terminal_cost(self.model(), &mut w.data, &self.costs, &mut w.costs, &w.x, None);
    }

    fn calc_diff(&self, d: &mut ActionData, w: &mut KinematicWorkspace, x: &[f64], u: &[f64]) {
        let m = self.model();
        let nv = m.nv;
        self.load(w, x, u);
        terminal_cost_diff(m, &mut w.data, &self.costs, &mut w.costs, &w.x, None);
        d_integrate(m, &w.step, Argument::First, d.Fx.as_mut());
        d_integrate(m, &w.step, Argument::Second, d.Fu.as_mut());
        for v in d.Fu.as_mut_slice() {
            *v *= self.dt;
        }
        let c = &w.costs;
        d.Lx.copy_from_slice(&c.Lx[..nv]);
        d.Lu.copy_from_slice(&c.Lx[nv..]);
        let lxx = c.Lxx.as_ref();
        copy(d.Lxx.as_mut(), lxx.submatrix(0, 0, nv, nv));
        copy(d.Lxu.as_mut(), lxx.submatrix(0, nv, nv, nv));
        copy(d.Luu.as_mut(), lxx.submatrix(nv, nv, nv, nv));
    }
}
