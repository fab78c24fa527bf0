//! Spatial inertias.

use nalgebra::{Matrix3, Matrix6, RealField, Vector3};

use super::{skew, Force, Motion, Se3};

/// A rigid body's spatial inertia: mass `m`, centre of mass `c` and
/// rotational inertia `I_c` about the centre of mass, in some frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia<T: RealField + Copy> {
    /// Mass.
    pub mass: T,
    /// Centre of mass.
    pub lever: Vector3<T>,
    /// Rotational inertia about the centre of mass.
    pub inertia: Matrix3<T>,
}

impl<T: RealField + Copy> Inertia<T> {
    /// `(m, c, I_c)`.
    pub fn new(mass: T, lever: Vector3<T>, inertia: Matrix3<T>) -> Self {
        Self { mass, lever, inertia }
    }

    /// The zero inertia.
    pub fn zero() -> Self {
        Self::new(T::zero(), Vector3::zeros(), Matrix3::zeros())
    }

    /// `I·m = (m(v − c × ω), I_c ω + c × f)`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion<T>) -> Force<T> {
        let f = (v.linear - self.lever.cross(&v.angular)) * self.mass;
        Force::new(f, self.inertia * v.angular + self.lever.cross(&f))
    }

    /// The inertia expressed in the parent frame of `m`.
    pub fn act(&self, m: &Se3<T>) -> Self {
        Self::new(
            self.mass,
            m.act_point(&self.lever),
            m.rotation * self.inertia * m.rotation.transpose(),
        )
    }

    /// The inertia expressed in the child frame of `m`.
    pub fn act_inv(&self, m: &Se3<T>) -> Self {
        let rt = m.rotation.transpose();
        Self::new(self.mass, m.act_inv_point(&self.lever), rt * self.inertia * m.rotation)
    }

    /// The sum of two inertias (both in the same frame): the combined mass, centre
    /// of mass, and rotational inertia about the new centre (parallel axes).
    pub fn add(&self, o: &Self) -> Self {
        let m = self.mass + o.mass;
        if m == T::zero() {
            return Self::zero();
        }
        let c = (self.lever * self.mass + o.lever * o.mass) / m;
        let d1 = self.lever - c;
        let d2 = o.lever - c;
        let s1 = skew(&d1);
        let s2 = skew(&d2);
        let i = self.inertia + o.inertia - s1 * s1 * self.mass - s2 * s2 * o.mass;
        Self::new(m, c, i)
    }

    /// The 6×6 matrix, linear part first: `[[mI, −m[c]×], [m[c]×, I_c − m[c]×²]]`.
    pub fn matrix(&self) -> Matrix6<T> {
        let mut out = Matrix6::zeros();
        let sc = skew(&self.lever) * self.mass;
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-sc));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&sc);
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.inertia - skew(&self.lever) * sc));
        out
    }
}

/// A spatial inertia in origin form: mass `m`, first moment `h = m c` and
/// rotational inertia `I_o = I_c + m [c]×ᵀ[c]×` about the frame origin. Sums
/// of bodies are plain sums in this form, which makes it the cheap
/// representation for composite inertias.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OriginInertia<T: RealField + Copy> {
    /// Mass.
    pub mass: T,
    /// First moment of mass `m c`.
    pub h: Vector3<T>,
    /// Rotational inertia about the origin.
    pub inertia: Matrix3<T>,
}

impl<T: RealField + Copy> OriginInertia<T> {
    /// From the centre-of-mass form.
    pub fn from_inertia(y: &Inertia<T>) -> Self {
        // [c]×ᵀ[c]× = |c|² 1 − c cᵀ.
        let c = y.lever;
        let mut inertia = y.inertia - c * c.transpose() * y.mass;
        let cc = c.dot(&c) * y.mass;
        for d in 0..3 {
            inertia[(d, d)] += cc;
        }
        Self {
            mass: y.mass,
            h: c * y.mass,
            inertia,
        }
    }

    /// The inertia `y` of a body placed at `m = (R, p)`, expressed in the outer
    /// frame (the world, for `m = oMi`): `c' = R c + p`,
    /// `I_o = R I_c Rᵀ + m(|c'|² 1 − c' c'ᵀ)`.
    #[inline]
    pub fn placed(y: &Inertia<T>, m: &Se3<T>) -> Self {
        let c = m.act_point(&y.lever);
        let mut io = m.rotation * y.inertia * m.rotation.transpose() - c * c.transpose() * y.mass;
        let cc = c.dot(&c) * y.mass;
        for d in 0..3 {
            io[(d, d)] += cc;
        }
        Self {
            mass: y.mass,
            h: c * y.mass,
            inertia: io,
        }
    }

    /// Back to the centre-of-mass form (zero for a zero mass).
    pub fn to_inertia(&self) -> Inertia<T> {
        if self.mass == T::zero() {
            return Inertia::zero();
        }
        let c = self.h / self.mass;
        let s = skew(&c);
        Inertia::new(self.mass, c, self.inertia + s * s * self.mass)
    }

    /// `I·m = (m v − h × ω, I_o ω + h × v)`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion<T>) -> Force<T> {
        Force::new(
            v.linear * self.mass - self.h.cross(&v.angular),
            self.inertia * v.angular + self.h.cross(&v.linear),
        )
    }

    /// The inertia expressed in the parent frame of `m = (R, p)`:
    /// `h' = Rh + m p`, `I' = R I_o Rᵀ + m(|p|²I − p pᵀ) + 2(p·Rh) I − (Rh pᵀ + p (Rh)ᵀ)`.
    pub fn act(&self, m: &Se3<T>) -> Self {
        let rh = m.rotation * self.h;
        let p = m.translation;
        let two = T::one() + T::one();
        let pp = p.dot(&p);
        let prh = p.dot(&rh);
        let mut i = m.rotation * self.inertia * m.rotation.transpose();
        i += (Matrix3::identity() * pp - p * p.transpose()) * self.mass;
        i += Matrix3::identity() * (two * prh) - (rh * p.transpose() + p * rh.transpose());
        Self {
            mass: self.mass,
            h: rh + p * self.mass,
            inertia: i,
        }
    }

    /// The sum of two inertias expressed in the same frame.
    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            inertia: self.inertia + o.inertia,
        }
    }
}
