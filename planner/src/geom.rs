//! Plain geometry values (metres; x east, y north, z up) shared by planner and simulators.

use serde::{Deserialize, Serialize};

/// A point or vector in the horizontal plane, in metres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec2 {
    /// East coordinate, metres.
    pub x: f64,
    /// North coordinate, metres.
    pub y: f64,
}

/// A point or vector in space, in metres (z up).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec3 {
    /// East coordinate, metres.
    pub x: f64,
    /// North coordinate, metres.
    pub y: f64,
    /// Height above ground, metres.
    pub z: f64,
}

impl Vec2 {
    /// Builds a 2D vector.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    /// Euclidean distance to `o`.
    pub fn dist(self, o: Vec2) -> f64 {
        self.dist2(o).sqrt()
    }
    /// Squared Euclidean distance to `o` (for comparisons; no square root).
    pub fn dist2(self, o: Vec2) -> f64 {
        let (dx, dy) = (self.x - o.x, self.y - o.y);
        dx * dx + dy * dy
    }
    /// Lifts to 3D at height `z`.
    pub fn at_height(self, z: f64) -> Vec3 {
        Vec3::new(self.x, self.y, z)
    }
    /// True when both coordinates are finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Vec3 {
    /// Builds a 3D vector.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }
    /// The horizontal part.
    pub fn xy(self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
    /// Euclidean distance to `o`.
    pub fn dist(self, o: Vec3) -> f64 {
        ((self.x - o.x).powi(2) + (self.y - o.y).powi(2) + (self.z - o.z).powi(2)).sqrt()
    }
    /// True when all coordinates are finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}
