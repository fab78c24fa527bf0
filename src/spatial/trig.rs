//! `sin` and `cos` together, for joint angles.
//!
//! Forward kinematics takes one sine–cosine pair per revolute joint, and the
//! C library's `sincos` is a noticeable share of it. Joint angles are small,
//! so a Cody–Waite reduction to `r ∈ [−π/4, π/4]` (π/2 split into a 33-bit
//! head, whose products with the quadrant count are exact, and a tail) and
//! the Taylor series to degree 17 / 18 (truncation below 1e-19 on that
//! interval) give results within a couple of ulps of the library's, at a
//! fraction of the cost. Arguments of magnitude 1e5 and above, infinities and
//! NaN go to the standard library.

/// π/2 rounded to 33 significant bits.
const PIO2_HI: f64 = 1.5707963267341256;
/// π/2 − `PIO2_HI`.
const PIO2_LO: f64 = 6.077100506506192e-11;
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() >= 1e5 || x.is_nan() {
        return x.sin_cos();
    }
    // Round to the nearest integer by the 1.5·2⁵² shift (no SSE4.1 `round` on baseline x86-64).
    const SHIFT: f64 = 6755399441055744.0;
    let k = (x * TWO_OVER_PI + SHIFT) - SHIFT;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let (s, c) = kernel(r);
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Taylor series of sin and cos at `r`, `|r| ≤ π/4 (1 + ε)`.
#[inline]
fn kernel(r: f64) -> (f64, f64) {
    // 1/n! for the odd and even powers.
    const S: [f64; 8] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362880.0,
        -1.0 / 39916800.0,
        1.0 / 6227020800.0,
        -1.0 / 1307674368000.0,
        1.0 / 355687428096000.0,
    ];
    const C: [f64; 8] = [
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40320.0,
        -1.0 / 3628800.0,
        1.0 / 479001600.0,
        -1.0 / 87178291200.0,
        1.0 / 20922789888000.0,
        -1.0 / 6402373705728000.0,
    ];
    let z = r * r;
    let (z2, z4) = (z * z, z * z * z * z);
    // Estrin's scheme: short dependency chains (the loop over joints overlaps them).
    let estrin = |p: &[f64; 8]| {
        let (a, b, c, d) = (p[0] + p[1] * z, p[2] + p[3] * z, p[4] + p[5] * z, p[6] + p[7] * z);
        (a + b * z2) + (c + d * z2) * z4
    };
    let (ps, pc) = (estrin(&S), estrin(&C));
    let s = r + r * z * ps;
    // cos r = 1 − z/2 + z² P(z), with 1 − z/2 split to keep its rounding error.
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * z * pc);
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::sin_cos;

    fn ulps(a: f64, b: f64) -> f64 {
        let scale = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
        (a - b).abs() / scale
    }

    #[test]
    fn agrees_with_the_standard_library() {
        let mut worst: f64 = 0.0;
        let mut x = -200.0;
        while x < 200.0 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // Relative to the magnitude 1 of the pair: absolute error in units of ε.
            worst = worst.max((s - s0).abs().max((c - c0).abs()) / f64::EPSILON);
            x += 0.000_731;
        }
        assert!(worst <= 1.0, "worst error {worst} ε");
        for x in [
            0.0,
            -0.0,
            1e-300,
            -1e-20,
            std::f64::consts::FRAC_PI_4,
            1.0,
            3.0,
            1e4,
            -99_999.0,
        ] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(ulps(s, s0) <= 4.0 || (s - s0).abs() < 1e-16, "sin {x}: {s} vs {s0}");
            assert!(ulps(c, c0) <= 4.0, "cos {x}: {c} vs {c0}");
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(1e6), 1e6f64.sin_cos());
    }
}
