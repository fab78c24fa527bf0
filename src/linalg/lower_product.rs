//! The lower triangle of a product known to be symmetric,
//! `tril(C) (op)= α tril(X Y)` (`C` square), for the Riccati-type updates
//! of a knot (`ZZᵀ`, `AᵀŜA`, `KᵀQuuK`, `AΣAᵀ`).
//!
//! The library's triangular product splits the triangle recursively and, at
//! the sizes of a knot (tens), costs nearly as much as the full square. Here
//! the triangle is covered by register tiles, and the tiles on the diagonal
//! store only their lower part (masked stores):
//! - a column-major `X`: tiles of 8 × 4 (4 × 4 and single entries at the
//!   edges), the `k` rank-one updates `acc += X[i₀.., p] · Y[p, j₀..]` held
//!   in eight accumulators of four lanes;
//! - a row-major `X` (a transpose, `Aᵀ` in `AᵀT`) with a column-major `Y`:
//!   tiles of 4 × 2 dot products `X[i, ·]·Y[·, j]` along `p`, reduced at
//!   the end;
//! - other strides: `X` copied column-major onto the stack first.
//!
//! Where the CPU lacks AVX2 and FMA (or for larger odd-strided operands)
//! the library's routine is used.

#[cfg(target_arch = "x86_64")]
use super::cpu::has_fma;
use super::Op;
use super::{MatMut, MatRef};

/// `tril(C) (op)= α tril(X Y)`, `C` `n × n`, `X` `n × k`, `Y` `k × n`; the
/// strict upper triangle of `C` is left untouched.
pub(crate) fn lower_product(c: MatMut<'_, f64>, op: Op, x: MatRef<'_, f64>, y: MatRef<'_, f64>, alpha: f64) {
    let n = c.nrows();
    assert!(
        c.ncols() == n && x.nrows() == n && y.ncols() == n && x.ncols() == y.nrows(),
        "lower_product: C {}×{}, X {}×{}, Y {}×{}",
        c.nrows(),
        c.ncols(),
        x.nrows(),
        x.ncols(),
        y.nrows(),
        y.ncols()
    );
    if n == 0 {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if c.row_stride() == 1 && has_fma() {
        let k = x.ncols();
        if x.row_stride() == 1 || n == 1 {
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            unsafe { lower_product_fma(c, op, x, y, alpha) };
            return;
        }
        if x.col_stride() == 1 && y.row_stride() == 1 && n >= 4 {
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            unsafe { lower_product_dot_fma(c, op, x, y, alpha) };
            return;
        }
        if n * k <= SCRATCH {
            // Any other X is copied column-major onto the stack first (n·k
            // copies against n²k/2 multiply-adds).
            let mut buf = [std::mem::MaybeUninit::<f64>::uninit(); SCRATCH];
            let (xp, rs, cs) = (x.as_ptr(), x.row_stride(), x.col_stride());
            let bp = buf.as_mut_ptr() as *mut f64;
            for i in 0..n {
                for p in 0..k {
                    // SAFETY: (i, p) is inside X, i + p·n inside the buffer.
                    unsafe { *bp.add(i + p * n) = *xp.offset(i as isize * rs + p as isize * cs) };
                }
            }
            // SAFETY: the first n·k entries were written above.
            let xc = MatRef::from_faer(unsafe {
                faer::MatRef::from_raw_parts(buf.as_ptr() as *const f64, n, k, 1, n as isize)
            });
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            unsafe { lower_product_fma(c, op, xc, y, alpha) };
            return;
        }
    }
    super::gemm_lower_faer(c, op, x, y, alpha);
}

/// The largest row-major `X` (`n·k` entries) copied to the stack (32 KiB).
#[cfg(target_arch = "x86_64")]
const SCRATCH: usize = 4096;

/// # Safety
/// The CPU has AVX2 and FMA; `C` is `n × n` with unit row stride, `X` is
/// `n × k` with unit row stride, `Y` is `k × n` (as [`lower_product`] checks).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn lower_product_fma(c: MatMut<'_, f64>, op: Op, x: MatRef<'_, f64>, y: MatRef<'_, f64>, alpha: f64) {
    // SAFETY: compiled for AVX2 and FMA; the shapes are the caller's.
    unsafe { body::<false>(c, op, x, y, alpha) }
}

