//! Contact-constrained forward dynamics as a differential action model
//! (Crocoddyl's `DifferentialActionModelContactFwdDynamics`).
//!
//! `τ = actuation(u)`; `M q̈ + b = τ + J_cᵀ λ`, `J_c q̈ + γ = 0` (KKT, with
//! optional damping `μ` on `J_c M⁻¹ J_cᵀ`); the cost sum is evaluated at
//! `(x, u)` with the contact forces `λ`. Each contact's force is reported in
//! its reference frame: `Local` (the contact frame) or `LocalWorldAligned`
//! (= `World` for forces at a point, as Crocoddyl treats them alike:
//! `λ_w = R_f λ_local`, the same physical solution). Its derivatives follow
//! from the local ones: `∂λ_w/∂q_k = R_f (∂λ_local/∂q_k + ω_k × λ_local)` with
//! `ω_k` the local angular Jacobian column of the contact frame.
#![allow(non_snake_case)]

use std::sync::Arc;

use nalgebra::Vector3;

use crate::action::{ControlLimits, DifferentialActionData, DifferentialActionModel};
use crate::linalg::{copy, zeros, Mat};
use crate::multibody::algorithms::update_frame_placements;
use crate::multibody::contact::{contact_dynamics, contact_dynamics_derivatives, Contact, ContactDynamicsData};
use crate::multibody::jacobians::{get_frame_jacobian, ReferenceFrame};
use crate::multibody::{Data, Model};
use crate::pieces::actuation::Actuation;
use crate::pieces::constraint::{ConstraintLayout, ConstraintSet, ConstraintSetData};
use crate::pieces::cost::{CostSum, CostSumData};
use crate::pieces::residual::Collector;
use crate::state::{State, StateMultibody};

use super::{
    check_constraints, check_contact_kinds, effort_control_limits, running_cost_diff, terminal_cost,
    terminal_cost_diff, ConstraintOut, ForceBuffers, MultibodyModelError,
};

/// A named contact with the frame its force is expressed in.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactItem {
    /// Its name (unique in the model).
    pub name: String,
    /// The constraint.
    pub contact: Contact,
    /// `Local` or `LocalWorldAligned` (`World` is treated as `LocalWorldAligned`).
    pub frame: ReferenceFrame,
}

/// Contact forward dynamics with a cost sum.
#[derive(Debug)]
pub struct ContactFwdDynamics {
    state: Arc<StateMultibody>,
    actuation: Actuation,
    contacts: Vec<ContactItem>,
    costs: CostSum,
    constraints: ConstraintSet,
    damping: f64,
    force_derivatives: bool,
    limits: ControlLimits,
    name: String,
}

/// Per-knot workspace of [`ContactFwdDynamics`].
pub struct ContactFwdDynamicsWorkspace {
    /// The multibody evaluation.
    pub data: Data,
    /// The KKT solution and its derivatives.
    pub contact: ContactDynamicsData,
    /// The cost terms.
    pub costs: CostSumData,
    /// The constraint blocks.
    pub constraints: ConstraintSetData,
    /// The forces in the contacts' reference frames and their derivatives.
    pub forces: ForceBuffers,
    tau: Vec<f64>,
    jf: Mat<f64>,
}

impl ContactFwdDynamics {
    /// The model; contact names must be unique and `costs` sized for this state and actuation.
    pub fn new(
        state: Arc<StateMultibody>,
        actuation: Actuation,
        contacts: Vec<ContactItem>,
        costs: CostSum,
        damping: f64,
    ) -> Result<Self, MultibodyModelError> {
        let model = state.model();
        if actuation.nv() != model.nv {
            return Err(MultibodyModelError::Dimension(format!(
                "the actuation has nv = {}, the model {}",
                actuation.nv(),
                model.nv
            )));
        }
        if costs.nu() != actuation.nu() {
            return Err(MultibodyModelError::Dimension(format!(
                "the costs are sized for nu = {}, the actuation has nu = {}",
                costs.nu(),
                actuation.nu()
            )));
        }
        for (i, c) in contacts.iter().enumerate() {
            if c.contact.frame >= model.frames.len() {
                return Err(MultibodyModelError::UnknownFrame(c.contact.frame));
            }
            if contacts[..i].iter().any(|o| o.name == c.name) {
                return Err(MultibodyModelError::Duplicate(c.name.clone()));
            }
        }
        if !(damping.is_finite() && damping >= 0.0) {
            return Err(MultibodyModelError::Dimension(format!(
                "the KKT damping {damping} must be finite and non-negative"
            )));
        }
        check_contact_kinds(model, &contacts, &costs, None)?;
        let limits = effort_control_limits(model, actuation.nu())?;
        let constraints = ConstraintSet::new(model.nv, actuation.nu());
        Ok(Self {
            state,
            actuation,
            contacts,
            costs,
            constraints,
            damping,
            force_derivatives: true,
            limits,
            name: "contact forward dynamics".into(),
        })
    }

