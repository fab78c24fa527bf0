//! The one place where crocus talks to faer.
//!
//! Every matrix sized by `nv`, `ndx` or `nu` is a [`Mat`] (column-major, heap
//! allocated once at setup). Vectors are plain `[f64]` slices. The kernels here
//! never allocate and always run sequentially (`Par::Seq`): parallelism in
//! crocus is over knots, never inside one product.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::linalg::matmul::matmul;
use faer::reborrow::ReborrowMut;
use faer::{Accum, ColMut, ColRef, Par};

pub use mat::Mat;
pub use view::{MatMut, MatRef};

pub(crate) mod cpu;
mod lower_product;
mod mat;
pub(crate) mod small;
mod view;

/// Whether a kernel overwrites its destination or accumulates into it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// `dst = alpha·A·B`
    Set,
    /// `dst += alpha·A·B`
    Add,
}

impl Op {
    #[inline]
    fn accum(self) -> Accum {
        match self {
            Op::Set => Accum::Replace,
            Op::Add => Accum::Add,
        }
    }
}

/// A zero matrix of shape `nrows × ncols`.
#[inline]
pub fn zeros(nrows: usize, ncols: usize) -> Mat<f64> {
    Mat::zeros(nrows, ncols)
}

/// The identity matrix of size `n`.
#[inline]
pub fn identity(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

/// `dst (op)= alpha · lhs · rhs`. Transposes are free: pass `a.transpose()`.
#[inline]
pub fn gemm(dst: MatMut<'_, f64>, op: Op, lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>, alpha: f64) {
    matmul(dst.faer(), op.accum(), lhs.faer(), rhs.faer(), alpha, Par::Seq);
}

/// `y += A x` for a symmetric `A` of which only the lower triangle is read.
pub fn symv_lower(y: &mut [f64], a: MatRef<'_, f64>, x: &[f64]) {
    let n = a.nrows();
    assert!(a.ncols() == n && x.len() == n && y.len() == n, "symv_lower: shapes");
    for j in 0..n {
        let col = &col_slice(a, j)[j..];
        let xj = x[j];
        y[j] += col[0] * xj;
        let mut acc = 0.0;
        for (k, &aij) in col.iter().enumerate().skip(1) {
            y[j + k] += aij * xj;
            acc += aij * x[j + k];
        }
        y[j] += acc;
    }
}

/// `dst (op)= alpha · lhs · rhs` on the lower triangle of `dst` only (diagonal
/// included), for products known to be symmetric; the strict upper triangle is
/// left untouched.
#[inline]
pub fn gemm_lower(dst: MatMut<'_, f64>, op: Op, lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>, alpha: f64) {
    lower_product::lower_product(dst, op, lhs, rhs, alpha);
}

/// [`gemm_lower`] by the library's triangular product (the fallback of
/// [`lower_product`](lower_product::lower_product)).
fn gemm_lower_faer(dst: MatMut<'_, f64>, op: Op, lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>, alpha: f64) {
    use faer::linalg::matmul::triangular::{matmul as tri, BlockStructure};
    tri(
        dst.faer(),
        BlockStructure::TriangularLower,
        op.accum(),
        lhs.faer(),
        BlockStructure::Rectangular,
        rhs.faer(),
        BlockStructure::Rectangular,
        alpha,
        Par::Seq,
    );
}

/// Copies the strict lower triangle of a square matrix onto its upper triangle.
///
/// Column-major views go by tiles of 8 columns: the strict upper part of
/// column `i` is row `i` of the lower triangle, read with unit stride down
/// the columns `j < i` of the tile (no bounds checks in the inner loop).
pub fn mirror_lower(a: MatMut<'_, f64>) {
    let mut a = a.faer();
    let n = a.nrows();
    assert_eq!(n, a.ncols());
    if n < 2 {
        return;
    }
    let cs = a.col_stride();
    if a.row_stride() != 1 || cs < n as isize {
        for j in 0..n {
            for i in (j + 1)..n {
                a[(j, i)] = a[(i, j)];
            }
        }
        return;
    }
    let cs = cs as usize;
    let ptr = a.as_ptr_mut();
    const TILE: usize = 8;
    // Tile of source columns j0..j1: writes the entries (j, i), j0 ≤ j < j1, i > j.
    let mut j0 = 0;
    while j0 < n {
        let j1 = (j0 + TILE).min(n);
        for i in (j0 + 1)..n {
            let jmax = j1.min(i);
            for j in j0..jmax {
                // SAFETY: i, j < n, the view is n × n with unit row stride and
                // column stride cs ≥ n; (j, i) is strictly upper, (i, j)
                // strictly lower, so source and destination never alias.
                unsafe {
                    *ptr.add(j + i * cs) = *ptr.add(i + j * cs);
                }
            }
        }
        j0 = j1;
    }
}

/// `dst := srcᵀ` (`dst` column-major, `m × n` for `src` `n × m`), by
/// tiles of 8 columns of `src`, without bounds checks in the inner loop.
pub fn copy_transpose(dst: MatMut<'_, f64>, src: MatRef<'_, f64>) {
    let (mut dst, src) = (dst.faer(), src.faer());
    let (m, n) = (dst.nrows(), dst.ncols());
    assert!(src.nrows() == n && src.ncols() == m);
    let (dcs, scs) = (dst.col_stride(), src.col_stride());
    // The unchecked path needs unit row strides and column strides that
    // cover the rows (so that the columns are disjoint).
    if dst.row_stride() != 1 || src.row_stride() != 1 || dcs < m as isize || scs < n as isize {
        for j in 0..n {
            for i in 0..m {
                dst[(i, j)] = src[(j, i)];
            }
        }
        return;
    }
    let (dcs, scs) = (dcs as usize, scs as usize);
    let (d, s) = (dst.as_ptr_mut(), src.as_ptr());
    const TILE: usize = 8;
    let mut i0 = 0;
    while i0 < m {
        let i1 = (i0 + TILE).min(m);
        for j in 0..n {
            for i in i0..i1 {
                // SAFETY: i < m, j < n, both views have unit row stride and
                // column strides covering their rows; dst and src are
                // distinct borrows.
                unsafe {
                    *d.add(i + j * dcs) = *s.add(j + i * scs);
                }
            }
        }
        i0 = i1;
    }
}

/// `dst (op)= alpha · a · x` for a vector `x`.
#[inline]
pub fn gemv(dst: &mut [f64], op: Op, a: MatRef<'_, f64>, x: &[f64], alpha: f64) {
    let dst = ColMut::from_slice_mut(dst);
    let x = ColRef::from_slice(x);
    matmul(dst, op.accum(), a.faer(), x, alpha, Par::Seq);
}

/// `dst (op)= alpha · aᵀ · x` for a vector `x`.
#[inline]
pub fn gemv_t(dst: &mut [f64], op: Op, a: MatRef<'_, f64>, x: &[f64], alpha: f64) {
    gemv(dst, op, a.transpose(), x, alpha);
}

/// Dot product of two slices of equal length (eight independent partial
/// sums, so that the loop vectorises and is not bound by the add latency).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

/// `xᵀ A y`, column by column (`Σ_j y_j · A[:, j]ᵀx`).
#[inline]
pub fn quad_form(x: &[f64], a: &Mat<f64>, y: &[f64]) -> f64 {
    debug_assert_eq!((a.nrows(), a.ncols()), (x.len(), y.len()));
    let mut s = 0.0;
    for (j, &yj) in y.iter().enumerate() {
        s += dot(a.col_as_slice(j), x) * yj;
    }
    s
}

/// `xᵀ A x` for a symmetric `A` of which only the lower triangle is read.
#[inline]
pub fn quad_form_lower(a: MatRef<'_, f64>, x: &[f64]) -> f64 {
    debug_assert_eq!((a.nrows(), a.ncols()), (x.len(), x.len()));
    let mut diag = 0.0;
    let mut off = 0.0;
    for (j, &xj) in x.iter().enumerate() {
        let col = &col_slice(a, j)[j..];
        diag += col[0] * xj * xj;
        off += dot(&col[1..], &x[j + 1..]) * xj;
    }
    diag + 2.0 * off
}

/// Infinity norm of a slice (NaN propagates).
#[inline]
pub fn norm_inf(a: &[f64]) -> f64 {
    let mut m: f64 = 0.0;
    for &v in a {
        if v.is_nan() {
            return f64::NAN;
        }
        m = m.max(v.abs());
    }
    m
}

/// Whether every entry of a slice is finite: an integer test on the exponent
/// bits, without early exit, so that the loop vectorises.
#[inline]
pub fn slice_finite(v: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    let mut bad = 0u64;
    for x in v {
        bad |= ((x.to_bits() & EXP) == EXP) as u64;
    }
    bad == 0
}

/// Whether every entry of an owned matrix is finite (fast path: contiguous columns).
pub fn mat_finite(a: &Mat<f64>) -> bool {
    (0..a.ncols()).fold(true, |ok, j| ok & slice_finite(a.col_as_slice(j)))
}

/// Whether every entry of a matrix is finite.
pub fn all_finite(a: MatRef<'_, f64>) -> bool {
    let a = a.faer();
    let mut ok = true;
    for j in 0..a.ncols() {
        let c = a.col(j);
        match c.try_as_col_major() {
            Some(c) => ok &= slice_finite(c.as_slice()),
            None => ok &= (0..a.nrows()).all(|i| c[i].is_finite()),
        }
    }
    ok
}

/// Copies `src` into `dst` (shapes must agree): column by column with
/// `memcpy` when both are column-major (faer's generic `copy_from` costs
/// several times more on the small matrices of a knot).
#[inline]
pub fn copy(dst: MatMut<'_, f64>, src: MatRef<'_, f64>) {
    assert!(dst.nrows() == src.nrows() && dst.ncols() == src.ncols());
    // A transposed view on one side: the tiled transposition.
    if src.nrows() > 1 && src.ncols() > 1 {
        if dst.row_stride() == 1 && src.col_stride() == 1 && src.row_stride() != 1 {
            copy_transpose(dst, src.transpose());
            return;
        }
        if src.row_stride() == 1 && dst.col_stride() == 1 && dst.row_stride() != 1 {
            copy_transpose(dst.transpose_mut(), src);
            return;
        }
    }
    let (mut dst, src) = (dst.faer(), src.faer());
    for j in 0..src.ncols() {
        match (
            src.col(j).try_as_col_major(),
            dst.rb_mut().col_mut(j).try_as_col_major_mut(),
        ) {
            (Some(s), Some(d)) => d.as_slice_mut().copy_from_slice(s.as_slice()),
            _ => {
                dst.copy_from(src);
                return;
            }
        }
    }
}

/// Column `j` of a column-major view as a slice.
#[inline]
pub fn col_slice(a: MatRef<'_, f64>, j: usize) -> &[f64] {
    a.col_as_slice(j)
}

/// Column `j` of a column-major view as a mutable slice.
#[inline]
pub fn col_slice_mut(a: MatMut<'_, f64>, j: usize) -> &mut [f64] {
    a.col_as_slice_mut(j)
}

/// Adds `s` to every diagonal entry of a square matrix.
#[inline]
pub fn add_diagonal(mut a: MatMut<'_, f64>, s: f64) {
    for i in 0..a.nrows().min(a.ncols()) {
        a[(i, i)] += s;
    }
}

/// Replaces a square matrix by its symmetric part `½(A + Aᵀ)`.
pub fn symmetrize(mut a: MatMut<'_, f64>) {
    let n = a.nrows();
    for j in 0..n {
        for i in (j + 1)..n {
            let m = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = m;
            a[(j, i)] = m;
        }
    }
}

/// A factor `F` of a symmetric positive semi-definite `A`, `F Fᵀ = A` (`F`
/// lower triangular, `n × n`; only the lower triangle of `A` is read):
/// Cholesky in which a pivot `≤ rel_tol · maxᵢ Aᵢᵢ` is a direction without
/// variance, whose column of `F` is zero. Without such pivots `F` is the
/// Cholesky factor. The covariances of the estimators are semi-definite
/// whenever a direction is known exactly (no initial uncertainty, noise on
/// some coordinates only).
pub fn psd_factor(mut f: MatMut<'_, f64>, a: MatRef<'_, f64>, rel_tol: f64) {
    let n = a.nrows();
    let floor = rel_tol * (0..n).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
    // Positive definite with every pivot above the floor (the usual case):
    // the blocked Cholesky gives the same factor.
    copy(f.rb_mut(), a);
    if small::cholesky_in_place(f.rb_mut()).is_ok() && (0..n).all(|j| f[(j, j)] * f[(j, j)] > floor) {
        for j in 1..n {
            for i in 0..j {
                f[(i, j)] = 0.0;
            }
        }
        return;
    }
    for j in 0..n {
        for i in 0..j {
            f[(i, j)] = 0.0;
        }
        let d = a[(j, j)] - (0..j).map(|k| f[(j, k)] * f[(j, k)]).sum::<f64>();
        if d <= floor || d <= 0.0 {
            for i in j..n {
                f[(i, j)] = 0.0;
            }
            continue;
        }
        let r = d.sqrt();
        f[(j, j)] = r;
        for i in j + 1..n {
            let v = a[(i, j)] - (0..j).map(|k| f[(i, k)] * f[(j, k)]).sum::<f64>();
            f[(i, j)] = v / r;
        }
    }
}

/// Fills a matrix with zeros.
#[inline]
pub fn fill_zero(mut a: MatMut<'_, f64>) {
    a.fill(0.0);
}

/// A preallocated Cholesky factorisation `A = L Lᵀ` of a symmetric
/// positive-definite matrix, factorised and solved in place without allocation.
pub struct Cholesky {
    l: Mat<f64>,
    stack: MemBuffer,
}

impl Clone for Cholesky {
    /// The same factor, with a scratch of its own.
    fn clone(&self) -> Self {
        let n = self.l.ncols();
        let mut c = Self::with_panel(n, self.l.nrows() - n);
        c.l.copy_from(&self.l);
        c
    }
}

impl std::fmt::Debug for Cholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cholesky")
            .field("dim", &self.l.ncols())
            .finish_non_exhaustive()
    }
}

