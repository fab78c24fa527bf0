//! Action models of rigid-body systems (Crocoddyl's multibody actions):
//!
//! - [`ContactFwdDynamics`]: contact-constrained forward dynamics (a
//!   differential model, integrated by [`crate::action::integrator`]);
//! - [`FreeFwdDynamics`]: unconstrained forward dynamics (ABA);
//! - [`ImpulseFwdDynamics`]: the discrete impact map at a touchdown.
//!
//! Both evaluate a [`crate::pieces::cost::CostSum`] on the knot's shared
//! multibody evaluation.

mod contact_fwddyn;
mod free_fwddyn;
mod impulse;
mod kinematic;

pub use contact_fwddyn::{ContactFwdDynamics, ContactFwdDynamicsWorkspace, ContactItem};
pub use free_fwddyn::{FreeFwdDynamics, FreeFwdDynamicsWorkspace};
pub use impulse::{ImpulseFwdDynamics, ImpulseFwdDynamicsWorkspace};
pub use kinematic::{KinematicModel, KinematicWorkspace};

use crate::action::ControlLimits;

use crate::action::DifferentialActionData;
use crate::linalg::{zeros, Mat};
use crate::multibody::algorithms::{forward_kinematics, update_frame_placements, velocities_placed};
use crate::multibody::contact::{Contact, ContactKind};
use crate::multibody::jacobians::{com_jacobian_placed, joint_jacobians_placed};
use crate::multibody::{Data, Model};
use crate::pieces::constraint::{ConstraintSet, ConstraintSetData};
use crate::pieces::cost::{CostSum, CostSumData};
use crate::pieces::residual::{Collector, ContactView};

/// The contact forces of a knot in the contacts' reference frames, with
/// their derivatives: what the force residuals read.
pub struct ForceBuffers {
    /// The frame of each contact.
    pub frames: Vec<usize>,
    /// The first row of each contact (and nc at the end).
    pub offsets: Vec<usize>,
    /// The stacked forces (nc).
    pub force: Vec<f64>,
    /// `∂λ/∂x` (nc × ndx).
    pub dforce_dx: Mat<f64>,
    /// `∂λ/∂u` (nc × nu).
    pub dforce_du: Mat<f64>,
}

impl ForceBuffers {
    pub(crate) fn new(model: &Model, contacts: &[Contact], nu: usize) -> Self {
        let mut offsets = vec![0];
        for c in contacts {
            offsets.push(offsets.last().unwrap() + c.dim());
        }
        let nc = *offsets.last().unwrap();
        Self {
            frames: contacts.iter().map(|c| c.frame).collect(),
            offsets,
            force: vec![0.0; nc],
            dforce_dx: zeros(nc, 2 * model.nv),
            dforce_du: zeros(nc, nu),
        }
    }

    /// The view the residuals read.
    pub fn view(&self) -> ContactView<'_> {
        ContactView {
            frames: &self.frames,
            offsets: &self.offsets,
            force: &self.force,
            dforce_dx: self.dforce_dx.as_ref(),
            dforce_du: self.dforce_du.as_ref(),
        }
    }
}

/// Errors building a multibody action model.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum MultibodyModelError {
    /// Sizes that do not fit together.
    #[error("{0}")]
    Dimension(String),
    /// A frame index outside the model.
    #[error("frame index {0} is not in the model")]
    UnknownFrame(usize),
    /// Two contacts with one name.
    #[error("contact '{0}' is defined twice")]
    Duplicate(String),
    /// Invalid control bounds (from the URDF effort limits or given).
    #[error(transparent)]
    ControlLimits(#[from] crate::action::ControlLimitsError),
    /// A cost or constraint term needs a contact of another kind at its frame
    /// (the wrench cone on a point contact).
    #[error(
        "{term} ({residual}) needs a {} contact at frame '{frame}', but contact '{contact}' there is a {} contact",
        kind_name(*.needs),
        kind_name(*.found)
    )]
    ContactKind {
        /// `cost 'NAME'` or `constraint 'NAME'`.
        term: String,
        /// The residual's class name.
        residual: String,
        /// The frame's name.
        frame: String,
        /// The contact's name.
        contact: String,
        /// The kind the term needs.
        needs: ContactKind,
        /// The contact's kind.
        found: ContactKind,
    },
}

/// Crocoddyl's control bounds of a multibody model: `u_lb = −effortLimit.tail(nu)`,
/// `u_ub = effortLimit.tail(nu)` (the URDF effort limits of the actuated dofs).
pub(crate) fn effort_control_limits(model: &Model, nu: usize) -> Result<ControlLimits, MultibodyModelError> {
    let effort = model.effort_limit();
    Ok(ControlLimits::symmetric(&effort[model.nv - nu..])?)
}

fn kind_name(k: ContactKind) -> &'static str {
    match k {
        ContactKind::Point3D => "point (3D)",
        ContactKind::Frame6D => "6D",
    }
}