    /// The same model with the control bounds `lb ≤ u ≤ ub` instead of the
    /// URDF effort limits (Crocoddyl's `u_lb`/`u_ub` setters).
    pub fn with_control_limits(mut self, lb: Vec<f64>, ub: Vec<f64>) -> Result<Self, MultibodyModelError> {
        self.limits = ControlLimits::new(self.actuation.nu(), lb, ub)?;
        Ok(self)
    }

    /// The control bounds: by default `∓` the URDF effort limits of the
    /// actuated dofs (Crocoddyl's `DifferentialActionModelContactFwdDynamics`).
    pub fn limits(&self) -> &ControlLimits {
        &self.limits
    }

    /// The same model without contact-force derivatives (Crocoddyl's
    /// `enable_force = false`): `calc_diff` skips `∂λ/∂(x, u)`. The forces
    /// themselves are still computed; a cost term that reads them
    /// ([`crate::pieces::residual::Residual::reads_contact_forces`]) is an error.
    pub fn without_force_derivatives(mut self) -> Result<Self, MultibodyModelError> {
        if let Some(t) = self.costs.terms().iter().find(|t| t.residual.reads_contact_forces()) {
            return Err(MultibodyModelError::Dimension(format!(
                "cost '{}' reads the contact forces: the model needs its force derivatives",
                t.name
            )));
        }
        if let Some(name) = self.constraints.reads_contact_forces() {
            return Err(MultibodyModelError::Dimension(format!(
                "constraint '{name}' reads the contact forces: the model needs its force derivatives"
            )));
        }
        self.force_derivatives = false;
        Ok(self)
    }

    /// Whether `calc_diff` computes the contact-force derivatives.
    pub fn force_derivatives(&self) -> bool {
        self.force_derivatives
    }

    /// The contacts.
    pub fn contacts(&self) -> &[ContactItem] {
        &self.contacts
    }

    /// The cost sum.
    pub fn costs(&self) -> &CostSum {
        &self.costs
    }

    /// The same model with hard constraints (enforced by [`crate::solver::Sqp`]
    /// only), sized for this state and actuation.
    pub fn with_constraints(mut self, constraints: ConstraintSet) -> Result<Self, MultibodyModelError> {
        check_constraints(
            &constraints,
            self.actuation.nu(),
            self.force_derivatives
                .then_some(())
                .ok_or("the model needs its force derivatives"),
        )?;
        check_contact_kinds(self.model(), &self.contacts, &self.costs, Some(&constraints))?;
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

    /// Rotates the local forces into each contact's reference frame.
    fn express_forces(&self, w: &mut ContactFwdDynamicsWorkspace) {
        let model = self.model();
        let mut row = 0;
        for c in &self.contacts {
            let n = c.contact.dim();
            let l = &w.contact.lambda[row..row + n];
            match c.frame {
                ReferenceFrame::Local => w.forces.force[row..row + n].copy_from_slice(l),
                _ => {
                    let fr = &model.frames[c.contact.frame];
                    let rot = w.data.oMi[fr.parent_joint].rotation * fr.placement.rotation;
                    for part in 0..n / 3 {
                        let v = rot * Vector3::new(l[3 * part], l[3 * part + 1], l[3 * part + 2]);
                        w.forces.force[row + 3 * part..row + 3 * part + 3].copy_from_slice(v.as_slice());
                    }
                }
            }
            row += n;
        }
    }

    /// `∂λ/∂x`, `∂λ/∂u` in the contacts' reference frames.
    fn express_force_derivatives(&self, w: &mut ContactFwdDynamicsWorkspace) {
        let model = self.model();
        let (nv, nu) = (model.nv, self.actuation.nu());
        let o = nv - nu;
        let mut row = 0;
        for c in &self.contacts {
            let n = c.contact.dim();
            let cd = &w.contact;
            match c.frame {
                ReferenceFrame::Local => {
                    for r in row..row + n {
                        for k in 0..nv {
                            w.forces.dforce_dx[(r, k)] = cd.dlambda_dq[(r, k)];
                            w.forces.dforce_dx[(r, nv + k)] = cd.dlambda_dv[(r, k)];
                        }
                        for k in 0..nu {
                            w.forces.dforce_du[(r, k)] = cd.dlambda_dtau[(r, o + k)];
                        }
                    }
                }
                _ => {
                    let fr = &model.frames[c.contact.frame];
                    let rot = w.data.oMi[fr.parent_joint].rotation * fr.placement.rotation;
                    get_frame_jacobian(model, &w.data, c.contact.frame, ReferenceFrame::Local, w.jf.as_mut());
                    for part in 0..n / 3 {
                        let r0 = row + 3 * part;
                        let l = Vector3::new(cd.lambda[r0], cd.lambda[r0 + 1], cd.lambda[r0 + 2]);
                        let col = |m: &Mat<f64>, k: usize| Vector3::new(m[(r0, k)], m[(r0 + 1, k)], m[(r0 + 2, k)]);
                        for k in 0..nv {
                            let wk = Vector3::new(w.jf[(3, k)], w.jf[(4, k)], w.jf[(5, k)]);
                            let dq = rot * (col(&cd.dlambda_dq, k) + wk.cross(&l));
                            let dv = rot * col(&cd.dlambda_dv, k);
                            for i in 0..3 {
                                w.forces.dforce_dx[(r0 + i, k)] = dq[i];
                                w.forces.dforce_dx[(r0 + i, nv + k)] = dv[i];
                            }
                        }
                        for k in 0..nu {
                            let du = rot * col(&cd.dlambda_dtau, o + k);
                            for i in 0..3 {
                                w.forces.dforce_du[(r0 + i, k)] = du[i];
                            }
                        }
                    }
                }
            }
            row += n;
        }
    }
}

impl DifferentialActionModel for ContactFwdDynamics {
    type Workspace = ContactFwdDynamicsWorkspace;

