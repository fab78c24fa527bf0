//! Kernels for the small dense matrices of a knot (sizes of tens): the
//! Cholesky factorisation and the triangular solves from the right, on
//! column-major storage, as column updates `x_j −= Σ_k l_k x_k` over
//! contiguous columns (four at a time). At these sizes the library's
//! blocked, recursive versions spend more in dispatch than in arithmetic.
//! Where the CPU has AVX2 and FMA (checked at run time) the same code is
//! compiled for them, with fused multiply-adds.

use super::cpu::has_fma;
use super::{col_slice, col_slice_mut, dot, Op};
use super::{MatMut, MatRef};

/// `y −= a₀x₀ + a₁x₁ + a₂x₂ + a₃x₃` (`FMA`: fused).
#[inline(always)]
fn axpy4<const FMA: bool>(y: &mut [f64], a: [f64; 4], x: [&[f64]; 4]) {
    let n = y.len();
    let (x0, x1, x2, x3) = (&x[0][..n], &x[1][..n], &x[2][..n], &x[3][..n]);
    for i in 0..n {
        let v = if FMA {
            let s = x0[i].mul_add(a[0], x1[i] * a[1]);
            let s = x2[i].mul_add(a[2], s);
            x3[i].mul_add(a[3], s)
        } else {
            x0[i] * a[0] + x1[i] * a[1] + x2[i] * a[2] + x3[i] * a[3]
        };
        y[i] -= v;
    }
}

/// `y −= a x`.
#[inline(always)]
fn axpy1<const FMA: bool>(y: &mut [f64], a: f64, x: &[f64]) {
    let x = &x[..y.len()];
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi = if FMA { (-a).mul_add(*xi, *yi) } else { *yi - a * xi };
    }
}

/// `y −= Σ_k a_k x_k` over the columns `ks` of `x` (rows `r0..`), four at a time.
#[inline(always)]
fn update<const FMA: bool>(
    y: &mut [f64],
    x: MatRef<'_, f64>,
    r0: usize,
    ks: std::ops::Range<usize>,
    coef: impl Fn(usize) -> f64,
) {
    let mut k = ks.start;
    while k + 4 <= ks.end {
        let a = [coef(k), coef(k + 1), coef(k + 2), coef(k + 3)];
        let xs = [
            &col_slice(x, k)[r0..],
            &col_slice(x, k + 1)[r0..],
            &col_slice(x, k + 2)[r0..],
            &col_slice(x, k + 3)[r0..],
        ];
        axpy4::<FMA>(y, a, xs);
        k += 4;
    }
    for k in k..ks.end {
        axpy1::<FMA>(y, coef(k), &col_slice(x, k)[r0..]);
    }
}

#[inline(always)]
fn cholesky_body<const FMA: bool>(mut a: MatMut<'_, f64>) -> Result<(), usize> {
    let n = a.ncols();
    cholesky_columns::<FMA>(&mut a, 0..n)
}

/// The columns `js` of the factorisation, the updates by the columns before
/// `js.start` done: `A[j.., j] −= Σ_{js.start ≤ k < j} L[j.., k] L[j, k]`,
/// then the pivot step.
#[inline(always)]
fn cholesky_columns<const FMA: bool>(a: &mut MatMut<'_, f64>, js: std::ops::Range<usize>) -> Result<(), usize> {
    let j0 = js.start;
    for j in js {
        let (left, right) = a.rb_mut().split_at_col_mut(j);
        let left = left.rb();
        let cj = &mut col_slice_mut(right, 0)[j..];
        update::<FMA>(cj, left, j, j0..j, |k| left[(j, k)]);
        pivot(cj).map_err(|()| j)?;
    }
    Ok(())
}

