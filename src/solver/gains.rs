//! The feedback gains every Riccati-type backward pass computes at a knot:
//! with `Quu` (regularised) factored by Cholesky,
//! `K = Quu⁻¹ Qux`, `k = Quu⁻¹ Qu` (Crocoddyl's `computeGains`), for the
//! policy `δu = −k − K δx`. DDP, FDDP, the risk-sensitive sweep and the
//! `ral2021` recursion share it; Box-FDDP's box-QP knots take the feedback
//! part from [`gains_from_factor`] with the QP's factorisation of the free
//! block (their `k` is the QP's solution).
#![allow(non_snake_case)]

use crate::linalg::{copy, Cholesky, MatMut, MatRef, NotPositiveDefinite, ReborrowMut};

/// Factors `Quu` into `chol`, then `K = Quu⁻¹ (Qux [+ Qux_extra])` and
/// `k = Quu⁻¹ Qu` (`K` is `nu × n`, `Qux` and `Qux_extra` too); allocation-free.
pub(crate) fn feedback_gains(
    chol: &mut Cholesky,
    Quu: MatRef<'_, f64>,
    Qux: MatRef<'_, f64>,
    Qux_extra: Option<MatRef<'_, f64>>,
    Qu: &[f64],
    K: MatMut<'_, f64>,
    k: &mut [f64],
) -> Result<(), NotPositiveDefinite> {
    chol.factor(Quu)?;
    gains_from_factor(chol, Qux, Qux_extra, K);
    k.copy_from_slice(Qu);
    chol.solve_vec_in_place(k);
    Ok(())
}

/// `K = Quu⁻¹ (Qux [+ Qux_extra])` with `Quu` already factored in `chol`.
pub(crate) fn gains_from_factor(
    chol: &mut Cholesky,
    Qux: MatRef<'_, f64>,
    Qux_extra: Option<MatRef<'_, f64>>,
    mut K: MatMut<'_, f64>,
) {
    copy(K.rb_mut(), Qux);
    if let Some(h) = Qux_extra {
        for j in 0..K.ncols() {
            for i in 0..K.nrows() {
                K[(i, j)] += h[(i, j)];
            }
        }
    }
    chol.solve_in_place(K);
}