/// Checks that every cost and constraint term that needs one kind of contact
/// at its frame ([`crate::pieces::residual::Residual::contact_kind`]) finds
/// no contact of another kind there.
pub(crate) fn check_contact_kinds(
    model: &Model,
    contacts: &[ContactItem],
    costs: &CostSum,
    constraints: Option<&ConstraintSet>,
) -> Result<(), MultibodyModelError> {
    let terms = costs
        .terms()
        .iter()
        .map(|t| (format!("cost '{}'", t.name), t.residual.as_ref()))
        .chain(
            constraints
                .map_or(&[][..], |c| c.terms())
                .iter()
                .map(|t| (format!("constraint '{}'", t.name), t.residual.as_ref())),
        );
    for (term, r) in terms {
        let Some((frame, needs)) = r.contact_kind() else {
            continue;
        };
        if let Some(c) = contacts
            .iter()
            .find(|c| c.contact.frame == frame && c.contact.kind != needs)
        {
            return Err(MultibodyModelError::ContactKind {
                term,
                residual: r.name().into(),
                frame: model
                    .frames
                    .get(frame)
                    .map_or_else(|| frame.to_string(), |f| f.name.clone()),
                contact: c.name.clone(),
                needs,
                found: c.contact.kind,
            });
        }
    }
    Ok(())
}

/// Checks a constraint set for a model with `nu` controls; `forces` says
/// whether the model can give constraints the contact-force derivatives
/// (`Err(why not)` otherwise).
pub(crate) fn check_constraints(
    constraints: &ConstraintSet,
    nu: usize,
    forces: Result<(), &str>,
) -> Result<(), MultibodyModelError> {
    if constraints.nu() != nu {
        return Err(MultibodyModelError::Dimension(format!(
            "the constraints are sized for nu = {}, the actuation has nu = {nu}",
            constraints.nu()
        )));
    }
    if let (Some(name), Err(why)) = (constraints.reads_contact_forces(), forces) {
        return Err(MultibodyModelError::Dimension(format!(
            "constraint '{name}' reads the contact forces, but {why}"
        )));
    }
    Ok(())
}

/// Where a multibody knot writes its constraints: the set, its data, and
/// the `g`, `Gx`, `Gu` of the knot's differential data.
pub(crate) struct ConstraintOut<'a> {
    set: &'a ConstraintSet,
    data: &'a mut ConstraintSetData,
    d: &'a mut DifferentialActionData,
}

impl<'a> ConstraintOut<'a> {
    /// `None` when the set is empty (nothing to evaluate).
    pub(crate) fn of(
        set: &'a ConstraintSet,
        data: &'a mut ConstraintSetData,
        d: &'a mut DifferentialActionData,
    ) -> Option<Self> {
        (!set.is_empty()).then_some(Self { set, data, d })
    }

    /// `g` at the collector's point.
    pub(crate) fn calc(self, c: &Collector<'_>) {
        self.set.calc(self.data, c, &mut self.d.g);
    }

    /// `Gx`, `Gu` at the collector's point.
    pub(crate) fn calc_diff(self, c: &Collector<'_>) {
        self.set.calc_diff(self.data, c, self.d.Gx.as_mut(), self.d.Gu.as_mut());
    }
}

/// The terminal cost of a multibody knot at `x` (no control, no dynamics, no
/// forces): kinematics (placements and velocities), frame placements and CoM,
/// then the cost sum (and the constraints, if any).
pub(crate) fn terminal_cost(
    model: &Model,
    data: &mut Data,
    costs: &CostSum,
    cd: &mut CostSumData,
    x: &[f64],
    cons: Option<ConstraintOut<'_>>,
) -> f64 {
    forward_kinematics(model, data, &x[..model.nq]);
    velocities_placed(model, data, &x[model.nq..]);
    update_frame_placements(model, data);
    data.com = crate::multibody::algorithms::mass_and_com_placed(model, data).1;
    let c = terminal_collector(model, data, x);
    if let Some(cons) = cons {
        cons.calc(&c);
    }
    costs.calc(cd, &c)
}

/// The derivatives of [`terminal_cost`] into `cd`, at the placements and
/// velocities its `calc` left (joint Jacobians and the CoM Jacobian first).
pub(crate) fn terminal_cost_diff(
    model: &Model,
    data: &mut Data,
    costs: &CostSum,
    cd: &mut CostSumData,
    x: &[f64],
    cons: Option<ConstraintOut<'_>>,
) {
    joint_jacobians_placed(model, data);
    com_jacobian_placed(model, data);
    let c = terminal_collector(model, data, x);
    if let Some(cons) = cons {
        cons.calc_diff(&c);
    }
    costs.calc_diff(cd, &c);
}

/// The cost derivatives of a running multibody knot at `(x, u)`, after its
/// dynamics derivatives, at the placements and frame placements its `calc`
/// left: the joint Jacobians (unless `jacobians_current`), the CoM Jacobian,
/// then the cost sum.
#[allow(clippy::too_many_arguments)]
pub(crate) fn running_cost_diff(
    model: &Model,
    data: &mut Data,
    costs: &CostSum,
    cd: &mut CostSumData,
    x: &[f64],
    u: &[f64],
    contacts: Option<ContactView<'_>>,
    jacobians_current: bool,
    cons: Option<ConstraintOut<'_>>,
) {
    if !jacobians_current {
        joint_jacobians_placed(model, data);
    }
    com_jacobian_placed(model, data);
    let c = Collector {
        model,
        data,
        x,
        u,
        contacts,
        impulse: None,
        terminal: false,
    };
    if let Some(cons) = cons {
        cons.calc_diff(&c);
    }
    costs.calc_diff(cd, &c);
}

fn terminal_collector<'a>(model: &'a Model, data: &'a Data, x: &'a [f64]) -> Collector<'a> {
    Collector {
        model,
        data,
        x,
        u: &[],
        contacts: None,
        impulse: None,
        terminal: true,
    }
}
