//! The navigator: a short collision-free path from the drone to a waypoint, checked with
//! real shape casts, and a follower that flies it with the quadrotor.
//!
//! Algorithm, per call [`Navigator::plan`]:
//! 1. Altitude: climb first when the waypoint is higher, descend last when it is lower, so
//!    the horizontal leg is flown at the higher of the two heights (fewer obstacles up
//!    there); if that fails the lower height is tried. Vertical legs are sweep-checked.
//! 2. Horizontal leg: if the straight segment is sweep-free, that is the path. Otherwise
//!    8-connected A* ([`sarbox_planner::astar::RasterSearch`]) on an obstacle raster at the
//!    leg's height, inflated to `r + c + 2 slack + res·√2/2` around obstacles (`c` the world's
//!    safety clearance, [`Scene::clearance_m`]) and `r + 2 slack + res·√2/2` around active
//!    no-fly volumes: every step between two adjacent free pixel centres is then clear for a
//!    ball of `r + c + slack` (each point of the step is within `res·√2/2` of a free centre).
//!    The ends are joined to the nearest free pixel centres reachable by a sweep.
//! 3. Line-of-sight smoothing (string pulling, forward scan) where each shortcut is
//!    accepted only if a parry shape cast of the ball (`r + c + slack`) along it is clear.
//!    Segments touching the true ends drop the slack (never the clearance): a waypoint is
//!    promised clear at `r + c`, not more. The one exception is a drone already closer than
//!    `r + c` to an obstacle (a start next to a wall): the segment leaving it is checked with
//!    the bare radius `r`, and the referee reports the breach.
//! 4. Climbing over: when neither height has a path (a street narrower than `2 (r + c)`), the
//!    leg is tried above every obstacle (their top plus `r + c + 2 slack`), if that is within
//!    [`NavigatorConfig::ceiling_m`], and then at the lowest roof level that still has a path
//!    (a binary search over the obstacles' tops); the faster of the two is flown. Climbing to
//!    the tallest roof of the map for a hop between two low blocks cost up to ~50 s a leg on
//!    imported towns.
//!
//! One margin, not two: the safety clearance is the world's (`mission.clearance_m`, in the
//! scene); [`NavigatorConfig::slack_m`] is only the numerical slack that lets the raster's
//! paths pass the exact sweeps.
//!
//! Timed no-fly volumes, conservative choice: the path avoids every volume active at
//! *any* time in `[t, t + T]`, where `T` bounds the flight time. `T` starts from the
//! straight-line estimate and grows (x`horizon_slack`) until the found path's own
//! rest-to-rest flight time (plus `horizon_slack`) fits inside it. The one exception is the
//! escape from a volume about to open over the drone (free now, not over the horizon): that
//! path avoids what is active now, and is refused unless the drone is past every point of the
//! volume before it opens (bounded flight times along the path).
//!
//! Rasters are cached per (height, active set) for the scene; the cache is dropped when a
//! different scene is passed. No path gives [`NavError::Unreachable`] with the reason.

use crate::physics::quadrotor::{Quadrotor, QuadrotorLimits};
use crate::physics::scene::{ActiveSet, Scene};
use sarbox_planner::astar::RasterSearch;
use sarbox_planner::geom::{AtHeight, Finite, distance};
use sarbox_planner::{ObstacleRaster, Point3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use thiserror::Error;

/// Seconds after arrival during which a waypoint must stay outside every no-fly volume.
pub const GOAL_LINGER_S: f64 = 30.0;

/// How far below its current gap a drone inside the clearance may come on its way out, metres
/// (the sweeps' numerical slack).
const LEAVE_SLACK_M: f64 = 0.01;

/// How the first leg of a plan may leave a start inside the safety clearance.
#[derive(Clone, Copy, Debug, PartialEq)]
enum LeavingBreach {
    /// The start keeps the clearance: every leg keeps it.
    No,
    /// The first leg may keep this gap (metres beyond the radius) instead of the clearance.
    NoCloser(f64),
    /// No path keeps the gap: the first leg keeps only the bare radius.
    Bare,
}

/// Spacing of the points an escape path is checked at against volumes opening on the way, metres.
const ESCAPE_SAMPLE_M: f64 = 0.5;

/// Why no path exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum UnreachableReason {
    /// The drone's own position is off the map or not free.
    StartBlocked,
    /// The waypoint is off the map or not free.
    GoalBlocked,
    /// A climb or descent leg is blocked at both candidate heights.
    VerticalBlocked,
    /// No horizontal path at either candidate height.
    NoPath,
    /// The way out of a no-fly volume about to open over the drone would still be inside it
    /// when it opens.
    ZoneOpensOnTheWay,
}

