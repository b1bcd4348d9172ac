//! The world-file schema: plain serde types, one per RON section.
//!
//! Every struct denies unknown fields; optional sections and fields have the
//! defaults listed in `docs/world-format.md`. Units are metres, seconds and
//! degrees (x east, y north, z up). 2D points are [`Point2`] written in struct
//! form, `(x: 10, y: 20)`, the same form the planner's [`Peak`] uses.
//!
//! Behaviour lives beside the data, not in it: route kinematics in `world/route.rs`, shapes
//! in [`super::geometry`], what the perception section means in [`crate::sensing`].

pub use crate::clock::PlanningCost;
use sarbox_planner::geom::{Point2, Vector2};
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
    /// Buildings with a polygon footprint (non-convex, with courtyards), e.g. imported maps'.
    #[serde(default, deserialize_with = "bounded_list", skip_serializing_if = "Vec::is_empty")]
    pub polygon_buildings: Vec<PolygonBuilding>,
    /// Trees: a trunk cylinder with a canopy cylinder on top.
    #[serde(default, deserialize_with = "bounded_list")]
    pub trees: Vec<Tree>,
    /// No-fly volumes, each with an altitude band and an optional time window.
    #[serde(default, deserialize_with = "bounded_list")]
    pub no_fly: Vec<NoFlyZone>,
    /// Every vehicle on the ground, targets and distractors alike.
    #[serde(default, deserialize_with = "bounded_list")]
    pub vehicles: Vec<Vehicle>,
    /// The street graph (imported from OSM `highway=*` ways), where vehicle routes are drawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub streets: Option<super::streets::StreetGraph>,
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
    /// A uniform wind with gusts ([`super::wind`]); None = still air.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<super::wind::WindSpec>,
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
    /// Search the next plan while the drone flies the last leg of the current plan.
    pub plan_while_flying: bool,
    /// When that search starts: `JustInTime` (to end as the leg ends; the default) or `LegStart`.
    pub plan_ahead_start: crate::clock::PlanAheadStart,
    /// Anytime budget: search seconds per planner call, converted by the planning-cost clock
    /// (None = the planner's iteration count).
    pub planning_budget_s: Option<f64>,
    /// Another spelling of `planning_cost: Flat(s)`, seconds per call, accepted so that world
    /// files written with it keep loading (cannot be set together with `planning_cost`).
    pub planning_latency_s: Option<f64>,
    /// Posterior probability at which a detection becomes a COP report.
    pub report_threshold: f64,
    /// Number of targets the mission briefing announces (prior mass); None = number of targets in the file.
    pub expected_targets: Option<f64>,
    /// How fast a lost target may move, m/s: the world model's prediction step spreads the belief at this speed between frames (0 = static targets).
    pub target_speed_mps: f64,
    /// How lost targets move at `target_speed_mps` (`Diffusion`, `Streets`, `OnFoot(stay_put:
    /// p)`; see [`crate::worldmodel::motion`]); None = `Diffusion`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_motion: Option<crate::worldmodel::motion::TargetMotion>,
    /// Safety clearance kept beyond the drone's radius from every building and tree, metres
    /// (default [`DEFAULT_CLEARANCE_M`]). The sandbox knows the drone's position exactly; a real
    /// drone does not: GNSS alone is off by 1-3 m, a gust pushes it off its line, its tracking
    /// controller lags at turns, and the map itself is off by its survey error. The planner's
    /// valid positions, the navigator and the exports keep `radius + clearance`; the referee
    /// reports a step closer than that (but not touching) as a clearance breach, apart from
    /// collisions. No-fly volumes keep their own rule (the drone's centre stays out).
    pub clearance_m: f64,
    /// The detector the world model believes it has, when that is not the one that flies
    /// (`perception`): a mis-specified world model. Its rates (detection probability against
    /// range, confusions, false positives) drive the belief update and the track existence
    /// posterior; the detections themselves still come from `perception`. None = the world
    /// model knows the detector's true rates.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub assumed_perception: Option<PerceptionSpec>,
    /// The airspace ceiling the referee enforces: the drone's centre above it is a violation,
    /// metres (None = `h_max_m + clearance_m`: the search flies at most `h_max_m`, and keeps
    /// the clearance from the ceiling as from every obstacle).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ceiling_m: Option<f64>,
    /// Least distance between the centres of two drones of a team, metres (None =
    /// [`DEFAULT_SEPARATION_M`]); a team's referee reports every closer approach as a breach.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub separation_m: Option<f64>,
    /// The take-off poses of a team, one per drone (at most [`MAX_DRONES`]); empty = one drone
    /// at `start`, or the starts a team of `--drones K` spreads along the launch edge.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub drones: Vec<Start>,
    /// How a team's world models are kept: `Centralised` (one fuses every camera) or
    /// `Decentralised(range_m: .., delay_s: .., drop: ..)` (one per drone, the others' frames
    /// over a lossy link; see [`crate::worldmodel::exchange`]); None = `Centralised`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub team_belief: Option<crate::worldmodel::exchange::TeamBelief>,
}

