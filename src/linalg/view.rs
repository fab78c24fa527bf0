//! crocus's matrix views: borrowed, strided windows onto a [`Mat`] or any
//! column-major storage, as the kernels of [`crate::linalg`] and the
//! [`State`](crate::state::State) Jacobians take them.
//!
//! A view is `(pointer, nrows, ncols, row stride, column stride)`: a
//! sub-block ([`MatRef::submatrix`]) or a transpose ([`MatRef::transpose`])
//! is another view of the same entries, at no cost. The views wrap the matrix
//! library behind the kernels, which stays private: its upgrades do not change
//! these types.

use super::Mat;
use faer::reborrow::{IntoConst, Reborrow, ReborrowMut};

/// A read-only view of an `nrows × ncols` block of `f64` entries (`Copy`).
///
/// The type parameter is always `f64`; it keeps the spelling
/// `MatRef<'_, f64>` of the signatures.
#[derive(Clone, Copy)]
pub struct MatRef<'a, T = f64> {
    inner: faer::MatRef<'a, T>,
}

/// A mutable view of an `nrows × ncols` block of `f64` entries. Reborrow it
/// with [`MatMut::rb_mut`] to pass it on and keep using it.
pub struct MatMut<'a, T = f64> {
    inner: faer::MatMut<'a, T>,
}

/// The shape and strides of a view (the same for both kinds).
macro_rules! shape_accessors {
    () => {
        /// Number of rows.
        #[inline]
        pub fn nrows(&self) -> usize {
            self.inner.nrows()
        }

        /// Number of columns.
        #[inline]
        pub fn ncols(&self) -> usize {
            self.inner.ncols()
        }

        /// Distance in memory (entries) between two rows.
        #[inline]
        pub fn row_stride(&self) -> isize {
            self.inner.row_stride()
        }

        /// Distance in memory (entries) between two columns.
        #[inline]
        pub fn col_stride(&self) -> isize {
            self.inner.col_stride()
        }
    };
}

impl<'a> MatRef<'a, f64> {
    /// The view of `data` as an `nrows × ncols` column-major matrix
    /// (column `j` is `data[j·nrows..(j+1)·nrows]`).
    ///
    /// # Panics
    /// If `data.len() != nrows · ncols`.
    #[inline]
    pub fn from_column_major_slice(data: &'a [f64], nrows: usize, ncols: usize) -> Self {
        assert_eq!(
            data.len(),
            nrows * ncols,
            "MatRef: {} entries for a {nrows} × {ncols} view",
            data.len()
        );
        Self::from_faer(faer::MatRef::from_column_major_slice(data, nrows, ncols))
    }

    /// The view of a vector as an `n × 1` column.
    #[inline]
    pub fn from_column(data: &'a [f64]) -> Self {
        Self::from_column_major_slice(data, data.len(), 1)
    }

    #[inline]
    pub(crate) fn from_faer(inner: faer::MatRef<'a, f64>) -> Self {
        Self { inner }
    }

    /// The library view, for the kernels of [`crate::linalg`].
    #[inline]
    pub(crate) fn faer(self) -> faer::MatRef<'a, f64> {
        self.inner
    }

    shape_accessors!();

    /// Pointer to entry `(0, 0)`, for the kernels of [`crate::linalg`].
    #[inline]
    pub(crate) fn as_ptr(&self) -> *const f64 {
        self.inner.as_ptr()
    }

    /// The same view (a `MatRef` is `Copy`; for symmetry with [`MatMut::rb`]).
    #[inline]
    pub fn rb(&self) -> MatRef<'_, f64> {
        *self
    }

    /// The transposed view `Aᵀ` (no copy).
    #[inline]
    pub fn transpose(self) -> MatRef<'a, f64> {
        Self::from_faer(self.inner.transpose())
    }

    /// The `nrows × ncols` block whose top-left entry is `(i, j)`.
    ///
    /// # Panics
    /// If the block does not fit.
    #[inline]
    pub fn submatrix(self, i: usize, j: usize, nrows: usize, ncols: usize) -> MatRef<'a, f64> {
        Self::from_faer(self.inner.submatrix(i, j, nrows, ncols))
    }

    /// Rows `i..i + nrows`.
    #[inline]
    pub fn subrows(self, i: usize, nrows: usize) -> MatRef<'a, f64> {
        Self::from_faer(self.inner.subrows(i, nrows))
    }

    /// Columns `j..j + ncols`.
    #[inline]
    pub fn subcols(self, j: usize, ncols: usize) -> MatRef<'a, f64> {
        Self::from_faer(self.inner.subcols(j, ncols))
    }

    /// Column `j` as a slice.
    ///
    /// # Panics
    /// If the view's rows are not contiguous (a transposed view).
    #[inline]
    pub fn col_as_slice(self, j: usize) -> &'a [f64] {
        match self.inner.col(j).try_as_col_major() {
            Some(c) => c.as_slice(),
            None => panic!(
                "MatRef::col_as_slice: the rows are not contiguous (row stride {})",
                self.row_stride()
            ),
        }
    }

    /// Entry `(i, j)`, or `None` outside the view.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> Option<f64> {
        (i < self.nrows() && j < self.ncols()).then(|| self.inner[(i, j)])
    }

    /// An owned copy.
    pub fn to_owned(&self) -> Mat<f64> {
        Mat::from_view(*self)
    }
}