/// Errors of the navigator.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NavError {
    /// No collision-free path avoids the obstacles and the volumes active on the way.
    #[error("waypoint ({:.1}, {:.1}, {:.1}) unreachable from ({:.1}, {:.1}, {:.1}): {reason:?}", to.x, to.y, to.z, from.x, from.y, from.z)]
    Unreachable {
        /// Drone position.
        from: Point3,
        /// Waypoint.
        to: Point3,
        /// What failed.
        reason: UnreachableReason,
    },
    /// A configuration value or input point is invalid.
    #[error("navigator `{name}`: {why}")]
    BadInput {
        /// Parameter or input name.
        name: &'static str,
        /// What is wrong.
        why: String,
    },
}

/// Navigator settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NavigatorConfig {
    /// Raster pixel size, metres.
    pub raster_res_m: f64,
    /// Numerical slack on top of the scene's safety clearance on planned segments, metres
    /// (the raster is inflated by twice it, so its paths pass the exact sweeps). Not a safety
    /// margin: that is `mission.clearance_m` ([`Scene::clearance_m`]).
    pub slack_m: f64,
    /// Highest altitude the navigator may climb to in order to pass over obstacles, metres
    /// (None = never climbs over; the mission sets `mission.h_max_m`).
    #[serde(default)]
    pub ceiling_m: Option<f64>,
    /// Factor (> 1) the flight-time horizon is grown by and padded with.
    pub horizon_slack: f64,
    /// Most horizon enlargements before giving up on fitting the window.
    pub max_horizon_rounds: usize,
    /// Rasters kept in the cache.
    pub cache_capacity: usize,
    /// Horizontal wind speed the flight-time estimates allow for, m/s (0 = still air): a
    /// headwind slows the drone to `max_speed − wind` (at least a quarter of its top speed) in
    /// the estimates that bound when it is where, a tailwind speeds it up by `wind`.
    #[serde(default)]
    pub design_wind_mps: f64,
    /// Pixels searched around an end point for a free, sweep-reachable pixel centre.
    pub connect_radius_px: usize,
}

impl Default for NavigatorConfig {
    fn default() -> Self {
        Self {
            raster_res_m: 1.0,
            slack_m: 0.1,
            ceiling_m: None,
            horizon_slack: 1.25,
            max_horizon_rounds: 4,
            cache_capacity: 32,
            connect_radius_px: 4,
            design_wind_mps: 0.0,
        }
    }
}

impl NavigatorConfig {
    /// The mission's navigator settings for a world: the defaults, climbing over obstacles up
    /// to the search's ceiling `mission.h_max_m`, timing flights for the world's wind.
    pub fn of_world(world: &crate::world::World) -> Self {
        let design_wind_mps = world.wind.as_ref().map_or(0.0, crate::physics::wind::design_wind_mps);
        Self { ceiling_m: Some(world.mission.h_max_m), design_wind_mps, ..Self::default() }
    }
}

/// A planned path: points to fly through in order, straight segments between them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NavPath {
    /// Drone position first, waypoint last.
    pub points: Vec<Point3>,
    /// Total length, metres.
    pub length_m: f64,
    /// Rest-to-rest flight time under the quadrotor limits (stopping at every point), seconds.
    pub est_duration_s: f64,
    /// The window `[t0, t1]` whose active no-fly volumes the path avoids, seconds.
    pub avoid_window_s: (f64, f64),
}

