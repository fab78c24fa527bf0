//! Residuals `r(x, u) ∈ ℝ^nr` and their Jacobians `Rx = ∂r/∂x` (nr × ndx,
//! tangent space) and `Ru = ∂r/∂u` (nr × nu) (Crocoddyl's residual models).
//!
//! A residual reads the knot's shared evaluation through a [`Collector`]:
//! the multibody data (placements, frame placements, joint velocities, joint
//! Jacobians, centre of mass and its Jacobian), the state and control, at
//! contact knots the contact forces with their derivatives, and at impulse
//! knots the post-impact velocity with its derivatives. The action model
//! fills the collector once per knot; residuals never run a multibody
//! algorithm themselves, so a knot with ten frame costs pays for one
//! kinematics pass.
//!
//! Residuals are trait objects: users add their own by implementing
//! [`Residual`].
#![allow(non_snake_case)]

mod centroidal;
mod com;
mod contact;
mod frame;
mod frame_velocity;
mod impulse_com;
mod state;

pub use centroidal::CentroidalMomentum;
pub use com::CoMPosition;
pub use contact::{ContactForce, FrictionCone, FrictionConeResidual, WrenchCone, WrenchConeResidual};
pub use frame::{FramePlacement, FrameRotation, FrameTranslation};
pub use frame_velocity::FrameVelocity;
pub use impulse_com::ImpulseCoM;
pub use state::{Control, StateResidual};

use crate::linalg::{zeros, Mat, MatRef};
use crate::multibody::{Data, Model};
use crate::spatial::Motion;

/// Which parts of `(q, v, u)` a residual depends on. The cost sum restricts
/// its products to the matching columns of `Rx` and `Ru`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dependence {
    /// On the configuration `q` (columns `0..nv` of `Rx`).
    pub q: bool,
    /// On the velocity `v` (columns `nv..2nv` of `Rx`).
    pub v: bool,
    /// On the control `u`.
    pub u: bool,
}

/// The contact forces of a contact knot and their derivatives, stacked in
/// the order of the knot's active contacts.
#[derive(Clone, Copy)]
pub struct ContactView<'a> {
    /// The frame of each active contact.
    pub frames: &'a [usize],
    /// The first row of each contact in the stacked force (one more entry at the end: nc).
    pub offsets: &'a [usize],
    /// The stacked contact forces `λ` (nc).
    pub force: &'a [f64],
    /// `∂λ/∂x` (nc × ndx).
    pub dforce_dx: MatRef<'a, f64>,
    /// `∂λ/∂u` (nc × nu).
    pub dforce_du: MatRef<'a, f64>,
}

impl ContactView<'_> {
    /// The rows `start..end` of the contact at `frame`, if it is active.
    pub fn rows_of(&self, frame: usize) -> Option<(usize, usize)> {
        let k = self.frames.iter().position(|&f| f == frame)?;
        Some((self.offsets[k], self.offsets[k + 1]))
    }
}

/// The post-impact velocity of an impulse knot and its derivatives
/// (`x = (q, v)` the pre-impact state).
#[derive(Clone, Copy)]
pub struct ImpulseView<'a> {
    /// `v⁺` (nv).
    pub vnext: &'a [f64],
    /// `∂v⁺/∂q` (nv × nv); current before `calc_diff` only.
    pub dvnext_dq: MatRef<'a, f64>,
    /// `∂v⁺/∂v` (nv × nv); current before `calc_diff` only.
    pub dvnext_dv: MatRef<'a, f64>,
}

