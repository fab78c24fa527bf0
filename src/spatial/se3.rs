//! Rigid transformations.

use nalgebra::{Matrix3, Matrix6, RealField, UnitQuaternion, Vector3};

use super::skew;

/// A rigid transformation `M = (R, p)`: `x_parent = R x_child + p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3<T: RealField + Copy> {
    /// Rotation `R` (child axes in the parent frame).
    pub rotation: Matrix3<T>,
    /// Translation `p` (child origin in the parent frame).
    pub translation: Vector3<T>,
}

impl<T: RealField + Copy> Se3<T> {
    /// `M = (R, p)`.
    #[inline]
    pub fn new(rotation: Matrix3<T>, translation: Vector3<T>) -> Self {
        Self { rotation, translation }
    }

    /// The identity.
    #[inline]
    pub fn identity() -> Self {
        Self::new(Matrix3::identity(), Vector3::zeros())
    }

    /// From a unit quaternion and a translation.
    #[inline]
    pub fn from_quaternion(q: &UnitQuaternion<T>, translation: Vector3<T>) -> Self {
        Self::new(q.to_rotation_matrix().into_inner(), translation)
    }

    /// From roll–pitch–yaw angles (URDF convention: `R = Rz(yaw) Ry(pitch) Rx(roll)`).
    pub fn from_rpy_xyz(rpy: [T; 3], xyz: [T; 3]) -> Self {
        let r = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        Self::new(r, Vector3::new(xyz[0], xyz[1], xyz[2]))
    }

    /// `self · other`.
    #[inline]
    pub fn compose(&self, other: &Self) -> Self {
        Self::new(
            self.rotation * other.rotation,
            self.rotation * other.translation + self.translation,
        )
    }

    /// `M⁻¹ = (Rᵀ, −Rᵀp)`.
    #[inline]
    pub fn inverse(&self) -> Self {
        let rt = self.rotation.transpose();
        Self::new(rt, -(rt * self.translation))
    }

    /// `M⁻¹ · other`.
    #[inline]
    pub fn inverse_compose(&self, other: &Self) -> Self {
        let rt = self.rotation.transpose();
        Self::new(rt * other.rotation, rt * (other.translation - self.translation))
    }

    /// `R x + p`.
    #[inline]
    pub fn act_point(&self, x: &Vector3<T>) -> Vector3<T> {
        self.rotation * x + self.translation
    }

    /// `Rᵀ (x − p)`.
    #[inline]
    pub fn act_inv_point(&self, x: &Vector3<T>) -> Vector3<T> {
        self.rotation.transpose() * (x - self.translation)
    }

    /// The action matrix on motions, `[[R, [p]×R], [0, R]]` (Pinocchio's `toActionMatrix`).
    pub fn action_matrix(&self) -> Matrix6<T> {
        let mut m = Matrix6::zeros();
        let r = self.rotation;
        let pr = skew(&self.translation) * r;
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&pr);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
        m
    }

    /// The action matrix of `M⁻¹` on motions.
    pub fn action_matrix_inverse(&self) -> Matrix6<T> {
        self.inverse().action_matrix()
    }

    /// The dual action matrix on forces, `[[R, 0], [[p]×R, R]]`.
    pub fn dual_action_matrix(&self) -> Matrix6<T> {
        let mut m = Matrix6::zeros();
        let r = self.rotation;
        let pr = skew(&self.translation) * r;
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&pr);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
        m
    }
}
