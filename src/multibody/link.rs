//! The structure of a parent-to-child placement `liMi`, and spatial actions
//! specialised to it.
//!
//! For most URDF robots every revolute joint turns about a principal axis of
//! a frame that its parent only translates: `liMi = (R_k(θ), p)`. Acting
//! with such a transform needs a plane rotation of two coordinates instead of
//! a 3 × 3 product; [`LinkShape`] records this when the forward kinematics
//! builds `liMi`, and the dynamics algorithms use it. Results equal the
//! general formulas (to rounding).

use nalgebra::{Matrix3, Vector3};

use crate::spatial::{Force, Motion, OriginInertia, Se3};

/// How a joint's `liMi` is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum LinkShape {
    /// `liMi = (R_k(θ), p)`: a rotation about the principal axis `e_k`, with
    /// `c = cos θ`, `s = sin θ`, and the translation of `liMi`.
    Axis { k: usize, c: f64, s: f64 },
    /// Any other placement.
    General,
}

/// `R_k(θ) x`: with `(a, b)` the two other axes in cyclic order,
/// `x'_a = c x_a − s x_b`, `x'_b = s x_a + c x_b`.
#[inline]
pub(crate) fn rotate(k: usize, c: f64, s: f64, x: &Vector3<f64>) -> Vector3<f64> {
    match k {
        0 => Vector3::new(x.x, c * x.y - s * x.z, s * x.y + c * x.z),
        1 => Vector3::new(s * x.z + c * x.x, x.y, c * x.z - s * x.x),
        _ => Vector3::new(c * x.x - s * x.y, s * x.x + c * x.y, x.z),
    }
}

/// `R_k(θ) I R_k(θ)ᵀ` for a symmetric `I`. Only the plane `(a, b)` turns:
/// `I'_ka = c I_ka − s I_kb`, `I'_kb = s I_ka + c I_kb`, and the 2 × 2 block
/// `[[c, −s], [s, c]] I_ab [[c, −s], [s, c]]ᵀ`. Indices are spelled out per axis
/// (no run-time indexing through memory).
#[inline]
fn rotate_symmetric(k: usize, c: f64, s: f64, i: &Matrix3<f64>) -> Matrix3<f64> {
    let m = |r: usize, q: usize| i[(r, q)];
    // (I_kk, I_aa, I_bb, I_ab, I_ka, I_kb) for (a, b) the axes after k.
    let (ikk, iaa, ibb, iab, ika, ikb) = match k {
        0 => (m(0, 0), m(1, 1), m(2, 2), m(1, 2), m(0, 1), m(0, 2)),
        1 => (m(1, 1), m(2, 2), m(0, 0), m(2, 0), m(1, 2), m(1, 0)),
        _ => (m(2, 2), m(0, 0), m(1, 1), m(0, 1), m(2, 0), m(2, 1)),
    };
    let (cc, ss, cs) = (c * c, s * s, c * s);
    let ka = c * ika - s * ikb;
    let kb = s * ika + c * ikb;
    let aa = cc * iaa - 2.0 * cs * iab + ss * ibb;
    let bb = ss * iaa + 2.0 * cs * iab + cc * ibb;
    let ab = cs * (iaa - ibb) + (cc - ss) * iab;
    match k {
        0 => Matrix3::new(ikk, ka, kb, ka, aa, ab, kb, ab, bb),
        1 => Matrix3::new(bb, kb, ab, kb, ikk, ka, ab, ka, aa),
        _ => Matrix3::new(aa, ab, ka, ab, bb, kb, ka, kb, ikk),
    }
}

/// The origin-form inertia `(m, h, I)` expressed in a frame whose origin is
/// at `−p` (same axes): `h' = h + m p`, `I' = I + m(|p|² 1 − p pᵀ) + 2(p·h) 1 − (h pᵀ + p hᵀ)`.
#[inline]
pub(crate) fn translate_inertia(y: &OriginInertia<f64>, p: &Vector3<f64>) -> OriginInertia<f64> {
    let (m, h) = (y.mass, y.h);
    let d = m * p.dot(p) + 2.0 * p.dot(&h);
    let hp = h * p.transpose();
    let mut i = y.inertia - (p * m) * p.transpose() - hp - hp.transpose();
    for r in 0..3 {
        i[(r, r)] += d;
    }
    OriginInertia {
        mass: m,
        h: h + p * m,
        inertia: i,
    }
}