/// Work counters of a navigator (for benchmarks and the speed split).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NavStats {
    /// Calls of [`Navigator::plan`].
    pub plans: u64,
    /// Horizontal legs solved by the straight segment alone.
    pub direct: u64,
    /// Rasters built (cache misses).
    pub rasters_built: u64,
    /// Raster cache hits.
    pub cache_hits: u64,
    /// A* searches run.
    pub astar_runs: u64,
    /// Shape-cast sweeps asked of the scene.
    pub sweeps: u64,
}

/// The navigator with its raster cache and A* workspace.
#[derive(Clone, Debug)]
pub struct Navigator {
    config: NavigatorConfig,
    limits: QuadrotorLimits,
    /// The limits the flight-time estimates use: `limits` slowed by a headwind of `design_wind_mps`.
    timing: QuadrotorLimits,
    cache: BTreeMap<(i64, u64), (u64, Arc<ObstacleRaster>)>,
    cache_clock: u64,
    scene_fingerprint: Option<u64>,
    search: RasterSearch,
    stats: NavStats,
    /// How the first leg of the current plan may leave a start inside the clearance.
    leaving_breach: LeavingBreach,
}

impl Navigator {
    /// A navigator for a quadrotor with these limits.
    pub fn new(limits: QuadrotorLimits, config: NavigatorConfig) -> Result<Self, NavError> {
        let bad = |name, why: &str| Err(NavError::BadInput { name, why: why.to_string() });
        if !(config.raster_res_m.is_finite() && config.raster_res_m > 0.0) {
            return bad("raster_res_m", "must be a positive length");
        }
        if !(config.slack_m.is_finite() && config.slack_m >= 0.0) {
            return bad("slack_m", "must be >= 0");
        }
        if config.ceiling_m.is_some_and(|c| !c.is_finite()) {
            return bad("ceiling_m", "must be finite");
        }
        if !(config.horizon_slack.is_finite() && config.horizon_slack > 1.0) {
            return bad("horizon_slack", "must be > 1");
        }
        if limits.validate().is_err() {
            return bad("limits", "quadrotor limits must be positive and finite");
        }
        if !(config.design_wind_mps.is_finite() && config.design_wind_mps >= 0.0) {
            return bad("design_wind_mps", "must be >= 0");
        }
        let timing = if config.design_wind_mps > 0.0 {
            QuadrotorLimits { max_speed_mps: (limits.max_speed_mps - config.design_wind_mps).max(0.25 * limits.max_speed_mps), ..limits }
        } else {
            limits
        };
        Ok(Self {
            config,
            limits,
            timing,
            cache: BTreeMap::new(),
            cache_clock: 0,
            scene_fingerprint: None,
            search: RasterSearch::new(),
            stats: NavStats::default(),
            leaving_breach: LeavingBreach::No,
        })
    }

    /// The settings.
    pub fn config(&self) -> &NavigatorConfig {
        &self.config
    }
    /// Work counters so far.
    pub fn stats(&self) -> NavStats {
        self.stats
    }

    /// Radius the raster is inflated by around obstacles: `r + c + 2 slack + res·√2/2`.
    pub fn inflation_radius_m(&self, scene: &Scene) -> f64 {
        self.zone_inflation_radius_m(scene) + scene.clearance_m()
    }

    /// Radius the raster is inflated by around active no-fly volumes: `r + 2 slack + res·√2/2`.
    pub fn zone_inflation_radius_m(&self, scene: &Scene) -> f64 {
        scene.drone_radius_m() + 2.0 * self.config.slack_m + self.config.raster_res_m * std::f64::consts::FRAC_1_SQRT_2
    }

