//! The configuration manifold: `q ⊕ v` and `q1 ⊖ q0` joint by joint
//! (Pinocchio's `integrate`, `difference`, `neutral`).

use super::Model;
use crate::linalg::MatMut;

/// With respect to which argument a Jacobian is taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Argument {
    /// The first (`q` of `q ⊕ v`, `q0` of `q1 ⊖ q0`).
    First,
    /// The second (`v` of `q ⊕ v`, `q1` of `q1 ⊖ q0`).
    Second,
}

/// `qout = q ⊕ v`.
pub fn integrate(model: &Model, q: &[f64], v: &[f64], qout: &mut [f64]) {
    for j in &model.joints[1..] {
        let (iq, iv) = (j.idx_q..j.idx_q + j.nq(), j.idx_v..j.idx_v + j.nv());
        j.kind.integrate(&q[iq.clone()], &v[iv], &mut qout[iq]);
    }
}

/// `vout = q1 ⊖ q0`.
pub fn difference(model: &Model, q0: &[f64], q1: &[f64], vout: &mut [f64]) {
    for j in &model.joints[1..] {
        let (iq, iv) = (j.idx_q..j.idx_q + j.nq(), j.idx_v..j.idx_v + j.nv());
        j.kind.difference(&q0[iq.clone()], &q1[iq], &mut vout[iv]);
    }
}

/// `q0 ⊕ α (q1 ⊖ q0)`; `scratch` holds nv values.
pub fn interpolate(model: &Model, q0: &[f64], q1: &[f64], alpha: f64, scratch: &mut [f64], qout: &mut [f64]) {
    difference(model, q0, q1, scratch);
    scratch.iter_mut().for_each(|x| *x *= alpha);
    integrate(model, q0, scratch, qout);
}

/// Jacobian of `q ⊕ v` (nv × nv, block diagonal, overwritten), in the tangent
/// space at `q ⊕ v` (Pinocchio's `dIntegrate`): the joints' blocks
/// (`JointKind::integrate_block`).
pub fn d_integrate(model: &Model, v: &[f64], arg: Argument, mut out: MatMut<'_, f64>) {
    out.fill(0.0);
    for j in &model.joints[1..] {
        let (iv, n) = (j.idx_v, j.nv());
        let b = j.kind.integrate_block(&v[iv..iv + n], arg == Argument::First);
        for r in 0..n {
            for c in 0..n {
                out[(iv + r, iv + c)] = b[(r, c)];
            }
        }
    }
}

/// Jacobian of `q1 ⊖ q0` (nv × nv, block diagonal, overwritten) with respect
/// to `q0` or `q1` (Pinocchio's `dDifference`): the joints' blocks
/// (`JointKind::difference_block`).
pub fn d_difference(model: &Model, q0: &[f64], q1: &[f64], arg: Argument, mut out: MatMut<'_, f64>) {
    out.fill(0.0);
    d_difference_blocks(model, q0, q1, arg, out);
}

/// [`d_difference`] written only on the joints' diagonal blocks (the rest of
/// `out` is left as it is).
pub(crate) fn d_difference_blocks(model: &Model, q0: &[f64], q1: &[f64], arg: Argument, mut out: MatMut<'_, f64>) {
    for j in &model.joints[1..] {
        let (iq, iv, n) = (j.idx_q, j.idx_v, j.nv());
        let b = j
            .kind
            .difference_block(&q0[iq..iq + j.nq()], &q1[iq..iq + j.nq()], arg == Argument::First);
        for r in 0..n {
            for c in 0..n {
                out[(iv + r, iv + c)] = b[(r, c)];
            }
        }
    }
}

/// Jacobian of `q0 ⊕ α(q1 ⊖ q0)` with respect to `q0` (`Argument::First`) or
/// `q1` (`Argument::Second`), into `out` (nv × nv), by the chain rule:
/// `∂/∂q0 = J₁ + α J₂ D₀`, `∂/∂q1 = α J₂ D₁` with `J₁, J₂` the Jacobians of
/// `⊕` at `(q0, αd)` and `D₀, D₁` those of `⊖`. `scratch` holds nv values and
/// `work` is an nv × nv buffer.
#[allow(clippy::too_many_arguments)]
pub fn d_interpolate(
    model: &Model,
    q0: &[f64],
    q1: &[f64],
    alpha: f64,
    arg: Argument,
    scratch: &mut [f64],
    work: &mut crate::linalg::Mat<f64>,
    mut out: MatMut<'_, f64>,
) {
    difference(model, q0, q1, scratch);
    scratch.iter_mut().for_each(|x| *x *= alpha);
    // work = J₂ (∂/∂v of q0 ⊕ αd).
    d_integrate(model, scratch, Argument::Second, work.as_mut());
    let nv = model.nv;
    // out = α J₂ D, accumulated column by column without extra buffers:
    // D is block diagonal, so (J₂ D) only mixes columns within each joint block.
    d_difference(model, q0, q1, arg, out.rb_mut());
    for j in &model.joints[1..] {
        let (b, n) = (j.idx_v, j.nv());
        // Block: out[b..b+n, b..b+n] = α · work[b..b+n, b..b+n] · out[b..b+n, b..b+n].
        let mut blk = [[0.0f64; 6]; 6];
        for r in 0..n {
            for c in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += work[(b + r, b + k)] * out[(b + k, b + c)];
                }
                blk[r][c] = alpha * s;
            }
        }
        for r in 0..n {
            for c in 0..n {
                out[(b + r, b + c)] = blk[r][c];
            }
        }
    }
    if arg == Argument::First {
        // + J₁ = ∂/∂q of q0 ⊕ αd.
        d_integrate(model, scratch, Argument::First, work.as_mut());
        for r in 0..nv {
            for c in 0..nv {
                out[(r, c)] += work[(r, c)];
            }
        }
    }
}
