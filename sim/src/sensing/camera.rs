//! The forward camera: a frustum fixed to the drone (yawing with it, fixed pitch), what it
//! sees through the scene's occluders, and which planning-grid cells it searched this frame.
//!
//! A point is *in view* when it lies inside the four side planes of the frustum, in front
//! of the camera, and within `range_m` (slant distance; the far end is a sphere cap, not a
//! plane). It is *seen* when it is in view and the segment from the camera to it is not
//! blocked by an obstacle ([`Scene::ray_blocked`]).
//!
//! Cell coverage ([`Camera::seen_cells`]): each cell's ground is sampled at an s x s
//! lattice of points at [`TARGET_SIGHT_HEIGHT_M`] (the height targets are sighted at too).
//! Its `visible_fraction` is the share of samples seen, and its `p_detect` is the mean over
//! *all* samples of `seen * p(range)`: the chance a target placed uniformly in the cell
//! would be detected this frame, the number the "searched, nothing found" update needs.
//! A cell is reported when `visible_fraction >= min_visible_fraction` (default 1/2).

use crate::physics::scene::Scene;
use crate::world;
use sarbox_planner::{Cell, Grid, Point2, Point3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Height above ground at which targets and cell ground samples are sighted, metres.
pub const TARGET_SIGHT_HEIGHT_M: f64 = 0.5;

/// Errors of the camera model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CameraError {
    /// A camera parameter is out of range.
    #[error("camera `{name}` is {value}; {why}")]
    BadParam {
        /// Field name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// Allowed range.
        why: &'static str,
    },
}

/// How [`Camera::seen_cells`] samples cells.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoverageSampling {
    /// Lattice side s: each cell is sampled at s x s ground points.
    pub samples_per_side: usize,
    /// Smallest share of a cell's samples that must be seen for the cell to be reported.
    pub min_visible_fraction: f64,
}

impl Default for CoverageSampling {
    fn default() -> Self {
        Self { samples_per_side: 3, min_visible_fraction: 0.5 }
    }
}

/// A planning cell seen in one frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeenCell {
    /// The cell.
    pub cell: Cell,
    /// Share of the cell's ground samples seen, in (0, 1].
    pub visible_fraction: f64,
    /// Probability that a target uniformly placed in the cell is detected this frame.
    pub p_detect: f64,
}

/// The forward camera: intrinsic parameters plus the current pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    half_hfov_rad: f64,
    half_vfov_rad: f64,
    pitch_rad: f64,
    range_m: f64,
    frame_rate_hz: f64,
    position: Point3,
    yaw_rad: f64,
    forward: Vector3,
    right: Vector3,
    up: Vector3,
    // Inward normals of the left, right, top and bottom planes (all through the apex).
    planes: [Vector3; 4],
}

impl Camera {
    /// A camera from the world's camera section, at the origin looking east.
    pub fn new(spec: &world::CameraSpec) -> Result<Self, CameraError> {
        let bad = |name, value, why| Err(CameraError::BadParam { name, value, why });
        if !(spec.hfov_deg.is_finite() && spec.hfov_deg > 0.0 && spec.hfov_deg < 180.0) {
            return bad("hfov_deg", spec.hfov_deg, "must be in (0, 180)");
        }
        if !(spec.vfov_deg.is_finite() && spec.vfov_deg > 0.0 && spec.vfov_deg < 180.0) {
            return bad("vfov_deg", spec.vfov_deg, "must be in (0, 180)");
        }
        if !(spec.pitch_deg.is_finite() && spec.pitch_deg.abs() <= 90.0) {
            return bad("pitch_deg", spec.pitch_deg, "must be in [-90, 90]");
        }
        if !(spec.range_m.is_finite() && spec.range_m > 0.0) {
            return bad("range_m", spec.range_m, "must be a positive distance");
        }
        if !(spec.frame_rate_hz.is_finite() && spec.frame_rate_hz > 0.0) {
            return bad("frame_rate_hz", spec.frame_rate_hz, "must be positive");
        }
        let mut c = Self {
            half_hfov_rad: spec.hfov_deg.to_radians() / 2.0,
            half_vfov_rad: spec.vfov_deg.to_radians() / 2.0,
            pitch_rad: spec.pitch_deg.to_radians(),
            range_m: spec.range_m,
            frame_rate_hz: spec.frame_rate_hz,
            position: Point3::origin(),
            yaw_rad: 0.0,
            forward: Vector3::x(),
            right: -Vector3::y(),
            up: Vector3::z(),
            planes: [Vector3::zeros(); 4],
        };
        c.set_pose(Point3::origin(), 0.0);
        Ok(c)
    }

    /// Moves the camera with the drone: position and yaw (radians CCW from east).
    pub fn set_pose(&mut self, position: Point3, yaw_rad: f64) {
        self.position = position;
        self.yaw_rad = yaw_rad;
        let (sy, cy) = yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        // Pitch is positive up (the world file's -45 looks down).
        let f = Vector3::new(cp * cy, cp * sy, sp);
        let r = Vector3::new(sy, -cy, 0.0);
        let u = r.cross(&f);
        let (sh, ch) = self.half_hfov_rad.sin_cos();
        let (sv, cv) = self.half_vfov_rad.sin_cos();
        // A point d is inside the left/right planes when |d.r| <= tan(h) d.f, i.e.
        // d.(f sin h - r cos h) >= 0 and d.(f sin h + r cos h) >= 0; same for up/down.
        self.planes = [f * sh - r * ch, f * sh + r * ch, f * sv - u * cv, f * sv + u * cv];
        self.forward = f;
        self.right = r;
        self.up = u;
    }

