//! Finite-difference Jacobians of `diff` and `integrate` (for testing any [`State`]).

use super::State;
use crate::linalg::{zeros, Mat};

const H: f64 = 1e-6;

/// Central differences of `x1 ⊖ x0` with respect to `x0` and `x1` (tangent perturbations).
pub fn jdiff(state: &dyn State, x0: &[f64], x1: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let (nx, ndx) = (state.nx(), state.ndx());
    let mut j1 = zeros(ndx, ndx);
    let mut j2 = zeros(ndx, ndx);
    let mut e = vec![0.0; ndx];
    let mut xp = vec![0.0; nx];
    let mut dp = vec![0.0; ndx];
    let mut dm = vec![0.0; ndx];
    for j in 0..ndx {
        for (which, jac) in [(0, &mut j1), (1, &mut j2)] {
            for (sign, out) in [(1.0, &mut dp), (-1.0, &mut dm)] {
                e.fill(0.0);
                e[j] = sign * H;
                if which == 0 {
                    state.integrate(x0, &e, &mut xp);
                    state.diff(&xp, x1, out);
                } else {
                    state.integrate(x1, &e, &mut xp);
                    state.diff(x0, &xp, out);
                }
            }
            for i in 0..ndx {
                jac[(i, j)] = (dp[i] - dm[i]) / (2.0 * H);
            }
        }
    }
    (j1, j2)
}

/// Central differences of `x ⊕ dx` with respect to `x` and `dx`, expressed in the
/// tangent space at `x ⊕ dx`.
pub fn jintegrate(state: &dyn State, x: &[f64], dx: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let (nx, ndx) = (state.nx(), state.ndx());
    let mut j1 = zeros(ndx, ndx);
    let mut j2 = zeros(ndx, ndx);
    let mut xout = vec![0.0; nx];
    state.integrate(x, dx, &mut xout);
    let mut e = vec![0.0; ndx];
    let mut xp = vec![0.0; nx];
    let mut xq = vec![0.0; nx];
    let mut dxp = vec![0.0; ndx];
    let mut dp = vec![0.0; ndx];
    let mut dm = vec![0.0; ndx];
    for j in 0..ndx {
        for (which, jac) in [(0, &mut j1), (1, &mut j2)] {
            for (sign, out) in [(1.0, &mut dp), (-1.0, &mut dm)] {
                e.fill(0.0);
                e[j] = sign * H;
                if which == 0 {
                    state.integrate(x, &e, &mut xp);
                    state.integrate(&xp, dx, &mut xq);
                } else {
                    for k in 0..ndx {
                        dxp[k] = dx[k] + e[k];
                    }
                    state.integrate(x, &dxp, &mut xq);
                }
                state.diff(&xout, &xq, out);
            }
            for i in 0..ndx {
                jac[(i, j)] = (dp[i] - dm[i]) / (2.0 * H);
            }
        }
    }
    (j1, j2)
}