/// The lower part (`i ≥ j`) of a tall `C` (`m × n`, `m ≥ n`, column-major),
/// `C (op)= α X Y` with a column-major `X` (`m × k`) and any `Y` (`k × n`),
/// by the tiles of [`lower_product`]: the trailing update of a blocked
/// Cholesky factorisation ([`super::small`]).
///
/// # Safety
/// The CPU has AVX2 and FMA: call it from code compiled for them. The
/// shapes and strides are checked (a violation panics).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) unsafe fn lower_tall_avx2(c: MatMut<'_, f64>, op: Op, x: MatRef<'_, f64>, y: MatRef<'_, f64>, alpha: f64) {
    assert!(c.nrows() >= c.ncols() && c.row_stride() == 1 && x.row_stride() == 1);
    assert!(x.nrows() == c.nrows() && y.ncols() == c.ncols() && x.ncols() == y.nrows());
    // SAFETY: AVX2 and FMA are the caller's; the shapes are checked above.
    unsafe { body::<false>(c, op, x, y, alpha) }
}

/// The whole product `C (op)= α X Y` (`C` `m × n`, column-major, as `X`)
/// by the same tiles: the block updates of the triangular solves of
/// [`super::small`].
///
/// # Safety
/// As [`lower_tall_avx2`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) unsafe fn full_avx2(c: MatMut<'_, f64>, op: Op, x: MatRef<'_, f64>, y: MatRef<'_, f64>, alpha: f64) {
    assert!(c.row_stride() == 1 && x.row_stride() == 1);
    assert!(x.nrows() == c.nrows() && y.ncols() == c.ncols() && x.ncols() == y.nrows());
    // SAFETY: AVX2 and FMA are the caller's; the shapes are checked above.
    unsafe { body::<true>(c, op, x, y, alpha) }
}

/// # Safety
/// The CPU has AVX2 and FMA; `C` is `n × n` with unit row stride, `X` is
/// `n × k` with unit column stride, `Y` is `k × n` with unit row stride
/// (as [`lower_product`] checks).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn lower_product_dot_fma(c: MatMut<'_, f64>, op: Op, x: MatRef<'_, f64>, y: MatRef<'_, f64>, alpha: f64) {
    // SAFETY: compiled for AVX2 and FMA; the shapes are the caller's.
    unsafe { body_dot(c, op, x, y, alpha) }
}

#[cfg(target_arch = "x86_64")]
/// Raw views of the three operands (strides in elements).
#[derive(Clone, Copy)]
struct Operands {
    x: *const f64,
    xcs: isize,
    y: *const f64,
    yrs: isize,
    ycs: isize,
    c: *mut f64,
    ccs: isize,
    k: usize,
}

#[cfg(target_arch = "x86_64")]
impl Operands {
    /// The views of `C`, `X` and `Y`; `xstep` is the stride of `X` along
    /// `p` (its column stride, or its row stride for the dot-product form).
    fn new(c: &MatMut<'_, f64>, x: MatRef<'_, f64>, xstep: isize, y: MatRef<'_, f64>) -> Self {
        Self {
            x: x.as_ptr(),
            xcs: xstep,
            y: y.as_ptr(),
            yrs: y.row_stride(),
            ycs: y.col_stride(),
            c: c.as_ptr_mut(),
            ccs: c.col_stride(),
            k: x.ncols(),
        }
    }
}

/// The tiles over `C` (`m × n`; its lower part unless `FULL`).
///
/// # Safety
/// The CPU has AVX2 and FMA; `C` and `X` have unit row stride, `X` is
/// `m × k` and `Y` `k × n`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn body<const FULL: bool>(c: MatMut<'_, f64>, op: Op, x: MatRef<'_, f64>, y: MatRef<'_, f64>, alpha: f64) {
    let (m, n) = (c.nrows(), c.ncols());
    let o = Operands::new(&c, x, x.col_stride(), y);
    let mut j0 = 0;
    while j0 < n {
        let nc = (n - j0).min(4);
        let mut i0 = if FULL { 0 } else { j0 };
        while i0 < m {
            let mr = (m - i0).min(8);
            // SAFETY: the tile (i0..i0+mr, j0..j0+nc) lies inside C, its rows
            // inside X and its columns inside Y (the caller's shapes); AVX2
            // and FMA are the caller's.
            unsafe {
                match (mr, nc) {
                    (8, 4) => tile::<8, 4, FULL>(o, op, alpha, i0, j0),
                    (4..=7, 4) => tile::<4, 4, FULL>(o, op, alpha, i0, j0),
                    _ => tile_any::<FULL>(o, op, alpha, i0, j0, mr.min(4), nc),
                }
            }
            i0 += if mr == 8 && nc == 4 { 8 } else { mr.min(4) };
        }
        j0 += nc;
    }
}

