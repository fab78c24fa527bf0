//! Output buffers of action models, preallocated once per knot.
#![allow(non_snake_case)]

use crate::linalg::{zeros, Mat};

/// What a discrete action model computes at one knot (Crocoddyl's
/// `ActionDataAbstract`): the next state, the cost and their derivatives in
/// the tangent space.
#[derive(Clone, Debug)]
pub struct ActionData {
    /// `f(x, u)` (length `nx`).
    pub xnext: Vec<f64>,
    /// `ℓ(x, u)`.
    pub cost: f64,
    /// `∂f/∂x`, `ndx × ndx`.
    pub Fx: Mat<f64>,
    /// `∂f/∂u`, `ndx × nu`.
    pub Fu: Mat<f64>,
    /// `∂ℓ/∂x` (length `ndx`).
    pub Lx: Vec<f64>,
    /// `∂ℓ/∂u` (length `nu`).
    pub Lu: Vec<f64>,
    /// `∂²ℓ/∂x²`, `ndx × ndx`.
    pub Lxx: Mat<f64>,
    /// `∂²ℓ/∂x∂u`, `ndx × nu`.
    pub Lxu: Mat<f64>,
    /// `∂²ℓ/∂u²`, `nu × nu`.
    pub Luu: Mat<f64>,
    /// Constraint values `g(x, u)` (length `ng`, see
    /// [`crate::pieces::constraint::ConstraintLayout`]; empty without constraints).
    pub g: Vec<f64>,
    /// `∂g/∂x`, `ng × ndx`.
    pub Gx: Mat<f64>,
    /// `∂g/∂u`, `ng × nu`.
    pub Gu: Mat<f64>,
}

impl ActionData {
    /// Zeroed buffers for a model with dimensions `nx`, `ndx`, `nu`.
    pub fn new(nx: usize, ndx: usize, nu: usize) -> Self {
        Self {
            xnext: vec![0.0; nx],
            cost: 0.0,
            Fx: zeros(ndx, ndx),
            Fu: zeros(ndx, nu),
            Lx: vec![0.0; ndx],
            Lu: vec![0.0; nu],
            Lxx: zeros(ndx, ndx),
            Lxu: zeros(ndx, nu),
            Luu: zeros(nu, nu),
            g: Vec::new(),
            Gx: zeros(0, ndx),
            Gu: zeros(0, nu),
        }
    }

    /// The same buffers with room for `ng` constraint rows.
    pub fn with_constraints(mut self, ng: usize) -> Self {
        self.g = vec![0.0; ng];
        self.Gx = zeros(ng, self.Lx.len());
        self.Gu = zeros(ng, self.Lu.len());
        self
    }
}

/// What a differential (continuous-time) action model computes: the
/// acceleration `xout = a(x, u) ∈ ℝ^nv`, the cost rate and their derivatives
/// (Crocoddyl's `DifferentialActionDataAbstract`).
#[derive(Clone, Debug)]
pub struct DifferentialActionData {
    /// `a(x, u)` (length `nv`).
    pub xout: Vec<f64>,
    /// Cost rate `ℓ(x, u)`.
    pub cost: f64,
    /// `∂a/∂x`, `nv × ndx`.
    pub Fx: Mat<f64>,
    /// `∂a/∂u`, `nv × nu`.
    pub Fu: Mat<f64>,
    /// `∂ℓ/∂x`.
    pub Lx: Vec<f64>,
    /// `∂ℓ/∂u`.
    pub Lu: Vec<f64>,
    /// `∂²ℓ/∂x²`.
    pub Lxx: Mat<f64>,
    /// `∂²ℓ/∂x∂u`.
    pub Lxu: Mat<f64>,
    /// `∂²ℓ/∂u²`.
    pub Luu: Mat<f64>,
    /// Constraint values `g(x, u)` (length `ng`; empty without constraints).
    pub g: Vec<f64>,
    /// `∂g/∂x`, `ng × ndx`.
    pub Gx: Mat<f64>,
    /// `∂g/∂u`, `ng × nu`.
    pub Gu: Mat<f64>,
}

impl DifferentialActionData {
    /// Zeroed buffers for a model with dimensions `nv`, `ndx`, `nu`.
    pub fn new(nv: usize, ndx: usize, nu: usize) -> Self {
        Self {
            xout: vec![0.0; nv],
            cost: 0.0,
            Fx: zeros(nv, ndx),
            Fu: zeros(nv, nu),
            Lx: vec![0.0; ndx],
            Lu: vec![0.0; nu],
            Lxx: zeros(ndx, ndx),
            Lxu: zeros(ndx, nu),
            Luu: zeros(nu, nu),
            g: Vec::new(),
            Gx: zeros(0, ndx),
            Gu: zeros(0, nu),
        }
    }

    /// The same buffers with room for `ng` constraint rows.
    pub fn with_constraints(mut self, ng: usize) -> Self {
        self.g = vec![0.0; ng];
        self.Gx = zeros(ng, self.Lx.len());
        self.Gu = zeros(ng, self.Lu.len());
        self
    }
}
