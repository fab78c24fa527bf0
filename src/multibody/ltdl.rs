//! The tree-sparse factorisation `M = Lᵀ D L` of the joint-space inertia
//! matrix (Featherstone, *Rigid Body Dynamics Algorithms*, §6.5) and `M⁻¹`.
//!
//! `L` is unit lower triangular with non-zeros only at `(k, i)` for `i` an
//! ancestor dof of `k`: the kinematic tree creates no fill-in. Its inverse
//! `N = L⁻¹` has the same pattern, so column `k` of `N` is non-zero only on
//! the dofs of the subtree of `k`, a contiguous range `k..end(k)`, and
//! `M⁻¹ = N D⁻¹ Nᵀ = Σ_k D_k⁻¹ n_k n_kᵀ` is a sum of dense rank-one blocks.
//! On Solo12 this costs about a fifth of a dense Cholesky inverse.

use super::Model;
use crate::linalg::{Mat, NotPositiveDefinite};

/// The dof topology the factorisation walks (Pinocchio's `parents_fromRow`
/// and subtree ends), and its work space.
pub(crate) struct TreeFactor {
    /// The dof before `k` on the path to the root (`NONE` at the root).
    pub(crate) parent: Vec<usize>,
    /// One past the last dof of the subtree of dof `k`.
    pub(crate) end: Vec<usize>,
    /// Row-major `nv × nv`: `L` strictly below the diagonal, `D` on it.
    h: Vec<f64>,
    /// Row-major `N = L⁻¹` (ancestor entries only).
    n: Vec<f64>,
    col: Vec<f64>,
}

/// No parent dof.
pub(crate) const NONE: usize = usize::MAX;

impl TreeFactor {
    pub(crate) fn new(model: &Model) -> Self {
        let nv = model.nv;
        let mut parent = vec![NONE; nv];
        let mut end = vec![0; nv];
        for j in &model.joints[1..] {
            for k in 0..j.nv() {
                let dof = j.idx_v + k;
                parent[dof] = if k > 0 {
                    dof - 1
                } else if j.parent == 0 {
                    NONE
                } else {
                    let p = &model.joints[j.parent];
                    p.idx_v + p.nv() - 1
                };
                end[dof] = j.idx_v + j.nv_subtree;
            }
        }
        Self {
            parent,
            end,
            h: vec![0.0; nv * nv],
            n: vec![0.0; nv * nv],
            col: vec![0.0; nv],
        }
    }
}

/// `M⁻¹` into `minv` from `M` (symmetric, both triangles), through `M = Lᵀ D L`.
pub(crate) fn inverse(tf: &mut TreeFactor, m: &Mat<f64>, minv: &mut Mat<f64>) -> Result<(), NotPositiveDefinite> {
    let nv = m.nrows();
    let TreeFactor { parent, end, h, n, col } = tf;
    // H ← M on the tree pattern (ancestor entries and the diagonal).
    for k in 0..nv {
        h[k * nv + k] = m[(k, k)];
        let mut i = parent[k];
        while i != NONE {
            h[k * nv + i] = m[(k, i)];
            i = parent[i];
        }
    }
    // Factor from the leaves: H[i][j] −= a H[k][j] along the path, a = H[k][i] / H[k][k].
    for k in (0..nv).rev() {
        let d = h[k * nv + k];
        if d.is_nan() || d <= 0.0 {
            return Err(NotPositiveDefinite { pivot: k });
        }
        let mut i = parent[k];
        while i != NONE {
            let a = h[k * nv + i] / d;
            let mut j = i;
            while j != NONE {
                h[i * nv + j] -= a * h[k * nv + j];
                j = parent[j];
            }
            h[k * nv + i] = a;
            i = parent[i];
        }
    }
    // N = L⁻¹: N[k][j] = −Σ_{i on the path from k to j} L[k][i] N[i][j].
    for k in 0..nv {
        let mut j = parent[k];
        while j != NONE {
            n[k * nv + j] = 0.0;
            j = parent[j];
        }
        let mut i = parent[k];
        while i != NONE {
            let l = h[k * nv + i];
            n[k * nv + i] -= l;
            let mut j = parent[i];
            while j != NONE {
                n[k * nv + j] -= l * n[i * nv + j];
                j = parent[j];
            }
            i = parent[i];
        }
    }
    // M⁻¹ = Σ_k D_k⁻¹ n_k n_kᵀ, n_k = N[k..end(k), k] (N[k][k] = 1).
    minv.fill(0.0);
    for k in 0..nv {
        let e = end[k];
        let dinv = 1.0 / h[k * nv + k];
        col[k] = 1.0;
        for r in k + 1..e {
            col[r] = n[r * nv + k];
        }
        for b in k..e {
            let t = col[b] * dinv;
            let out = &mut minv.col_as_slice_mut(b)[k..e];
            for (o, x) in out.iter_mut().zip(&col[k..e]) {
                *o += x * t;
            }
        }
    }
    Ok(())
}