impl LinkShape {
    /// `liMi.act(f)`: the force expressed in the parent frame.
    #[inline]
    pub(crate) fn force_act(&self, lim: &Se3<f64>, f: &Force<f64>) -> Force<f64> {
        match *self {
            LinkShape::Axis { k, c, s } => {
                let fl = rotate(k, c, s, &f.linear);
                Force::new(fl, rotate(k, c, s, &f.angular) + lim.translation.cross(&fl))
            }
            LinkShape::General => f.act(lim),
        }
    }

    /// `liMi.actInv(m)`: the parent's motion expressed in the child frame.
    #[inline]
    pub(crate) fn motion_act_inv(&self, lim: &Se3<f64>, m: &Motion<f64>) -> Motion<f64> {
        match *self {
            LinkShape::Axis { k, c, s } => Motion::new(
                rotate(k, c, -s, &(m.linear - lim.translation.cross(&m.angular))),
                rotate(k, c, -s, &m.angular),
            ),
            LinkShape::General => m.act_inv(lim),
        }
    }

    /// `liMi.act(Y)`: the child's inertia expressed in the parent frame.
    #[inline]
    pub(crate) fn inertia_act(&self, lim: &Se3<f64>, y: &OriginInertia<f64>) -> OriginInertia<f64> {
        match *self {
            LinkShape::Axis { k, c, s } => {
                let rotated = OriginInertia {
                    mass: y.mass,
                    h: rotate(k, c, s, &y.h),
                    inertia: rotate_symmetric(k, c, s, &y.inertia),
                };
                translate_inertia(&rotated, &lim.translation)
            }
            LinkShape::General => y.act(lim),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::Inertia;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-13)
    }

    #[test]
    fn specialised_actions_equal_the_general_ones() {
        let y = OriginInertia::from_inertia(&Inertia::new(
            1.7,
            Vector3::new(0.1, -0.2, 0.3),
            Matrix3::new(0.5, 0.01, -0.02, 0.01, 0.4, 0.03, -0.02, 0.03, 0.6),
        ));
        let f = Force::new(Vector3::new(0.3, -1.2, 2.0), Vector3::new(-0.7, 0.4, 1.1));
        let mo = Motion::new(Vector3::new(-0.5, 0.9, 0.2), Vector3::new(1.3, -0.6, 0.8));
        let p = Vector3::new(0.2, -0.4, 0.7);
        for k in 0..3 {
            for theta in [0.3, -2.1] {
                let (s, c) = f64::sin_cos(theta);
                let mut axis = Vector3::zeros();
                axis[k] = 1.0;
                let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), theta);
                let lim = Se3::new(*r.matrix(), p);
                let shape = LinkShape::Axis { k, c, s };
                let (a, b) = (shape.force_act(&lim, &f), f.act(&lim));
                assert!(close(a.to_vector().as_slice(), b.to_vector().as_slice()));
                let (a, b) = (shape.motion_act_inv(&lim, &mo), mo.act_inv(&lim));
                assert!(close(a.to_vector().as_slice(), b.to_vector().as_slice()));
                let (a, b) = (shape.inertia_act(&lim, &y), y.act(&lim));
                assert!(close(a.h.as_slice(), b.h.as_slice()));
                assert!(close(a.inertia.as_slice(), b.inertia.as_slice()));
                assert_eq!(a.mass, b.mass);
            }
        }
    }
}

#[cfg(test)]
mod solo12 {
    use super::LinkShape;
    use crate::multibody::{algorithms::forward_kinematics, from_urdf_file, Data, RootJoint};

    #[test]
    fn the_solo12_legs_take_the_principal_axis_path() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf");
        let m = from_urdf_file(path, RootJoint::FreeFlyer).unwrap();
        let mut d = Data::new(&m);
        forward_kinematics(&m, &mut d, &m.neutral());
        assert_eq!(d.shape[1], LinkShape::General);
        for i in 2..m.njoints() {
            assert!(
                matches!(d.shape[i], LinkShape::Axis { .. }),
                "joint {i}: {:?}",
                d.shape[i]
            );
        }
    }
}
