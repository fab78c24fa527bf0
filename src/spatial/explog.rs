//! Exponential and logarithm maps on SO(3) and SE(3), and their right
//! Jacobians (Pinocchio's `exp3, log3, Jexp3, Jlog3, exp6, log6, Jexp6, Jlog6`).
//!
//! With `W = [ω]×`, `θ = ‖ω‖`:
//! - `exp3(ω) = I + (sin θ/θ) W + ((1 − cos θ)/θ²) W²` (Rodrigues);
//! - `Jexp3(ω) = I − ((1 − cos θ)/θ²) W + ((θ − sin θ)/θ³) W²`, the right
//!   Jacobian: `exp3(ω + δ) ≈ exp3(ω) exp3(Jexp3(ω) δ)`;
//! - `Jlog3(R) = Jexp3(log3 R)⁻¹ = I + ½W + (1/θ² − (1 + cos θ)/(2θ sin θ)) W²`;
//! - `exp6(v, ω) = (exp3(ω), Jₗ(ω) v)` with the left Jacobian `Jₗ(ω) = Jexp3(−ω)`;
//! - `Jexp6(ξ) = [[Jexp3(ω), Q(−v, −ω)], [0, Jexp3(ω)]]` with Barfoot's
//!   coupling block `Q` (Barfoot, *State Estimation for Robotics*, eq. 7.86);
//!   `Jlog6(M) = Jexp6(log6 M)⁻¹`.
//!
//! Near `θ = 0` every coefficient uses its Taylor series; `log3` has a
//! separate branch near `θ = π`.

use nalgebra::{Matrix3, Matrix6, RealField, Vector3};

use super::{c, skew, unskew, Motion, Se3};

const SMALL: f64 = 1e-3;

/// `sin θ / θ`, `(1 − cos θ)/θ²`, `(θ − sin θ)/θ³` from `θ`.
fn abc<T: RealField + Copy>(theta: T) -> (T, T, T) {
    let t = theta * theta;
    if theta < c::<T>(SMALL) {
        (
            T::one() - t / c::<T>(6.0) + t * t / c::<T>(120.0),
            c::<T>(0.5) - t / c::<T>(24.0) + t * t / c::<T>(720.0),
            c::<T>(1.0 / 6.0) - t / c::<T>(120.0) + t * t / c::<T>(5040.0),
        )
    } else {
        let (s, co) = (theta.sin(), theta.cos());
        (s / theta, (T::one() - co) / t, (theta - s) / (t * theta))
    }
}

/// `1/θ² − (1 + cos θ)/(2θ sin θ)`.
fn dcoef<T: RealField + Copy>(theta: T) -> T {
    let t = theta * theta;
    if theta < c::<T>(SMALL) {
        c::<T>(1.0 / 12.0) + t / c::<T>(720.0) + t * t / c::<T>(30240.0)
    } else {
        T::one() / t - (T::one() + theta.cos()) / (c::<T>(2.0) * theta * theta.sin())
    }
}

/// Rodrigues' formula.
pub fn exp3<T: RealField + Copy>(w: &Vector3<T>) -> Matrix3<T> {
    let theta = w.norm();
    let (a, b, _) = abc(theta);
    let s = skew(w);
    Matrix3::<T>::identity() + s * a + s * s * b
}