impl MissionSpec {
    /// The refereed ceiling, metres: `ceiling_m`, or `h_max_m + clearance_m` when unset.
    pub fn ceiling(&self) -> f64 {
        self.ceiling_m.unwrap_or(self.h_max_m + self.clearance_m)
    }
    /// The team's least separation, metres: `separation_m`, or [`DEFAULT_SEPARATION_M`] when unset.
    pub fn separation(&self) -> f64 {
        self.separation_m.unwrap_or(DEFAULT_SEPARATION_M)
    }
}

/// Default [`MissionSpec::separation_m`], metres: two GNSS errors (1-3 m each) apart, so two
/// drones that each think they keep half of it do not touch.
pub const DEFAULT_SEPARATION_M: f64 = 5.0;

/// Most drones a team may fly.
pub const MAX_DRONES: usize = 8;

/// Default [`MissionSpec::clearance_m`], metres: about a consumer GNSS receiver's horizontal
/// error (1-3 m, 95 %) with wind and tracking error inside it.
pub const DEFAULT_CLEARANCE_M: f64 = 2.0;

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
            plan_ahead_start: crate::clock::PlanAheadStart::JustInTime,
            planning_budget_s: None,
            planning_latency_s: None,
            report_threshold: 0.8,
            expected_targets: None,
            target_speed_mps: 0.0,
            target_motion: None,
            clearance_m: DEFAULT_CLEARANCE_M,
            assumed_perception: None,
            ceiling_m: None,
            separation_m: None,
            drones: Vec::new(),
            team_belief: None,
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

/// A building with a polygon footprint (convex or not, with courtyards): imported maps' buildings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolygonBuilding {
    /// Outer ring, metres, either winding, implicitly closed (first point not repeated).
    #[serde(with = "sarbox_planner::geom::serde_xy::vec")]
    pub outline: Vec<Point2>,
    /// Inner rings (courtyards), same conventions.
    #[serde(default, deserialize_with = "bounded_rings", serialize_with = "rings_ser", skip_serializing_if = "Vec::is_empty")]
    pub holes: Vec<Vec<Point2>>,
    /// Roof height above ground, metres.
    pub height_m: f64,
    /// Bottom of the solid part above ground (bridges, overhangs), metres; 0 = on the ground.
    #[serde(default = "f64_0", skip_serializing_if = "is_zero")]
    pub min_height_m: f64,
    /// Where it came from, for the user (e.g. "osm:way/4242"); not used by the sandbox.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// One ring read as a list of `(x, y)` structs (the form every polygon in a world file has).
#[derive(Deserialize)]
#[serde(transparent)]
struct Ring(#[serde(with = "sarbox_planner::geom::serde_xy::vec")] Vec<Point2>);

/// Reads a building's holes, at most [`super::limits::MAX_OBJECTS`] of them.
fn bounded_rings<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Vec<Point2>>, D::Error> {
    let rings: Vec<Ring> = bounded_seq(d, super::limits::MAX_OBJECTS, "limits::MAX_OBJECTS holes per building")?;
    Ok(rings.into_iter().map(|r| r.0).collect())
}

/// Writes a building's holes as lists of `(x, y)` structs.
fn rings_ser<S: serde::Serializer>(rings: &[Vec<Point2>], s: S) -> Result<S::Ok, S::Error> {
    struct RingRef<'a>(&'a [Point2]);
    impl Serialize for RingRef<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            sarbox_planner::geom::serde_xy::vec::serialize(self.0, s)
        }
    }
    s.collect_seq(rings.iter().map(|r| RingRef(r)))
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
    /// A last known position and who is lost: the ring prior of lost-person behaviour,
    /// clipped to where a person can be (see [`super::ring`]).
    Ring(super::ring::RingPrior),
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
