//! Spatial algebra (Featherstone; Pinocchio's conventions).
//!
//! - [`Se3`] `M = (R, p)` maps coordinates of a child frame to its parent:
//!   `x_parent = R x_child + p`.
//! - [`Motion`] `m = (v, ω)` and [`Force`] `f = (f, τ)` are 6-vectors with the
//!   linear part first, as in Pinocchio.
//! - [`Inertia`] `(m, c, I_c)`: mass, centre of mass and rotational inertia at
//!   the centre of mass.
//! - [`explog`]: `exp`/`log` on SO(3) and SE(3) and their (right) Jacobians.
//! - [`trig::sin_cos`]: a fast sine–cosine pair for joint angles (`f64`).
//!
//! Everything else is generic over `T: RealField + Copy` so that tests can run
//! the same code on dual numbers.

pub mod explog;
mod inertia;
mod motion;
mod se3;
pub mod trig;

pub use inertia::{Inertia, OriginInertia};
pub use motion::{Force, Motion};
pub use se3::Se3;

use nalgebra::{Matrix3, RealField, Vector3};

/// `x` as a scalar of type `T`.
#[inline]
pub fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// The skew-symmetric matrix `[a]×` with `[a]× b = a × b`.
#[inline]
pub fn skew<T: RealField + Copy>(a: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -a.z, a.y, a.z, z, -a.x, -a.y, a.x, z)
}

/// The vector of a skew-symmetric matrix (`unskew(skew(a)) = a`), from its
/// antisymmetric part.
#[inline]
pub fn unskew<T: RealField + Copy>(m: &Matrix3<T>) -> Vector3<T> {
    let h = c::<T>(0.5);
    Vector3::new(
        (m[(2, 1)] - m[(1, 2)]) * h,
        (m[(0, 2)] - m[(2, 0)]) * h,
        (m[(1, 0)] - m[(0, 1)]) * h,
    )
}