    /// The shortest (A* + smoothing) collision-free path from `from` to `to`, leaving at `t_s`.
    pub fn plan(&mut self, scene: &Scene, from: Point3, to: Point3, t_s: f64) -> Result<NavPath, NavError> {
        self.stats.plans += 1;
        if !from.is_finite() || !to.is_finite() || !t_s.is_finite() {
            return Err(NavError::BadInput { name: "from/to/t_s", why: "must be finite".into() });
        }
        if self.scene_fingerprint != Some(scene.fingerprint()) {
            self.cache.clear();
            self.scene_fingerprint = Some(scene.fingerprint());
        }
        let unreachable = |reason| NavError::Unreachable { from, to, reason };
        let slack = self.config.horizon_slack;
        let mut horizon = self.straight_time(from, to) * slack + 1.0;
        // The drone lingers at a waypoint (camera frames, the next epoch): a goal inside a
        // volume that opens soon after arrival would trap it there, so refuse it now.
        let linger = scene.active_during(t_s, t_s + horizon * slack + GOAL_LINGER_S);
        if !scene.is_clear_with(to, &linger, 0.0) {
            return Err(unreachable(UnreachableReason::GoalBlocked));
        }
        // Escape: the drone stands where a volume is about to open (free now, not later).
        // Plan against the volumes active now, the only way out of a zone closing in on it.
        let now = scene.active_at(t_s);
        if scene.is_free_with(from, &now, 0.0) && !scene.is_free_with(from, &scene.active_during(t_s, t_s + horizon), 0.0) {
            let points = self.plan_in(scene, from, to, &now).map_err(unreachable)?;
            if !self.out_before_opening(scene, &points, t_s) {
                return Err(unreachable(UnreachableReason::ZoneOpensOnTheWay));
            }
            let (length_m, est) = self.path_time(&points);
            return Ok(NavPath { points, length_m, est_duration_s: est, avoid_window_s: (t_s, t_s) });
        }
        let mut prev: Option<(ActiveSet, Vec<Point3>)> = None;
        for _ in 0..=self.config.max_horizon_rounds {
            let window = (t_s, t_s + horizon);
            let active = scene.active_during(window.0, window.1);
            let points = match prev.take() {
                // Same volumes over the longer window: the same path stays valid.
                Some((a, pts)) if a == active => pts,
                // A longer horizon only adds volumes: no path now means none later.
                _ => self.plan_in(scene, from, to, &active).map_err(unreachable)?,
            };
            let (length_m, est) = self.path_time(&points);
            if est * slack <= horizon {
                return Ok(NavPath { points, length_m, est_duration_s: est, avoid_window_s: window });
            }
            horizon = horizon.max(est) * slack + 1.0;
            prev = Some((active, points));
        }
        Err(unreachable(UnreachableReason::NoPath))
    }

    /// The inflated raster at height `h_m` for an active set (cached).
    pub fn raster(&mut self, scene: &Scene, h_m: f64, active: &ActiveSet) -> Arc<ObstacleRaster> {
        if self.scene_fingerprint != Some(scene.fingerprint()) {
            self.cache.clear();
            self.scene_fingerprint = Some(scene.fingerprint());
        }
        let key = ((h_m * 1000.0).round() as i64, active.key());
        self.cache_clock += 1;
        if let Some((stamp, r)) = self.cache.get_mut(&key) {
            *stamp = self.cache_clock;
            self.stats.cache_hits += 1;
            return r.clone();
        }
        let r = Arc::new(rasterize_keeping(
            scene,
            self.config.raster_res_m,
            h_m,
            active,
            self.inflation_radius_m(scene),
            self.zone_inflation_radius_m(scene),
        ));
        self.stats.rasters_built += 1;
        if self.cache.len() >= self.config.cache_capacity.max(1) {
            // Evict the least recently used (ties impossible: stamps are unique).
            if let Some(old) = self.cache.iter().min_by_key(|(_, (s, _))| *s).map(|(k, _)| *k) {
                self.cache.remove(&old);
            }
        }
        self.cache.insert(key, (self.cache_clock, r.clone()));
        r
    }

