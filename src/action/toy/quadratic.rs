//! `ℓ(x, u) = ½ xᵀQx + ½ uᵀRu + xᵀNu + qᵀx + rᵀu`.
#![allow(non_snake_case)]

use super::{check_len, check_shape, SplitMix, ToyModelError};
use crate::linalg::{dot, gemv, gemv_t, quad_form, zeros, Mat, Op};

/// A quadratic cost with cross term; its terminal form drops every `u` term.
#[derive(Clone, Debug)]
pub struct QuadraticCost {
    /// `Q` (`n × n`).
    pub Q: Mat<f64>,
    /// `R` (`nu × nu`).
    pub R: Mat<f64>,
    /// `N` (`n × nu`).
    pub N: Mat<f64>,
    /// `q` (length `n`).
    pub q: Vec<f64>,
    /// `r` (length `nu`).
    pub r: Vec<f64>,
}

impl QuadraticCost {
    /// Checks shapes and finiteness for state dimension `n` and control dimension `nu`.
    pub fn new(Q: Mat<f64>, R: Mat<f64>, N: Mat<f64>, q: Vec<f64>, r: Vec<f64>) -> Result<Self, ToyModelError> {
        let n = Q.nrows();
        let nu = R.nrows();
        check_shape("Q", &Q, n, n)?;
        check_shape("R", &R, nu, nu)?;
        check_shape("N", &N, n, nu)?;
        check_len("q", &q, n)?;
        check_len("r", &r, nu)?;
        Ok(Self { Q, R, N, q, r })
    }

    /// A random cost whose Hessian `[Q N; Nᵀ R]` is positive definite, reproducible from `seed`.
    pub fn random(n: usize, nu: usize, seed: u64) -> Self {
        Self::random_with(n, nu, &mut SplitMix::new(seed))
    }

    pub(crate) fn random_with(n: usize, nu: usize, rng: &mut SplitMix) -> Self {
        let m = n + nu;
        let mut g = zeros(m, m);
        for j in 0..m {
            for i in 0..m {
                g[(i, j)] = rng.next();
            }
        }
        let mut h = zeros(m, m);
        crate::linalg::gemm(h.as_mut(), Op::Set, g.transpose(), g.as_ref(), 1.0 / m as f64);
        crate::linalg::add_diagonal(h.as_mut(), 0.1);
        let Q = Mat::from_fn(n, n, |i, j| h[(i, j)]);
        let R = Mat::from_fn(nu, nu, |i, j| h[(n + i, n + j)]);
        let N = Mat::from_fn(n, nu, |i, j| h[(i, n + j)]);
        let q = (0..n).map(|_| rng.next()).collect();
        let r = (0..nu).map(|_| rng.next()).collect();
        Self { Q, R, N, q, r }
    }

    /// State dimension.
    pub fn n(&self) -> usize {
        self.Q.nrows()
    }
    /// Control dimension.
    pub fn nu(&self) -> usize {
        self.R.nrows()
    }

    /// Scratch for [`QuadraticCost::value_with`].
    pub fn scratch(&self) -> QuadraticScratch {
        QuadraticScratch {
            tx: vec![0.0; self.n()],
            tu: vec![0.0; self.nu()],
        }
    }

    /// The running cost at `(x, u)` without allocating:
    /// `xᵀ(½Qx + Nu + q) + uᵀ(½Ru + r)`.
    pub fn value_with(&self, s: &mut QuadraticScratch, x: &[f64], u: &[f64]) -> f64 {
        s.tx.copy_from_slice(&self.q);
        gemv(&mut s.tx, Op::Add, self.Q.as_ref(), x, 0.5);
        gemv(&mut s.tx, Op::Add, self.N.as_ref(), u, 1.0);
        s.tu.copy_from_slice(&self.r);
        gemv(&mut s.tu, Op::Add, self.R.as_ref(), u, 0.5);
        dot(x, &s.tx) + dot(u, &s.tu)
    }

