//! The world-file schema: plain serde types, one per RON section.
//!
//! Every struct denies unknown fields; optional sections and fields have the
//! defaults listed in `docs/world-format.md`. Units are metres, seconds and
//! degrees (x east, y north, z up). 2D points are [`Point2`] written in struct
//! form, `(x: 10, y: 20)`, the same form the planner's [`Peak`] uses.

pub use crate::clock::PlanningCost;
use sarbox_planner::geom::{Point2, Vector2, distance};
use sarbox_planner::{Peak, PlannerConfig};
use serde::{Deserialize, Serialize};

fn f64_0() -> f64 {
    0.0
}
fn f64_1000() -> f64 {
    1000.0
}
fn f64_1() -> f64 {
    1.0
}
fn trunk_radius() -> f64 {
    0.3
}
fn trunk_height() -> f64 {
    4.0
}
fn canopy_radius() -> f64 {
    3.0
}
fn canopy_height() -> f64 {
    5.0
}

/// A whole scenario: map, start, mission, obstacles, vehicles, prior, sensors and planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// Short name of the scenario.
    pub name: String,
    /// One-line description (listed by `sarbox worlds`).
    #[serde(default)]
    pub description: String,
    /// Map extent and planning grid.
    #[serde(default)]
    pub map: MapSpec,
    /// Where the drone takes off.
    pub start: Start,
    /// Time limit, altitudes and simulation step.
    #[serde(default)]
    pub mission: MissionSpec,
    /// Box-shaped buildings.
    #[serde(default, deserialize_with = "bounded_list")]
    pub buildings: Vec<Building>,
    /// Trees: a trunk cylinder with a canopy cylinder on top.
    #[serde(default, deserialize_with = "bounded_list")]
    pub trees: Vec<Tree>,
    /// No-fly volumes, each with an altitude band and an optional time window.
    #[serde(default, deserialize_with = "bounded_list")]
    pub no_fly: Vec<NoFlyZone>,
    /// Every vehicle on the ground, targets and distractors alike.
    #[serde(default, deserialize_with = "bounded_list")]
    pub vehicles: Vec<Vehicle>,
    /// What the mission searches for: vehicles matching any entry are targets.
    #[serde(default, deserialize_with = "bounded_list")]
    pub interest: Vec<EntityOfInterest>,
    /// Initial belief over the planning grid.
    #[serde(default)]
    pub belief: BeliefSpec,
    /// Forward camera.
    #[serde(default)]
    pub camera: CameraSpec,
    /// Perception noise model.
    #[serde(default)]
    pub perception: PerceptionSpec,
    /// Quadrotor motion limits.
    #[serde(default)]
    pub quadrotor: QuadrotorSpec,
    /// Planner choice and parameters (`planner.height` is taken from `mission`).
    #[serde(default)]
    pub planner: PlannerConfig,
}

/// Map extent and planning grid; the map is the square [0, size_m] x [0, size_m].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapSpec {
    /// Side length L of the square map, metres.
    pub size_m: f64,
    /// Cells per side N of the planning grid.
    pub grid_n: u16,
    /// Optional geographic anchor of the map's south-west corner (for exports only).
    pub origin: Option<GeoOrigin>,
}

impl Default for MapSpec {
    fn default() -> Self {
        Self { size_m: 400.0, grid_n: 20, origin: None }
    }
}

/// WGS-84 position of the map's south-west corner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeoOrigin {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Ground altitude of the map (and the take-off point) above mean sea level, metres: the
    /// home altitude of exported `.plan` missions.
    #[serde(default)]
    pub alt_m: f64,
}

/// The drone's take-off pose on the ground.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Take-off point, metres.
    #[serde(with = "sarbox_planner::geom::serde_xy")]
    pub position: Point2,
    /// Initial heading, degrees counter-clockwise from east (x axis).
    #[serde(default = "f64_0")]
    pub heading_deg: f64,
}