    fn plan_in(&mut self, scene: &Scene, from: Point3, to: Point3, active: &ActiveSet) -> Result<Vec<Point3>, UnreachableReason> {
        if !scene.is_free_with(from, active, 0.0) {
            return Err(UnreachableReason::StartBlocked);
        }
        if !scene.is_clear_with(to, active, 0.0) {
            return Err(UnreachableReason::GoalBlocked);
        }
        // A drone already inside the clearance (but not touching) may leave it: first without
        // coming closer to an obstacle than it is now, and only if no such path exists with the
        // bare radius (a first leg flown at the bare radius would otherwise cut every corner on
        // its way, however far it goes).
        if scene.is_clear_with(from, active, 0.0) {
            self.leaving_breach = LeavingBreach::No;
            return self.plan_from(scene, from, to, active);
        }
        let gap = scene.obstacle_distance(from) - scene.drone_radius_m();
        self.leaving_breach = LeavingBreach::NoCloser((gap - LEAVE_SLACK_M).max(0.0));
        let first = self.plan_from(scene, from, to, active);
        if first.is_ok() {
            return first;
        }
        self.leaving_breach = LeavingBreach::Bare;
        self.plan_from(scene, from, to, active)
    }

    fn plan_from(&mut self, scene: &Scene, from: Point3, to: Point3, active: &ActiveSet) -> Result<Vec<Point3>, UnreachableReason> {
        let hi = from.z.max(to.z);
        let lo = from.z.min(to.z);
        let mut reason = UnreachableReason::NoPath;
        let mut heights = vec![hi];
        if (hi - lo).abs() > 1e-9 {
            heights.push(lo);
        }
        for h in heights {
            match self.at_height(scene, from, to, h, active) {
                Ok(pts) => return Ok(pts),
                Err(r) => reason = r,
            }
        }
        // Climbing over: first above every obstacle, then the lowest roof level that still has
        // a path. A binary search over the roof levels: paths get easier with height except
        // under bridges and zones' altitude bands, so it may miss a lower window, but every
        // path it returns was found and checked. Of the two, the faster flight is kept.
        let levels = self.climb_levels(scene, hi);
        let Some(&top) = levels.last() else { return Err(reason) };
        let over_all = match self.at_height(scene, from, to, top, active) {
            Ok(pts) => pts,
            Err(r) => return Err(r),
        };
        let (mut lo_i, mut hi_i) = (0, levels.len() - 1);
        let mut lowest = None;
        while lo_i < hi_i {
            let mid = (lo_i + hi_i) / 2;
            match self.at_height(scene, from, to, levels[mid], active) {
                Ok(pts) => {
                    lowest = Some(pts);
                    hi_i = mid;
                }
                Err(_) => lo_i = mid + 1,
            }
        }
        match lowest {
            Some(pts) if self.path_time(&pts).1 < self.path_time(&over_all).1 => Ok(pts),
            _ => Ok(over_all),
        }
    }

    /// Heights to climb over obstacles at, ascending: each obstacle's top plus `r + c + 2 slack`
    /// (rounded up to a whole metre so nearby roofs share a cached raster), above `above_m` and
    /// within the ceiling. The last one passes over every obstacle.
    fn climb_levels(&self, scene: &Scene, above_m: f64) -> Vec<f64> {
        let Some(ceiling) = self.config.ceiling_m else { return Vec::new() };
        let margin = scene.drone_radius_m() + scene.clearance_m() + 2.0 * self.config.slack_m;
        let over = scene.obstacles().iter().map(|o| o.prism.z_max).fold(0.0, f64::max) + margin;
        if !(over > above_m + 1e-9 && over <= ceiling) {
            return Vec::new();
        }
        let mut levels: Vec<f64> = scene
            .obstacles()
            .iter()
            .map(|o| o.prism.z_max + margin)
            .filter(|h| *h > above_m + 1e-9 && *h < over)
            .map(|h| h.ceil().min(over))
            .collect();
        levels.push(over);
        levels.sort_by(f64::total_cmp);
        levels.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        levels
    }

    /// The path from `from` to `to` with its horizontal leg at height `h`: vertical legs at the
    /// ends, then the horizontal leg (straight or A*).
    fn at_height(&mut self, scene: &Scene, from: Point3, to: Point3, h: f64, active: &ActiveSet) -> Result<Vec<Point3>, UnreachableReason> {
        let a = from.xy().at_height(h);
        let b = to.xy().at_height(h);
        // Vertical legs at the ends (each either empty or a pure climb/descent).
        if !self.los(scene, from, a, active, true, false) || !self.los(scene, b, to, active, false, true) {
            return Err(UnreachableReason::VerticalBlocked);
        }
        let ends_a = same(from, a);
        let ends_b = same(b, to);
        let mid = self.horizontal(scene, a, b, active, ends_a, ends_b).ok_or(UnreachableReason::NoPath)?;
        let mut pts = vec![from];
        for p in mid {
            if !same(*pts.last().unwrap_or(&from), p) {
                pts.push(p);
            }
        }
        if !same(*pts.last().unwrap_or(&from), to) {
            pts.push(to);
        }
        Ok(pts)
    }

