//! The impact map at a touchdown (Crocoddyl's `ActionModelImpulseFwdDynamics`).
//!
//! A discrete model without control: `M (v⁺ − v) = J_cᵀ Λ`, `J_c v⁺ = −e J_c v`
//! (restitution `e`, optional damping `μ` on `J_c M⁻¹ J_cᵀ`), `x' = (q, v⁺)`.
//! The cost sum is evaluated at the pre-impact state `x` (placements and joint
//! velocities of `(q, v)`, as Crocoddyl) and is not scaled by a time step; its
//! residuals see `v⁺` and its derivatives through [`ImpulseView`].
//! `Fx = [[1, 0], [∂v⁺/∂q, ∂v⁺/∂v]]`.
#![allow(non_snake_case)]

use std::sync::Arc;

use nalgebra::Vector3;

use crate::action::{ActionData, ActionModel};
use crate::linalg::{copy, zeros, Mat};
use crate::multibody::algorithms::{update_frame_placements, velocities_placed};
use crate::multibody::contact::{impulse_dynamics, impulse_dynamics_derivatives, Contact, ContactDynamicsData};
use crate::multibody::jacobians::{com_jacobian_placed, get_frame_jacobian, ReferenceFrame};
use crate::multibody::{Data, Model};
use crate::pieces::cost::{CostSum, CostSumData};
use crate::pieces::residual::{Collector, ImpulseView};
use crate::state::{State, StateMultibody};

use super::{terminal_cost, terminal_cost_diff, ContactItem, ForceBuffers, MultibodyModelError};

/// The impact map of a set of impulses, with a cost sum.
#[derive(Debug)]
pub struct ImpulseFwdDynamics {
    state: Arc<StateMultibody>,
    impulses: Vec<ContactItem>,
    costs: CostSum,
    restitution: f64,
    damping: f64,
}

/// Per-knot workspace of [`ImpulseFwdDynamics`].
pub struct ImpulseFwdDynamicsWorkspace {
    /// The multibody evaluation.
    pub data: Data,
    /// The impulse solution and its derivatives.
    pub impulse: ContactDynamicsData,
    /// The cost terms.
    pub costs: CostSumData,
    /// The impulses in their reference frames and their derivatives.
    pub forces: ForceBuffers,
    jf: Mat<f64>,
}

impl ImpulseFwdDynamics {
    /// The impact map of `impulses` with restitution `restitution ∈ [0, 1]`
    /// and KKT damping `damping ≥ 0`; `costs` must have `nu = 0`.
    pub fn new(
        state: Arc<StateMultibody>,
        impulses: Vec<ContactItem>,
        costs: CostSum,
        restitution: f64,
        damping: f64,
    ) -> Result<Self, MultibodyModelError> {
        let model = state.model();
        if costs.nu() != 0 {
            return Err(MultibodyModelError::Dimension(format!(
                "an impulse model has no control, but its costs are sized for nu = {}",
                costs.nu()
            )));
        }
        for (i, c) in impulses.iter().enumerate() {
            if c.contact.frame >= model.frames.len() {
                return Err(MultibodyModelError::UnknownFrame(c.contact.frame));
            }
            if impulses[..i].iter().any(|o| o.name == c.name) {
                return Err(MultibodyModelError::Duplicate(c.name.clone()));
            }
        }
        super::check_contact_kinds(model, &impulses, &costs, None)?;
        if !(0.0..=1.0).contains(&restitution) {
            return Err(MultibodyModelError::Dimension(format!(
                "the restitution coefficient {restitution} must be in [0, 1]"
            )));
        }
        if !(damping.is_finite() && damping >= 0.0) {
            return Err(MultibodyModelError::Dimension(format!(
                "the KKT damping {damping} must be finite and non-negative"
            )));
        }
        Ok(Self {
            state,
            impulses,
            costs,
            restitution,
            damping,
        })
    }

    /// The impulses.
    pub fn impulses(&self) -> &[ContactItem] {
        &self.impulses
    }

    fn model(&self) -> &Model {
        self.state.model()
    }

    fn express(&self, w: &mut ImpulseFwdDynamicsWorkspace, derivatives: bool) {
        let model = self.model();
        let nv = model.nv;
        let mut row = 0;
        for c in &self.impulses {
            let n = c.contact.dim();
            let cd = &w.impulse;
            let fr = &model.frames[c.contact.frame];
            let local = c.frame == ReferenceFrame::Local;
            let rot = if local {
                nalgebra::Matrix3::identity()
            } else {
                w.data.oMi[fr.parent_joint].rotation * fr.placement.rotation
            };
            if derivatives && !local {
                get_frame_jacobian(model, &w.data, c.contact.frame, ReferenceFrame::Local, w.jf.as_mut());
            }
            for part in 0..n / 3 {
                let r0 = row + 3 * part;
                let l = Vector3::new(cd.lambda[r0], cd.lambda[r0 + 1], cd.lambda[r0 + 2]);
                w.forces.force[r0..r0 + 3].copy_from_slice((rot * l).as_slice());
                if !derivatives {
                    continue;
                }
                let col = |m: &Mat<f64>, k: usize| Vector3::new(m[(r0, k)], m[(r0 + 1, k)], m[(r0 + 2, k)]);
                for k in 0..nv {
                    let mut dq = col(&cd.dlambda_dq, k);
                    if !local {
                        dq += Vector3::new(w.jf[(3, k)], w.jf[(4, k)], w.jf[(5, k)]).cross(&l);
                    }
                    let (dq, dv) = (rot * dq, rot * col(&cd.dlambda_dv, k));
                    for i in 0..3 {
                        w.forces.dforce_dx[(r0 + i, k)] = dq[i];
                        w.forces.dforce_dx[(r0 + i, nv + k)] = dv[i];
                    }
                }
            }
            row += n;
        }
    }
}