    /// Camera position, metres.
    pub fn position(&self) -> Point3 {
        self.position
    }
    /// Camera yaw, radians CCW from east.
    pub fn yaw_rad(&self) -> f64 {
        self.yaw_rad
    }
    /// Unit optical axis.
    pub fn forward(&self) -> Vector3 {
        self.forward
    }
    /// Unit image-right axis (horizontal).
    pub fn right(&self) -> Vector3 {
        self.right
    }
    /// Unit image-up axis.
    pub fn up(&self) -> Vector3 {
        self.up
    }

    /// Direction (not normalised) of the ray through normalised image coordinates
    /// `(u, v)` in `[-1, 1]²` (u right, v up; the corners are the frustum edges).
    pub fn image_ray(&self, u: f64, v: f64) -> Vector3 {
        let (th, tv) = (self.half_hfov_rad.tan(), self.half_vfov_rad.tan());
        self.forward + (self.right * (u * th) + self.up * (v * tv))
    }

    /// Where the ray through image point `(u, v)` meets the horizontal plane at `z_m`, if in range.
    pub fn image_to_plane(&self, u: f64, v: f64, z_m: f64) -> Option<Point3> {
        let d = self.image_ray(u, v);
        if d.z >= -1e-12 {
            return None;
        }
        let t = (z_m - self.position.z) / d.z;
        if t <= 0.0 {
            return None;
        }
        let q = self.position + d * t;
        (self.range_to(q) <= self.range_m).then_some(q)
    }

    /// Farthest slant distance seen, metres.
    pub fn range_m(&self) -> f64 {
        self.range_m
    }
    /// Time between frames, seconds.
    pub fn frame_period_s(&self) -> f64 {
        1.0 / self.frame_rate_hz
    }

    /// Slant distance from the camera to `p`, metres.
    pub fn range_to(&self, p: Point3) -> f64 {
        (p - self.position).norm()
    }

    /// True when `p` is inside the frustum (side planes, in front, within range); ignores occlusion.
    pub fn in_frustum(&self, p: Point3) -> bool {
        let d = p - self.position;
        if d.norm_squared() > self.range_m * self.range_m || d.dot(&self.forward) <= 0.0 {
            return false;
        }
        self.planes.iter().all(|n| d.dot(n) >= 0.0)
    }

    /// True when `p` is in the frustum and an unblocked ray reaches it.
    pub fn sees(&self, scene: &Scene, p: Point3) -> bool {
        self.in_frustum(p) && !scene.ray_blocked(self.position, p)
    }

    /// Axis-aligned ground bounds (min, max) that contain every in-view point at heights in `[0, z_top]`.
    ///
    /// The frustum within range lies in the ball of radius `range_m` around the camera, so
    /// the square around that ball's horizontal disc bounds it (the frustum test then
    /// rejects the samples outside the real footprint at a few ns each).
    pub fn ground_bounds(&self) -> (Point2, Point2) {
        let r = self.range_m;
        let p = self.position;
        (Point2::new(p.x - r, p.y - r), Point2::new(p.x + r, p.y + r))
    }

    /// The planning cells whose ground this frame sees, in row-major cell order.
    ///
    /// `p_of_range` is the detection probability at a slant range (see
    /// [`crate::sensing::conditions::PerceptionParams::p_detect_at`]).
    pub fn seen_cells(&self, scene: &Scene, grid: &Grid, sampling: &CoverageSampling, p_of_range: impl Fn(f64) -> f64) -> Vec<SeenCell> {
        let s = sampling.samples_per_side.max(1);
        let total = (s * s) as f64;
        let cs = grid.cell_size();
        let (lo, hi) = self.ground_bounds();
        let n = grid.n as i64;
        let to_idx = |v: f64| ((v / cs).floor() as i64).clamp(0, n - 1);
        if hi.x < 0.0 || hi.y < 0.0 || lo.x > grid.size_m || lo.y > grid.size_m || n == 0 {
            return Vec::new();
        }
        let (i0, i1, j0, j1) = (to_idx(lo.x), to_idx(hi.x), to_idx(lo.y), to_idx(hi.y));
        let mut out = Vec::new();
        for j in j0..=j1 {
            for i in i0..=i1 {
                let (ox, oy) = (i as f64 * cs, j as f64 * cs);
                let mut seen = 0usize;
                let mut p_sum = 0.0;
                for b in 0..s {
                    for a in 0..s {
                        let q = Point3::new(
                            ox + (a as f64 + 0.5) / s as f64 * cs,
                            oy + (b as f64 + 0.5) / s as f64 * cs,
                            TARGET_SIGHT_HEIGHT_M,
                        );
                        if self.sees(scene, q) {
                            seen += 1;
                            p_sum += p_of_range(self.range_to(q)).clamp(0.0, 1.0);
                        }
                    }
                }
                if seen == 0 {
                    continue;
                }
                let frac = seen as f64 / total;
                if frac + 1e-12 >= sampling.min_visible_fraction {
                    out.push(SeenCell { cell: Cell::new(i as u16, j as u16), visible_fraction: frac, p_detect: p_sum / total });
                }
            }
        }
        out
    }
}