/// Mission settings: clock, altitudes (the paper's height adjustment) and reporting.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionSpec {
    /// Mission time limit, seconds.
    pub time_limit_s: f64,
    /// Initial search altitude h_init, metres.
    pub h_init_m: f64,
    /// Climb step dh of the height adjustment, metres.
    pub dh_m: f64,
    /// Highest altitude h_max, metres.
    pub h_max_m: f64,
    /// Obstacle tolerance tau: fewest valid positions a usable cell needs.
    pub tau: usize,
    /// Valid-position sample lattice side k (k x k points per cell).
    pub samples_per_side: usize,
    /// Fixed simulation step, seconds.
    pub sim_dt_s: f64,
    /// The planning-cost clock: what each planner call costs in mission time while the drone
    /// hovers (default `Free`; see [`crate::clock`]).
    pub planning_cost: PlanningCost,
    /// Start the next search while the drone flies the last leg of the current plan.
    pub plan_while_flying: bool,
    /// Anytime budget: search seconds per planner call, converted by the planning-cost clock
    /// (None = the planner's iteration count).
    pub planning_budget_s: Option<f64>,
    /// Old spelling of `planning_cost: Flat(s)`, seconds per call (cannot be set with `planning_cost`).
    pub planning_latency_s: Option<f64>,
    /// Posterior probability at which a detection becomes a COP report.
    pub report_threshold: f64,
    /// Number of targets the mission briefing announces (prior mass); None = number of targets in the file.
    pub expected_targets: Option<f64>,
    /// How fast a lost target may move, m/s: the world model's prediction step spreads the belief at this speed between frames (0 = static targets).
    pub target_speed_mps: f64,
}

impl Default for MissionSpec {
    fn default() -> Self {
        Self {
            time_limit_s: 300.0,
            h_init_m: 10.0,
            dh_m: 3.0,
            h_max_m: 30.0,
            tau: 3,
            samples_per_side: 5,
            sim_dt_s: 0.05,
            planning_cost: PlanningCost::Free,
            plan_while_flying: false,
            planning_budget_s: None,
            planning_latency_s: None,
            report_threshold: 0.8,
            expected_targets: None,
            target_speed_mps: 0.0,
        }
    }
}

/// A box building standing on the ground.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Building {
    /// Footprint centre, metres.
    #[serde(with = "sarbox_planner::geom::serde_xy")]
    pub center: Point2,
    /// Footprint size before rotation: x = width along the building's own x axis, y = depth, metres.
    #[serde(with = "sarbox_planner::geom::serde_xy")]
    pub size: Vector2,
    /// Roof height above ground, metres.
    pub height_m: f64,
    /// Rotation of the footprint, degrees counter-clockwise.
    #[serde(default = "f64_0")]
    pub yaw_deg: f64,
}

/// A tree: trunk cylinder from the ground, canopy cylinder on top of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tree {
    /// Trunk axis position, metres.
    #[serde(with = "sarbox_planner::geom::serde_xy")]
    pub position: Point2,
    /// Trunk radius, metres.
    #[serde(default = "trunk_radius")]
    pub trunk_radius_m: f64,
    /// Trunk height (canopy bottom), metres.
    #[serde(default = "trunk_height")]
    pub trunk_height_m: f64,
    /// Canopy radius, metres (0 = no canopy).
    #[serde(default = "canopy_radius")]
    pub canopy_radius_m: f64,
    /// Canopy height (thickness), metres; the tree top is trunk_height_m + canopy_height_m.
    #[serde(default = "canopy_height")]
    pub canopy_height_m: f64,
}

/// A no-fly volume: a 2D shape extruded over an altitude band, active in a time window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoFlyZone {
    /// Unique name, used in reports and violations.
    pub name: String,
    /// Horizontal shape.
    pub shape: NoFlyShape,
    /// Bottom of the altitude band, metres.
    #[serde(default = "f64_0")]
    pub z_min_m: f64,
    /// Top of the altitude band, metres.
    #[serde(default = "f64_1000")]
    pub z_max_m: f64,
    /// The zone becomes active at this mission time, seconds (None = from the start).
    #[serde(default)]
    pub no_earlier_than_s: Option<f64>,
    /// The zone stops being active after this mission time, seconds (None = until the end).
    #[serde(default)]
    pub no_later_than_s: Option<f64>,
}