/// What residuals read at one knot (Crocoddyl's data collector).
///
/// Before `calc`, `data` holds at `x = (q, v)` the placements (`oMi`, `oMf`),
/// the joint velocities `v` (local spatial velocities, Pinocchio's
/// convention; at impulse knots those of the pre-impact `v`, as in
/// Crocoddyl) and the centre of mass; before `calc_diff`, also the world
/// joint Jacobians `J` and the centre-of-mass Jacobian `Jcom`. At impulse
/// knots `J` and `Jcom` are current before `calc` already.
#[derive(Clone, Copy)]
pub struct Collector<'a> {
    /// The rigid-body model.
    pub model: &'a Model,
    /// Its evaluation at `q`.
    pub data: &'a Data,
    /// The state `(q, v)`.
    pub x: &'a [f64],
    /// The control (empty at terminal and impulse knots).
    pub u: &'a [f64],
    /// The contact forces, at contact knots.
    pub contacts: Option<ContactView<'a>>,
    /// The post-impact velocity, at impulse knots (`None` elsewhere).
    pub impulse: Option<ImpulseView<'a>>,
    /// Whether this is a terminal evaluation (no control, no dynamics).
    pub terminal: bool,
}

impl Collector<'_> {
    /// The world spatial velocity `oMi · v_i` of joint `i` (zero for the universe).
    #[inline]
    pub fn world_velocity(&self, i: usize) -> Motion<f64> {
        if i == 0 {
            Motion::zero()
        } else {
            self.data.v[i].act(&self.data.oMi[i])
        }
    }
}

/// What a residual computes, preallocated once per cost term.
#[derive(Clone, Debug)]
pub struct ResidualData {
    /// `r` (nr).
    pub r: Vec<f64>,
    /// `∂r/∂x` (nr × ndx).
    pub Rx: Mat<f64>,
    /// `∂r/∂u` (nr × nu).
    pub Ru: Mat<f64>,
    /// A 6 × nv scratch (frame Jacobians).
    pub J: Mat<f64>,
    /// An nv scratch (joint velocities).
    pub w: Vec<f64>,
}

impl ResidualData {
    /// Buffers for a residual of dimension `nr` on a model with `nv` dofs and `nu` controls.
    pub fn new(nr: usize, nv: usize, nu: usize) -> Self {
        Self {
            r: vec![0.0; nr],
            Rx: zeros(nr, 2 * nv),
            Ru: zeros(nr, nu),
            J: zeros(6, nv),
            w: vec![0.0; nv],
        }
    }
}

/// Structural zeros of a residual's Jacobians, which the cost sum skips.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Structure<'a> {
    /// Nothing assumed beyond [`Dependence`].
    Dense,
    /// `nr = ndx`; `Rx` is block diagonal with these square blocks
    /// `(offset, size)` (in order, covering `0..ndx`) and `Ru = 0`.
    BlockDiagonalX(&'a [(usize, usize)]),
    /// `nr = nu`; `Ru = I` and `Rx = 0`.
    IdentityU,
}

/// A residual model.
///
/// `calc_diff` follows `calc` at the same point and may reuse what `calc`
/// left in the data. Columns of `Rx`/`Ru` outside [`Residual::dependence`]
/// are never read, and neither method may allocate.
pub trait Residual: Send + Sync + std::fmt::Debug {
    /// Residual dimension.
    fn nr(&self) -> usize;
    /// What it depends on.
    fn dependence(&self) -> Dependence;
    /// `r` into `d.r`.
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>);
    /// `Rx`, `Ru` into `d`.
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>);
    /// The class name (Crocoddyl's, for reports).
    fn name(&self) -> &str;
    /// The structure of `Rx` and `Ru` (default: dense). A residual that
    /// claims a structure must fill the blocks it names.
    fn structure(&self) -> Structure<'_> {
        Structure::Dense
    }
    /// Whether it reads the contact forces of the collector (and their
    /// derivatives). A contact model built without force derivatives
    /// refuses cost terms that do. Default: no.
    fn reads_contact_forces(&self) -> bool {
        false
    }
    /// The frame and kind of the contact it reads, when it needs one kind
    /// there (the wrench cone: a 6D contact). A multibody model with a
    /// contact (or impulse) of another kind at that frame refuses the term
    /// ([`crate::action::multibody::MultibodyModelError::ContactKind`]).
    /// Default: none.
    fn contact_kind(&self) -> Option<(usize, crate::multibody::contact::ContactKind)> {
        None
    }
}