    /// Horizontal leg a -> b at a's height; `a_is_end`/`b_is_end` say whether the bare radius may be used there.
    fn horizontal(
        &mut self,
        scene: &Scene,
        a: Point3,
        b: Point3,
        active: &ActiveSet,
        a_is_end: bool,
        b_is_end: bool,
    ) -> Option<Vec<Point3>> {
        if self.los(scene, a, b, active, a_is_end, b_is_end) {
            self.stats.direct += 1;
            return Some(vec![a, b]);
        }
        let h = a.z;
        let raster = self.raster(scene, h, active);
        let pa = self.connect(scene, &raster, a, active, a_is_end, true)?;
        let pb = self.connect(scene, &raster, b, active, b_is_end, false)?;
        self.stats.astar_runs += 1;
        let (_, px) = self.search.astar(&raster, pa, pb)?;
        let mut pts = Vec::with_capacity(px.len() + 2);
        pts.push(a);
        pts.extend(px.iter().map(|&(x, y)| raster.center(x, y).at_height(h)));
        pts.push(b);
        Some(self.smooth(scene, &pts, active, a_is_end, b_is_end))
    }

    /// The nearest free pixel around `p` whose centre a sweep reaches from (or to) `p`.
    fn connect(
        &mut self,
        scene: &Scene,
        r: &ObstacleRaster,
        p: Point3,
        active: &ActiveSet,
        p_is_end: bool,
        outward: bool,
    ) -> Option<(usize, usize)> {
        let (px, py) = r.pixel_of(p.xy())?;
        let k = self.config.connect_radius_px as i64;
        let mut cands: Vec<(f64, usize, usize)> = Vec::new();
        for dy in -k..=k {
            for dx in -k..=k {
                let (x, y) = (px as i64 + dx, py as i64 + dy);
                if x < 0 || y < 0 || x >= r.w as i64 || y >= r.w as i64 {
                    continue;
                }
                let (x, y) = (x as usize, y as usize);
                if !r.is_blocked(x, y) {
                    cands.push((distance(&r.center(x, y), &p.xy()), x, y));
                }
            }
        }
        cands.sort_by(|u, v| u.0.total_cmp(&v.0).then(u.2.cmp(&v.2)).then(u.1.cmp(&v.1)));
        for (_, x, y) in cands {
            let c = r.center(x, y).at_height(p.z);
            let ok = if outward { self.los(scene, p, c, active, p_is_end, false) } else { self.los(scene, c, p, active, false, p_is_end) };
            if ok {
                return Some((x, y));
            }
        }
        None
    }

    /// String pulling: keep the farthest point reachable by a free sweep, repeatedly.
    fn smooth(&mut self, scene: &Scene, pts: &[Point3], active: &ActiveSet, a_is_end: bool, b_is_end: bool) -> Vec<Point3> {
        let n = pts.len();
        let mut out = vec![pts[0]];
        let mut i = 0;
        while i + 1 < n {
            let mut j = i + 1;
            while j + 1 < n && self.los(scene, pts[i], pts[j + 1], active, i == 0 && a_is_end, j + 1 == n - 1 && b_is_end) {
                j += 1;
            }
            out.push(pts[j]);
            i = j;
        }
        out
    }