impl NoFlyZone {
    /// True when the zone is active at mission time `t_s` (closed window).
    pub fn active_at(&self, t_s: f64) -> bool {
        self.no_earlier_than_s.is_none_or(|a| t_s >= a) && self.no_later_than_s.is_none_or(|b| t_s <= b)
    }
    /// True when the horizontal point `p` lies inside the zone's footprint (boundary included).
    pub fn contains_xy(&self, p: Point2) -> bool {
        use super::geometry::{in_rotated_rect, point_in_polygon};
        match &self.shape {
            NoFlyShape::Box { center, size, yaw_deg } => in_rotated_rect(p, *center, *size, *yaw_deg, 0.0),
            NoFlyShape::Cylinder { center, radius_m } => distance(&p, center) <= *radius_m,
            NoFlyShape::Polygon { points } => point_in_polygon(p, points),
        }
    }
    /// True when the altitude `z_m` lies inside the zone's band.
    pub fn covers_altitude(&self, z_m: f64) -> bool {
        z_m >= self.z_min_m && z_m <= self.z_max_m
    }
}

/// Horizontal shape of a no-fly zone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum NoFlyShape {
    /// A rotated rectangle.
    Box {
        /// Centre, metres.
        #[serde(with = "sarbox_planner::geom::serde_xy")]
        center: Point2,
        /// Size before rotation (x width, y depth), metres.
        #[serde(with = "sarbox_planner::geom::serde_xy")]
        size: Vector2,
        /// Rotation, degrees counter-clockwise.
        #[serde(default = "f64_0")]
        yaw_deg: f64,
    },
    /// A vertical cylinder.
    Cylinder {
        /// Axis position, metres.
        #[serde(with = "sarbox_planner::geom::serde_xy")]
        center: Point2,
        /// Radius, metres.
        radius_m: f64,
    },
    /// A simple polygon (implicitly closed, at least 3 points, no self-intersection).
    Polygon {
        /// Vertices in order, metres.
        #[serde(with = "sarbox_planner::geom::serde_xy::vec")]
        points: Vec<Point2>,
    },
}

/// Vehicle body types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum VehicleClass {
    /// A saloon car.
    Sedan,
    /// A sport-utility vehicle.
    Suv,
    /// A lorry.
    Truck,
    /// A van.
    Van,
    /// A pickup truck.
    Pickup,
}

impl VehicleClass {
    /// All classes, in file order.
    pub const ALL: [VehicleClass; 5] =
        [VehicleClass::Sedan, VehicleClass::Suv, VehicleClass::Truck, VehicleClass::Van, VehicleClass::Pickup];
}

/// Vehicle paint colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Colour {
    /// Red.
    Red,
    /// Blue.
    Blue,
    /// White.
    White,
    /// Black.
    Black,
    /// Silver.
    Silver,
    /// Green.
    Green,
    /// Yellow.
    Yellow,
}

impl Colour {
    /// All colours, in file order.
    pub const ALL: [Colour; 7] = [Colour::Red, Colour::Blue, Colour::White, Colour::Black, Colour::Silver, Colour::Green, Colour::Yellow];
}

/// A vehicle on the ground (a target if it matches an entity of interest, else a distractor).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Body type.
    pub class: VehicleClass,
    /// Paint colour.
    pub colour: Colour,
    /// Position of the vehicle's centre, metres.
    #[serde(with = "sarbox_planner::geom::serde_xy")]
    pub position: Point2,
    /// Heading, degrees counter-clockwise from east.
    #[serde(default = "f64_0")]
    pub yaw_deg: f64,
    /// Mission time at which the vehicle appears (a "target change" for COP latency), seconds.
    #[serde(default = "f64_0")]
    pub appears_at_s: f64,
    /// The vehicle drives this route; None = it stays at `position`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub route: Option<Route>,
}

/// How a vehicle moves: from its `position` through `waypoints` at a constant speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Route {
    /// Points driven to after the vehicle's `position`, in order (at least one: a route has at least two points).
    #[serde(with = "sarbox_planner::geom::serde_xy::vec")]
    pub waypoints: Vec<Point2>,
    /// Driving speed, m/s (> 0).
    pub speed_mps: f64,
    /// What happens after the last waypoint (default Loop: back to `position` and round again).
    #[serde(default)]
    pub mode: RouteMode,
    /// Mission time at which the vehicle starts driving, seconds (default 0); before it waits at `position`.
    #[serde(default = "f64_0")]
    pub start_s: f64,
}

/// What a vehicle does at the end of its route.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RouteMode {
    /// After the last waypoint, drive back to the vehicle's `position` and round again, forever.
    #[default]
    Loop,
    /// Drive the route once and stop at the last waypoint.
    Once,
}