/// `out = α A X` for a dense `A` (any number of rows) and an `X` with the pattern of `M` (column
/// `c` non-zero only on the ancestors of `c` and on its subtree, as `∂τ/∂q`
/// and `∂τ/∂v`): a sum of whole columns of `A`, skipping the structural zeros.
pub(crate) fn times_tree_sparse(tf: &TreeFactor, a: &Mat<f64>, x: &Mat<f64>, alpha: f64, out: &mut Mat<f64>) {
    for c in 0..x.ncols() {
        let xc = x.col_as_slice(c);
        let oc = out.col_as_slice_mut(c);
        oc.fill(0.0);
        let mut axpy = |m: usize| {
            let t = alpha * xc[m];
            for (o, y) in oc.iter_mut().zip(a.col_as_slice(m)) {
                *o += t * y;
            }
        };
        let mut m = tf.parent[c];
        while m != NONE {
            axpy(m);
            m = tf.parent[m];
        }
        for m in c..tf.end[c] {
            axpy(m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::multibody::algorithms::crba;
    use crate::multibody::{configuration, Data};

    /// `M M⁻¹ = I`, and the tree-sparse product equals the dense one on a
    /// matrix with `M`'s pattern, for a tall and a wide left factor.
    #[test]
    fn inverse_and_tree_sparse_products() {
        let (gait, _) = crate::bundled::solo12();
        let model = gait.state().model().clone();
        let nv = model.nv;
        let mut d = Data::new(&model);
        let dq: Vec<f64> = (0..nv).map(|i| (1.7 * i as f64).sin()).collect();
        let mut q = vec![0.0; model.nq];
        configuration::integrate(&model, &model.neutral(), &dq, &mut q);
        crba(&model, &mut d, &q);
        let mut minv = crate::linalg::zeros(nv, nv);
        inverse(&mut d.tree, &d.M, &mut minv).unwrap();
        for r in 0..nv {
            for c in 0..nv {
                let e: f64 = (0..nv).map(|k| d.M[(r, k)] * minv[(k, c)]).sum();
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((e - want).abs() < 1e-10, "(M M⁻¹)[{r}, {c}] = {e}");
            }
        }
        for rows in [nv, 5] {
            let a = crate::linalg::Mat::from_fn(rows, nv, |i, j| ((i * nv + j) as f64 * 0.37).sin());
            let mut out = crate::linalg::zeros(rows, nv);
            times_tree_sparse(&d.tree, &a, &d.M, 2.0, &mut out);
            for i in 0..rows {
                for j in 0..nv {
                    let e: f64 = (0..nv).map(|k| 2.0 * a[(i, k)] * d.M[(k, j)]).sum();
                    assert!((out[(i, j)] - e).abs() < 1e-10, "row {i} col {j}");
                }
            }
        }
    }
}
