//! A kinematic quadrotor: position, velocity and yaw advanced with a fixed step under
//! speed, acceleration and climb-rate limits. No wall clock: time is the caller's `dt`.
//!
//! Limits (all hard, every step):
//! - horizontal speed `|v_xy| <= max_speed_mps`,
//! - vertical speed `|v_z| <= max_climb_mps`,
//! - acceleration `|v_new - v_old| / dt <= max_accel_mps2` (3D norm).
//!
//! The velocity set allowed by the speed limits is convex, so moving the velocity a
//! clamped step towards an allowed command keeps it allowed.
//! Yaw follows the direction of horizontal travel (it is kept while hovering or moving
//! purely vertically), so the forward camera looks where the drone goes.

use crate::world;
use sarbox_planner::geom::{Finite, Point3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Horizontal speed below which yaw is held instead of following the velocity, m/s.
pub const YAW_HOLD_SPEED_MPS: f64 = 1e-6;

/// Errors of the quadrotor model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QuadrotorError {
    /// A limit is not a positive finite number.
    #[error("quadrotor limit `{name}` is {value}; it must be a positive finite number")]
    BadLimit {
        /// The limit's field name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A position or yaw is NaN or infinite.
    #[error("quadrotor {what} is not finite")]
    NotFinite {
        /// What was not finite.
        what: &'static str,
    },
}

/// Motion limits of the kinematic quadrotor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct QuadrotorLimits {
    /// Highest horizontal speed, m/s.
    pub max_speed_mps: f64,
    /// Highest acceleration (3D norm), m/s².
    pub max_accel_mps2: f64,
    /// Highest climb or descent rate, m/s.
    pub max_climb_mps: f64,
    /// Radius of the collision ball, metres.
    pub radius_m: f64,
}

impl From<&world::QuadrotorSpec> for QuadrotorLimits {
    fn from(q: &world::QuadrotorSpec) -> Self {
        Self { max_speed_mps: q.max_speed_mps, max_accel_mps2: q.max_accel_mps2, max_climb_mps: q.max_climb_mps, radius_m: q.radius_m }
    }
}

impl QuadrotorLimits {
    /// Checks every limit is positive and finite, naming the bad one.
    pub fn validate(&self) -> Result<(), QuadrotorError> {
        for (name, value) in [
            ("max_speed_mps", self.max_speed_mps),
            ("max_accel_mps2", self.max_accel_mps2),
            ("max_climb_mps", self.max_climb_mps),
            ("radius_m", self.radius_m),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(QuadrotorError::BadLimit { name, value });
            }
        }
        Ok(())
    }

    /// Clamps a velocity into the allowed set (horizontal speed and climb rate).
    pub fn clamp_velocity(&self, v: Vector3) -> Vector3 {
        let h = v.x.hypot(v.y);
        let s = if h > self.max_speed_mps { self.max_speed_mps / h } else { 1.0 };
        Vector3::new(v.x * s, v.y * s, v.z.clamp(-self.max_climb_mps, self.max_climb_mps))
    }

    /// Highest speed along the unit direction `dir` that respects both speed limits.
    pub fn max_speed_along(&self, dir: Vector3) -> f64 {
        let h = dir.x.hypot(dir.y);
        let by_h = if h > 1e-12 { self.max_speed_mps / h } else { f64::INFINITY };
        let by_v = if dir.z.abs() > 1e-12 { self.max_climb_mps / dir.z.abs() } else { f64::INFINITY };
        by_h.min(by_v)
    }

    /// Time to fly a straight segment of `length_m` along unit `dir` from rest to rest, seconds.
    pub fn segment_time_s(&self, length_m: f64, dir: Vector3) -> f64 {
        if length_m <= 0.0 {
            return 0.0;
        }
        let v = self.max_speed_along(dir);
        let a = self.max_accel_mps2;
        if length_m >= v * v / a { length_m / v + v / a } else { 2.0 * (length_m / a).sqrt() }
    }
}

/// Position, velocity and yaw of the quadrotor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct QuadrotorState {
    /// Position, metres.
    pub position: Point3,
    /// Velocity, m/s.
    pub velocity: Vector3,
    /// Heading, radians counter-clockwise from east (x axis).
    pub yaw_rad: f64,
}