/// Where a route's clock puts a vehicle (see [`Route::state`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum RouteState {
    /// Not moving: before `start_s`, or the route cannot be driven (no length, bad numbers).
    Waiting,
    /// On leg `leg`, at this fraction of its length in [0, 1] (1 only when rounding ends the path).
    OnLeg { leg: usize, fraction: f64 },
    /// A `Once` route is over: at the end of the last leg.
    Done,
}

impl Route {
    /// Number of legs: one per waypoint, plus the closing leg back to the start for `Loop`.
    pub fn leg_count(&self) -> usize {
        match (self.waypoints.len(), self.mode) {
            (0, _) => 0,
            (n, RouteMode::Once) => n,
            (n, RouteMode::Loop) => n + 1,
        }
    }

    /// Leg `i` (from, to) of the route driven from `start` (the vehicle's `position`); for `Loop`
    /// the last leg runs from the last waypoint back to `start`. None past the last leg.
    pub fn leg(&self, start: Point2, i: usize) -> Option<(Point2, Point2)> {
        if i >= self.leg_count() {
            return None;
        }
        let at = |k: usize| if k == 0 || k > self.waypoints.len() { start } else { self.waypoints[k - 1] };
        Some((at(i), at(i + 1)))
    }

    /// Every leg (from, to) of the route driven from `start`, in order.
    pub fn legs(&self, start: Point2) -> impl Iterator<Item = (Point2, Point2)> + '_ {
        (0..self.leg_count()).filter_map(move |i| self.leg(start, i))
    }

    /// Length of the whole path driven from `start` (closing leg included for `Loop`), metres.
    pub fn length_m(&self, start: Point2) -> f64 {
        self.legs(start).map(|(a, b)| distance(&a, &b)).sum()
    }

    /// Where the route's clock puts the vehicle at mission time `t_s`. Never panics; a
    /// non-finite time, speed, start or path length gives `Waiting`.
    fn state(&self, start: Point2, t_s: f64) -> RouteState {
        let ok = t_s.is_finite() && self.start_s.is_finite() && self.speed_mps.is_finite() && self.speed_mps > 0.0;
        if !ok || t_s < self.start_s {
            return RouteState::Waiting;
        }
        let length = self.length_m(start);
        if !(length.is_finite() && length > 0.0) {
            return RouteState::Waiting;
        }
        let elapsed = t_s - self.start_s;
        let driven = elapsed * self.speed_mps;
        let mut s = match self.mode {
            RouteMode::Once if driven >= length => return RouteState::Done,
            RouteMode::Once => driven,
            RouteMode::Loop if driven.is_finite() => driven % length,
            // So late that the distance overflows: wrap the time by the lap time instead.
            RouteMode::Loop => (elapsed % (length / self.speed_mps)) * self.speed_mps,
        };
        if !(s.is_finite() && s >= 0.0) {
            return RouteState::Waiting;
        }
        let mut last = None;
        for (i, (a, b)) in self.legs(start).enumerate() {
            let d = distance(&a, &b);
            if d > 0.0 {
                if s < d {
                    return RouteState::OnLeg { leg: i, fraction: s / d };
                }
                last = Some(i);
            }
            s -= d;
        }
        // Rounding left a sliver past the end: the end of the last leg with a length.
        match last {
            Some(leg) => RouteState::OnLeg { leg, fraction: 1.0 },
            None => RouteState::Waiting,
        }
    }

    /// Where the route driven from `start` puts a vehicle at mission time `t_s` (see
    /// [`Vehicle::position_at`]); `start` for any non-finite input.
    pub fn position_at(&self, start: Point2, t_s: f64) -> Point2 {
        let p = match self.state(start, t_s) {
            RouteState::Waiting => start,
            RouteState::OnLeg { leg, fraction } => match self.leg(start, leg) {
                Some((a, b)) => a + (b - a) * fraction,
                None => start,
            },
            RouteState::Done => self.waypoints.last().copied().unwrap_or(start),
        };
        if p.x.is_finite() && p.y.is_finite() { p } else { start }
    }

    /// Heading of leg `i`, degrees counter-clockwise from east; a zero-length leg keeps the
    /// heading of the nearest earlier leg with a length, else None.
    fn heading_deg(&self, start: Point2, i: usize) -> Option<f64> {
        (0..=i).rev().find_map(|j| {
            let (a, b) = self.leg(start, j)?;
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let h = dy.atan2(dx).to_degrees();
            (dx.hypot(dy) > 0.0 && h.is_finite()).then_some(h)
        })
    }
}

