//! Spatial motions (twists) and forces (wrenches).

use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use nalgebra::{RealField, Vector3, Vector6};

use super::Se3;

/// A spatial motion `(v, ω)`: linear velocity of the point at the frame
/// origin, and angular velocity, both in the frame's axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion<T: RealField + Copy> {
    /// Linear part `v`.
    pub linear: Vector3<T>,
    /// Angular part `ω`.
    pub angular: Vector3<T>,
}

/// A spatial force `(f, τ)`: force, and moment about the frame origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Force<T: RealField + Copy> {
    /// Linear part `f`.
    pub linear: Vector3<T>,
    /// Angular part `τ`.
    pub angular: Vector3<T>,
}

macro_rules! six_vector {
    ($t:ident) => {
        impl<T: RealField + Copy> $t<T> {
            /// From its linear and angular parts.
            #[inline]
            pub fn new(linear: Vector3<T>, angular: Vector3<T>) -> Self {
                Self { linear, angular }
            }
            /// Zero.
            #[inline]
            pub fn zero() -> Self {
                Self::new(Vector3::zeros(), Vector3::zeros())
            }
            /// As a 6-vector, linear part first.
            #[inline]
            pub fn to_vector(&self) -> Vector6<T> {
                Vector6::new(
                    self.linear.x,
                    self.linear.y,
                    self.linear.z,
                    self.angular.x,
                    self.angular.y,
                    self.angular.z,
                )
            }
            /// From a 6-vector, linear part first.
            #[inline]
            pub fn from_slice(s: &[T]) -> Self {
                Self::new(Vector3::new(s[0], s[1], s[2]), Vector3::new(s[3], s[4], s[5]))
            }
        }
        impl<T: RealField + Copy> Add for $t<T> {
            type Output = Self;
            #[inline]
            fn add(self, o: Self) -> Self {
                Self::new(self.linear + o.linear, self.angular + o.angular)
            }
        }
        impl<T: RealField + Copy> Sub for $t<T> {
            type Output = Self;
            #[inline]
            fn sub(self, o: Self) -> Self {
                Self::new(self.linear - o.linear, self.angular - o.angular)
            }
        }
        impl<T: RealField + Copy> AddAssign for $t<T> {
            #[inline]
            fn add_assign(&mut self, o: Self) {
                self.linear += o.linear;
                self.angular += o.angular;
            }
        }
        impl<T: RealField + Copy> SubAssign for $t<T> {
            #[inline]
            fn sub_assign(&mut self, o: Self) {
                self.linear -= o.linear;
                self.angular -= o.angular;
            }
        }
        impl<T: RealField + Copy> Neg for $t<T> {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                Self::new(-self.linear, -self.angular)
            }
        }
        impl<T: RealField + Copy> Mul<T> for $t<T> {
            type Output = Self;
            #[inline]
            fn mul(self, s: T) -> Self {
                Self::new(self.linear * s, self.angular * s)
            }
        }
    };
}

six_vector!(Motion);
six_vector!(Force);

impl<T: RealField + Copy> Motion<T> {
    /// `M.act(m)`: the motion expressed in the parent frame,
    /// `ω' = Rω`, `v' = Rv + p × ω'`.
    #[inline]
    pub fn act(&self, m: &Se3<T>) -> Self {
        let w = m.rotation * self.angular;
        Self::new(m.rotation * self.linear + m.translation.cross(&w), w)
    }

    /// `M.actInv(m)`: the motion expressed in the child frame,
    /// `ω' = Rᵀω`, `v' = Rᵀ(v − p × ω)`.
    #[inline]
    pub fn act_inv(&self, m: &Se3<T>) -> Self {
        let rt = m.rotation.transpose();
        Self::new(
            rt * (self.linear - m.translation.cross(&self.angular)),
            rt * self.angular,
        )
    }

    /// Motion cross product `self ×ₘ m = (ω × v₂ + v × ω₂, ω × ω₂)`.
    #[inline]
    pub fn cross(&self, m: &Self) -> Self {
        Self::new(
            self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            self.angular.cross(&m.angular),
        )
    }

    /// Dual cross product `self ×* f = (ω × f, ω × τ + v × f)`.
    #[inline]
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force::new(
            self.angular.cross(&f.linear),
            self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        )
    }

    /// The power `⟨m, f⟩ = v·f + ω·τ`.
    #[inline]
    pub fn dot(&self, f: &Force<T>) -> T {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }
}

impl<T: RealField + Copy> Force<T> {
    /// `M.act(f)`: the force expressed in the parent frame,
    /// `f' = Rf`, `τ' = Rτ + p × f'`.
    #[inline]
    pub fn act(&self, m: &Se3<T>) -> Self {
        let f = m.rotation * self.linear;
        Self::new(f, m.rotation * self.angular + m.translation.cross(&f))
    }

    /// `M.actInv(f)`: `f' = Rᵀf`, `τ' = Rᵀ(τ − p × f)`.
    #[inline]
    pub fn act_inv(&self, m: &Se3<T>) -> Self {
        let rt = m.rotation.transpose();
        Self::new(
            rt * self.linear,
            rt * (self.angular - m.translation.cross(&self.linear)),
        )
    }
}
