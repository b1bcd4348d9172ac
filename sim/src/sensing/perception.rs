//! Seeded, noisy perception: what the camera reports about the vehicles it sees in a frame.
//!
//! For each vehicle present (its `appears_at_s` has passed) and seen by the camera (in the
//! frustum, ray unblocked) at slant range r:
//! - it is detected with probability `p(r) = p_detect_max / (1 + (r / range_half_m)²)`
//!   ([`PerceptionParams::p_detect_at`]; halves at `range_half_m`);
//! - the reported class is wrong with probability `class_confusion` (then uniform over the
//!   *other* classes), the colour likewise with `colour_confusion`;
//! - the reported position is the true one plus isotropic Gaussian noise of
//!   `location_sigma_m` per axis.
//!
//! Each frame also yields Poisson(`false_positives_per_frame`) false detections at ground
//! points the camera sees, drawn uniformly over the image (up to [`FALSE_POSITIVE_TRIES`]
//! draws each; one that finds no seen ground is dropped), with uniform class and colour.
//! The scenario's conditions (fog, night, rain) are applied by
//! [`world::PerceptionSpec::effective`] ([`crate::sensing::conditions`]) before any of this.
//! All randomness comes from the `SimRng` passed in, drawn in a fixed order (vehicles in file
//! order, then false positives), so a frame is a function of its inputs and the generator
//! state.

use crate::physics::scene::Scene;
use crate::sensing::camera::{Camera, TARGET_SIGHT_HEIGHT_M};
use crate::sensing::conditions::PerceptionParams;
use crate::world::{self, Colour, Vehicle, VehicleClass};
use rand::RngExt;
use rand_distr::{Distribution, Normal, Poisson};
use sarbox_planner::geom::AtHeight;
use sarbox_planner::{Point2, Point3, SimRng};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Draws tried per false positive to land on a ground point the camera sees.
pub const FALSE_POSITIVE_TRIES: usize = 16;

/// Errors of the perception model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PerceptionError {
    /// A parameter is out of range.
    #[error("perception `{name}` is {value}; {why}")]
    BadParam {
        /// Field name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// Allowed range.
        why: &'static str,
    },
}

/// One reported detection.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Reported class (may be confused).
    pub class: VehicleClass,
    /// Reported colour (may be confused).
    pub colour: Colour,
    /// Reported ground position, metres.
    pub position_estimate: Point2,
    /// Index into `World::vehicles` of the vehicle detected; None for a false positive.
    pub true_vehicle: Option<usize>,
    /// Slant range from the camera to the detected point, metres.
    pub range_m: f64,
    /// Mission time of the frame, seconds.
    pub time_s: f64,
}

/// The perception model with its effective (conditions-applied) parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerceptionModel {
    params: PerceptionParams,
}

impl PerceptionModel {
    /// The model of a world's perception section, its conditions applied.
    pub fn new(spec: &world::PerceptionSpec) -> Result<Self, PerceptionError> {
        Self::from_params(spec.effective())
    }

    /// A model from already-effective parameters, checked.
    pub fn from_params(params: PerceptionParams) -> Result<Self, PerceptionError> {
        let bad = |name, value, why| Err(PerceptionError::BadParam { name, value, why });
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        if !unit(params.p_detect_max) {
            return bad("p_detect_max", params.p_detect_max, "must be in [0, 1]");
        }
        if !(params.range_half_m.is_finite() && params.range_half_m > 0.0) {
            return bad("range_half_m", params.range_half_m, "must be a positive distance");
        }
        if !unit(params.class_confusion) {
            return bad("class_confusion", params.class_confusion, "must be in [0, 1]");
        }
        if !unit(params.colour_confusion) {
            return bad("colour_confusion", params.colour_confusion, "must be in [0, 1]");
        }
        if !(params.false_positives_per_frame.is_finite() && params.false_positives_per_frame >= 0.0) {
            return bad("false_positives_per_frame", params.false_positives_per_frame, "must be >= 0");
        }
        if !(params.location_sigma_m.is_finite() && params.location_sigma_m >= 0.0) {
            return bad("location_sigma_m", params.location_sigma_m, "must be >= 0");
        }
        Ok(Self { params })
    }

    /// The effective parameters.
    pub fn params(&self) -> &PerceptionParams {
        &self.params
    }

    /// Detection probability at slant range `range_m`.
    pub fn p_detect(&self, range_m: f64) -> f64 {
        self.params.p_detect_at(range_m)
    }

    /// The detections of one camera frame at mission time `t_s`.
    pub fn observe(&self, camera: &Camera, scene: &Scene, vehicles: &[Vehicle], t_s: f64, rng: &mut SimRng) -> Vec<Detection> {
        let mut out = Vec::new();
        // sigma >= 0 and finite was checked, so Normal::new cannot fail.
        let noise = Normal::new(0.0, self.params.location_sigma_m).ok();
        for (k, v) in vehicles.iter().enumerate() {
            if v.appears_at_s > t_s {
                continue;
            }
            let sight = v.position.at_height(TARGET_SIGHT_HEIGHT_M);
            if !camera.sees(scene, sight) {
                continue;
            }
            let range_m = camera.range_to(sight);
            if rng.random::<f64>() >= self.p_detect(range_m) {
                continue;
            }
            let class = confuse(v.class, &VehicleClass::ALL, self.params.class_confusion, rng);
            let colour = confuse(v.colour, &Colour::ALL, self.params.colour_confusion, rng);
            let (nx, ny) = match &noise {
                Some(n) => (n.sample(rng), n.sample(rng)),
                None => (0.0, 0.0),
            };
            out.push(Detection {
                class,
                colour,
                position_estimate: Point2::new(v.position.x + nx, v.position.y + ny),
                true_vehicle: Some(k),
                range_m,
                time_s: t_s,
            });
        }
        let lambda = self.params.false_positives_per_frame;
        if lambda > 0.0 {
            let count = Poisson::new(lambda).map(|p| p.sample(rng)).unwrap_or(0.0) as u64;
            for _ in 0..count {
                if let Some(q) = random_seen_ground_point(camera, scene, rng) {
                    let class = VehicleClass::ALL[rng.random_range(0..VehicleClass::ALL.len())];
                    let colour = Colour::ALL[rng.random_range(0..Colour::ALL.len())];
                    out.push(Detection {
                        class,
                        colour,
                        position_estimate: q.xy(),
                        true_vehicle: None,
                        range_m: camera.range_to(q),
                        time_s: t_s,
                    });
                }
            }
        }
        out
    }
}

/// With probability `p`, a value drawn uniformly from the *other* entries of `all`.
fn confuse<T: Copy + PartialEq>(truth: T, all: &[T], p: f64, rng: &mut SimRng) -> T {
    if all.len() < 2 || !rng.random_bool(p.clamp(0.0, 1.0)) {
        return truth;
    }
    let others: Vec<T> = all.iter().copied().filter(|x| *x != truth).collect();
    others[rng.random_range(0..others.len())]
}

/// A ground point the camera sees, drawn uniformly over the image (as a detector's false
/// alarms are), or None after [`FALSE_POSITIVE_TRIES`] draws that hit sky, off-map ground,
/// ground beyond range or an occluder.
fn random_seen_ground_point(camera: &Camera, scene: &Scene, rng: &mut SimRng) -> Option<Point3> {
    for _ in 0..FALSE_POSITIVE_TRIES {
        let (u, v) = (rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
        let Some(q) = camera.image_to_plane(u, v, TARGET_SIGHT_HEIGHT_M) else { continue };
        if scene.on_map(q.xy()) && camera.sees(scene, q) {
            return Some(q);
        }
    }
    None
}