/// The pivot step of a column `c = A[j.., j]` whose updates are done:
/// `c₀ := √c₀`, `c₁.. := c₁.. / c₀` (an error for a non-positive or
/// non-finite pivot).
#[inline(always)]
fn pivot(cj: &mut [f64]) -> Result<(), ()> {
    let d = cj[0];
    if !d.is_finite() || d <= 0.0 {
        return Err(());
    }
    let r = d.sqrt();
    cj[0] = r;
    let inv = 1.0 / r;
    cj[1..].iter_mut().for_each(|v| *v *= inv);
    Ok(())
}

#[inline(always)]
fn solve_right_lt_body<const FMA: bool>(mut b: MatMut<'_, f64>, l: MatRef<'_, f64>) {
    let n = l.nrows();
    solve_right_lt_columns::<FMA>(&mut b, l, 0..n);
}

/// The columns `js` of `B L⁻ᵀ`, those before `js.start` applied:
/// `b_j = (b_j − Σ_{js.start ≤ k < j} L[j, k] b_k) / L[j, j]`.
#[inline(always)]
fn solve_right_lt_columns<const FMA: bool>(b: &mut MatMut<'_, f64>, l: MatRef<'_, f64>, js: std::ops::Range<usize>) {
    let j0 = js.start;
    for j in js {
        let (left, right) = b.rb_mut().split_at_col_mut(j);
        let left = left.rb();
        let bj = col_slice_mut(right, 0);
        update::<FMA>(bj, left, 0, j0..j, |k| l[(j, k)]);
        let inv = 1.0 / l[(j, j)];
        bj.iter_mut().for_each(|v| *v *= inv);
    }
}

#[inline(always)]
fn solve_right_l_body<const FMA: bool>(mut b: MatMut<'_, f64>, l: MatRef<'_, f64>) {
    let n = l.nrows();
    solve_right_l_columns::<FMA>(&mut b, l, 0..n);
}

/// The columns `js` of `B L⁻¹`, last first, those from `js.end` on applied:
/// `b_j = (b_j − Σ_{j < k < js.end} L[k, j] b_k) / L[j, j]`.
#[inline(always)]
fn solve_right_l_columns<const FMA: bool>(b: &mut MatMut<'_, f64>, l: MatRef<'_, f64>, js: std::ops::Range<usize>) {
    let j1 = js.end;
    for j in js.rev() {
        let (left, right) = b.rb_mut().split_at_col_mut(j + 1);
        let right = right.rb();
        let bj = col_slice_mut(left, j);
        update::<FMA>(bj, right, 0, 0..j1 - j - 1, |k| l[(j + 1 + k, j)]);
        let inv = 1.0 / l[(j, j)];
        bj.iter_mut().for_each(|v| *v *= inv);
    }
}

/// `L x = b` in place by forward substitution over the columns of the
/// column-major factor (`x_j = b_j / L_jj`, then `b_{j+1..} −= x_j L_{j+1.., j}`).
#[inline(always)]
pub(crate) fn solve_lower_vec(l: MatRef<'_, f64>, b: &mut [f64]) {
    let n = l.ncols();
    debug_assert_eq!(b.len(), n);
    for j in 0..n {
        let col = col_slice(l, j);
        let xj = b[j] / col[j];
        b[j] = xj;
        for (bi, li) in b[j + 1..].iter_mut().zip(&col[j + 1..n]) {
            *bi -= xj * li;
        }
    }
}

/// `Lᵀ x = b` in place by back substitution, each step a dot product with a
/// column of `L` below its diagonal (`x_i = (b_i − L_{i+1.., i}·x_{i+1..}) / L_ii`).
#[inline(always)]
pub(crate) fn solve_lower_t_vec(l: MatRef<'_, f64>, b: &mut [f64]) {
    let n = l.ncols();
    debug_assert_eq!(b.len(), n);
    for i in (0..n).rev() {
        let col = col_slice(l, i);
        let s = dot(&col[i + 1..n], &b[i + 1..]);
        b[i] = (b[i] - s) / col[i];
    }
}