    /// The terminal cost at `x` without allocating: `xᵀ(½Qx + q)`.
    pub fn value_terminal_with(&self, s: &mut QuadraticScratch, x: &[f64]) -> f64 {
        s.tx.copy_from_slice(&self.q);
        gemv(&mut s.tx, Op::Add, self.Q.as_ref(), x, 0.5);
        dot(x, &s.tx)
    }

    /// The running cost at `(x, u)`.
    pub fn value(&self, x: &[f64], u: &[f64]) -> f64 {
        0.5 * quad_form(x, &self.Q, x)
            + 0.5 * quad_form(u, &self.R, u)
            + quad_form(x, &self.N, u)
            + dot(&self.q, x)
            + dot(&self.r, u)
    }

    /// The terminal cost at `x`.
    pub fn value_terminal(&self, x: &[f64]) -> f64 {
        0.5 * quad_form(x, &self.Q, x) + dot(&self.q, x)
    }

    /// Gradients `Lx = Qx + Nu + q`, `Lu = Ru + Nᵀx + r`, Hessians `Lxx = Q`, `Lxu = N`, `Luu = R`
    /// (the Hessians use the symmetric parts of `Q` and `R`).
    #[allow(clippy::too_many_arguments)]
    pub fn derivatives(
        &self,
        x: &[f64],
        u: &[f64],
        lx: &mut [f64],
        lu: &mut [f64],
        lxx: &mut Mat<f64>,
        lxu: &mut Mat<f64>,
        luu: &mut Mat<f64>,
    ) {
        self.gradients(x, u, lx, lu);
        sym_into(lxx, &self.Q);
        lxu.copy_from(&self.N);
        sym_into(luu, &self.R);
    }

    /// The gradients only (the Hessians are constant).
    pub fn gradients(&self, x: &[f64], u: &[f64], lx: &mut [f64], lu: &mut [f64]) {
        lx.copy_from_slice(&self.q);
        sym_gemv(lx, &self.Q, x);
        gemv(lx, Op::Add, self.N.as_ref(), u, 1.0);
        lu.copy_from_slice(&self.r);
        sym_gemv(lu, &self.R, u);
        gemv_t(lu, Op::Add, self.N.as_ref(), x, 1.0);
    }

    /// The terminal gradient only.
    pub fn gradient_terminal(&self, x: &[f64], lx: &mut [f64]) {
        lx.copy_from_slice(&self.q);
        sym_gemv(lx, &self.Q, x);
    }

    /// Terminal gradient and Hessian.
    pub fn derivatives_terminal(&self, x: &[f64], lx: &mut [f64], lxx: &mut Mat<f64>) {
        self.gradient_terminal(x, lx);
        sym_into(lxx, &self.Q);
    }
}

/// Scratch vectors of a [`QuadraticCost`] evaluation.
#[derive(Clone, Debug)]
pub struct QuadraticScratch {
    tx: Vec<f64>,
    tu: Vec<f64>,
}

/// `out = f + A x + B u` (the affine dynamics of the linear toy models).
pub(crate) fn affine_into(out: &mut [f64], f: &[f64], a: &Mat<f64>, x: &[f64], b: &Mat<f64>, u: &[f64]) {
    out.copy_from_slice(f);
    gemv(out, Op::Add, a.as_ref(), x, 1.0);
    gemv(out, Op::Add, b.as_ref(), u, 1.0);
}

/// `y += ½(A + Aᵀ) x`.
fn sym_gemv(y: &mut [f64], a: &Mat<f64>, x: &[f64]) {
    gemv(y, Op::Add, a.as_ref(), x, 0.5);
    gemv_t(y, Op::Add, a.as_ref(), x, 0.5);
}

fn sym_into(dst: &mut Mat<f64>, a: &Mat<f64>) {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            dst[(i, j)] = 0.5 * (a[(i, j)] + a[(j, i)]);
        }
    }
}