/// What the residuals read of the impulse solve.
fn impulse_view(cd: &ContactDynamicsData) -> ImpulseView<'_> {
    ImpulseView {
        vnext: &cd.out,
        dvnext_dq: cd.dout_dq.as_ref(),
        dvnext_dv: cd.dout_dv.as_ref(),
    }
}

/// What the costs of an impulse knot read: the pre-impact evaluation, the
/// impulses and the post-impact velocity.
fn collector<'a>(
    model: &'a Model,
    data: &'a Data,
    forces: &'a ForceBuffers,
    impulse: &'a ContactDynamicsData,
    x: &'a [f64],
) -> Collector<'a> {
    Collector {
        model,
        data,
        x,
        u: &[],
        contacts: Some(forces.view()),
        impulse: Some(impulse_view(impulse)),
        terminal: false,
    }
}

impl ActionModel for ImpulseFwdDynamics {
    type Workspace = ImpulseFwdDynamicsWorkspace;

    fn state(&self) -> &dyn State {
        self.state.as_ref()
    }
    fn nu(&self) -> usize {
        0
    }
    fn name(&self) -> &str {
        "impulse dynamics"
    }

    fn create_workspace(&self) -> Self::Workspace {
        let model = self.model();
        let contacts: Vec<Contact> = self.impulses.iter().map(|c| c.contact).collect();
        let impulse = ContactDynamicsData::new(model, &contacts);
        ImpulseFwdDynamicsWorkspace {
            data: Data::new(model),
            costs: self.costs.create_data(),
            forces: ForceBuffers::new(model, &contacts, 0),
            jf: zeros(6, model.nv),
            impulse,
        }
    }

    fn calc(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], _u: &[f64]) {
        let model = self.model();
        let (nq, nv) = (model.nq, model.nv);
        let (q, v) = x.split_at(nq);
        if impulse_dynamics(model, &mut w.data, &mut w.impulse, q, v, self.restitution, self.damping).is_err() {
            d.xnext.fill(f64::NAN);
            d.cost = f64::NAN;
            return;
        }
        d.xnext[..nq].copy_from_slice(q);
        d.xnext[nq..nq + nv].copy_from_slice(&w.impulse.out);
        self.express(w, false);
        // The joint Jacobians are those of the impulse solve; the residuals
        // read the pre-impact velocities and, already in calc, Jcom.
        velocities_placed(model, &mut w.data, v);
        update_frame_placements(model, &mut w.data);
        com_jacobian_placed(model, &mut w.data);
        let c = collector(model, &w.data, &w.forces, &w.impulse, x);
        d.cost = self.costs.calc(&mut w.costs, &c);
    }

    fn calc_diff(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], _u: &[f64]) {
        let model = self.model();
        let (nq, nv) = (model.nq, model.nv);
        let (q, v) = x.split_at(nq);
        impulse_dynamics_derivatives(model, &mut w.data, &mut w.impulse, q, v, self.restitution);
        d.Fx.fill(0.0);
        for k in 0..nv {
            d.Fx[(k, k)] = 1.0;
            for r in 0..nv {
                d.Fx[(nv + r, k)] = w.impulse.dout_dq[(r, k)];
                d.Fx[(nv + r, nv + k)] = w.impulse.dout_dv[(r, k)];
            }
        }
        self.express(w, true);
        // The joint Jacobians, frame placements and Jcom are those of `calc`;
        // the derivative sweep left `data.v` at `v⁺ + e v`: back to `v`.
        velocities_placed(model, &mut w.data, v);
        let c = collector(model, &w.data, &w.forces, &w.impulse, x);
        self.costs.calc_diff(&mut w.costs, &c);
        d.Lx.copy_from_slice(&w.costs.Lx);
        copy(d.Lxx.as_mut(), w.costs.Lxx.as_ref());
    }

    fn calc_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        d.xnext.copy_from_slice(x);
        d.cost = terminal_cost(self.model(), &mut w.data, &self.costs, &mut w.costs, x, None);
    }

    fn calc_diff_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        terminal_cost_diff(self.model(), &mut w.data, &self.costs, &mut w.costs, x, None);
        d.Lx.copy_from_slice(&w.costs.Lx);
        copy(d.Lxx.as_mut(), w.costs.Lxx.as_ref());
    }
}
