//! The ground of a simulation: a horizontal floor and axis-aligned blocks.

use nalgebra::Vector3;

/// An axis-aligned box: its centre and half-extents (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    pub center: Vector3<f64>,
    pub half: Vector3<f64>,
}

impl Block {
    /// A block standing on the floor at height `floor`: its footprint
    /// centred at `(x, y)`, of size `sx × sy` and height `h`.
    pub fn on_floor(x: f64, y: f64, sx: f64, sy: f64, h: f64, floor: f64) -> Self {
        Self {
            center: Vector3::new(x, y, floor + 0.5 * h),
            half: Vector3::new(0.5 * sx, 0.5 * sy, 0.5 * h),
        }
    }

    /// Whether the block covers the horizontal position `(x, y)`.
    fn covers(&self, x: f64, y: f64) -> bool {
        (x - self.center.x).abs() <= self.half.x && (y - self.center.y).abs() <= self.half.y
    }

    /// The point's penetration through the block's nearest face, if inside.
    fn penetration(&self, p: &Vector3<f64>) -> Option<Penetration> {
        let d = p - self.center;
        let mut best: Option<Penetration> = None;
        for axis in 0..3 {
            let depth = self.half[axis] - d[axis].abs();
            if depth < 0.0 {
                return None;
            }
            if best.as_ref().is_none_or(|b| depth < b.depth) {
                let mut normal = Vector3::zeros();
                normal[axis] = if d[axis] >= 0.0 { 1.0 } else { -1.0 };
                best = Some(Penetration {
                    depth,
                    normal,
                    surface: p + normal * depth,
                });
            }
        }
        best
    }
}

/// Where a point is inside the terrain: how deep, the outward normal of the
/// surface it went through, and the point of that surface above it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penetration {
    pub depth: f64,
    pub normal: Vector3<f64>,
    pub surface: Vector3<f64>,
}

/// A floor at height `floor` (normal `+z`) and axis-aligned blocks.
#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    pub floor: f64,
    pub blocks: Vec<Block>,
}

/// A terrain that is not a terrain.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TerrainError {
    #[error("the floor height is not finite ({0})")]
    Floor(f64),
    #[error(
        "block {index}: its centre and half-extents must be finite and its extents positive (half-extents {half:?})"
    )]
    Block { index: usize, half: [f64; 3] },
}

impl Default for Terrain {
    fn default() -> Self {
        Self::flat()
    }
}

impl Terrain {
    /// The floor `z = 0` alone.
    pub fn flat() -> Self {
        Self {
            floor: 0.0,
            blocks: Vec::new(),
        }
    }

    /// Checks the floor and the blocks.
    pub fn validate(&self) -> Result<(), TerrainError> {
        if !self.floor.is_finite() {
            return Err(TerrainError::Floor(self.floor));
        }
        for (index, b) in self.blocks.iter().enumerate() {
            let ok = b.center.iter().all(|c| c.is_finite()) && b.half.iter().all(|h| h.is_finite() && *h > 0.0);
            if !ok {
                return Err(TerrainError::Block {
                    index,
                    half: [b.half.x, b.half.y, b.half.z],
                });
            }
        }
        Ok(())
    }

    /// The height of the top surface at `(x, y)`: the floor, or the highest
    /// block covering the position.
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.blocks
            .iter()
            .filter(|b| b.covers(x, y))
            .map(|b| b.center.z + b.half.z)
            .fold(self.floor, f64::max)
    }

    /// The point's penetration, if it is inside the floor or a block: the
    /// shallowest of those it is in (the surface it most likely came
    /// through).
    pub fn penetration(&self, p: &Vector3<f64>) -> Option<Penetration> {
        let floor = (p.z < self.floor).then(|| Penetration {
            depth: self.floor - p.z,
            normal: Vector3::z(),
            surface: Vector3::new(p.x, p.y, self.floor),
        });
        self.blocks
            .iter()
            .filter_map(|b| b.penetration(p))
            .chain(floor)
            .min_by(|a, b| a.depth.total_cmp(&b.depth))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_and_block_penetrations() {
        let t = Terrain {
            floor: 0.0,
            blocks: vec![Block::on_floor(0.3, 0.0, 0.1, 0.1, 0.03, 0.0)],
        };
        assert!(t.validate().is_ok());
        assert_eq!(t.penetration(&Vector3::new(0.0, 0.0, 0.01)), None);
        let p = t.penetration(&Vector3::new(0.0, 0.0, -0.002)).unwrap();
        assert!((p.depth - 0.002).abs() < 1e-15 && p.normal == Vector3::z() && p.surface.z == 0.0);
        // On top of the block, 1 mm deep: its top face.
        let p = t.penetration(&Vector3::new(0.31, 0.01, 0.029)).unwrap();
        assert!((p.depth - 0.001).abs() < 1e-12 && p.normal == Vector3::z());
        assert!((p.surface.z - 0.03).abs() < 1e-15);
        // Through its side, 2 mm in.
        let p = t.penetration(&Vector3::new(0.252, 0.0, 0.01)).unwrap();
        assert!((p.depth - 0.002).abs() < 1e-12 && p.normal == -Vector3::x());
        assert_eq!(t.height_at(0.3, 0.0), 0.03);
        assert_eq!(t.height_at(0.5, 0.0), 0.0);
        let bad = Terrain {
            floor: 0.0,
            blocks: vec![Block::on_floor(0.3, 0.0, 0.1, 0.0, 0.03, 0.0)],
        };
        assert!(matches!(bad.validate(), Err(TerrainError::Block { index: 0, .. })));
        assert!(Terrain {
            floor: f64::NAN,
            blocks: vec![]
        }
        .validate()
        .is_err());
    }
}