impl Vehicle {
    /// Where the vehicle is at mission time `t_s`: `position` without a route; with one, the
    /// point reached after driving (t_s - start_s) * speed_mps along the path [position,
    /// waypoints...] (wrapping round for `Loop`, stopping at the last waypoint for `Once`),
    /// and `position` before `start_s`. A non-finite `t_s` gives `position`.
    pub fn position_at(&self, t_s: f64) -> Point2 {
        match &self.route {
            None => self.position,
            Some(r) => r.position_at(self.position, t_s),
        }
    }

    /// The vehicle's heading at mission time `t_s`, degrees counter-clockwise from east:
    /// `yaw_deg` without a route; with one, the direction of the current leg (the first leg
    /// while waiting to start, the last leg once a `Once` route is over; a zero-length leg
    /// keeps the previous leg's direction, or `yaw_deg` when there is none).
    pub fn yaw_deg_at(&self, t_s: f64) -> f64 {
        let Some(r) = &self.route else {
            return self.yaw_deg;
        };
        let leg = match r.state(self.position, t_s) {
            RouteState::Waiting => 0,
            RouteState::OnLeg { leg, .. } => leg,
            RouteState::Done => r.leg_count().saturating_sub(1),
        };
        r.heading_deg(self.position, leg).unwrap_or(self.yaw_deg)
    }

    /// True when the vehicle ever moves: it has a route with a positive finite speed, a finite
    /// start time and a path of positive finite length.
    pub fn is_moving(&self) -> bool {
        self.route.as_ref().is_some_and(|r| {
            let l = r.length_m(self.position);
            r.speed_mps.is_finite() && r.speed_mps > 0.0 && r.start_s.is_finite() && l.is_finite() && l > 0.0
        })
    }
}

/// What the mission looks for, e.g. a red sedan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntityOfInterest {
    /// Body type sought.
    pub class: VehicleClass,
    /// Colour sought.
    pub colour: Colour,
}

impl EntityOfInterest {
    /// True when a vehicle has this class and colour.
    pub fn matches(&self, v: &Vehicle) -> bool {
        self.class == v.class && self.colour == v.colour
    }
}

/// A polygon region of interest with a relative weight, for [`BeliefSpec::Polygons`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionOfInterest {
    /// Vertices in order, metres (implicitly closed, at least 3, simple).
    #[serde(with = "sarbox_planner::geom::serde_xy::vec")]
    pub points: Vec<Point2>,
    /// Relative weight per square metre covered.
    #[serde(default = "f64_1")]
    pub weight: f64,
}

/// The initial belief, turned into a grid by [`World::belief_prior`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum BeliefSpec {
    /// Equal mass in every cell.
    #[default]
    Uniform,
    /// Sum of Gaussian bumps.
    Peaks(#[serde(deserialize_with = "bounded_list")] Vec<Peak>),
    /// Mass proportional to the area each cell shares with weighted polygons; zero elsewhere.
    Polygons(#[serde(deserialize_with = "bounded_list")] Vec<RegionOfInterest>),
    /// Raw non-negative weights, row-major from the south-west cell (index j * N + i), N² values.
    Raster(#[serde(deserialize_with = "bounded_raster")] Vec<f64>),
}

/// Forward camera, fixed to the drone and yawing with it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Horizontal field of view, degrees.
    pub hfov_deg: f64,
    /// Vertical field of view, degrees.
    pub vfov_deg: f64,
    /// Pitch of the optical axis, degrees (negative = looking down).
    pub pitch_deg: f64,
    /// Farthest distance seen, metres.
    pub range_m: f64,
    /// Frames per second.
    pub frame_rate_hz: f64,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self { hfov_deg: 90.0, vfov_deg: 60.0, pitch_deg: -45.0, range_m: 60.0, frame_rate_hz: 5.0 }
    }
}

/// Environmental conditions of a scenario; they scale the perception model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Conditions {
    /// Daylight, good visibility (no change).
    #[default]
    Clear,
    /// Fog: much shorter detection range, more confusion.
    Fog,
    /// Night: shorter range, colours hard to tell apart.
    Night,
    /// Rain: somewhat shorter range, a little more confusion.
    Rain,
}

