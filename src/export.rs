//! Exports for real drone tools: the flown or planned path as a QGroundControl `.plan`
//! mission and as GeoJSON.
//!
//! Map metres are turned into WGS-84 latitude/longitude from the world's
//! `map.origin` (the south-west corner of the map) with the equirectangular
//! approximation on a sphere of radius R = 6 371 000 m:
//! `lat = lat0 + y / R`, `lon = lon0 + x / (R cos lat0)` (angles in radians). Over a few
//! kilometres its error is far below GPS accuracy. A world without an origin cannot be
//! exported ([`ExportError::NoOrigin`]).
//!
//! Altitudes are metres above the take-off point (QGroundControl frame 3,
//! `MAV_FRAME_GLOBAL_RELATIVE_ALT`).

use sarbox_planner::{Point2, Point3};
use sarbox_sim::mission::{MissionReport, TrajectorySample};
use sarbox_sim::world::{GeoOrigin, World};
use serde_json::{Value, json};
use thiserror::Error;

/// Mean Earth radius used by the conversion, metres.
pub const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// `MAV_CMD_NAV_WAYPOINT`.
pub const MAV_CMD_NAV_WAYPOINT: u32 = 16;
/// `MAV_CMD_NAV_TAKEOFF`.
pub const MAV_CMD_NAV_TAKEOFF: u32 = 22;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u32 = 3;

/// Why an export is refused.
#[derive(Debug, Error)]
pub enum ExportError {
    /// The world has no `map.origin`.
    #[error(
        "world `{world}` has no geographic origin: add `origin: (lat_deg: .., lon_deg: ..)` (the map's south-west corner) to its `map` section to export lat/lon paths"
    )]
    NoOrigin {
        /// The world's name.
        world: String,
    },
    /// The origin is not a usable latitude/longitude.
    #[error("map.origin ({lat}, {lon}) is not a usable latitude/longitude (|lat| < 89, |lon| <= 180)")]
    BadOrigin {
        /// Latitude, degrees.
        lat: f64,
        /// Longitude, degrees.
        lon: f64,
    },
    /// There is nothing to export.
    #[error("the run has no {0} to export")]
    Empty(&'static str),
}

/// Export formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// QGroundControl `.plan` (JSON).
    Plan,
    /// GeoJSON FeatureCollection.
    GeoJson,
}

impl Format {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Plan => "plan",
            Format::GeoJson => "geojson",
        }
    }
}

/// Which path goes into a `.plan` mission.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathSource {
    /// The flown trajectory, thinned (collision-free, as the navigator flew it).
    Flown,
    /// The planner's waypoints, in order (straight legs between them may cross obstacles).
    Planned,
}

/// The map-to-geographic conversion of one world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoFrame {
    lat0_rad: f64,
    lon0_rad: f64,
}

impl GeoFrame {
    /// The frame anchored at `origin` (the map's south-west corner).
    pub fn new(origin: &GeoOrigin) -> Result<Self, ExportError> {
        let (lat, lon) = (origin.lat_deg, origin.lon_deg);
        if !(lat.is_finite() && lon.is_finite() && lat.abs() < 89.0 && lon.abs() <= 180.0) {
            return Err(ExportError::BadOrigin { lat, lon });
        }
        Ok(Self { lat0_rad: lat.to_radians(), lon0_rad: lon.to_radians() })
    }
    /// The frame of a world, or [`ExportError::NoOrigin`].
    pub fn of_world(w: &World) -> Result<Self, ExportError> {
        let o = w.map.origin.as_ref().ok_or_else(|| ExportError::NoOrigin { world: w.name.clone() })?;
        Self::new(o)
    }
    /// Map metres to (latitude, longitude) in degrees.
    pub fn to_lat_lon(&self, p: Point2) -> (f64, f64) {
        let lat = self.lat0_rad + p.y / EARTH_RADIUS_M;
        let lon = self.lon0_rad + p.x / (EARTH_RADIUS_M * self.lat0_rad.cos());
        (lat.to_degrees(), lon.to_degrees())
    }
    /// (latitude, longitude) in degrees back to map metres.
    pub fn to_map(&self, lat_deg: f64, lon_deg: f64) -> Point2 {
        Point2::new(
            (lon_deg.to_radians() - self.lon0_rad) * EARTH_RADIUS_M * self.lat0_rad.cos(),
            (lat_deg.to_radians() - self.lat0_rad) * EARTH_RADIUS_M,
        )
    }
}

/// Thins a trajectory: keeps the first and last sample, a sample every `every_s` seconds,
/// and every sample where the heading turned more than `turn_deg` since the last kept one.
pub fn thin_trajectory(samples: &[TrajectorySample], every_s: f64, turn_deg: f64) -> Vec<TrajectorySample> {
    let mut out: Vec<TrajectorySample> = Vec::new();
    for (k, s) in samples.iter().enumerate() {
        let keep = match out.last() {
            None => true,
            Some(last) => {
                let mut d = (s.yaw_rad - last.yaw_rad).to_degrees().rem_euclid(360.0);
                if d > 180.0 {
                    d = 360.0 - d;
                }
                s.t_s - last.t_s >= every_s - 1e-9 || d > turn_deg || k + 1 == samples.len()
            }
        };
        if keep {
            out.push(*s);
        }
    }
    out
}