    /// Sweep test of a segment: radius `r + c + slack`, or `r + c` when it touches a true end
    /// (when it leaves a drone already inside the clearance: `r` + the gap it has now, else bare `r`).
    fn los(&mut self, scene: &Scene, a: Point3, b: Point3, active: &ActiveSet, a_is_end: bool, b_is_end: bool) -> bool {
        if same(a, b) {
            return true;
        }
        self.stats.sweeps += 1;
        if scene.sweep_clear_with(a, b, active, self.config.slack_m) {
            return true;
        }
        if a_is_end || b_is_end {
            self.stats.sweeps += 1;
            if scene.sweep_clear_with(a, b, active, 0.0) {
                return true;
            }
            if a_is_end && self.leaving_breach != LeavingBreach::No {
                self.stats.sweeps += 1;
                let r = scene.drone_radius_m();
                return match self.leaving_breach {
                    LeavingBreach::NoCloser(gap) => scene.sweep_free_radii(a, b, active, r + gap, r),
                    _ => scene.sweep_free_with(a, b, active, 0.0),
                };
            }
        }
        false
    }

    fn straight_time(&self, from: Point3, to: Point3) -> f64 {
        let h = distance(&from.xy(), &to.xy());
        let v = (to.z - from.z).abs();
        h / self.timing.max_speed_mps + v / self.timing.max_climb_mps + 2.0 * self.timing.max_speed_mps / self.timing.max_accel_mps2
    }

    /// True when a path flown from `t_s` keeps the drone's centre out of every no-fly volume
    /// while the volume is active. An escape is planned against the volumes active now, so a
    /// volume opening on the way must find the drone already past. When the drone is at a point
    /// is bounded below by the distance at top speed and above by stopping at every path point
    /// (each stretch flown rest to rest), stretched by the horizon slack; the volume must be
    /// closed over that whole span at that point.
    fn out_before_opening(&self, scene: &Scene, pts: &[Point3], t_s: f64) -> bool {
        let slack = self.config.horizon_slack;
        let v_max = (self.limits.max_speed_mps + self.config.design_wind_mps).max(self.limits.max_climb_mps);
        let (mut before_s, mut flown_m) = (0.0, 0.0);
        for w in pts.windows(2) {
            let d = distance(&w[0], &w[1]);
            if d <= 0.0 {
                continue;
            }
            let dir = (w[1] - w[0]) / d;
            let n = (d / ESCAPE_SAMPLE_M).ceil().max(1.0) as usize;
            for k in 0..=n {
                let x = d * k as f64 / n as f64;
                let p = w[0] + dir * x;
                let earliest = t_s + (flown_m + x) / v_max;
                let latest = t_s + slack * (before_s + if x > 0.0 { self.timing.segment_time_s(x, dir) } else { 0.0 });
                if scene.no_fly().iter().any(|v| v.active_during(earliest, latest) && v.prism.distance(p) <= 0.0) {
                    return false;
                }
            }
            flown_m += d;
            before_s += self.timing.segment_time_s(d, dir);
        }
        true
    }

    /// Length and rest-to-rest flight time of a polyline.
    fn path_time(&self, pts: &[Point3]) -> (f64, f64) {
        let mut len = 0.0;
        let mut t = 0.0;
        for w in pts.windows(2) {
            let d = distance(&w[0], &w[1]);
            if d <= 0.0 {
                continue;
            }
            let dir = (w[1] - w[0]) / d;
            len += d;
            t += self.timing.segment_time_s(d, dir);
        }
        (len, t)
    }
}

/// True when two points coincide (within a micrometre).
fn same(a: Point3, b: Point3) -> bool {
    distance(&a, &b) < 1e-6
}

/// The obstacle raster at height `h`: a pixel is blocked when a ball of `r_inf` at its centre
/// touches an obstacle prism or an active no-fly prism, or its centre is off the map.
///
/// This is the analytic twin of [`Scene::is_free_with`] (same prisms, exact distances),
/// rasterised footprint by footprint instead of pixel by pixel.
pub fn rasterize(scene: &Scene, res_m: f64, h: f64, active: &ActiveSet, r_inf: f64) -> ObstacleRaster {
    rasterize_keeping(scene, res_m, h, active, r_inf, r_inf)
}

