//! What the planner may ask of the world: is a drone-sized ball free here, now?
//!
//! The 2D surrogate answers from an obstacle raster ([`RasterAirspace`]); the
//! 3D sandbox answers with parry3d collision queries. Valid positions, height
//! adjustment and the rollout raster are all built from this one question.

use crate::geom::AtHeight;
use crate::geom::{Point2, Point3};
use crate::hash::fnv1a;
use serde::{Deserialize, Serialize};

/// The planner's view of obstacles and active no-fly volumes.
pub trait Airspace {
    /// Radius of the drone-sized ball used in every free-space test, metres.
    fn drone_radius(&self) -> f64;
    /// True when a drone-sized ball centred at `p` touches no obstacle and no no-fly volume active at `t_s`.
    fn is_free(&self, p: Point3, t_s: f64) -> bool;
    /// A key that changes whenever the set of active no-fly volumes changes (for caching per epoch).
    fn version_at(&self, _t_s: f64) -> u64 {
        0
    }
    /// Side of the map, metres (the map spans [0, L] in x and y).
    fn map_size_m(&self) -> f64;
    /// A key of the static layout (obstacles, zones, drone size), so caches never mix two
    /// different airspaces that report the same [`Airspace::version_at`].
    fn fingerprint(&self) -> u64 {
        0
    }
}

/// A boolean obstacle raster over the map at a fixed resolution (true = blocked).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleRaster {
    /// Raster side length in pixels.
    pub w: usize,
    /// Pixel size in metres.
    pub res_m: f64,
    /// Row-major (y * w + x) blocked flags.
    pub blocked: Vec<bool>,
}

impl ObstacleRaster {
    /// An all-free raster covering `size_m` at `res_m` metres per pixel.
    pub fn free(size_m: f64, res_m: f64) -> Self {
        let w = (size_m / res_m).ceil().max(1.0) as usize;
        Self { w, res_m, blocked: vec![false; w * w] }
    }
    /// Samples an airspace at height `h` and time `t_s`: a pixel is blocked when its centre is not free.
    pub fn from_airspace(air: &dyn Airspace, res_m: f64, h: f64, t_s: f64) -> Self {
        let mut r = Self::free(air.map_size_m(), res_m);
        for y in 0..r.w {
            for x in 0..r.w {
                let c = r.center(x, y);
                r.blocked[y * r.w + x] = !air.is_free(c.at_height(h), t_s);
            }
        }
        r
    }
    /// Marks every pixel whose centre lies in the axis-aligned rectangle [x0, x1] x [y0, y1].
    pub fn block_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        for y in 0..self.w {
            for x in 0..self.w {
                let c = self.center(x, y);
                if c.x >= x0 && c.x <= x1 && c.y >= y0 && c.y <= y1 {
                    self.blocked[y * self.w + x] = true;
                }
            }
        }
    }
    /// Centre of pixel (x, y) in metres.
    pub fn center(&self, x: usize, y: usize) -> Point2 {
        Point2::new((x as f64 + 0.5) * self.res_m, (y as f64 + 0.5) * self.res_m)
    }
    /// The pixel holding a point (clamped to the raster), or None outside the map.
    pub fn pixel_of(&self, p: Point2) -> Option<(usize, usize)> {
        let size = self.w as f64 * self.res_m;
        if !(p.x >= 0.0 && p.y >= 0.0 && p.x <= size && p.y <= size) {
            return None;
        }
        let x = ((p.x / self.res_m) as usize).min(self.w - 1);
        let y = ((p.y / self.res_m) as usize).min(self.w - 1);
        Some((x, y))
    }
    /// True when pixel (x, y) is blocked.
    pub fn is_blocked(&self, x: usize, y: usize) -> bool {
        self.blocked[y * self.w + x]
    }
}

/// An [`Airspace`] answered from a raster: obstacles at every height, no time dependence.
///
/// The 2D surrogate simulator uses this; a ball is free when no blocked pixel
/// lies within the drone radius of its centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RasterAirspace {
    /// The obstacle raster.
    pub raster: ObstacleRaster,
    /// Drone radius, metres.
    pub radius_m: f64,
}

impl Airspace for RasterAirspace {
    fn drone_radius(&self) -> f64 {
        self.radius_m
    }
    fn is_free(&self, p: Point3, _t_s: f64) -> bool {
        let r = &self.raster;
        let size = r.w as f64 * r.res_m;
        if !(p.x >= 0.0 && p.y >= 0.0 && p.x <= size && p.y <= size) {
            return false;
        }
        let rad = self.radius_m.max(0.0);
        let x0 = ((p.x - rad) / r.res_m).floor().max(0.0) as usize;
        let y0 = ((p.y - rad) / r.res_m).floor().max(0.0) as usize;
        let x1 = (((p.x + rad) / r.res_m).floor() as usize).min(r.w - 1);
        let y1 = (((p.y + rad) / r.res_m).floor() as usize).min(r.w - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                if !r.is_blocked(x, y) {
                    continue;
                }
                // Closest point of the pixel square to p: blocked if within the radius.
                let cx = p.x.clamp(x as f64 * r.res_m, (x + 1) as f64 * r.res_m);
                let cy = p.y.clamp(y as f64 * r.res_m, (y + 1) as f64 * r.res_m);
                if (cx - p.x).hypot(cy - p.y) < rad.max(1e-9) {
                    return false;
                }
            }
        }
        true
    }
    fn map_size_m(&self) -> f64 {
        self.raster.w as f64 * self.raster.res_m
    }
    fn fingerprint(&self) -> u64 {
        // Blocked flags packed 64 to a word, then the size, resolution and radius.
        let r = &self.raster;
        let packed = r.blocked.chunks(64).map(|c| c.iter().enumerate().fold(0u64, |acc, (k, b)| acc | ((*b as u64) << k)));
        fnv1a(packed.chain([r.w as u64, r.res_m.to_bits(), self.radius_m.to_bits()]))
    }
}
