//! The feedback gains every Riccati-type backward pass computes at a knot:
//! with `Quu` (regularised) factored by Cholesky,
//! `K = Quu⁻¹ Qux`, `k = Quu⁻¹ Qu` (Crocoddyl's `computeGains`), for the
//! policy `δu = −k − K δx`. DDP, FDDP, the risk-sensitive sweep and the
//! `ral2021` recursion share it; Box-FDDP's box-QP knots take the feedback
//! part from [`gains_from_factor`] with the QP's factorisation of the free
//! block (their `k` is the QP's solution), and the SQP's active-set gains
//! solve their range-space KKT systems with both. [`policy_value`] is the
//! value function of any affine policy under a quadratic model.
#![allow(non_snake_case)]

use crate::linalg::{
    copy, gemm, gemv, gemv_t, symmetrize, zeros, Cholesky, Mat, MatMut, MatRef, NotPositiveDefinite, Op,
};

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

/// Scratch of [`policy_value`] for up to `nu_max` controls.
pub(crate) struct PolicyValueScratch {
    quu_k: Mat<f64>,
    qxu_k: Mat<f64>,
    w: Vec<f64>,
}

impl PolicyValueScratch {
    pub(crate) fn new(ndx: usize, nu_max: usize) -> Self {
        Self {
            quu_k: zeros(nu_max, ndx),
            qxu_k: zeros(ndx, ndx),
            w: vec![0.0; nu_max],
        }
    }
}

/// The value of any affine policy `δu = −Kδx − k` under the quadratic model
/// `Q`, `V(δx) = Q(δx, −Kδx − k)`:
/// `Vxx = sym(Qxx − QxuK − KᵀQux + KᵀQuuK)`, `Vx = Qx − KᵀQu − Qxuk + KᵀQuuk`
/// (for `K = Quu⁻¹Qux`, `k = Quu⁻¹Qu` these are the Riccati sweep's
/// `Qxx − QxuK`, `Qx − KᵀQu`; the constrained gains of the SQP need the
/// general form).
#[allow(clippy::too_many_arguments)]
pub(crate) fn policy_value(
    Qxx: MatRef<'_, f64>,
    Qxu: MatRef<'_, f64>,
    Quu: MatRef<'_, f64>,
    Qx: &[f64],
    Qu: &[f64],
    K: MatRef<'_, f64>,
    k: &[f64],
    s: &mut PolicyValueScratch,
    mut Vxx: MatMut<'_, f64>,
    Vx: &mut [f64],
) {
    let (nu, ndx) = (K.nrows(), K.ncols());
    let mut quu_k = s.quu_k.as_mut().subrows_mut(0, nu);
    gemm(quu_k.rb_mut(), Op::Set, Quu, K, 1.0);
    copy(Vxx.rb_mut(), Qxx);
    gemm(Vxx.rb_mut(), Op::Add, K.transpose(), quu_k.rb(), 1.0);
    let a = &mut s.qxu_k;
    gemm(a.as_mut(), Op::Set, Qxu, K, 1.0);
    for j in 0..ndx {
        for i in 0..ndx {
            Vxx[(i, j)] -= a[(i, j)] + a[(j, i)];
        }
    }
    symmetrize(Vxx);
    let w = &mut s.w[..nu];
    gemv(w, Op::Set, Quu, k, 1.0);
    for (wi, qi) in w.iter_mut().zip(Qu) {
        *wi -= qi;
    }
    Vx.copy_from_slice(Qx);
    gemv_t(Vx, Op::Add, K, w, 1.0);
    gemv(Vx, Op::Add, Qxu, k, -1.0);
}