/// [`rasterize`] with one inflation radius for the obstacles (`r_obstacle`: the drone radius
/// plus the safety clearance, for the navigator) and another for the active no-fly volumes.
pub fn rasterize_keeping(scene: &Scene, res_m: f64, h: f64, active: &ActiveSet, r_obstacle: f64, r_zone: f64) -> ObstacleRaster {
    let mut r = ObstacleRaster::free(scene.map_size_m(), res_m);
    let w = r.w;
    let l = scene.map_size_m();
    for y in 0..w {
        for x in 0..w {
            let c = r.center(x, y);
            if c.x > l || c.y > l {
                r.blocked[y * w + x] = true;
            }
        }
    }
    let prisms = scene
        .obstacles()
        .iter()
        .map(|o| (&o.prism, r_obstacle))
        .chain(scene.no_fly().iter().enumerate().filter(|(i, _)| active.contains(*i)).map(|(_, v)| (&v.prism, r_zone)));
    for (p, r_inf) in prisms {
        let dz = (p.z_min - h).max(h - p.z_max).max(0.0);
        if dz >= r_inf {
            continue;
        }
        let rxy = (r_inf * r_inf - dz * dz).sqrt();
        let (lo, hi) = p.footprint.bounds();
        let to_px = |v: f64| ((v / res_m).floor().max(0.0) as usize).min(w - 1);
        let (x0, x1) = (to_px(lo.x - rxy), to_px(hi.x + rxy));
        let (y0, y1) = (to_px(lo.y - rxy), to_px(hi.y + rxy));
        if lo.x - rxy > l || lo.y - rxy > l || hi.x + rxy < 0.0 || hi.y + rxy < 0.0 {
            continue;
        }
        for y in y0..=y1 {
            for x in x0..=x1 {
                let k = y * w + x;
                if !r.blocked[k] && p.footprint.distance(r.center(x, y)) < rxy {
                    r.blocked[k] = true;
                }
            }
        }
    }
    r
}

/// What a [`PathFollower`] step did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FollowStatus {
    /// Still flying towards point `next` of the path.
    Flying {
        /// Index of the point being approached.
        next: usize,
    },
    /// The last point was reached, at rest.
    Arrived,
}

/// Flies a [`NavPath`] with a quadrotor: straight to each point, arriving at rest.
///
/// Starting at rest at the path's first point, the drone stays on the planned segments
/// (see [`Quadrotor::step_toward`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathFollower {
    points: Vec<Point3>,
    next: usize,
}

impl PathFollower {
    /// A follower for a path (its first point is where the drone is).
    pub fn new(path: &NavPath) -> Self {
        Self { points: path.points.clone(), next: 1.min(path.points.len()) }
    }
    /// The point being approached, if any.
    pub fn target(&self) -> Option<Point3> {
        self.points.get(self.next).copied()
    }
    /// The points still to reach.
    pub fn remaining(&self) -> &[Point3] {
        &self.points[self.next.min(self.points.len())..]
    }
    /// One fixed step of `dt_s` seconds.
    pub fn step(&mut self, quad: &mut Quadrotor, dt_s: f64) -> FollowStatus {
        let Some(t) = self.target() else { return FollowStatus::Arrived };
        if quad.step_toward(t, dt_s) {
            self.next += 1;
            if self.next >= self.points.len() {
                return FollowStatus::Arrived;
            }
        }
        FollowStatus::Flying { next: self.next }
    }

    /// The planned leg being flown: the point left last (the path's start first) and the point
    /// approached, if any.
    pub fn leg(&self) -> Option<(Point3, Point3)> {
        let to = self.target()?;
        Some((self.points[self.next.saturating_sub(1)], to))
    }

    /// One fixed step of `dt_s` seconds in `wind` ([`Quadrotor::step_toward_in_wind`]): the
    /// drone flies the planned leg and moves on to the next point once it has reached this one.
    pub fn step_in_wind(&mut self, quad: &mut Quadrotor, wind: Vector3, dt_s: f64) -> FollowStatus {
        let Some((from, to)) = self.leg() else { return FollowStatus::Arrived };
        if quad.step_toward_in_wind(from, to, wind, dt_s) {
            self.next += 1;
            if self.next >= self.points.len() {
                return FollowStatus::Arrived;
            }
        }
        FollowStatus::Flying { next: self.next }
    }
}
