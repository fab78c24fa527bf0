//! States on manifolds: `x ∈ M` (dimension `nx`) with deviations in the tangent
//! space (dimension `ndx`).
//!
//! Conventions follow Crocoddyl's `StateAbstract`:
//! - `diff(x0, x1) = x1 ⊖ x0 ∈ T_{x0}M`,
//! - `integrate(x, dx) = x ⊕ dx`,
//! - `Jdiff` returns `∂(x1 ⊖ x0)/∂x0` (first) and `∂(x1 ⊖ x0)/∂x1` (second),
//! - `Jintegrate` returns `∂(x ⊕ dx)/∂x` (first) and `∂(x ⊕ dx)/∂dx` (second),
//! - `Jintegrate_transport` multiplies a matrix in place by one of those Jacobians.
//!
//! A state also names its configuration and velocity sizes `nq`, `nv`: the
//! last `nv` entries of `x` and of `dx` are the (Euclidean) velocity, which is
//! what the integrators of differential models rely on.

mod multibody;
pub mod numdiff;
mod vector;

pub use multibody::StateMultibody;
pub use vector::StateVector;

use crate::linalg::MatMut;

/// Which Jacobian of a two-argument state function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Jacobian {
    /// With respect to the first argument.
    First,
    /// With respect to the second argument.
    Second,
}

/// Whether a Jacobian overwrites, is added to, or is subtracted from its output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JacobianOp {
    /// `J = ∂`
    Set,
    /// `J += ∂`
    Add,
    /// `J -= ∂`
    Remove,
}

/// A state space: a manifold with its tangent-space operations.
///
/// Implementations are immutable (`Send + Sync`) and must not allocate.
pub trait State: Send + Sync {
    /// Dimension of the state representation.
    fn nx(&self) -> usize;
    /// Dimension of the tangent space.
    fn ndx(&self) -> usize;
    /// Dimension of the configuration part.
    fn nq(&self) -> usize;
    /// Dimension of the velocity part (the last `nv` entries of `x` and `dx`).
    fn nv(&self) -> usize;

    /// The neutral state, written into `x`.
    fn zero_into(&self, x: &mut [f64]);

    /// The neutral state (allocating convenience).
    fn zero(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.nx()];
        self.zero_into(&mut x);
        x
    }

    /// `dxout = x1 ⊖ x0`.
    fn diff(&self, x0: &[f64], x1: &[f64], dxout: &mut [f64]);

    /// `xout = x ⊕ dx`.
    fn integrate(&self, x: &[f64], dx: &[f64], xout: &mut [f64]);

    /// Jacobians of `x1 ⊖ x0` with respect to `x0` (`jfirst`) and `x1` (`jsecond`);
    /// pass `None` for the one not needed. Both are `ndx × ndx` and overwritten.
    fn jdiff(&self, x0: &[f64], x1: &[f64], jfirst: Option<MatMut<'_, f64>>, jsecond: Option<MatMut<'_, f64>>);

    /// Jacobians of `x ⊕ dx` with respect to `x` (`jfirst`) and `dx` (`jsecond`),
    /// combined into the outputs according to `op`.
    fn jintegrate(
        &self,
        x: &[f64],
        dx: &[f64],
        jfirst: Option<MatMut<'_, f64>>,
        jsecond: Option<MatMut<'_, f64>>,
        op: JacobianOp,
    );

    /// `jin ← J · jin` where `J` is the Jacobian of `x ⊕ dx` selected by `which`
    /// (parallel transport of the columns of `jin`).
    fn jintegrate_transport(&self, x: &[f64], dx: &[f64], jin: MatMut<'_, f64>, which: Jacobian);

    /// The block-diagonal pattern of the `jdiff` and `jintegrate` Jacobians:
    /// square blocks `(offset, size)` along the diagonal, covering `0..ndx`
    /// in order, with zeros outside them. Costs use it to skip structural
    /// zeros (a state regularisation on a free-flyer robot touches one 6 × 6
    /// block and a diagonal). The default, one dense block, is always valid.
    fn tangent_blocks(&self) -> Vec<(usize, usize)> {
        vec![(0, self.ndx())]
    }

    /// `∂(x1 ⊖ x0)/∂x1` written only inside the [`State::tangent_blocks`]
    /// (the other entries of `j` are left as they are: zeros, for a buffer
    /// that only ever receives this). The default writes the whole matrix.
    fn jdiff_second_blocks(&self, x0: &[f64], x1: &[f64], j: MatMut<'_, f64>) {
        self.jdiff(x0, x1, None, Some(j));
    }
}
