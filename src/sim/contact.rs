//! One penalty contact: a spring–damper to an anchor, unilateral, in a
//! Coulomb cone with a sliding anchor.

use nalgebra::Vector3;

use super::terrain::Terrain;

/// The contact law's constants (defaults: the paper's `k = 1e5 N/m`,
/// `b = 3e2 N·s/m`, `μ = 0.7`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Spring stiffness `k` (N/m), the same in every direction.
    pub stiffness: f64,
    /// Damping `b` (N·s/m).
    pub damping: f64,
    /// Friction coefficient `μ`.
    pub friction: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            stiffness: 1e5,
            damping: 3e2,
            friction: 0.7,
        }
    }
}

/// A contact point (the origin of a frame) and its contact state.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactPoint {
    /// The frame.
    pub frame: usize,
    /// The anchor `a` while in contact (world), set at touchdown.
    pub anchor: Option<Vector3<f64>>,
    /// The outward normal of the surface touched.
    pub normal: Vector3<f64>,
    /// The force on the robot at the last evaluation (world axes, N).
    pub force: Vector3<f64>,
    /// Whether that force was on the cone's boundary (the anchor slid).
    pub sliding: bool,
}

impl ContactPoint {
    /// A point not in contact.
    pub fn new(frame: usize) -> Self {
        Self {
            frame,
            anchor: None,
            normal: Vector3::z(),
            force: Vector3::zeros(),
            sliding: false,
        }
    }

    /// The force at position `p` and velocity `v` (world): zero out of the
    /// terrain (the anchor is released); otherwise `f = k(a − p) − b v`,
    /// zero if it would pull (`f·n ≤ 0`), and with a tangential part
    /// `f_t` beyond `μ f_n` scaled onto the cone, the anchor moved by
    /// `(f_t' − f_t)/k` so that the spring gives exactly that force.
    pub fn update(&mut self, c: &ContactParams, terrain: &Terrain, p: &Vector3<f64>, v: &Vector3<f64>) {
        self.sliding = false;
        let Some(pen) = terrain.penetration(p) else {
            self.anchor = None;
            self.force = Vector3::zeros();
            return;
        };
        let anchor = match self.anchor {
            Some(a) => a,
            None => {
                self.normal = pen.normal;
                pen.surface
            }
        };
        let n = self.normal;
        let f = (anchor - p) * c.stiffness - v * c.damping;
        let fnormal = f.dot(&n);
        if fnormal <= 0.0 {
            self.anchor = Some(anchor);
            self.force = Vector3::zeros();
            return;
        }
        let ft = f - n * fnormal;
        let limit = c.friction * fnormal;
        let norm_t = ft.norm();
        if norm_t > limit {
            let ft_cone = ft * (limit / norm_t);
            self.anchor = Some(anchor + (ft_cone - ft) / c.stiffness);
            self.force = n * fnormal + ft_cone;
            self.sliding = true;
        } else {
            self.anchor = Some(anchor);
            self.force = f;
        }
    }

    /// The normal component of the force, `f·n` (non-negative: contacts do
    /// not pull; zero out of contact).
    pub fn normal_force(&self) -> f64 {
        self.force.dot(&self.normal)
    }

    /// The energy stored in the spring, `½k‖a − p‖²` (zero out of contact).
    pub fn spring_energy(&self, c: &ContactParams, p: &Vector3<f64>) -> f64 {
        self.anchor.map_or(0.0, |a| 0.5 * c.stiffness * (a - p).norm_squared())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_law_is_unilateral_and_in_the_cone() {
        let c = ContactParams::default();
        let t = Terrain::flat();
        let mut pt = ContactPoint::new(0);
        // Above the floor: nothing.
        pt.update(&c, &t, &Vector3::new(0.0, 0.0, 0.01), &Vector3::zeros());
        assert_eq!((pt.anchor, pt.force), (None, Vector3::zeros()));
        // 1 mm in, at rest: k·1 mm up; the anchor on the surface below.
        pt.update(&c, &t, &Vector3::new(0.1, 0.2, -1e-3), &Vector3::zeros());
        assert_eq!(pt.anchor, Some(Vector3::new(0.1, 0.2, 0.0)));
        assert!((pt.force - Vector3::new(0.0, 0.0, 100.0)).norm() < 1e-9);
        // Moving up fast enough to pull: zero force, anchor kept.
        pt.update(&c, &t, &Vector3::new(0.1, 0.2, -1e-3), &Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(pt.force, Vector3::zeros());
        assert!(pt.anchor.is_some());
        // Dragged 1 cm sideways: 1000 N tangential against 100 N normal, so
        // the force sits on the cone and the anchor follows to 0.7 mm behind.
        pt.update(&c, &t, &Vector3::new(0.11, 0.2, -1e-3), &Vector3::zeros());
        assert!(pt.sliding);
        assert!((pt.force - Vector3::new(-70.0, 0.0, 100.0)).norm() < 1e-9);
        let a = pt.anchor.unwrap();
        assert!((a - Vector3::new(0.11 - 7e-4, 0.2, 0.0)).norm() < 1e-12);
        // Out of the floor: released.
        pt.update(&c, &t, &Vector3::new(0.11, 0.2, 1e-4), &Vector3::zeros());
        assert_eq!(pt.anchor, None);
    }
}
