//! crocus's dense matrix: column-major, its columns packed one after the
//! other (leading dimension = number of rows, no padding), owned.
//!
//! Users index it (`m[(i, j)]`), read and write its columns as slices and
//! fill it; the kernels of [`crate::linalg`] take its views
//! ([`Mat::as_ref`], [`Mat::as_mut`]). The storage is crocus's own, so the
//! matrix library behind the kernels can change without changing this type.

use super::{MatMut, MatRef};

/// A dense column-major matrix of `f64` (the parameter is always `f64`; it
/// keeps the spelling `Mat<f64>` of the signatures).
#[derive(Clone, PartialEq)]
pub struct Mat<T = f64> {
    data: Vec<T>,
    nrows: usize,
    ncols: usize,
}

impl Mat<f64> {
    /// The `nrows × ncols` zero matrix.
    pub fn zeros(nrows: usize, ncols: usize) -> Self {
        Self {
            data: vec![0.0; nrows * ncols],
            nrows,
            ncols,
        }
    }

    /// The `nrows × ncols` matrix with ones on its diagonal.
    pub fn identity(nrows: usize, ncols: usize) -> Self {
        let mut m = Self::zeros(nrows, ncols);
        for i in 0..nrows.min(ncols) {
            m[(i, i)] = 1.0;
        }
        m
    }

    /// The matrix with entries `f(i, j)`.
    pub fn from_fn(nrows: usize, ncols: usize, mut f: impl FnMut(usize, usize) -> f64) -> Self {
        let mut data = Vec::with_capacity(nrows * ncols);
        for j in 0..ncols {
            for i in 0..nrows {
                data.push(f(i, j));
            }
        }
        Self { data, nrows, ncols }
    }

    /// A copy of the view `a`.
    pub fn from_view(a: MatRef<'_, f64>) -> Self {
        Self::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
    }

    /// Number of rows.
    #[inline]
    pub fn nrows(&self) -> usize {
        self.nrows
    }

    /// Number of columns.
    #[inline]
    pub fn ncols(&self) -> usize {
        self.ncols
    }

    /// Column `j`.
    #[inline]
    pub fn col_as_slice(&self, j: usize) -> &[f64] {
        &self.data[j * self.nrows..(j + 1) * self.nrows]
    }

    /// Column `j`, mutable.
    #[inline]
    pub fn col_as_slice_mut(&mut self, j: usize) -> &mut [f64] {
        &mut self.data[j * self.nrows..(j + 1) * self.nrows]
    }

    /// All entries, column after column.
    #[inline]
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// All entries, column after column, mutable.
    #[inline]
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data
    }

    /// The Frobenius norm `‖A‖_F`.
    pub fn norm_l2(&self) -> f64 {
        self.data.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// Sets every entry to `v`.
    pub fn fill(&mut self, v: f64) {
        self.data.fill(v);
    }

    /// `self ← other` (same shape).
    ///
    /// # Panics
    /// If the shapes differ.
    pub fn copy_from(&mut self, other: &Mat<f64>) {
        assert_eq!(
            (self.nrows, self.ncols),
            (other.nrows, other.ncols),
            "Mat::copy_from: shapes differ"
        );
        self.data.copy_from_slice(&other.data);
    }

    /// A view, for the kernels of [`crate::linalg`].
    #[inline]
    pub fn as_ref(&self) -> MatRef<'_, f64> {
        MatRef::from_faer(faer::MatRef::from_column_major_slice(
            &self.data, self.nrows, self.ncols,
        ))
    }

    /// A mutable view, for the kernels of [`crate::linalg`].
    #[inline]
    pub fn as_mut(&mut self) -> MatMut<'_, f64> {
        MatMut::from_faer(faer::MatMut::from_column_major_slice_mut(
            &mut self.data,
            self.nrows,
            self.ncols,
        ))
    }

    /// The transposed view.
    #[inline]
    pub fn transpose(&self) -> MatRef<'_, f64> {
        self.as_ref().transpose()
    }
}

impl std::ops::Index<(usize, usize)> for Mat<f64> {
    type Output = f64;
    #[inline]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        assert!(
            i < self.nrows && j < self.ncols,
            "({i}, {j}) outside a {} × {} matrix",
            self.nrows,
            self.ncols
        );
        // SAFETY: i < nrows and j < ncols, so j·nrows + i < nrows·ncols = data.len().
        unsafe { self.data.get_unchecked(j * self.nrows + i) }
    }
}

impl std::ops::IndexMut<(usize, usize)> for Mat<f64> {
    #[inline]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        assert!(
            i < self.nrows && j < self.ncols,
            "({i}, {j}) outside a {} × {} matrix",
            self.nrows,
            self.ncols
        );
        // SAFETY: i < nrows and j < ncols, so j·nrows + i < nrows·ncols = data.len().
        unsafe { self.data.get_unchecked_mut(j * self.nrows + i) }
    }
}

impl std::fmt::Debug for Mat<f64> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "Mat {} × {} [", self.nrows, self.ncols)?;
        for i in 0..self.nrows {
            write!(f, "  ")?;
            for j in 0..self.ncols {
                write!(f, "{:12.5e} ", self[(i, j)])?;
            }
            writeln!(f)?;
        }
        write!(f, "]")
    }
}