/// The kinematic quadrotor: a state advanced under its limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quadrotor {
    /// Current state.
    pub state: QuadrotorState,
    /// Motion limits.
    pub limits: QuadrotorLimits,
}

impl Quadrotor {
    /// A quadrotor at rest at `position` heading `yaw_rad`.
    pub fn new(position: Point3, yaw_rad: f64, limits: QuadrotorLimits) -> Result<Self, QuadrotorError> {
        limits.validate()?;
        if !position.is_finite() {
            return Err(QuadrotorError::NotFinite { what: "position" });
        }
        if !yaw_rad.is_finite() {
            return Err(QuadrotorError::NotFinite { what: "yaw" });
        }
        Ok(Self { state: QuadrotorState { position, velocity: Vector3::zeros(), yaw_rad }, limits })
    }

    /// Position, metres.
    pub fn position(&self) -> Point3 {
        self.state.position
    }

    /// Velocity, m/s.
    pub fn velocity(&self) -> Vector3 {
        self.state.velocity
    }

    /// Heading, radians counter-clockwise from east.
    pub fn yaw_rad(&self) -> f64 {
        self.state.yaw_rad
    }

    /// Advances one step of `dt_s` seconds towards a commanded velocity (clamped to the limits).
    ///
    /// The velocity moves towards the command by at most `max_accel * dt`; the position
    /// then advances with the new velocity (semi-implicit Euler). A non-finite command
    /// or step is treated as "hover" / "no step".
    pub fn step_velocity(&mut self, command: Vector3, dt_s: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let cmd = if command.is_finite() { self.limits.clamp_velocity(command) } else { Vector3::zeros() };
        let v = self.state.velocity;
        let dv = cmd - v;
        let max_dv = self.limits.max_accel_mps2 * dt_s;
        let n = dv.norm();
        let dv = if n > max_dv { dv * (max_dv / n) } else { dv };
        let v_new = v + dv;
        self.state.velocity = v_new;
        self.state.position += v_new * dt_s;
        self.update_yaw();
    }

    /// Advances one step towards `target`, arriving there at rest; returns true on arrival.
    ///
    /// The command points at the target with the fastest speed that still lets the drone
    /// brake to rest at it (`sqrt(2 a d)`, capped by the speed limits along that direction).
    /// Starting at rest, the drone moves exactly along the straight segment to the target,
    /// which is what makes a path of sweep-checked segments safe to fly. Arrival snaps the
    /// last few millimetres (less than one step of braking) and zeroes the velocity, which
    /// stays within the acceleration limit.
    pub fn step_toward(&mut self, target: Point3, dt_s: f64) -> bool {
        if !dt_s.is_finite() || dt_s <= 0.0 || !target.is_finite() {
            return false;
        }
        let a = self.limits.max_accel_mps2;
        let p = self.state.position;
        let d_vec = target - p;
        let d = d_vec.norm();
        let speed = self.state.velocity.norm();
        // Within one braking step of the target and slow enough to stop this step: arrive.
        if d <= a * dt_s * dt_s && speed <= a * dt_s {
            self.state.position = target;
            self.state.velocity = Vector3::zeros();
            return true;
        }
        if d <= 1e-12 {
            self.step_velocity(Vector3::zeros(), dt_s);
            return false;
        }
        // Multiply by the reciprocal (not divide): the golden fingerprints hang on these exact bits.
        let dir = d_vec * (1.0 / d);
        // Speed from which constant braking stops within d, discretised so that one step
        // of travel never overshoots: v such that v*dt + v^2/(2a) <= d.
        let v_brake = {
            let b = a * dt_s;
            // Solve v^2/(2a) + v*dt - d = 0 for v >= 0.
            -b + (b * b + 2.0 * a * d).sqrt()
        };
        let v_cmd = self.limits.max_speed_along(dir).min(v_brake).min(d / dt_s);
        self.step_velocity(dir * v_cmd, dt_s);
        false
    }

    fn update_yaw(&mut self) {
        let v = self.state.velocity;
        if v.x.hypot(v.y) > YAW_HOLD_SPEED_MPS {
            self.state.yaw_rad = v.y.atan2(v.x);
        }
    }
}