    fn state(&self) -> &dyn State {
        self.state.as_ref()
    }
    fn nu(&self) -> usize {
        self.actuation.nu()
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        Some(self.limits.as_slices())
    }
    fn constraints(&self) -> Option<&ConstraintLayout> {
        (!self.constraints.is_empty()).then(|| self.constraints.layout())
    }

    fn create_workspace(&self) -> Self::Workspace {
        let model = self.model();
        let contacts: Vec<Contact> = self.contacts.iter().map(|c| c.contact).collect();
        let mut contact = ContactDynamicsData::for_contact_dynamics(model, &contacts);
        contact.set_force_derivatives(self.force_derivatives);
        ContactFwdDynamicsWorkspace {
            data: Data::new(model),
            costs: self.costs.create_data(),
            constraints: self.constraints.create_data(),
            forces: ForceBuffers::new(model, &contacts, self.actuation.nu()),
            tau: vec![0.0; model.nv],
            jf: zeros(6, model.nv),
            contact,
        }
    }

    fn calc(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]) {
        let model = self.model();
        let (q, v) = x.split_at(model.nq);
        self.actuation.calc(&mut w.tau, u);
        if contact_dynamics(model, &mut w.data, &mut w.contact, q, v, &w.tau, self.damping).is_err() {
            // Signalled to the solver as a non-finite acceleration.
            d.xout.fill(f64::NAN);
            d.cost = f64::NAN;
            return;
        }
        d.xout.copy_from_slice(&w.contact.out);
        self.express_forces(w);
        update_frame_placements(model, &mut w.data);
        w.data.com = crate::multibody::algorithms::mass_and_com_placed(model, &w.data).1;
        let c = Collector {
            model,
            data: &w.data,
            x,
            u,
            contacts: Some(w.forces.view()),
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
        let v = &x[nq..];
        contact_dynamics_derivatives(model, &mut w.data, &mut w.contact, v);
        let o = nv - nu;
        for k in 0..nv {
            d.Fx.col_as_slice_mut(k)
                .copy_from_slice(w.contact.dout_dq.col_as_slice(k));
            d.Fx.col_as_slice_mut(nv + k)
                .copy_from_slice(w.contact.dout_dv.col_as_slice(k));
        }
        for k in 0..nu {
            d.Fu.col_as_slice_mut(k)
                .copy_from_slice(w.contact.dout_dtau.col_as_slice(o + k));
        }
        if self.force_derivatives {
            self.express_force_derivatives(w);
        }
        running_cost_diff(
            model,
            &mut w.data,
            &self.costs,
            &mut w.costs,
            x,
            u,
            Some(w.forces.view()),
            true,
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

/// The cost sum's derivatives into the action data: the gradients copied,
/// the Hessian buffers swapped (no copy; the cost sum refills its own at
/// every `calc_diff`, so its `Lxx`, `Lxu`, `Luu` are stale afterwards).
pub(super) fn move_cost_derivatives(d: &mut DifferentialActionData, c: &mut CostSumData) {
    d.Lx.copy_from_slice(&c.Lx);
    let nu = d.Lu.len();
    d.Lu.copy_from_slice(&c.Lu[..nu]);
    swap_or_copy(&mut d.Lxx, &mut c.Lxx);
    swap_or_copy(&mut d.Lxu, &mut c.Lxu);
    swap_or_copy(&mut d.Luu, &mut c.Luu);
}

/// `dst ← src` by swapping the buffers when the shapes agree.
pub(crate) fn swap_or_copy(dst: &mut Mat<f64>, src: &mut Mat<f64>) {
    if dst.nrows() == src.nrows() && dst.ncols() == src.ncols() {
        std::mem::swap(dst, src);
    } else {
        copy(dst.as_mut(), src.as_ref());
    }
}