/// The rotation vector of `R` (angle in `[0, π]`).
pub fn log3<T: RealField + Copy>(r: &Matrix3<T>) -> Vector3<T> {
    let one = T::one();
    let cos = ((r.trace() - one) * c::<T>(0.5)).clamp(-one, one);
    let theta = cos.acos();
    if theta < c::<T>(std::f64::consts::PI - 1e-3) {
        let (a, _, _) = abc(theta);
        unskew(r) / a
    } else {
        // Near π: ωωᵀ = θ²(R + Rᵀ − 2I)/(2(1 − cos θ)) + θ²I/… ; from the symmetric part
        // W² = (R + Rᵀ)/2 − I scaled by 1/b, and ωωᵀ = W² + θ² I.
        let (_, b, _) = abc(theta);
        let w2 = ((r + r.transpose()) * c::<T>(0.5) - Matrix3::<T>::identity()) / b;
        let wwt = w2 + Matrix3::<T>::identity() * (theta * theta);
        let k = (0..3)
            .max_by(|&i, &j| {
                wwt[(i, i)]
                    .partial_cmp(&wwt[(j, j)])
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .unwrap_or(0);
        let wk = wwt[(k, k)].max(T::zero()).sqrt();
        let mut w = Vector3::new(wwt[(0, k)], wwt[(1, k)], wwt[(2, k)]) / wk;
        // The sign comes from the antisymmetric part (sin θ ≥ 0).
        let anti = unskew(r);
        if w.dot(&anti) < T::zero() {
            w = -w;
        }
        w
    }
}

/// The right Jacobian of `exp3`.
pub fn jexp3<T: RealField + Copy>(w: &Vector3<T>) -> Matrix3<T> {
    let theta = w.norm();
    let (_, b, cc) = abc(theta);
    let s = skew(w);
    Matrix3::<T>::identity() - s * b + s * s * cc
}

/// The Jacobian of `log3` at `R` (the inverse of `jexp3(log3 R)`).
pub fn jlog3<T: RealField + Copy>(r: &Matrix3<T>) -> Matrix3<T> {
    jlog3_of(&log3(r))
}

fn jlog3_of<T: RealField + Copy>(w: &Vector3<T>) -> Matrix3<T> {
    let s = skew(w);
    Matrix3::<T>::identity() + s * c::<T>(0.5) + s * s * dcoef(w.norm())
}

/// `(θ² + 2cos θ − 2)/(2θ⁴)` and `(2θ − 3 sin θ + θ cos θ)/(2θ⁵)`.
fn q_coefs<T: RealField + Copy>(theta: T) -> (T, T) {
    let t = theta * theta;
    if theta < c::<T>(SMALL) {
        (
            c::<T>(1.0 / 24.0) - t / c::<T>(720.0) + t * t / c::<T>(40320.0),
            c::<T>(1.0 / 120.0) - t / c::<T>(2520.0) + t * t / c::<T>(120960.0),
        )
    } else {
        let (s, co) = (theta.sin(), theta.cos());
        let two = c::<T>(2.0);
        (
            (t + two * co - two) / (two * t * t),
            (two * theta - c::<T>(3.0) * s + theta * co) / (two * t * t * theta),
        )
    }
}

/// Barfoot's coupling block `Q(ρ, φ)` of the left Jacobian of SE(3).
fn barfoot_q<T: RealField + Copy>(rho: &Vector3<T>, phi: &Vector3<T>) -> Matrix3<T> {
    let theta = phi.norm();
    let (_, _, c1) = abc(theta);
    let (c2, c3) = q_coefs(theta);
    let p = skew(rho);
    let w = skew(phi);
    let wp = w * p;
    let pw = p * w;
    let wpw = wp * w;
    let ww = w * w;
    p * c::<T>(0.5) + (wp + pw + wpw) * c1 + (ww * p + pw * w - wpw * c::<T>(3.0)) * c2 + (wpw * w + ww * pw) * c3
}

/// `exp6(ξ)` for the twist `ξ = (v, ω)`.
pub fn exp6<T: RealField + Copy>(xi: &Motion<T>) -> Se3<T> {
    let w = xi.angular;
    let theta = w.norm();
    let (a, b, cc) = abc(theta);
    let s = skew(&w);
    let ss = s * s;
    let r = Matrix3::<T>::identity() + s * a + ss * b;
    let jl = Matrix3::<T>::identity() + s * b + ss * cc;
    Se3::new(r, jl * xi.linear)
}

/// `log6(M)`, the twist with `exp6(log6(M)) = M`.
pub fn log6<T: RealField + Copy>(m: &Se3<T>) -> Motion<T> {
    let w = log3(&m.rotation);
    let s = skew(&w);
    let jl_inv = Matrix3::<T>::identity() - s * c::<T>(0.5) + s * s * dcoef(w.norm());
    Motion::new(jl_inv * m.translation, w)
}

/// The right Jacobian of `exp6`: `exp6(ξ + δ) ≈ exp6(ξ) exp6(Jexp6(ξ) δ)`.
pub fn jexp6<T: RealField + Copy>(xi: &Motion<T>) -> Matrix6<T> {
    let jr = jexp3(&xi.angular);
    let q = barfoot_q(&(-xi.linear), &(-xi.angular));
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&jr);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&q);
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&jr);
    out
}

/// The Jacobian of `log6` at `M`: `log6(M exp6(δ)) ≈ log6(M) + Jlog6(M) δ`.
pub fn jlog6<T: RealField + Copy>(m: &Se3<T>) -> Matrix6<T> {
    let xi = log6(m);
    let jl = jlog3_of(&xi.angular);
    let q = barfoot_q(&(-xi.linear), &(-xi.angular));
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&jl);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-(jl * q * jl)));
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&jl);
    out
}