#[cfg(target_arch = "x86_64")]
/// The dot-product form, for a row-major `X` (e.g. `Aᵀ` of a column-major
/// `A`) and a column-major `Y`: `C[i, j] = X[i, ·]·Y[·, j]`, both contiguous,
/// by tiles of 4 rows × 2 columns (eight accumulators along `p`, reduced at
/// the end). The row tiles of a column pair end at row `n`; the first one
/// may start above the diagonal, its rows there are computed and not stored.
///
/// # Safety
/// As [`lower_product_dot_fma`].
#[inline(always)]
unsafe fn body_dot(c: MatMut<'_, f64>, op: Op, x: MatRef<'_, f64>, y: MatRef<'_, f64>, alpha: f64) {
    let n = c.nrows();
    // (Y is column-major here: yrs = 1.)
    let o = Operands::new(&c, x, x.row_stride(), y);
    let mut j = 0;
    while j < n {
        let nc = (n - j).min(2);
        let tiles = (n - j).div_ceil(4);
        let mut i0 = n as isize - 4 * tiles as isize;
        if i0 < 0 {
            // n − j < 4 rows left and fewer than 4 above: entry by entry.
            // SAFETY: rows j..n and columns j..j+nc are inside C, X and Y.
            unsafe { tile_dot_any(o, op, alpha, j, n, j, nc) };
            j += nc;
            continue;
        }
        while (i0 as usize) < n {
            // SAFETY: rows i0..i0+4 and columns j..j+nc are inside C, X, Y;
            // AVX2 and FMA are the caller's.
            unsafe { tile_dot(o, op, alpha, i0 as usize, j, nc) };
            i0 += 4;
        }
        j += nc;
    }
}

#[cfg(target_arch = "x86_64")]
/// `(X[i, ·]·Y[·, j])` for rows `i0..i1` and columns `j0..j0+nc`, `i ≥ j`.
///
/// # Safety
/// Rows `i0..i1` of `X` and `C`, columns `j0..j0 + nc` of `Y` and `C` exist.
#[inline(always)]
unsafe fn tile_dot_any(o: Operands, op: Op, alpha: f64, i0: usize, i1: usize, j0: usize, nc: usize) {
    // SAFETY: every offset is of an entry in the caller's rows and columns of X, Y and C.
    unsafe {
        for j in j0..j0 + nc {
            for i in i0.max(j)..i1 {
                let xr = o.x.offset(i as isize * o.xcs);
                let yc = o.y.offset(j as isize * o.ycs);
                let mut s = 0.0f64;
                for p in 0..o.k {
                    s = (*xr.add(p)).mul_add(*yc.add(p), s);
                }
                store::<false>(o, op, alpha, i, j, s);
            }
        }
    }
}