/// The points of a path: the thinned flown trajectory (2 s, 20 degree turns) or the planned waypoints.
pub fn path_points(report: &MissionReport, source: PathSource) -> Vec<Point3> {
    match source {
        PathSource::Flown => thin_trajectory(&report.trajectory, 2.0, 20.0).iter().map(|s| s.position).collect(),
        PathSource::Planned => report.epochs.iter().flat_map(|e| e.waypoints.iter().copied()).collect(),
    }
}

fn round7(x: f64) -> f64 {
    (x * 1e7).round() / 1e7
}

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

fn plan_item(id: usize, command: u32, lat: f64, lon: f64, alt: f64) -> Value {
    json!({
        "type": "SimpleItem",
        "autoContinue": true,
        "command": command,
        "doJumpId": id,
        "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
        "params": [0, 0, 0, Value::Null, round7(lat), round7(lon), round2(alt)],
        "Altitude": round2(alt),
        "AltitudeMode": 1,
        "AMSLAltAboveTerrain": Value::Null,
    })
}

/// The path as a QGroundControl `.plan` mission: a takeoff to the first point's altitude
/// at the take-off position, then one `NAV_WAYPOINT` per path point (relative altitude);
/// empty geofence and rally points. Coordinates are rounded to 1e-7 degrees (about 1 cm).
pub fn qgc_plan(world: &World, report: &MissionReport, source: PathSource) -> Result<Value, ExportError> {
    let frame = GeoFrame::of_world(world)?;
    let pts = path_points(report, source);
    if pts.is_empty() {
        return Err(ExportError::Empty(match source {
            PathSource::Flown => "trajectory",
            PathSource::Planned => "planned waypoints",
        }));
    }
    let home = world.start.position;
    let (hlat, hlon) = frame.to_lat_lon(home);
    let mut items = vec![plan_item(1, MAV_CMD_NAV_TAKEOFF, hlat, hlon, pts[0].z.max(world.mission.h_init_m))];
    for p in &pts {
        let (lat, lon) = frame.to_lat_lon(p.xy());
        items.push(plan_item(items.len() + 1, MAV_CMD_NAV_WAYPOINT, lat, lon, p.z));
    }
    Ok(json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "mission": {
            "version": 2,
            "firmwareType": 12,
            "vehicleType": 2,
            "cruiseSpeed": world.quadrotor.max_speed_mps,
            "hoverSpeed": world.quadrotor.max_speed_mps,
            "plannedHomePosition": [round7(hlat), round7(hlon), 0],
            "items": items,
        },
        "geoFence": { "version": 2, "circles": [], "polygons": [] },
        "rallyPoints": { "version": 2, "points": [] },
        "sarbox": {
            "world": world.name,
            "planner": report.planner,
            "seed": report.seed,
            "path": match source { PathSource::Flown => "flown", PathSource::Planned => "planned" },
            "projection": "equirectangular, R = 6371000 m, origin = map south-west corner",
        },
    }))
}

fn lon_lat_alt(frame: &GeoFrame, p: Point3) -> Value {
    let (lat, lon) = frame.to_lat_lon(p.xy());
    json!([round7(lon), round7(lat), round2(p.z)])
}

/// GeoJSON FeatureCollection: the flown path (LineString, thinned, altitude as third
/// coordinate), the planned waypoints (LineString) and one Point per COP report (numbered as
/// in the path plot). Coordinates are `[lon, lat, alt]` as GeoJSON requires.
pub fn geojson(world: &World, report: &MissionReport) -> Result<Value, ExportError> {
    let frame = GeoFrame::of_world(world)?;
    let flown = path_points(report, PathSource::Flown);
    if flown.is_empty() {
        return Err(ExportError::Empty("trajectory"));
    }
    let mut features = vec![json!({
        "type": "Feature",
        "properties": { "kind": "flown_path", "world": world.name, "planner": report.planner, "seed": report.seed,
                        "duration_s": report.duration_s, "distance_m": report.distance_m },
        "geometry": { "type": "LineString", "coordinates": flown.iter().map(|p| lon_lat_alt(&frame, *p)).collect::<Vec<_>>() },
    })];
    let planned = path_points(report, PathSource::Planned);
    if planned.len() >= 2 {
        features.push(json!({
            "type": "Feature",
            "properties": { "kind": "planned_waypoints", "epochs": report.epochs.len() },
            "geometry": { "type": "LineString", "coordinates": planned.iter().map(|p| lon_lat_alt(&frame, *p)).collect::<Vec<_>>() },
        }));
    }
    for (n, nr) in crate::plot::numbered_reports(report).iter().enumerate() {
        let r = &nr.latest;
        let (lat, lon) = frame.to_lat_lon(r.position);
        features.push(json!({
            "type": "Feature",
            "properties": { "kind": "report", "number": n + 1, "track": r.track, "first_time_s": nr.first_time_s, "time_s": r.time_s, "versions": nr.versions,
                            "class": format!("{:?}", r.class), "colour": format!("{:?}", r.colour), "confidence": r.confidence },
            "geometry": { "type": "Point", "coordinates": [round7(lon), round7(lat)] },
        }));
    }
    Ok(json!({ "type": "FeatureCollection", "features": features }))
}

/// The export in `format` as pretty JSON text (`.plan` uses the flown path unless `source` says otherwise).
pub fn export_text(world: &World, report: &MissionReport, format: Format, source: PathSource) -> Result<String, ExportError> {
    let v = match format {
        Format::Plan => qgc_plan(world, report, source)?,
        Format::GeoJson => geojson(world, report)?,
    };
    Ok(serde_json::to_string_pretty(&v).unwrap_or_default() + "\n")
}