/// Multipliers a [`Conditions`] value applies to the clear-weather perception parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionFactors {
    /// Multiplies `p_detect_max` (result capped at 1).
    pub p_detect: f64,
    /// Multiplies `range_half_m`.
    pub range: f64,
    /// Multiplies `class_confusion` (result capped at 0.5).
    pub class_confusion: f64,
    /// Multiplies `colour_confusion` (result capped at 0.5).
    pub colour_confusion: f64,
    /// Multiplies `false_positives_per_frame`.
    pub false_positives: f64,
    /// Multiplies `location_sigma_m`.
    pub location_sigma: f64,
}

impl Conditions {
    /// The documented factors of each condition.
    pub const fn factors(self) -> ConditionFactors {
        match self {
            Conditions::Clear => ConditionFactors {
                p_detect: 1.0,
                range: 1.0,
                class_confusion: 1.0,
                colour_confusion: 1.0,
                false_positives: 1.0,
                location_sigma: 1.0,
            },
            Conditions::Fog => ConditionFactors {
                p_detect: 0.9,
                range: 0.5,
                class_confusion: 2.0,
                colour_confusion: 2.0,
                false_positives: 2.0,
                location_sigma: 1.5,
            },
            Conditions::Night => ConditionFactors {
                p_detect: 0.85,
                range: 0.6,
                class_confusion: 1.5,
                colour_confusion: 3.0,
                false_positives: 1.5,
                location_sigma: 1.3,
            },
            Conditions::Rain => ConditionFactors {
                p_detect: 0.95,
                range: 0.8,
                class_confusion: 1.5,
                colour_confusion: 1.5,
                false_positives: 1.5,
                location_sigma: 1.2,
            },
        }
    }
}

/// Seeded perception noise model (clear-weather values; see [`PerceptionSpec::effective`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerceptionSpec {
    /// Environmental conditions that scale the parameters below.
    pub conditions: Conditions,
    /// Detection probability at zero range.
    pub p_detect_max: f64,
    /// Range at which the detection probability halves, metres.
    pub range_half_m: f64,
    /// Probability that a detection reports the wrong class.
    pub class_confusion: f64,
    /// Probability that a detection reports the wrong colour.
    pub colour_confusion: f64,
    /// Expected false detections per camera frame.
    pub false_positives_per_frame: f64,
    /// Standard deviation of a detection's reported position, metres.
    pub location_sigma_m: f64,
}

impl Default for PerceptionSpec {
    fn default() -> Self {
        Self {
            conditions: Conditions::Clear,
            p_detect_max: 0.95,
            range_half_m: 40.0,
            class_confusion: 0.05,
            colour_confusion: 0.05,
            false_positives_per_frame: 0.01,
            location_sigma_m: 1.5,
        }
    }
}

/// A named perception model: the detector the mission flies with, for comparisons that
/// separate the planner from the perception (the paper's COP figure mixes the two).
///
/// The figures are stated assumptions about detector classes, not measurements of a product;
/// `docs/world-format.md` lists them. `World` keeps the world file's own section.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum PerceptionProfile {
    /// The world file's own `perception` section.
    #[default]
    World,
    /// A strong, prompted detector (the paper's own VLM-based perception): few confusions,
    /// almost no false positives.
    Strong,
    /// An open-vocabulary detector (the YOLO v8 World class the paper's lawnmower flew with):
    /// shorter range, frequent class and colour confusions, more false positives.
    OpenVocabulary,
}

impl PerceptionProfile {
    /// Every profile, in table order.
    pub const ALL: [PerceptionProfile; 3] = [PerceptionProfile::World, PerceptionProfile::Strong, PerceptionProfile::OpenVocabulary];
    /// Name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            PerceptionProfile::World => "world",
            PerceptionProfile::Strong => "strong",
            PerceptionProfile::OpenVocabulary => "open-vocabulary",
        }
    }
    /// Parses a name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == s.to_ascii_lowercase())
    }
    /// The perception section this profile flies with on `world` (its conditions kept).
    pub fn spec(self, world: &PerceptionSpec) -> PerceptionSpec {
        let conditions = world.conditions;
        match self {
            PerceptionProfile::World => world.clone(),
            PerceptionProfile::Strong => PerceptionSpec {
                conditions,
                p_detect_max: 0.95,
                range_half_m: 50.0,
                class_confusion: 0.02,
                colour_confusion: 0.02,
                false_positives_per_frame: 0.002,
                location_sigma_m: 1.0,
            },
            PerceptionProfile::OpenVocabulary => PerceptionSpec {
                conditions,
                p_detect_max: 0.85,
                range_half_m: 30.0,
                class_confusion: 0.2,
                colour_confusion: 0.15,
                false_positives_per_frame: 0.1,
                location_sigma_m: 2.5,
            },
        }
    }
}

