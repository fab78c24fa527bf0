//! Unconstrained forward dynamics as a differential action model
//! (Crocoddyl's `DifferentialActionModelFreeFwdDynamics`): `q̈ = ABA(q, v, τ(u))`
//! with its analytical derivatives, and a cost sum.
#![allow(non_snake_case)]

use std::sync::Arc;

use crate::action::{ControlLimits, DifferentialActionData, DifferentialActionModel};
use crate::multibody::algorithms::update_frame_placements;
use crate::multibody::derivatives::{aba_derivatives, DerivativeData};
use crate::multibody::{Data, Model};
use crate::pieces::actuation::Actuation;
use crate::pieces::constraint::{ConstraintLayout, ConstraintSet, ConstraintSetData};
use crate::pieces::cost::{CostSum, CostSumData};
use crate::pieces::residual::Collector;
use crate::state::{State, StateMultibody};

use super::contact_fwddyn::move_cost_derivatives;
use super::{
    check_constraints, effort_control_limits, running_cost_diff, terminal_cost, terminal_cost_diff, ConstraintOut,
    MultibodyModelError,
};

/// Free forward dynamics with a cost sum.
#[derive(Debug)]
pub struct FreeFwdDynamics {
    state: Arc<StateMultibody>,
    actuation: Actuation,
    costs: CostSum,
    constraints: ConstraintSet,
    limits: ControlLimits,
}

/// Per-knot workspace of [`FreeFwdDynamics`].
pub struct FreeFwdDynamicsWorkspace {
    /// The multibody evaluation.
    pub data: Data,
    /// The ABA derivatives.
    pub derivatives: DerivativeData,
    /// The cost terms.
    pub costs: CostSumData,
    /// The constraint blocks.
    pub constraints: ConstraintSetData,
    tau: Vec<f64>,
}

impl FreeFwdDynamics {
    /// The model; `costs` must be sized for this state and actuation.
    pub fn new(state: Arc<StateMultibody>, actuation: Actuation, costs: CostSum) -> Result<Self, MultibodyModelError> {
        if actuation.nv() != state.model().nv || costs.nu() != actuation.nu() {
            return Err(MultibodyModelError::Dimension(format!(
                "the actuation has nv = {}, nu = {}; the model nv = {}, the costs nu = {}",
                actuation.nv(),
                actuation.nu(),
                state.model().nv,
                costs.nu()
            )));
        }
        let limits = effort_control_limits(state.model(), actuation.nu())?;
        let constraints = ConstraintSet::new(state.model().nv, actuation.nu());
        Ok(Self {
            state,
            actuation,
            costs,
            constraints,
            limits,
        })
    }

    /// The same model with the control bounds `lb ≤ u ≤ ub` instead of the URDF effort limits.
    pub fn with_control_limits(mut self, lb: Vec<f64>, ub: Vec<f64>) -> Result<Self, MultibodyModelError> {
        self.limits = ControlLimits::new(self.actuation.nu(), lb, ub)?;
        Ok(self)
    }

    /// The control bounds: by default `∓` the URDF effort limits of the
    /// actuated dofs (Crocoddyl's `DifferentialActionModelFreeFwdDynamics`).
    pub fn limits(&self) -> &ControlLimits {
        &self.limits
    }

    /// The same model with hard constraints (enforced by [`crate::solver::Sqp`]
    /// only), sized for this state and actuation; none may read contact forces.
    pub fn with_constraints(mut self, constraints: ConstraintSet) -> Result<Self, MultibodyModelError> {
        check_constraints(&constraints, self.actuation.nu(), Err("the dynamics are free"))?;
        self.constraints = constraints;
        Ok(self)
    }

    /// The hard constraints.
    pub fn constraint_set(&self) -> &ConstraintSet {
        &self.constraints
    }

    fn model(&self) -> &Model {
        self.state.model()
    }
}

impl DifferentialActionModel for FreeFwdDynamics {
    type Workspace = FreeFwdDynamicsWorkspace;

    fn state(&self) -> &dyn State {
        self.state.as_ref()
    }
    fn nu(&self) -> usize {
        self.actuation.nu()
    }
    fn name(&self) -> &str {
        "free forward dynamics"
    }
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        Some(self.limits.as_slices())
    }
    fn constraints(&self) -> Option<&ConstraintLayout> {
        (!self.constraints.is_empty()).then(|| self.constraints.layout())
    }

    fn create_workspace(&self) -> Self::Workspace {
        let model = self.model();
        FreeFwdDynamicsWorkspace {
            data: Data::new(model),
            derivatives: DerivativeData::new(model),
            costs: self.costs.create_data(),
            constraints: self.constraints.create_data(),
            tau: vec![0.0; model.nv],
        }
    }

    fn calc(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        let model = self.model();
        let (q, v) = x.split_at(model.nq);
        self.actuation.calc(&mut w.tau, u);
        let a = crate::multibody::algorithms::aba(model, &mut w.data, q, v, &w.tau);
        d.xout.copy_from_slice(a);
        update_frame_placements(model, &mut w.data);
        w.data.com = crate::multibody::algorithms::mass_and_com_placed(model, &w.data).1;
        let c = Collector {
            model,
            data: &w.data,
            x,
            u,
            contacts: None,
            impulse: None,
            terminal: false,
        };
        if let Some(cons) = ConstraintOut::of(&self.constraints, &mut w.constraints, d) {
            cons.calc(&c);
        }
        d.cost = self.costs.calc(&mut w.costs, &c);
    }

    fn calc_diff(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        let model = self.model();
        let (nq, nv, nu) = (model.nq, model.nv, self.actuation.nu());
        let (q, v) = x.split_at(nq);
        if aba_derivatives(model, &mut w.data, &mut w.derivatives, q, v, &w.tau).is_err() {
            d.Fx.fill(f64::NAN);
            return;
        }
        let o = nv - nu;
        let dd = &w.derivatives;
        for r in 0..nv {
            for k in 0..nv {
                d.Fx[(r, k)] = dd.ddq_dq[(r, k)];
                d.Fx[(r, nv + k)] = dd.ddq_dv[(r, k)];
            }
            for k in 0..nu {
                d.Fu[(r, k)] = dd.ddq_dtau[(r, o + k)];
            }
        }
        running_cost_diff(
            model,
            &mut w.data,
            &self.costs,
            &mut w.costs,
            x,
            u,
            None,
            false,
            ConstraintOut::of(&self.constraints, &mut w.constraints, d),
        );
        move_cost_derivatives(d, &mut w.costs);
    }

    fn calc_terminal(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64]) {
        d.cost = terminal_cost(
            self.model(),
            &mut w.data,
            &self.costs,
            &mut w.costs,
            x,
            ConstraintOut::of(&self.constraints, &mut w.constraints, d),
        );
    }

    fn calc_diff_terminal(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64]) {
        terminal_cost_diff(
            self.model(),
            &mut w.data,
            &self.costs,
            &mut w.costs,
            x,
            ConstraintOut::of(&self.constraints, &mut w.constraints, d),
        );
        move_cost_derivatives(d, &mut w.costs);
    }
}