impl<'a> MatMut<'a, f64> {
    /// The mutable view of `data` as an `nrows × ncols` column-major matrix.
    ///
    /// # Panics
    /// If `data.len() != nrows · ncols`.
    #[inline]
    pub fn from_column_major_slice_mut(data: &'a mut [f64], nrows: usize, ncols: usize) -> Self {
        assert_eq!(
            data.len(),
            nrows * ncols,
            "MatMut: {} entries for a {nrows} × {ncols} view",
            data.len()
        );
        Self::from_faer(faer::MatMut::from_column_major_slice_mut(data, nrows, ncols))
    }

    /// The mutable view of a vector as an `n × 1` column.
    #[inline]
    pub fn from_column_mut(data: &'a mut [f64]) -> Self {
        let n = data.len();
        Self::from_column_major_slice_mut(data, n, 1)
    }

    #[inline]
    pub(crate) fn from_faer(inner: faer::MatMut<'a, f64>) -> Self {
        Self { inner }
    }

    /// The library view, for the kernels of [`crate::linalg`].
    #[inline]
    pub(crate) fn faer(self) -> faer::MatMut<'a, f64> {
        self.inner
    }

    shape_accessors!();

    /// A read-only view of the same entries, for as long as `self` is borrowed.
    #[inline]
    pub fn rb(&self) -> MatRef<'_, f64> {
        MatRef::from_faer(self.inner.rb())
    }

    /// Pointer to entry `(0, 0)`, for the kernels of [`crate::linalg`].
    #[inline]
    pub(crate) fn as_ptr_mut(&self) -> *mut f64 {
        self.inner.as_ptr_mut()
    }

    /// The same as [`Self::rb`].
    #[inline]
    pub fn as_ref(&self) -> MatRef<'_, f64> {
        self.rb()
    }

    /// The same as [`Self::rb_mut`].
    #[inline]
    pub fn as_mut(&mut self) -> MatMut<'_, f64> {
        self.rb_mut()
    }

    /// A shorter-lived mutable view of the same entries, to pass on while
    /// keeping `self`.
    #[inline]
    pub fn rb_mut(&mut self) -> MatMut<'_, f64> {
        MatMut::from_faer(self.inner.rb_mut())
    }

    /// The read-only view (consumes the mutable one).
    #[inline]
    pub fn into_const(self) -> MatRef<'a, f64> {
        MatRef::from_faer(self.inner.into_const())
    }

    /// The transposed read-only view `Aᵀ`.
    #[inline]
    pub fn transpose(&self) -> MatRef<'_, f64> {
        self.rb().transpose()
    }

    /// The transposed mutable view `Aᵀ`.
    #[inline]
    pub fn transpose_mut(self) -> MatMut<'a, f64> {
        Self::from_faer(self.inner.transpose_mut())
    }

    /// The read-only `nrows × ncols` block whose top-left entry is `(i, j)`.
    #[inline]
    pub fn submatrix(&self, i: usize, j: usize, nrows: usize, ncols: usize) -> MatRef<'_, f64> {
        self.rb().submatrix(i, j, nrows, ncols)
    }

    /// The mutable `nrows × ncols` block whose top-left entry is `(i, j)`.
    ///
    /// # Panics
    /// If the block does not fit.
    #[inline]
    pub fn submatrix_mut(self, i: usize, j: usize, nrows: usize, ncols: usize) -> MatMut<'a, f64> {
        Self::from_faer(self.inner.submatrix_mut(i, j, nrows, ncols))
    }

    /// Rows `i..i + nrows`, mutable.
    #[inline]
    pub fn subrows_mut(self, i: usize, nrows: usize) -> MatMut<'a, f64> {
        Self::from_faer(self.inner.subrows_mut(i, nrows))
    }

    /// Columns `j..j + ncols`, mutable.
    #[inline]
    pub fn subcols_mut(self, j: usize, ncols: usize) -> MatMut<'a, f64> {
        Self::from_faer(self.inner.subcols_mut(j, ncols))
    }

    /// Rows `..i` and `i..`, both mutable.
    #[inline]
    pub fn split_at_row_mut(self, i: usize) -> (MatMut<'a, f64>, MatMut<'a, f64>) {
        let (a, b) = self.inner.split_at_row_mut(i);
        (Self::from_faer(a), Self::from_faer(b))
    }

    /// Columns `..j` and `j..`, both mutable.
    #[inline]
    pub fn split_at_col_mut(self, j: usize) -> (MatMut<'a, f64>, MatMut<'a, f64>) {
        let (a, b) = self.inner.split_at_col_mut(j);
        (Self::from_faer(a), Self::from_faer(b))
    }

    /// The four blocks split at row `i` and column `j`: top-left, top-right,
    /// bottom-left, bottom-right.
    #[inline]
    pub fn split_at_mut(self, i: usize, j: usize) -> [MatMut<'a, f64>; 4] {
        let (a, b, c, d) = self.inner.split_at_mut(i, j);
        [
            Self::from_faer(a),
            Self::from_faer(b),
            Self::from_faer(c),
            Self::from_faer(d),
        ]
    }

    /// Column `j` as a mutable slice.
    ///
    /// # Panics
    /// If the view's rows are not contiguous (a transposed view).
    #[inline]
    pub fn col_as_slice_mut(self, j: usize) -> &'a mut [f64] {
        let rs = self.row_stride();
        match self.inner.col_mut(j).try_as_col_major_mut() {
            Some(c) => c.as_slice_mut(),
            None => panic!("MatMut::col_as_slice_mut: the rows are not contiguous (row stride {rs})"),
        }
    }

    /// Sets every entry to `v`.
    #[inline]
    pub fn fill(&mut self, v: f64) {
        self.inner.fill(v);
    }

    /// `self ← src` (same shape), column by column.
    ///
    /// # Panics
    /// If the shapes differ.
    #[inline]
    pub fn copy_from(&mut self, src: MatRef<'_, f64>) {
        super::copy(self.rb_mut(), src);
    }
}

impl std::ops::Index<(usize, usize)> for MatRef<'_, f64> {
    type Output = f64;
    #[inline]
    fn index(&self, ij: (usize, usize)) -> &f64 {
        &self.inner[ij]
    }
}

impl std::ops::Index<(usize, usize)> for MatMut<'_, f64> {
    type Output = f64;
    #[inline]
    fn index(&self, ij: (usize, usize)) -> &f64 {
        &self.inner[ij]
    }
}

impl std::ops::IndexMut<(usize, usize)> for MatMut<'_, f64> {
    #[inline]
    fn index_mut(&mut self, ij: (usize, usize)) -> &mut f64 {
        &mut self.inner[ij]
    }
}

impl std::fmt::Debug for MatRef<'_, f64> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let rows: Vec<Vec<f64>> = (0..self.nrows())
            .map(|i| (0..self.ncols()).map(|j| self[(i, j)]).collect())
            .collect();
        f.debug_struct("MatRef")
            .field("nrows", &self.nrows())
            .field("ncols", &self.ncols())
            .field("rows", &rows)
            .finish()
    }
}

impl std::fmt::Debug for MatMut<'_, f64> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.rb().fmt(f)
    }
}
