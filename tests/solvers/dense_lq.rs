//! Dense linear-algebra helpers of the risk-sensitive references
//! (`risk_lq`, `risk_ral2021`): random matrices, conversions, block
//! assembly, comparisons, and the time-varying LQ problem built from plain
//! matrices.
#![allow(non_snake_case, dead_code)]

use std::sync::Arc;

use crocus::action::toy::{Lqr, QuadraticCost};
use crocus::linalg::Mat;
use crocus::problem::ShootingProblem;
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

pub type M = DMatrix<f64>;
pub type V = DVector<f64>;

pub fn rand_mat(rng: &mut ChaCha8Rng, r: usize, c: usize, scale: f64) -> M {
    M::from_fn(r, c, |_, _| scale * (2.0 * rng.random::<f64>() - 1.0))
}

/// `scale (AAᵀ/n + 0.2 I)`, `A` uniform in `[−1, 1]`.
pub fn rand_pd(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> M {
    let a = rand_mat(rng, n, n, 1.0);
    (&a * a.transpose() / n as f64 + M::identity(n, n) * 0.2) * scale
}

pub fn rand_vec(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> V {
    V::from_fn(n, |_, _| scale * (2.0 * rng.random::<f64>() - 1.0))
}

pub fn to_mat(a: &M) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

pub fn to_dm(a: &Mat<f64>) -> M {
    M::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

pub fn inv(a: &M) -> M {
    a.clone().try_inverse().expect("invertible")
}

pub fn blockdiag(a: &M, b: &M) -> M {
    let mut out = M::zeros(a.nrows() + b.nrows(), a.ncols() + b.ncols());
    out.view_mut((0, 0), a.shape()).copy_from(a);
    out.view_mut(a.shape(), b.shape()).copy_from(b);
    out
}

/// `[a b; c d]`.
pub fn stack2(a: &M, b: &M, c: &M, d: &M) -> M {
    let (r1, c1) = a.shape();
    let (r2, c2) = d.shape();
    let mut out = M::zeros(r1 + r2, c1 + c2);
    out.view_mut((0, 0), (r1, c1)).copy_from(a);
    out.view_mut((0, c1), (r1, c2)).copy_from(b);
    out.view_mut((r1, 0), (r2, c1)).copy_from(c);
    out.view_mut((r1, c1), (r2, c2)).copy_from(d);
    out
}

/// `|a − b| ≤ tol · max(|a|, |b|, 1)`.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

pub fn assert_mat(what: &str, a: &M, b: &M, tol: f64) {
    assert_eq!(a.shape(), b.shape(), "{what}: shapes");
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            assert!(
                close(a[(i, j)], b[(i, j)], tol),
                "{what}[{i},{j}]: {} vs {} (diff {:e})\n{a}\n{b}",
                a[(i, j)],
                b[(i, j)],
                a[(i, j)] - b[(i, j)]
            );
        }
    }
}

/// The matrices of a time-varying LQ problem: dynamics
/// `x' = A x + B u + f`, running cost `½xᵀQx + xᵀNu + ½uᵀRu + qᵀx + rᵀu`,
/// terminal `½xᵀQ_T x + q_Tᵀx`, start `x0`.
pub struct LqMatrices<'a> {
    pub A: &'a [M],
    pub B: &'a [M],
    /// `None`: no drift.
    pub f: Option<&'a [V]>,
    pub Q: &'a [M],
    pub R: &'a [M],
    pub N: &'a [M],
    pub q: &'a [V],
    pub r: &'a [V],
    pub QT: &'a M,
    pub qT: &'a V,
    pub x0: &'a V,
}

/// The shooting problem of `lq` with crocus's toy `Lqr` models.
pub fn lq_problem(lq: LqMatrices<'_>) -> ShootingProblem {
    let (n, m) = (lq.QT.nrows(), lq.R[0].nrows());
    let running: Vec<Arc<Lqr>> = (0..lq.A.len())
        .map(|t| {
            let cost = QuadraticCost::new(
                to_mat(&lq.Q[t]),
                to_mat(&lq.R[t]),
                to_mat(&lq.N[t]),
                lq.q[t].as_slice().to_vec(),
                lq.r[t].as_slice().to_vec(),
            )
            .unwrap();
            let f = lq.f.map_or_else(|| vec![0.0; n], |f| f[t].as_slice().to_vec());
            Arc::new(Lqr::new(to_mat(&lq.A[t]), to_mat(&lq.B[t]), f, cost).unwrap())
        })
        .collect();
    let cost = QuadraticCost::new(
        to_mat(lq.QT),
        to_mat(&M::identity(m, m)),
        to_mat(&M::zeros(n, m)),
        lq.qT.as_slice().to_vec(),
        vec![0.0; m],
    )
    .unwrap();
    let terminal = Arc::new(Lqr::new(to_mat(&M::identity(n, n)), to_mat(&M::zeros(n, m)), vec![0.0; n], cost).unwrap());
    ShootingProblem::new(lq.x0.as_slice().to_vec(), running, terminal).unwrap()
}