/// The factorisation met a non-positive pivot: the matrix is not positive definite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotPositiveDefinite {
    /// Index of the failing pivot.
    pub pivot: usize,
}

/// The largest factor solved by the substitutions of [`small`] rather than
/// the library's blocked solves.
const SMALL: usize = 64;

impl Cholesky {
    /// Workspace for matrices of size `n`.
    pub fn new(n: usize) -> Self {
        Self::with_panel(n, 0)
    }

    /// Workspace for matrices of size `n` with a panel of `m` rows below
    /// the factor ([`Self::storage_and_panel_mut`]): [`Self::factor_in_place`] then also
    /// solves `X Lᵀ = B` for the `m × n` matrix `B` written there.
    pub fn with_panel(n: usize, m: usize) -> Self {
        // The factorisation itself needs no scratch (`small`); the solves do.
        let req = llt::solve::solve_in_place_scratch::<f64>(n, n.max(1), Par::Seq);
        Self {
            l: Mat::zeros(n + m, n),
            stack: MemBuffer::new(req),
        }
    }

    /// Size of the factorised matrix.
    pub fn dim(&self) -> usize {
        self.l.ncols()
    }

    /// The square factor.
    #[inline]
    fn sq(&self) -> MatRef<'_, f64> {
        let n = self.l.ncols();
        self.l.as_ref().submatrix(0, 0, n, n)
    }

    /// Factorises `a` (only its lower triangle is read; the panel is not touched).
    pub fn factor(&mut self, a: MatRef<'_, f64>) -> Result<(), NotPositiveDefinite> {
        let mut sq = self.storage_mut();
        copy(sq.rb_mut(), a);
        small::cholesky_in_place(sq).map_err(|pivot| NotPositiveDefinite { pivot })
    }

    /// The factor's storage, to write the matrix to factorise into
    /// ([`Self::factor_in_place`]) without a copy (its lower triangle).
    pub fn storage_mut(&mut self) -> MatMut<'_, f64> {
        let n = self.l.ncols();
        self.l.as_mut().submatrix_mut(0, 0, n, n)
    }

    /// The factor's storage and the panel below it (`m × n`: `B` before
    /// [`Self::factor_in_place`], `B L⁻ᵀ` after), to write both.
    pub fn storage_and_panel_mut(&mut self) -> (MatMut<'_, f64>, MatMut<'_, f64>) {
        let n = self.l.ncols();
        let (top, bottom) = self.l.as_mut().split_at_row_mut(n);
        (top, bottom)
    }

    /// The panel (`B L⁻ᵀ` after [`Self::factor_in_place`]).
    pub fn panel(&self) -> MatRef<'_, f64> {
        let n = self.l.ncols();
        let m = self.l.nrows() - n;
        self.l.as_ref().submatrix(n, 0, m, n)
    }

    /// Factorises the matrix written into [`Self::storage_mut`], and with a
    /// panel solves `X Lᵀ = B` for the `B` written into the panel,
    /// in the same column updates.
    pub fn factor_in_place(&mut self) -> Result<(), NotPositiveDefinite> {
        small::cholesky_in_place(self.l.as_mut()).map_err(|pivot| NotPositiveDefinite { pivot })
    }

    /// `B := B A⁻¹ = B L⁻ᵀ L⁻¹` in place (`b` is `m × n`, column-major).
    pub fn solve_right_in_place(&self, mut b: MatMut<'_, f64>) {
        small::solve_right_lower_transpose(b.rb_mut(), self.sq());
        small::solve_right_lower(b, self.sq());
    }

    /// `B := B L⁻ᵀ` in place (`b` is `m × n`, column-major).
    pub fn solve_right_lower_transpose_in_place(&self, b: MatMut<'_, f64>) {
        small::solve_right_lower_transpose(b, self.sq());
    }

    /// `B := B L⁻¹` in place (`b` is `m × n`, column-major).
    pub fn solve_right_lower_in_place(&self, b: MatMut<'_, f64>) {
        small::solve_right_lower(b, self.sq());
    }

    /// Solves `A X = B` in place (`b` holds B on entry and X on exit).
    pub fn solve_in_place(&mut self, b: MatMut<'_, f64>) {
        if self.l.ncols() == 0 {
            return;
        }
        let n = self.l.ncols();
        let stack = MemStack::new(&mut self.stack);
        llt::solve::solve_in_place(self.l.as_ref().submatrix(0, 0, n, n).faer(), b.faer(), Par::Seq, stack);
    }

    /// The factor `L` (lower triangle; the strict upper triangle is not
    /// meaningful).
    pub fn lower(&self) -> MatRef<'_, f64> {
        self.sq()
    }

    /// Solves `L X = B` in place (forward substitution with the factor).
    pub fn solve_lower_in_place(&self, b: MatMut<'_, f64>) {
        if self.l.ncols() == 0 {
            return;
        }
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(self.sq().faer(), b.faer(), Par::Seq);
    }

    /// Solves `L x = b` in place for a vector.
    pub fn solve_lower_vec_in_place(&self, b: &mut [f64]) {
        if self.l.ncols() <= SMALL {
            small::solve_lower_vec(self.sq(), b);
            return;
        }
        self.solve_lower_in_place(MatMut::from_column_mut(b));
    }

    /// `log det A = 2 Σ log Lᵢᵢ` for `A = I + E`, accurate also when `E` is
    /// tiny: with `δᵢ = Lᵢᵢ² − 1 = Eᵢᵢ − Σ_{k<i} Lᵢₖ²` (from the diagonal of
    /// `E` and the off-diagonal entries of `L`, both small and exact to
    /// rounding), `log det A = Σ log1p(δᵢ)`. `e_diag` holds the diagonal of
    /// `E` on entry and the `δᵢ` on exit (accumulated column by column of
    /// `L`, contiguous in memory).
    pub fn log_det_identity_plus(&self, e_diag: &mut [f64]) -> f64 {
        let n = self.l.ncols();
        let d = &mut e_diag[..n];
        for k in 0..n {
            let col = &self.l.col_as_slice(k)[k + 1..n];
            for (di, lik) in d[k + 1..].iter_mut().zip(col) {
                *di -= lik * lik;
            }
        }
        d.iter().map(|di| di.ln_1p()).sum()
    }

    /// Solves `A x = b` in place for a vector.
    pub fn solve_vec_in_place(&mut self, b: &mut [f64]) {
        if self.l.ncols() == 0 {
            return;
        }
        if self.l.ncols() <= SMALL {
            small::solve_lower_vec(self.sq(), b);
            small::solve_lower_t_vec(self.sq(), b);
            return;
        }
        let n = self.l.ncols();
        let stack = MemStack::new(&mut self.stack);
        let b = ColMut::from_slice_mut(b);
        llt::solve::solve_in_place(
            self.l.as_ref().submatrix(0, 0, n, n).faer(),
            b.as_mat_mut(),
            Par::Seq,
            stack,
        );
    }
}