/// `y (op)= α A x` for a column-major `A`, as column updates (inlined into
/// its caller, so that a caller compiled for wider vectors gets them; the
/// library's product pays a dispatch per call that costs more than a
/// knot-sized product).
#[inline(always)]
pub(crate) fn gemv_cols(y: &mut [f64], op: Op, a: MatRef<'_, f64>, x: &[f64], alpha: f64) {
    debug_assert_eq!((a.nrows(), a.ncols()), (y.len(), x.len()));
    if op == Op::Set {
        y.fill(0.0);
    }
    update::<false>(y, a, 0, 0..a.ncols(), |j| -alpha * x[j]);
}

/// `y (op)= α Aᵀ x` for a column-major `A`, one dot product per column (as
/// [`gemv_cols`]).
#[inline(always)]
pub(crate) fn gemv_t_cols(y: &mut [f64], op: Op, a: MatRef<'_, f64>, x: &[f64], alpha: f64) {
    debug_assert_eq!((a.ncols(), a.nrows()), (y.len(), x.len()));
    for (j, yj) in y.iter_mut().enumerate() {
        let d = alpha * dot(col_slice(a, j), x);
        *yj = if op == Op::Set { d } else { *yj + d };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn cholesky_fma(mut a: MatMut<'_, f64>) -> Result<(), usize> {
    if a.row_stride() != 1 {
        return cholesky_body::<true>(a);
    }
    // Left-looking by blocks of four columns: the block's update by all the
    // columns before it, `A[j₀.., B] −= L[j₀.., :j₀] L[B, :j₀]ᵀ`, is one
    // product by register tiles (each entry of C loaded and stored once, not
    // once per column of L); the columns inside the block then follow
    // `cholesky_body` with the few columns of the block before them.
    let (m, n) = (a.nrows(), a.ncols());
    let mut j0 = 0;
    while j0 < n {
        let w = (n - j0).min(4);
        if j0 > 0 {
            let (left, right) = a.rb_mut().split_at_col_mut(j0);
            let left = left.rb();
            let x = left.submatrix(j0, 0, m - j0, j0);
            let y = left.submatrix(j0, 0, w, j0).transpose();
            // SAFETY: compiled for AVX2 and FMA; C and X are column-major
            // views of the same rows, Y has j₀ rows and w columns.
            unsafe {
                super::lower_product::lower_tall_avx2(right.submatrix_mut(j0, 0, m - j0, w), Op::Add, x, y, -1.0)
            };
        }
        cholesky_columns::<true>(&mut a, j0..j0 + w)?;
        j0 += w;
    }
    Ok(())
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn solve_right_lt_fma(mut b: MatMut<'_, f64>, l: MatRef<'_, f64>) {
    if b.row_stride() != 1 {
        return solve_right_lt_body::<true>(b, l);
    }
    // By blocks of four columns, as `cholesky_fma`: the block's update by
    // the columns solved before it is one tiled product,
    // `B[:, J] −= B[:, :j₀] L[J, :j₀]ᵀ`.
    let (m, n) = (b.nrows(), l.nrows());
    let mut j0 = 0;
    while j0 < n {
        let w = (n - j0).min(4);
        let (left, right) = b.rb_mut().split_at_col_mut(j0);
        let left = left.rb();
        if j0 > 0 {
            let y = l.submatrix(j0, 0, w, j0).transpose();
            // SAFETY: compiled for AVX2 and FMA; column-major C and X.
            unsafe { super::lower_product::full_avx2(right.submatrix_mut(0, 0, m, w), Op::Add, left, y, -1.0) };
        }
        solve_right_lt_columns::<true>(&mut b, l, j0..j0 + w);
        j0 += w;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn solve_right_l_fma(mut b: MatMut<'_, f64>, l: MatRef<'_, f64>) {
    if b.row_stride() != 1 {
        return solve_right_l_body::<true>(b, l);
    }
    // By blocks of four columns from the last: `B[:, J] −= B[:, j₁..]
    // L[j₁.., J]` in one tiled product, then the block backwards.
    let (m, n) = (b.nrows(), l.nrows());
    let mut j1 = n;
    while j1 > 0 {
        let j0 = j1 - j1.min(4);
        let (left, right) = b.rb_mut().split_at_col_mut(j1);
        if j1 < n {
            let y = l.submatrix(j1, j0, n - j1, j1 - j0);
            // SAFETY: compiled for AVX2 and FMA; column-major C and X.
            unsafe {
                super::lower_product::full_avx2(left.submatrix_mut(0, j0, m, j1 - j0), Op::Add, right.rb(), y, -1.0)
            };
        }
        solve_right_l_columns::<true>(&mut b, l, j0..j1);
        j1 = j0;
    }
}

/// Matrices to bring into the L2 cache a few at a time (hints: no effect on
/// results; nothing on other architectures). A sweep lists the matrices of
/// its next knot and issues them between the stages of the current one, so
/// that the loads overlap with the arithmetic instead of stalling it.
pub(crate) struct Prefetch {
    items: [(*const f64, usize, usize, isize); 12],
    len: usize,
    next: usize,
}

impl Prefetch {
    pub(crate) fn new() -> Self {
        Self {
            items: [(std::ptr::null(), 0, 0, 0); 12],
            len: 0,
            next: 0,
        }
    }

    /// Adds `a` to the list (ignored beyond 12 matrices).
    #[inline]
    pub(crate) fn push(&mut self, a: MatRef<'_, f64>) {
        if self.len < self.items.len() {
            self.items[self.len] = (a.as_ptr(), a.nrows(), a.ncols(), a.col_stride());
            self.len += 1;
        }
    }

    /// Issues the next `k` matrices of the list.
    #[inline]
    pub(crate) fn issue(&mut self, k: usize) {
        let end = (self.next + k).min(self.len);
        for &(p, m, n, cs) in &self.items[self.next..end] {
            prefetch_raw(p, m, n, cs);
        }
        self.next = end;
    }
}

#[inline]
#[allow(unused_variables)]
fn prefetch_raw(p: *const f64, m: usize, n: usize, cs: isize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T1};
        if m == 0 {
            return;
        }
        for j in 0..n {
            // A prefetch is a hint and never faults, whatever the address
            // (wrapping arithmetic: no pointer is dereferenced).
            let col = p.wrapping_offset(j as isize * cs) as *const i8;
            let bytes = m * 8;
            let mut off = 0;
            while off < bytes {
                // SAFETY: a prefetch never faults and reads nothing (SSE, always on x86-64).
                unsafe { _mm_prefetch::<_MM_HINT_T1>(col.wrapping_add(off)) };
                off += 64;
            }
            // SAFETY: as above.
            unsafe { _mm_prefetch::<_MM_HINT_T1>(col.wrapping_add(bytes - 1)) };
        }
    }
}

/// `A = LLᵀ` in place (the lower triangle of `a`, column-major, is read
/// and overwritten by `L`; the strict upper triangle is left alone). On a
/// non-positive (or non-finite) pivot, its index.
///
/// A tall `a = [A; B]` (`(n + m) × n`) is a panel: the same column updates
/// run down its whole height and leave `[L; B L⁻ᵀ]` — the factor and the
/// right-hand solve in one pass, over columns of `n + m` entries.
pub(crate) fn cholesky_in_place(a: MatMut<'_, f64>) -> Result<(), usize> {
    assert!(
        a.nrows() >= a.ncols(),
        "cholesky_in_place: a {}×{} is not tall",
        a.nrows(),
        a.ncols()
    );
    #[cfg(target_arch = "x86_64")]
    if has_fma() {
        // SAFETY: the CPU has the features the function is compiled for.
        return unsafe { cholesky_fma(a) };
    }
    cholesky_body::<false>(a)
}

/// `B := B L⁻ᵀ` (solves `X Lᵀ = B` in place), `L` lower triangular `n × n`,
/// `B` column-major `m × n`.
pub(crate) fn solve_right_lower_transpose(b: MatMut<'_, f64>, l: MatRef<'_, f64>) {
    assert!(
        b.ncols() == l.nrows() && l.nrows() == l.ncols(),
        "solve_right_lower_transpose: shapes"
    );
    #[cfg(target_arch = "x86_64")]
    if has_fma() {
        // SAFETY: the CPU has the features the function is compiled for.
        return unsafe { solve_right_lt_fma(b, l) };
    }
    solve_right_lt_body::<false>(b, l)
}

/// `B := B L⁻¹` (solves `X L = B` in place), shapes as
/// [`solve_right_lower_transpose`].
pub(crate) fn solve_right_lower(b: MatMut<'_, f64>, l: MatRef<'_, f64>) {
    assert!(
        b.ncols() == l.nrows() && l.nrows() == l.ncols(),
        "solve_right_lower: shapes"
    );
    #[cfg(target_arch = "x86_64")]
    if has_fma() {
        // SAFETY: the CPU has the features the function is compiled for.
        return unsafe { solve_right_l_fma(b, l) };
    }
    solve_right_l_body::<false>(b, l)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(rng: &mut ChaCha8Rng, r: usize, c: usize) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| rng.random::<f64>() - 0.5)
    }

    /// A random SPD matrix `MᵀM + I`.
    fn spd(rng: &mut ChaCha8Rng, n: usize) -> Mat<f64> {
        let m = random(rng, n, n);
        Mat::from_fn(n, n, |i, j| {
            (0..n).map(|k| m[(k, i)] * m[(k, j)]).sum::<f64>() + if i == j { 1.0 } else { 0.0 }
        })
    }

    /// The product `A B` by its definition.
    fn mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
        Mat::from_fn(a.nrows(), b.ncols(), |i, j| {
            (0..a.ncols()).map(|k| a[(i, k)] * b[(k, j)]).sum()
        })
    }

    fn lower(l: &Mat<f64>) -> Mat<f64> {
        Mat::from_fn(l.nrows(), l.ncols(), |i, j| if i >= j { l[(i, j)] } else { 0.0 })
    }

    fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
        (0..a.nrows())
            .flat_map(|i| (0..a.ncols()).map(move |j| (i, j)))
            .map(|(i, j)| (a[(i, j)] - b[(i, j)]).abs())
            .fold(0.0, f64::max)
    }

    /// Both builds (with and without FMA) factor and solve, for sizes from 0
    /// to past the unrolling width, to round-off of the naive products.
    #[test]
    fn factor_and_solves_match_the_definitions() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [0, 1, 2, 3, 4, 5, 7, 8, 12, 13, 36, 41] {
            let a = spd(&mut rng, n);
            for fma in [false, true] {
                if fma && !has_fma() {
                    continue;
                }
                let mut l = a.clone();
                // The strict upper triangle must be left alone.
                let upper: Vec<f64> = (0..n)
                    .flat_map(|j| (0..j).map(move |i| (i, j)))
                    .map(|(i, j)| a[(i, j)])
                    .collect();
                if fma {
                    cholesky_in_place(l.as_mut()).unwrap();
                } else {
                    cholesky_body::<false>(l.as_mut()).unwrap();
                }
                let kept: Vec<f64> = (0..n)
                    .flat_map(|j| (0..j).map(move |i| (i, j)))
                    .map(|(i, j)| l[(i, j)])
                    .collect();
                assert_eq!(upper, kept, "n = {n}");
                let ll = lower(&l);
                let llt = mul(ll.as_ref(), ll.transpose());
                assert!(max_diff(&llt, &a) <= 1e-12 * n as f64, "n = {n}, fma {fma}: LLᵀ − A");
                for m in [1, 5, 72] {
                    let b = random(&mut rng, m, n);
                    let mut x = b.clone();
                    if fma {
                        solve_right_lower_transpose(x.as_mut(), l.as_ref());
                    } else {
                        solve_right_lt_body::<false>(x.as_mut(), l.as_ref());
                    }
                    assert!(
                        max_diff(&mul(x.as_ref(), ll.transpose()), &b) < 1e-11,
                        "n = {n}, m = {m}: X Lᵀ − B"
                    );
                    let mut x = b.clone();
                    if fma {
                        solve_right_lower(x.as_mut(), l.as_ref());
                    } else {
                        solve_right_l_body::<false>(x.as_mut(), l.as_ref());
                    }
                    assert!(
                        max_diff(&mul(x.as_ref(), ll.as_ref()), &b) < 1e-11,
                        "n = {n}, m = {m}: X L − B"
                    );
                }
            }
        }
    }

    /// A panel `[A; B]` factors to `[L; B L⁻ᵀ]`, as the factorisation and
    /// the solve done apart.
    #[test]
    fn panel_factor_is_the_factor_and_the_solve() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (n, m) in [(1, 1), (5, 3), (12, 24), (36, 72), (13, 0)] {
            let a = spd(&mut rng, n);
            let b = random(&mut rng, m, n);
            let mut panel = Mat::<f64>::zeros(n + m, n);
            for j in 0..n {
                for i in 0..n {
                    panel[(i, j)] = a[(i, j)];
                }
                for i in 0..m {
                    panel[(n + i, j)] = b[(i, j)];
                }
            }
            cholesky_in_place(panel.as_mut()).unwrap();
            let mut l = a.clone();
            cholesky_in_place(l.as_mut()).unwrap();
            let mut x = b.clone();
            solve_right_lower_transpose(x.as_mut(), l.as_ref());
            for j in 0..n {
                for i in j..n {
                    assert!((panel[(i, j)] - l[(i, j)]).abs() < 1e-13, "n {n}: L ({i},{j})");
                }
                for i in 0..m {
                    assert!(
                        (panel[(n + i, j)] - x[(i, j)]).abs() < 1e-12,
                        "n {n} m {m}: BL⁻ᵀ ({i},{j})"
                    );
                }
            }
        }
    }

    /// The vector substitutions solve `L x = b` and `Lᵀ x = b`.
    #[test]
    fn vector_substitutions_match_the_definitions() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for n in [0, 1, 2, 5, 12, 36] {
            let mut l = spd(&mut rng, n);
            cholesky_in_place(l.as_mut()).unwrap();
            let ll = lower(&l);
            let b = random(&mut rng, n, 1);
            let b: Vec<f64> = (0..n).map(|i| b[(i, 0)]).collect();
            let mut x = b.clone();
            solve_lower_vec(l.as_ref(), &mut x);
            let mut y = b.clone();
            solve_lower_t_vec(l.as_ref(), &mut y);
            for i in 0..n {
                let lx: f64 = (0..n).map(|k| ll[(i, k)] * x[k]).sum();
                let lty: f64 = (0..n).map(|k| ll[(k, i)] * y[k]).sum();
                assert!((lx - b[i]).abs() < 1e-12, "n {n}: L x − b at {i}");
                assert!((lty - b[i]).abs() < 1e-12, "n {n}: Lᵀ y − b at {i}");
            }
        }
    }

    /// A non-positive pivot is reported at its index, also for NaN.
    #[test]
    fn indefinite_and_nan_pivots_are_reported() {
        let mut a = Mat::<f64>::identity(5, 5);
        a[(3, 3)] = -1.0;
        assert_eq!(cholesky_in_place(a.as_mut()), Err(3));
        let mut a = Mat::<f64>::identity(4, 4);
        a[(2, 1)] = 1.0; // L₂₂² = 1 − 1 = 0
        assert_eq!(cholesky_in_place(a.as_mut()), Err(2));
        let mut a = Mat::<f64>::identity(3, 3);
        a[(1, 0)] = f64::NAN;
        assert_eq!(cholesky_in_place(a.as_mut()), Err(1));
        // In a later block of columns, reached through the blocks' update:
        // L₉₁ = 1 makes L₉₉² = 1 − 1 = 0.
        let mut a = Mat::<f64>::identity(13, 13);
        a[(9, 1)] = 1.0;
        assert_eq!(cholesky_in_place(a.as_mut()), Err(9));
    }
}