/// Perception parameters after the conditions' factors are applied.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerceptionParams {
    /// Detection probability at zero range, in [0, 1].
    pub p_detect_max: f64,
    /// Range at which the detection probability halves, metres.
    pub range_half_m: f64,
    /// Probability of a wrong class, in [0, 0.5].
    pub class_confusion: f64,
    /// Probability of a wrong colour, in [0, 0.5].
    pub colour_confusion: f64,
    /// Expected false detections per frame.
    pub false_positives_per_frame: f64,
    /// Position noise, metres.
    pub location_sigma_m: f64,
}

impl PerceptionParams {
    /// Detection probability at range `r_m`: p_max / (1 + (r / r_half)²), so it halves at r_half.
    pub fn p_detect_at(&self, r_m: f64) -> f64 {
        let q = r_m / self.range_half_m;
        (self.p_detect_max / (1.0 + q * q)).clamp(0.0, 1.0)
    }
}

impl PerceptionSpec {
    /// The effective parameters under this scenario's conditions.
    pub fn effective(&self) -> PerceptionParams {
        let f = self.conditions.factors();
        PerceptionParams {
            p_detect_max: (self.p_detect_max * f.p_detect).clamp(0.0, 1.0),
            range_half_m: self.range_half_m * f.range,
            class_confusion: (self.class_confusion * f.class_confusion).clamp(0.0, 0.5),
            colour_confusion: (self.colour_confusion * f.colour_confusion).clamp(0.0, 0.5),
            false_positives_per_frame: self.false_positives_per_frame * f.false_positives,
            location_sigma_m: self.location_sigma_m * f.location_sigma,
        }
    }
}

/// Kinematic quadrotor limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadrotorSpec {
    /// Highest horizontal speed, m/s.
    pub max_speed_mps: f64,
    /// Highest acceleration, m/s².
    pub max_accel_mps2: f64,
    /// Highest climb or descent rate, m/s.
    pub max_climb_mps: f64,
    /// Radius of the drone's collision ball, metres.
    pub radius_m: f64,
}

impl Default for QuadrotorSpec {
    fn default() -> Self {
        Self { max_speed_mps: 8.0, max_accel_mps2: 4.0, max_climb_mps: 3.0, radius_m: 0.6 }
    }
}

/// Deserialises a list of at most `max` entries, refusing it at entry `max + 1`: a huge file is
/// refused while it is read, before its objects are built, so peak memory stays near what `max`
/// entries take instead of growing with the file.
fn bounded_seq<'de, D, T>(d: D, max: usize, what: &'static str) -> Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct Bounded<T> {
        max: usize,
        what: &'static str,
        item: std::marker::PhantomData<T>,
    }
    impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for Bounded<T> {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "a list of at most {} entries", self.max)
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
            let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1024));
            while let Some(x) = seq.next_element()? {
                if out.len() == self.max {
                    return Err(serde::de::Error::custom(format!(
                        "this list has more than {} entries; the limit is {} ({})",
                        self.max, self.max, self.what
                    )));
                }
                out.push(x);
            }
            Ok(out)
        }
    }
    d.deserialize_seq(Bounded { max, what, item: std::marker::PhantomData })
}

/// [`bounded_seq`] at `limits::MAX_OBJECTS` (buildings, trees, no-fly zones, vehicles, interest, peaks, regions).
fn bounded_list<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Vec<T>, D::Error> {
    bounded_seq(d, super::limits::MAX_OBJECTS, "limits::MAX_OBJECTS per list")
}

/// [`bounded_seq`] at N² for the largest grid (a raster belief has one weight per cell).
fn bounded_raster<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let n = usize::from(super::limits::MAX_GRID_N);
    bounded_seq(d, n * n, "one weight per cell of the largest grid, limits::MAX_GRID_N²")
}