/// One 4 × `nc` tile (`nc` = 1 or 2) of the dot-product form.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn tile_dot(o: Operands, op: Op, alpha: f64, i0: usize, j0: usize, nc: usize) {
    // SAFETY: the four rows from i0 and the nc columns from j0 are inside X, Y and C (the caller's); the masked loads read only the k entries of a row or column; AVX2 and FMA are the caller's.
    unsafe {
        use std::arch::x86_64::*;
        let k = o.k;
        let xr = [0, 1, 2, 3].map(|r| o.x.offset((i0 + r) as isize * o.xcs));
        let y0 = o.y.offset(j0 as isize * o.ycs);
        // The second column repeats the first when nc = 1 (not stored).
        let y1 = o.y.offset((j0 + nc - 1) as isize * o.ycs);
        let z = _mm256_setzero_pd();
        let mut acc = [[z; 2]; 4];
        let mut p = 0;
        while p + 4 <= k {
            let yv = [_mm256_loadu_pd(y0.add(p)), _mm256_loadu_pd(y1.add(p))];
            for r in 0..4 {
                let xv = _mm256_loadu_pd(xr[r].add(p));
                acc[r][0] = _mm256_fmadd_pd(xv, yv[0], acc[r][0]);
                acc[r][1] = _mm256_fmadd_pd(xv, yv[1], acc[r][1]);
            }
            p += 4;
        }
        if p < k {
            // The last 1–3 entries with masked loads.
            let rem = (k - p) as i64;
            let mask = _mm256_cmpgt_epi64(_mm256_set1_epi64x(rem), _mm256_set_epi64x(3, 2, 1, 0));
            let yv = [_mm256_maskload_pd(y0.add(p), mask), _mm256_maskload_pd(y1.add(p), mask)];
            for r in 0..4 {
                let xv = _mm256_maskload_pd(xr[r].add(p), mask);
                acc[r][0] = _mm256_fmadd_pd(xv, yv[0], acc[r][0]);
                acc[r][1] = _mm256_fmadd_pd(xv, yv[1], acc[r][1]);
            }
        }
        let va = _mm256_set1_pd(alpha);
        let lanes = _mm256_set_epi64x(3, 2, 1, 0);
        let rows = _mm256_add_epi64(lanes, _mm256_set1_epi64x(i0 as i64));
        for cc in 0..nc {
            // [Σacc[0][cc], Σacc[1][cc], Σacc[2][cc], Σacc[3][cc]].
            let h01 = _mm256_hadd_pd(acc[0][cc], acc[1][cc]);
            let h23 = _mm256_hadd_pd(acc[2][cc], acc[3][cc]);
            let v = _mm256_add_pd(
                _mm256_permute2f128_pd(h01, h23, 0x20),
                _mm256_permute2f128_pd(h01, h23, 0x31),
            );
            let j = j0 + cc;
            let d = o.c.offset(i0 as isize + j as isize * o.ccs);
            let r = match op {
                Op::Set => _mm256_mul_pd(va, v),
                Op::Add => _mm256_fmadd_pd(va, v, _mm256_loadu_pd(d)),
            };
            if i0 >= j {
                _mm256_storeu_pd(d, r);
            } else {
                let keep = _mm256_cmpgt_epi64(rows, _mm256_set1_epi64x(j as i64 - 1));
                _mm256_maskstore_pd(d, keep, r);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
/// Stores `α·acc` into `C[i, j]` for `i ≥ j` (any `i` with `FULL`).
#[inline(always)]
unsafe fn store<const FULL: bool>(o: Operands, op: Op, alpha: f64, i: usize, j: usize, v: f64) {
    // SAFETY: (i, j) is inside C (the caller's).
    unsafe {
        if FULL || i >= j {
            let p = o.c.offset(i as isize + j as isize * o.ccs);
            *p = match op {
                Op::Set => alpha * v,
                Op::Add => alpha.mul_add(v, *p),
            };
        }
    }
}

/// One `MR × 4` tile (`MR` = 4 or 8) with its accumulators in registers.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn tile<const MR: usize, const NC: usize, const FULL: bool>(
    o: Operands,
    op: Op,
    alpha: f64,
    i0: usize,
    j0: usize,
) {
    // SAFETY: the MR rows from i0 and the four columns from j0 are inside X, Y and C (the caller's); AVX2 and FMA are the caller's.
    unsafe {
        use std::arch::x86_64::*;
        debug_assert!(NC == 4 && (MR == 4 || MR == 8));
        let z = _mm256_setzero_pd();
        let (mut a0, mut a1, mut a2, mut a3) = (z, z, z, z);
        let (mut b0, mut b1, mut b2, mut b3) = (z, z, z, z);
        let mut xp = o.x.add(i0);
        let mut yp = o.y.offset(j0 as isize * o.ycs);
        let ycs = o.ycs;
        for _ in 0..o.k {
            let x0 = _mm256_loadu_pd(xp);
            let y0 = _mm256_broadcast_sd(&*yp);
            let y1 = _mm256_broadcast_sd(&*yp.offset(ycs));
            let y2 = _mm256_broadcast_sd(&*yp.offset(2 * ycs));
            let y3 = _mm256_broadcast_sd(&*yp.offset(3 * ycs));
            a0 = _mm256_fmadd_pd(x0, y0, a0);
            a1 = _mm256_fmadd_pd(x0, y1, a1);
            a2 = _mm256_fmadd_pd(x0, y2, a2);
            a3 = _mm256_fmadd_pd(x0, y3, a3);
            if MR == 8 {
                let x1 = _mm256_loadu_pd(xp.add(4));
                b0 = _mm256_fmadd_pd(x1, y0, b0);
                b1 = _mm256_fmadd_pd(x1, y1, b1);
                b2 = _mm256_fmadd_pd(x1, y2, b2);
                b3 = _mm256_fmadd_pd(x1, y3, b3);
            }
            xp = xp.offset(o.xcs);
            yp = yp.offset(o.yrs);
        }
        // α·acc (+ C) into C: whole columns below the diagonal, masked stores
        // (rows i ≥ j) on it.
        let va = _mm256_set1_pd(alpha);
        let below = FULL || i0 >= j0 + NC - 1;
        let lanes = _mm256_set_epi64x(3, 2, 1, 0);
        for (cc, (lo, hi)) in [(a0, b0), (a1, b1), (a2, b2), (a3, b3)].into_iter().enumerate() {
            let j = j0 + cc;
            let cp = o.c.offset(i0 as isize + j as isize * o.ccs);
            for (h, v) in [lo, hi].into_iter().enumerate().take(MR / 4) {
                let d = cp.add(4 * h);
                let r = match op {
                    Op::Set => _mm256_mul_pd(va, v),
                    Op::Add => _mm256_fmadd_pd(va, v, _mm256_loadu_pd(d)),
                };
                if below {
                    _mm256_storeu_pd(d, r);
                } else {
                    // Lane l is row i0 + 4h + l: kept when it is ≥ j.
                    let rows = _mm256_add_epi64(lanes, _mm256_set1_epi64x((i0 + 4 * h) as i64));
                    let keep = _mm256_cmpgt_epi64(rows, _mm256_set1_epi64x(j as i64 - 1));
                    _mm256_maskstore_pd(d, keep, r);
                }
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
/// An edge tile of at most 4 × 4, entry by entry.
#[inline(always)]
unsafe fn tile_any<const FULL: bool>(o: Operands, op: Op, alpha: f64, i0: usize, j0: usize, mr: usize, nc: usize) {
    // SAFETY: the mr rows from i0 and the nc columns from j0 are inside X, Y and C (the caller's).
    unsafe {
        for cc in 0..nc {
            let j = j0 + cc;
            for r in 0..mr {
                let i = i0 + r;
                if !FULL && i < j {
                    continue;
                }
                let mut s = 0.0f64;
                for p in 0..o.k {
                    let xv = *o.x.offset(i as isize + p as isize * o.xcs);
                    let yv = *o.y.offset(p as isize * o.yrs + j as isize * o.ycs);
                    s = xv.mul_add(yv, s);
                }
                store::<FULL>(o, op, alpha, i, j, s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Mat;

    fn rand_mat(m: usize, n: usize, seed: &mut u64) -> Mat<f64> {
        Mat::from_fn(m, n, |_, _| {
            *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
    }

    /// Against the definition, for every size and edge, both ops, `Y` as a
    /// column-major matrix and as a transposed view, with the strict upper
    /// triangle of `C` untouched.
    #[test]
    fn lower_product_matches_the_definition() {
        let mut seed = 7;
        for n in 0..=41 {
            for k in [0, 1, 3, 12, 36] {
                let x = rand_mat(n, k, &mut seed);
                let y = rand_mat(k, n, &mut seed);
                let yt = y.transpose().to_owned();
                for (op, alpha) in [(Op::Set, 1.0), (Op::Add, -0.7)] {
                    for transposed in [false, true] {
                        let c0 = rand_mat(n, n, &mut seed);
                        let mut c = c0.clone();
                        let yv = if transposed { yt.transpose() } else { y.as_ref() };
                        lower_product(c.as_mut(), op, x.as_ref(), yv, alpha);
                        // The same with a row-major X (the dot-product form
                        // when Y is column-major).
                        let xt = x.transpose().to_owned();
                        let mut c2 = c0.clone();
                        lower_product(c2.as_mut(), op, xt.transpose(), yv, alpha);
                        for j in 0..n {
                            for i in 0..n {
                                let tol = 1e-13 * (1.0 + c[(i, j)].abs());
                                assert!(
                                    (c2[(i, j)] - c[(i, j)]).abs() <= tol,
                                    "row-major X ({i},{j}) n {n} k {k}"
                                );
                            }
                        }
                        for j in 0..n {
                            for i in 0..n {
                                if i < j {
                                    assert_eq!(c[(i, j)], c0[(i, j)], "upper ({i},{j}) touched, n {n} k {k}");
                                    continue;
                                }
                                let xy: f64 = (0..k).map(|p| x[(i, p)] * y[(p, j)]).sum();
                                let want = match op {
                                    Op::Set => alpha * xy,
                                    Op::Add => c0[(i, j)] + alpha * xy,
                                };
                                assert!(
                                    (c[(i, j)] - want).abs() <= 1e-13 * (1.0 + want.abs()),
                                    "({i},{j}) n {n} k {k} {op:?}: {} vs {want}",
                                    c[(i, j)]
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// A row-major `X` (a transposed view) takes the library's path, with the
    /// same result.
    #[test]
    fn lower_product_with_a_transposed_x() {
        let mut seed = 3;
        let (n, k) = (13, 5);
        let xt = rand_mat(k, n, &mut seed);
        let y = rand_mat(k, n, &mut seed);
        let mut c = Mat::<f64>::zeros(n, n);
        lower_product(c.as_mut(), Op::Set, xt.transpose(), y.as_ref(), 2.0);
        for j in 0..n {
            for i in j..n {
                let want: f64 = 2.0 * (0..k).map(|p| xt[(p, i)] * y[(p, j)]).sum::<f64>();
                assert!((c[(i, j)] - want).abs() < 1e-13);
            }
        }
    }
}
