//! Actuation models: the joint torques `τ = τ(x, u)` a control produces, and
//! `∂τ/∂u` (constant here; `∂τ/∂x = 0`).

use crate::linalg::{zeros, Mat};
use crate::multibody::{JointKind, Model};

/// How controls become joint torques.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Actuation {
    /// Every dof is actuated: `τ = u`, `nu = nv`.
    Full {
        /// `nv`.
        nv: usize,
    },
    /// The free-flyer root is not: `τ = (0₆, u)`, `nu = nv − 6` (Crocoddyl's
    /// `ActuationModelFloatingBase`).
    FloatingBase {
        /// `nv`.
        nv: usize,
    },
}

/// Errors building an actuation model.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ActuationError {
    /// A floating-base actuation on a model whose first joint is not a free-flyer.
    #[error("floating-base actuation needs a free-flyer root joint; model '{0}' has none (load it with --free-flyer / RootJoint::FreeFlyer)")]
    NoFreeFlyer(String),
}

impl Actuation {
    /// Full actuation of `model`.
    pub fn full(model: &Model) -> Self {
        Actuation::Full { nv: model.nv }
    }

    /// Floating-base actuation of `model` (its first joint must be a free-flyer).
    pub fn floating_base(model: &Model) -> Result<Self, ActuationError> {
        match model.joints.get(1).map(|j| j.kind) {
            Some(JointKind::FreeFlyer) => Ok(Actuation::FloatingBase { nv: model.nv }),
            _ => Err(ActuationError::NoFreeFlyer(model.name.clone())),
        }
    }

    /// Control dimension.
    pub fn nu(&self) -> usize {
        match *self {
            Actuation::Full { nv } => nv,
            Actuation::FloatingBase { nv } => nv - 6,
        }
    }

    /// Velocity dimension.
    pub fn nv(&self) -> usize {
        match *self {
            Actuation::Full { nv } | Actuation::FloatingBase { nv } => nv,
        }
    }

    /// Index of the first actuated dof.
    fn offset(&self) -> usize {
        match self {
            Actuation::Full { .. } => 0,
            Actuation::FloatingBase { .. } => 6,
        }
    }

    /// `τ(u)` into `tau` (nv).
    pub fn calc(&self, tau: &mut [f64], u: &[f64]) {
        let o = self.offset();
        tau[..o].fill(0.0);
        tau[o..].copy_from_slice(u);
    }

    /// `∂τ/∂u` (nv × nu): a selection matrix, written once.
    pub fn dtau_du(&self) -> Mat<f64> {
        let mut m = zeros(self.nv(), self.nu());
        let o = self.offset();
        for k in 0..self.nu() {
            m[(o + k, k)] = 1.0;
        }
        m
    }

    /// `out = (∂τ/∂u)ᵀ a` for `a` (nv × n): the actuated rows of `a`.
    pub fn transpose_times(&self, a: crate::linalg::MatRef<'_, f64>, mut out: crate::linalg::MatMut<'_, f64>) {
        let o = self.offset();
        for c in 0..a.ncols() {
            for k in 0..self.nu() {
                out[(k, c)] = a[(o + k, c)];
            }
        }
    }
}