/// Gives the calling thread (and, if `pool`, every thread of the current
/// rayon pool) the per-thread packing buffers that faer's larger matrix
/// products allocate on first use, by running one such product there. Called
/// once at setup so that no later evaluation allocates.
pub fn warm_up_threads(pool: bool) {
    fn one() {
        let a = zeros(96, 96);
        let mut c = zeros(96, 96);
        gemm(c.as_mut(), Op::Set, a.as_ref(), a.as_ref(), 1.0);
    }
    one();
    if pool {
        rayon::broadcast(|_| one());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_and_reports_indefinite() {
        let mut a = zeros(3, 3);
        let vals = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        for i in 0..3 {
            for j in 0..3 {
                a[(i, j)] = vals[i][j];
            }
        }
        let mut c = Cholesky::new(3);
        c.factor(a.as_ref()).unwrap();
        let mut b = [1.0, 2.0, 3.0];
        c.solve_vec_in_place(&mut b);
        let mut r = [0.0; 3];
        gemv(&mut r, Op::Set, a.as_ref(), &b, 1.0);
        for (ri, bi) in r.iter().zip([1.0, 2.0, 3.0]) {
            assert!((ri - bi).abs() < 1e-14);
        }
        a[(2, 2)] = -1.0;
        assert!(c.factor(a.as_ref()).is_err());
    }

    /// Both paths of `psd_factor`: a positive-definite matrix (the Cholesky
    /// factor) and a semi-definite one of rank 2 in 4 (a zero column per
    /// exact direction); in both `FFᵀ = A` and `F` is lower triangular.
    #[test]
    fn psd_factor_definite_and_semidefinite() {
        let g = [[1.0, 0.3], [-0.5, 2.0], [0.7, 0.1], [0.2, -1.1]];
        let mut low = zeros(4, 2);
        for i in 0..4 {
            for j in 0..2 {
                low[(i, j)] = g[i][j];
            }
        }
        let mut semi = zeros(4, 4);
        gemm(semi.as_mut(), Op::Set, low.as_ref(), low.transpose(), 1.0);
        let mut def = semi.clone();
        add_diagonal(def.as_mut(), 0.5);
        for (a, rank) in [(def, 4), (semi, 2)] {
            let mut f = zeros(4, 4);
            f.fill(7.0);
            psd_factor(f.as_mut(), a.as_ref(), 1e-13);
            let mut fft = zeros(4, 4);
            gemm(fft.as_mut(), Op::Set, f.as_ref(), f.transpose(), 1.0);
            for i in 0..4 {
                for j in 0..4 {
                    assert!((fft[(i, j)] - a[(i, j)]).abs() < 1e-13, "rank {rank}: ({i}, {j})");
                    if j > i {
                        assert_eq!(f[(i, j)], 0.0);
                    }
                }
            }
            let nonzero = (0..4).filter(|&j| f[(j, j)] != 0.0).count();
            assert_eq!(nonzero, rank);
        }
    }

    /// `symv_lower` reads the lower triangle only and equals the product
    /// with the mirrored matrix.
    #[test]
    fn symv_lower_is_the_symmetric_product() {
        let n = 5;
        let mut a = zeros(n, n);
        for j in 0..n {
            for i in 0..n {
                a[(i, j)] = if i >= j { (1 + i + 2 * j) as f64 * 0.1 } else { f64::NAN };
            }
        }
        let mut full = a.clone();
        mirror_lower(full.as_mut());
        let x: Vec<f64> = (0..n).map(|i| 1.0 - 0.3 * i as f64).collect();
        let mut y = vec![0.5; n];
        symv_lower(&mut y, a.as_ref(), &x);
        let mut z = vec![0.5; n];
        gemv(&mut z, Op::Add, full.as_ref(), &x, 1.0);
        for (a, b) in y.iter().zip(&z) {
            assert!((a - b).abs() < 1e-14, "{y:?} vs {z:?}");
        }
    }

    #[test]
    fn symmetrize_and_quad_form() {
        let mut a = zeros(2, 2);
        a[(0, 1)] = 2.0;
        symmetrize(a.as_mut());
        assert_eq!(a[(1, 0)], 1.0);
        assert_eq!(quad_form(&[1.0, 2.0], &a, &[3.0, 4.0]), 1.0 * 4.0 + 2.0 * 3.0);
    }

    #[test]
    fn mirror_and_transposed_copies_on_views() {
        // 19 × 19 (more than two tiles, a partial one) inside a larger matrix.
        let big = Mat::from_fn(23, 21, |i, j| (i * 31 + j * 7) as f64);
        let mut a = big.clone();
        mirror_lower(a.as_mut().submatrix_mut(2, 1, 19, 19));
        for j in 0..19 {
            for i in 0..19 {
                let want = if i >= j {
                    big[(2 + i, 1 + j)]
                } else {
                    big[(2 + j, 1 + i)]
                };
                assert_eq!(a[(2 + i, 1 + j)], want);
            }
        }
        // dst := srcᵀ, and copies from and into transposed views.
        let src = big.as_ref().submatrix(1, 2, 11, 17);
        let mut d = zeros(17, 11);
        copy_transpose(d.as_mut(), src);
        let mut e = zeros(17, 11);
        copy(e.as_mut(), src.transpose());
        let mut f = zeros(11, 17);
        copy(f.as_mut().transpose_mut(), d.as_ref());
        for j in 0..11 {
            for i in 0..17 {
                assert_eq!(d[(i, j)], src[(j, i)]);
                assert_eq!(e[(i, j)], src[(j, i)]);
                assert_eq!(f[(j, i)], src[(j, i)]);
            }
        }
    }
}
