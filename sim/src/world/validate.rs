//! Semantic checks of a parsed world. Every check records an [`Issue`] naming the field
//! path and the run continues, so one pass reports every problem (up to
//! [`super::limits::MAX_ISSUES`]). Limits are checked before anything proportional to them is
//! allocated or computed.

use super::error::Issue;
use super::geometry::{dist_to_rotated_rect, holes_problem, in_rotated_rect, polygon_problem, segment_hits_rotated_rect};
use super::limits::*;
use super::schema::*;
use sarbox_planner::geom::{Finite, distance};
use sarbox_planner::{HeightParams, PlannerConfig, PlannerError, Point2, PomcpConfig, RolloutKind};

/// A distance to move in a hint, rounded up to the printed 0.1 m and never below it (an object
/// exactly on a wall must still move).
fn move_at_least(d_m: f64) -> f64 {
    ((d_m * 10.0).ceil() / 10.0).max(0.1)
}

struct V {
    issues: Vec<Issue>,
    dropped: usize,
}

impl V {
    fn err(&mut self, path: impl Into<String>, msg: impl Into<String>) {
        if self.issues.len() < MAX_ISSUES {
            self.issues.push(Issue::new(path, msg));
        } else {
            self.dropped += 1;
        }
    }
    /// Finite and > 0.
    fn positive(&mut self, path: impl Into<String>, v: f64, unit: &str) -> bool {
        if v.is_finite() && v > 0.0 {
            return true;
        }
        self.err(path, format!("is {v}{unit}; must be a positive finite number"));
        false
    }
    /// Finite and >= 0.
    fn non_negative(&mut self, path: impl Into<String>, v: f64, unit: &str) -> bool {
        if v.is_finite() && v >= 0.0 {
            return true;
        }
        self.err(path, format!("is {v}{unit}; must be finite and >= 0"));
        false
    }
    fn finite(&mut self, path: impl Into<String>, v: f64) -> bool {
        if v.is_finite() {
            return true;
        }
        self.err(path, format!("is {v}; must be a finite number"));
        false
    }
    /// Finite and in [lo, hi].
    fn within(&mut self, path: impl Into<String>, v: f64, lo: f64, hi: f64) -> bool {
        if v.is_finite() && v >= lo && v <= hi {
            return true;
        }
        self.err(path, format!("is {v}; must be in [{lo}, {hi}]"));
        false
    }
    fn point(&mut self, path: &str, p: Point2) -> bool {
        let a = self.finite(format!("{path}.x"), p.x);
        let b = self.finite(format!("{path}.y"), p.y);
        a && b
    }
    fn count(&mut self, path: &str, n: usize, limit: usize) -> bool {
        if n <= limit {
            return true;
        }
        self.err(path, format!("has {n} entries; the limit is {limit}"));
        false
    }
}

/// Checks the map size and grid against the limits (used before allocating a grid).
pub(crate) fn check_grid_limits(w: &World) -> Result<(), Issue> {
    let s = w.map.size_m;
    if !(s.is_finite() && s > 0.0) {
        return Err(Issue::new("map.size_m", format!("is {s} m; must be a positive finite length")));
    }
    if s > MAX_MAP_SIZE_M {
        return Err(Issue::new("map.size_m", format!("is {s} m; the limit is {MAX_MAP_SIZE_M} m")));
    }
    let n = w.map.grid_n;
    if n == 0 {
        return Err(Issue::new("map.grid_n", "is 0; the grid needs at least 1 cell per side"));
    }
    if n > MAX_GRID_N {
        return Err(Issue::new(
            "map.grid_n",
            format!("is {n}; the limit is {MAX_GRID_N} cells per side ({} cells)", MAX_GRID_N as usize * MAX_GRID_N as usize),
        ));
    }
    Ok(())
}

/// Every semantic problem of a world, in a fixed order (file order within each section).
pub(crate) fn validate(w: &World) -> Vec<Issue> {
    let mut v = V { issues: Vec::new(), dropped: 0 };
    if w.name.trim().is_empty() {
        v.err("name", "is empty; give the world a name");
    }
    // Map and grid.
    let grid_ok = match check_grid_limits(w) {
        Ok(()) => true,
        Err(i) => {
            v.err(i.path, i.message);
            false
        }
    };
    let size = w.map.size_m;
    if let Some(o) = &w.map.origin {
        v.within("map.origin.lat_deg", o.lat_deg, -90.0, 90.0);
        v.within("map.origin.lon_deg", o.lon_deg, -180.0, 180.0);
        v.within("map.origin.alt_m", o.alt_m, -500.0, 9000.0);
    }
    let inside_map = |p: Point2| p.x >= 0.0 && p.y >= 0.0 && p.x <= size && p.y <= size;

    mission(&mut v, w);
    let counts_ok = [
        v.count("buildings", w.buildings.len(), MAX_OBJECTS),
        v.count("polygon_buildings", w.polygon_buildings.len(), MAX_OBJECTS),
        v.count("trees", w.trees.len(), MAX_OBJECTS),
        v.count("no_fly", w.no_fly.len(), MAX_OBJECTS),
        v.count("vehicles", w.vehicles.len(), MAX_OBJECTS),
        v.count("interest", w.interest.len(), MAX_INTEREST),
    ];
    let [b_ok, pb_ok, t_ok, z_ok, veh_ok, _] = counts_ok;

    // Buildings.
    let mut good_buildings = Vec::new();
    if b_ok {
        for (k, b) in w.buildings.iter().enumerate() {
            let p = format!("buildings[{k}]");
            let c = v.point(&format!("{p}.center"), b.center);
            let sx = v.positive(format!("{p}.size.x"), b.size.x, " m");
            let sy = v.positive(format!("{p}.size.y"), b.size.y, " m");
            v.positive(format!("{p}.height_m"), b.height_m, " m");
            let yaw = v.finite(format!("{p}.yaw_deg"), b.yaw_deg);
            if c && sx && sy && yaw {
                good_buildings.push(k);
            }
        }
    }
    // Polygon buildings.
    let mut good_polygons = Vec::new();
    if pb_ok {
        for (k, b) in w.polygon_buildings.iter().enumerate() {
            if polygon_building(&mut v, &format!("polygon_buildings[{k}]"), b, size) {
                good_polygons.push(k);
            }
        }
    }
    // Trees.
    if t_ok {
        for (k, t) in w.trees.iter().enumerate() {
            let p = format!("trees[{k}]");
            v.point(&format!("{p}.position"), t.position);
            v.positive(format!("{p}.trunk_radius_m"), t.trunk_radius_m, " m");
            v.positive(format!("{p}.trunk_height_m"), t.trunk_height_m, " m");
            v.non_negative(format!("{p}.canopy_radius_m"), t.canopy_radius_m, " m");
            v.non_negative(format!("{p}.canopy_height_m"), t.canopy_height_m, " m");
        }
    }
    // No-fly zones.
    if z_ok {
        let mut names: Vec<(&str, usize)> = Vec::new();
        for (k, z) in w.no_fly.iter().enumerate() {
            let p = format!("no_fly[{k}]");
            if z.name.trim().is_empty() {
                v.err(format!("{p}.name"), "is empty; name the zone");
            } else if let Some((_, first)) = names.iter().find(|(n, _)| *n == z.name) {
                v.err(format!("{p}.name"), format!("`{}` is already used by no_fly[{first}]", z.name));
            } else {
                names.push((&z.name, k));
            }
            match &z.shape {
                NoFlyShape::Box { center, size, yaw_deg } => {
                    v.point(&format!("{p}.shape.center"), *center);
                    v.positive(format!("{p}.shape.size.x"), size.x, " m");
                    v.positive(format!("{p}.shape.size.y"), size.y, " m");
                    v.finite(format!("{p}.shape.yaw_deg"), *yaw_deg);
                }
                NoFlyShape::Cylinder { center, radius_m } => {
                    v.point(&format!("{p}.shape.center"), *center);
                    v.positive(format!("{p}.shape.radius_m"), *radius_m, " m");
                }
                NoFlyShape::Polygon { points } => {
                    polygon(&mut v, &format!("{p}.shape.points"), points);
                }
            }
            let lo = v.finite(format!("{p}.z_min_m"), z.z_min_m);
            let hi = v.finite(format!("{p}.z_max_m"), z.z_max_m);
            if lo && hi && z.z_max_m <= z.z_min_m {
                v.err(
                    format!("{p}.z_max_m"),
                    format!("is {} m, not above z_min_m ({} m): the altitude band is empty", z.z_max_m, z.z_min_m),
                );
            }
            let a = z.no_earlier_than_s.map(|a| v.finite(format!("{p}.no_earlier_than_s"), a));
            let b = z.no_later_than_s.map(|b| v.finite(format!("{p}.no_later_than_s"), b));
            if let (Some(true), Some(true), Some(a), Some(b)) = (a, b, z.no_earlier_than_s, z.no_later_than_s)
                && b <= a
            {
                v.err(format!("{p}.no_later_than_s"), format!("the window ends ({b} s) before it starts (no_earlier_than_s = {a} s)"));
            }
        }
    }
    // Start, and the team's starts: each must be a take-off point a drone can stand on.
    let takeoff = |v: &mut V, path: &str, start: Point2| {
        if !v.point(path, start) {
            return;
        }
        if size.is_finite() && size > 0.0 && !inside_map(start) {
            v.err(path, format!("({}, {}) is outside the map [0, {size}] x [0, {size}]", start.x, start.y));
        }
        let r = if w.quadrotor.radius_m.is_finite() && w.quadrotor.radius_m > 0.0 { w.quadrotor.radius_m } else { 0.0 };
        for &k in &good_buildings {
            let b = &w.buildings[k];
            if in_rotated_rect(start, b.center, b.size, b.yaw_deg, r) {
                v.err(path, format!("is inside buildings[{k}] (or within the drone radius {r} m of it)"));
            }
        }
        for &k in &good_polygons {
            // Under an overhang too: the drone takes off straight up.
            if w.polygon_buildings[k].distance_xy(start) <= r {
                v.err(path, format!("is inside or under polygon_buildings[{k}] (or within the drone radius {r} m of it)"));
            }
        }
        if t_ok {
            for (k, t) in w.trees.iter().enumerate() {
                if t.position.is_finite() && t.trunk_radius_m.is_finite() && distance(&start, &t.position) <= t.trunk_radius_m + r {
                    v.err(path, format!("is inside the trunk of trees[{k}]"));
                }
            }
        }
        if z_ok {
            let h = w.mission.h_init_m;
            for (k, z) in w.no_fly.iter().enumerate() {
                if z.active_at(0.0) && z.z_min_m <= h && z.z_max_m >= 0.0 && z.contains_xy(start) {
                    v.err(path, format!("is inside no-fly zone `{}` (no_fly[{k}]), active at take-off", z.name));
                }
            }
        }
    };
    takeoff(&mut v, "start.position", w.start.position);
    for (k, d) in w.mission.drones.iter().enumerate() {
        takeoff(&mut v, &format!("mission.drones[{k}].position"), d.position);
        v.finite(format!("mission.drones[{k}].heading_deg"), d.heading_deg);
    }
    team(&mut v, w);
    v.finite("start.heading_deg", w.start.heading_deg);

    // Vehicles.
    if veh_ok {
        for (k, veh) in w.vehicles.iter().enumerate() {
            let p = format!("vehicles[{k}]");
            let role = if w.is_target(veh) { "target" } else { "distractor" };
            if v.point(&format!("{p}.position"), veh.position) {
                if size.is_finite() && size > 0.0 && !inside_map(veh.position) {
                    v.err(
                        format!("{p}.position"),
                        format!("({}, {}) is outside the map [0, {size}] x [0, {size}]", veh.position.x, veh.position.y),
                    );
                }
                for &j in &good_buildings {
                    let b = &w.buildings[j];
                    if in_rotated_rect(veh.position, b.center, b.size, b.yaw_deg, 0.0) {
                        v.err(
                            format!("{p}.position"),
                            format!(
                                "{role} ({:?} {:?}) is inside buildings[{j}]; move it at least {:.1} m",
                                veh.colour,
                                veh.class,
                                move_at_least(escape_distance(veh.position, b))
                            ),
                        );
                    }
                }
            }
            if veh.position.is_finite() {
                for &j in &good_polygons {
                    let b = &w.polygon_buildings[j];
                    if !b.contains_xy(veh.position) {
                        continue;
                    }
                    let d = move_at_least(b.boundary_distance_xy(veh.position));
                    if b.min_height_m <= 0.0 {
                        v.err(
                            format!("{p}.position"),
                            format!(
                                "{role} ({:?} {:?}) is inside polygon_buildings[{j}]; move it at least {d:.1} m",
                                veh.colour, veh.class
                            ),
                        );
                    } else if role == "target" {
                        v.err(
                            format!("{p}.position"),
                            format!("target is under polygon_buildings[{j}] and can never be seen from the air; move it at least {d:.1} m"),
                        );
                    }
                }
            }
            // A car cannot stand inside a trunk, and a target under a canopy can never be seen
            // from the air (the occlusion rays hit the crown): refuse both.
            if t_ok && veh.position.is_finite() {
                for (j, t) in w.trees.iter().enumerate() {
                    let d = distance(&veh.position, &t.position);
                    if d <= t.trunk_radius_m {
                        v.err(
                            format!("{p}.position"),
                            format!(
                                "{role} is inside the trunk of trees[{j}]; move it at least {:.1} m",
                                move_at_least(t.trunk_radius_m - d)
                            ),
                        );
                    } else if role == "target" && d <= t.canopy_radius_m {
                        v.err(
                            format!("{p}.position"),
                            format!(
                                "target is under the canopy of trees[{j}] and can never be seen from the air; move it at least {:.1} m",
                                move_at_least(t.canopy_radius_m - d)
                            ),
                        );
                    }
                }
            }
            v.finite(format!("{p}.yaw_deg"), veh.yaw_deg);
            v.non_negative(format!("{p}.appears_at_s"), veh.appears_at_s, " s");
            if let Some(r) = &veh.route {
                route(&mut v, w, &p, veh.position, r, &good_buildings, &good_polygons);
            }
        }
    }
    if w.interest.is_empty() {
        v.err("interest", "is empty; list at least one entity of interest, e.g. [(class: Sedan, colour: Red)]");
    } else if veh_ok && w.targets().next().is_none() {
        v.err("interest", "no vehicle matches any entity of interest: the world has no target");
    }

    if let Some(g) = &w.streets {
        for i in g.issues(size) {
            v.err(i.path, i.message);
        }
    }
    for i in crate::worldmodel::motion::motion_issues(w) {
        v.err(i.path, i.message);
    }
    belief(&mut v, w, grid_ok);
    sensors(&mut v, w);
    if let Some(wind) = &w.wind {
        for (field, msg) in wind.problems(w.quadrotor.max_speed_mps) {
            v.err(format!("wind.{field}"), msg);
        }
    }
    planner(&mut v, w, grid_ok);

    if v.dropped > 0 {
        let n = v.dropped;
        v.issues.push(Issue::new("", format!("... and {n} more problem(s) not listed")));
    }
    v.issues
}

/// How far a point must move to leave a building footprint (approximately).
fn escape_distance(p: Point2, b: &Building) -> f64 {
    let (s, c) = b.yaw_deg.to_radians().sin_cos();
    let dx = p.x - b.center.x;
    let dy = p.y - b.center.y;
    let lx = (c * dx + s * dy).abs();
    let ly = (-s * dx + c * dy).abs();
    (b.size.x / 2.0 - lx).min(b.size.y / 2.0 - ly).max(0.0) + dist_to_rotated_rect(p, b.center, b.size, b.yaw_deg)
}

/// Checks a vehicle's route: waypoints (count, finite, on the map, not in a building),
/// speed, start time, and every leg (the closing one too for `Loop`) clear of buildings.
#[allow(clippy::too_many_arguments)]
fn route(v: &mut V, w: &World, p: &str, position: Point2, r: &Route, good_buildings: &[usize], good_polygons: &[usize]) {
    // Vehicles drive under bridges and overhangs: only footprints standing on the ground block them.
    let grounded: Vec<usize> = good_polygons.iter().copied().filter(|&j| w.polygon_buildings[j].min_height_m <= 0.0).collect();
    let rp = format!("{p}.route");
    let size = w.map.size_m;
    let n = r.waypoints.len();
    let mut points_ok = true;
    if n == 0 {
        v.err(
            format!("{rp}.waypoints"),
            "is empty; a route needs at least one waypoint after the vehicle's position (two points in all), e.g. waypoints: [(x: 50, y: 20)]",
        );
        points_ok = false;
    } else if n > MAX_POLYGON_POINTS {
        v.err(format!("{rp}.waypoints"), format!("has {n} waypoints; the limit is {MAX_POLYGON_POINTS}: drop some of them"));
        points_ok = false;
    } else {
        let map_ok = size.is_finite() && size > 0.0;
        for (k, q) in r.waypoints.iter().enumerate() {
            let wp = format!("{rp}.waypoints[{k}]");
            if !v.point(&wp, *q) {
                points_ok = false;
                continue;
            }
            if map_ok && !(q.x >= 0.0 && q.y >= 0.0 && q.x <= size && q.y <= size) {
                v.err(&wp, format!("({}, {}) is outside the map [0, {size}] x [0, {size}]; move the waypoint onto the map", q.x, q.y));
            }
            for &j in good_buildings {
                let b = &w.buildings[j];
                if in_rotated_rect(*q, b.center, b.size, b.yaw_deg, 0.0) {
                    v.err(&wp, format!("({}, {}) is inside buildings[{j}]; move the waypoint out of the building", q.x, q.y));
                }
            }
            for &j in &grounded {
                if w.polygon_buildings[j].contains_xy(*q) {
                    v.err(&wp, format!("({}, {}) is inside polygon_buildings[{j}]; move the waypoint out of the building", q.x, q.y));
                }
            }
        }
    }
    if !(r.speed_mps.is_finite() && r.speed_mps > 0.0) {
        v.err(format!("{rp}.speed_mps"), format!("is {} m/s; the driving speed must be a positive finite number of m/s", r.speed_mps));
    }
    if !(r.start_s.is_finite() && r.start_s >= 0.0) {
        v.err(
            format!("{rp}.start_s"),
            format!("is {} s; the time the vehicle starts driving must be finite and >= 0 (0 = from the start of the mission)", r.start_s),
        );
    }
    // Legs: only between checked points (a bad position is reported under `position`).
    if !points_ok || !position.is_finite() {
        return;
    }
    for (i, (a, b)) in r.legs(position).enumerate() {
        let closing = i == n;
        // The leg is named by the waypoint it ends at; the closing leg by the last waypoint.
        let path = format!("{rp}.waypoints[{}]", if closing { n - 1 } else { i });
        for &j in good_buildings {
            let bd = &w.buildings[j];
            // An end inside the building is reported already (under the waypoint or `position`).
            if in_rotated_rect(a, bd.center, bd.size, bd.yaw_deg, 0.0) || in_rotated_rect(b, bd.center, bd.size, bd.yaw_deg, 0.0) {
                continue;
            }
            if segment_hits_rotated_rect(a, b, bd.center, bd.size, bd.yaw_deg, 0.0) {
                v.err(&path, leg_crossing(a, b, closing, &format!("buildings[{j}]")));
            }
        }
        for &j in &grounded {
            let bd = &w.polygon_buildings[j];
            if bd.contains_xy(a) || bd.contains_xy(b) || !bd.segment_hits_xy(a, b) {
                continue;
            }
            v.err(&path, leg_crossing(a, b, closing, &format!("polygon_buildings[{j}]")));
        }
    }
}

/// Checks a perception section at `path` (the detector flown, or the one the world model assumes).
fn perception(v: &mut V, path: &str, p: &crate::world::PerceptionSpec) {
    if !(p.p_detect_max.is_finite() && p.p_detect_max > 0.0 && p.p_detect_max <= 1.0) {
        v.err(format!("{path}.p_detect_max"), format!("is {}; must be in (0, 1]", p.p_detect_max));
    }
    v.positive(format!("{path}.range_half_m"), p.range_half_m, " m");
    v.within(format!("{path}.class_confusion"), p.class_confusion, 0.0, 1.0);
    v.within(format!("{path}.colour_confusion"), p.colour_confusion, 0.0, 1.0);
    v.non_negative(format!("{path}.false_positives_per_frame"), p.false_positives_per_frame, "");
    v.non_negative(format!("{path}.location_sigma_m"), p.location_sigma_m, " m");
}

/// The message for a route leg from `a` to `b` that crosses `what` (the closing leg returns to the
/// vehicle's position, so it can also be avoided with `mode: Once`).
fn leg_crossing(a: Point2, b: Point2, closing: bool, what: &str) -> String {
    if closing {
        format!(
            "the closing leg from ({}, {}) back to the vehicle's position ({}, {}) crosses {what}; route around it (add a waypoint) or use mode: Once",
            a.x, a.y, b.x, b.y
        )
    } else {
        format!("the leg from ({}, {}) to ({}, {}) crosses {what}; route around it (add a waypoint)", a.x, a.y, b.x, b.y)
    }
}

/// Checks a simple polygon (count, finite points, [`polygon_problem`]); true when it is usable.
fn polygon(v: &mut V, path: &str, points: &[Point2]) -> bool {
    if !v.count(path, points.len(), MAX_POLYGON_POINTS) {
        return false;
    }
    let mut finite = true;
    for (k, q) in points.iter().enumerate() {
        finite &= v.point(&format!("{path}[{k}]"), *q);
    }
    if !finite {
        return false;
    }
    if let Some(why) = polygon_problem(points) {
        v.err(path, format!("polygon {why}"));
        return false;
    }
    true
}

/// Checks a polygon building: outline and holes (simple rings, holes strictly inside the
/// outline and apart), heights, and the outline on the map; true when its footprint is usable
/// by the other checks (start, vehicles, routes).
fn polygon_building(v: &mut V, p: &str, b: &PolygonBuilding, size: f64) -> bool {
    let mut ok = polygon(v, &format!("{p}.outline"), &b.outline);
    if ok && size.is_finite() && size > 0.0 {
        let off: Vec<usize> = (0..b.outline.len())
            .filter(|&k| {
                let q = b.outline[k];
                !(q.x >= 0.0 && q.y >= 0.0 && q.x <= size && q.y <= size)
            })
            .collect();
        if let Some(&k) = off.first() {
            let q = b.outline[k];
            v.err(
                format!("{p}.outline[{k}]"),
                format!(
                    "({}, {}) is outside the map [0, {size}] x [0, {size}] ({} point(s) of the outline are); clip the footprint to the map",
                    q.x,
                    q.y,
                    off.len()
                ),
            );
        }
    }
    let mut holes_ok = v.count(&format!("{p}.holes"), b.holes.len(), MAX_POLYGON_POINTS);
    if holes_ok {
        for (h, ring) in b.holes.iter().enumerate() {
            holes_ok &= polygon(v, &format!("{p}.holes[{h}]"), ring);
        }
    }
    if ok
        && holes_ok
        && let Some((h, why)) = holes_problem(&b.outline, &b.holes)
    {
        v.err(format!("{p}.holes[{h}]"), why);
        holes_ok = false;
    }
    ok &= holes_ok;
    let top = v.positive(format!("{p}.height_m"), b.height_m, " m");
    let bottom = v.non_negative(format!("{p}.min_height_m"), b.min_height_m, " m");
    if top && bottom && b.min_height_m >= b.height_m {
        v.err(
            format!("{p}.min_height_m"),
            format!("is {} m, not below height_m ({} m): the building would have no solid part", b.min_height_m, b.height_m),
        );
    }
    ok
}

fn mission(v: &mut V, w: &World) {
    let m = &w.mission;
    let t = v.positive("mission.time_limit_s", m.time_limit_s, " s");
    let h0 = v.positive("mission.h_init_m", m.h_init_m, " m");
    v.positive("mission.dh_m", m.dh_m, " m");
    if v.finite("mission.h_max_m", m.h_max_m) && h0 && m.h_max_m < m.h_init_m {
        v.err("mission.h_max_m", format!("is {} m; must be >= h_init_m ({} m)", m.h_max_m, m.h_init_m));
    }
    let k_ok = (1..=64).contains(&m.samples_per_side);
    if !k_ok {
        v.err("mission.samples_per_side", format!("is {}; must be in 1..=64", m.samples_per_side));
    } else if m.tau > m.samples_per_side * m.samples_per_side {
        v.err(
            "mission.tau",
            format!("is {}; a cell has only {} sample points (samples_per_side²)", m.tau, m.samples_per_side * m.samples_per_side),
        );
    }
    let dt = v.positive("mission.sim_dt_s", m.sim_dt_s, " s");
    if dt && m.sim_dt_s > 1.0 {
        v.err("mission.sim_dt_s", format!("is {} s; the simulation step must be at most 1 s", m.sim_dt_s));
    }
    if t && dt && m.time_limit_s / m.sim_dt_s > MAX_SIM_STEPS {
        v.err("mission.time_limit_s", format!("{} s at sim_dt_s = {} s is more than {MAX_SIM_STEPS} steps", m.time_limit_s, m.sim_dt_s));
    }
    if let Some(l) = m.planning_latency_s {
        v.non_negative("mission.planning_latency_s", l, " s");
        if m.planning_cost != crate::clock::PlanningCost::Free {
            v.err("mission.planning_latency_s", "is the old spelling of planning_cost: Flat(s); set only planning_cost");
        }
    }
    match m.planning_cost.validate() {
        Err(e) => v.err("mission.planning_cost", e.to_string()),
        Ok(()) => {
            if let Some(b) = m.planning_budget_s
                && let Err(e) = crate::clock::PlanningClock::new(&m.planning_cost, m.plan_while_flying, Some(b))
            {
                v.err("mission.planning_budget_s", e.to_string());
            }
        }
    }
    if !(m.report_threshold.is_finite() && m.report_threshold > 0.0 && m.report_threshold <= 1.0) {
        v.err("mission.report_threshold", format!("is {}; must be in (0, 1]", m.report_threshold));
    }
    if let Some(e) = m.expected_targets {
        v.positive("mission.expected_targets", e, "");
    }
    let ts = m.target_speed_mps;
    if !(ts.is_finite() && ts >= 0.0) {
        v.err("mission.target_speed_mps", format!("is {ts} m/s; must be finite and >= 0 (0 = static targets)"));
    }
    let c = m.clearance_m;
    if !(c.is_finite() && (0.0..=MAX_CLEARANCE_M).contains(&c)) {
        v.err("mission.clearance_m", format!("is {c} m; must be in [0, {MAX_CLEARANCE_M}] (the safety margin beyond the drone radius)"));
    }
    if let Some(ceiling) = m.ceiling_m
        && v.finite("mission.ceiling_m", ceiling)
        && m.h_max_m.is_finite()
        && ceiling < m.h_max_m
    {
        v.err(
            "mission.ceiling_m",
            format!("is {ceiling} m, below h_max_m ({} m): the search would fly above the airspace ceiling", m.h_max_m),
        );
    }
}

fn belief(v: &mut V, w: &World, grid_ok: bool) {
    let before = v.issues.len() + v.dropped;
    match &w.belief {
        BeliefSpec::Uniform => {}
        BeliefSpec::Peaks(peaks) => {
            if peaks.is_empty() {
                v.err("belief.peaks", "is empty; give at least one peak or use Uniform");
            }
            if v.count("belief.peaks", peaks.len(), MAX_OBJECTS) {
                for (k, p) in peaks.iter().enumerate() {
                    v.point(&format!("belief.peaks[{k}].center"), p.center);
                    v.positive(format!("belief.peaks[{k}].sigma_m"), p.sigma_m, " m");
                    v.non_negative(format!("belief.peaks[{k}].weight"), p.weight, "");
                }
            }
        }
        BeliefSpec::Polygons(regions) => {
            if regions.is_empty() {
                v.err("belief.polygons", "is empty; give at least one region or use Uniform");
            }
            if v.count("belief.polygons", regions.len(), MAX_OBJECTS) {
                for (k, r) in regions.iter().enumerate() {
                    polygon(v, &format!("belief.polygons[{k}].points"), &r.points);
                    v.non_negative(format!("belief.polygons[{k}].weight"), r.weight, "");
                }
            }
        }
        BeliefSpec::Ring(ring) => {
            v.point("belief.ring.last_known", ring.last_known);
            if let Some((row, why)) = super::ring::table_problem(ring.category.table()) {
                let path = match row {
                    Some(k) => format!("belief.ring.category.table[{k}]"),
                    None => "belief.ring.category.table".to_string(),
                };
                v.err(path, why);
            }
        }
        BeliefSpec::Raster(values) => {
            if grid_ok && values.len() != w.grid().len() {
                v.err("belief.raster", format!("has {} values; the {n}x{n} grid needs {}", values.len(), w.grid().len(), n = w.map.grid_n));
            } else if grid_ok {
                for (k, x) in values.iter().enumerate() {
                    v.non_negative(format!("belief.raster[{k}]"), *x, "");
                }
            }
        }
    }
    // The mass check needs a valid grid and a belief without element errors.
    if grid_ok && v.issues.len() + v.dropped == before {
        match w.belief_weights() {
            Ok(wts) => {
                let s: f64 = wts.iter().sum();
                if !(s.is_finite() && s > 0.0) {
                    v.err("belief", "has no mass inside the map: every cell of the grid gets zero weight");
                }
            }
            Err(e) => {
                for i in e.issues() {
                    let path = if i.path.is_empty() { "belief".to_string() } else { i.path.clone() };
                    v.err(path, i.message.clone());
                }
            }
        }
    }
}

fn sensors(v: &mut V, w: &World) {
    let c = &w.camera;
    if !(c.hfov_deg.is_finite() && c.hfov_deg > 0.0 && c.hfov_deg < 180.0) {
        v.err("camera.hfov_deg", format!("is {}°; must be in (0, 180)", c.hfov_deg));
    }
    if !(c.vfov_deg.is_finite() && c.vfov_deg > 0.0 && c.vfov_deg < 180.0) {
        v.err("camera.vfov_deg", format!("is {}°; must be in (0, 180)", c.vfov_deg));
    }
    v.within("camera.pitch_deg", c.pitch_deg, -90.0, 90.0);
    v.positive("camera.range_m", c.range_m, " m");
    if v.positive("camera.frame_rate_hz", c.frame_rate_hz, " Hz") {
        let dt = w.mission.sim_dt_s;
        if dt.is_finite() && dt > 0.0 && c.frame_rate_hz * dt > 1.0 + 1e-9 {
            v.err(
                "camera.frame_rate_hz",
                format!("is {} Hz; at most one frame per simulation step ({} Hz at sim_dt_s = {dt} s)", c.frame_rate_hz, 1.0 / dt),
            );
        }
    }
    perception(v, "perception", &w.perception);
    if let Some(a) = &w.mission.assumed_perception {
        perception(v, "mission.assumed_perception", a);
    }
    let q = &w.quadrotor;
    v.positive("quadrotor.max_speed_mps", q.max_speed_mps, " m/s");
    v.positive("quadrotor.max_accel_mps2", q.max_accel_mps2, " m/s²");
    v.positive("quadrotor.max_climb_mps", q.max_climb_mps, " m/s");
    v.positive("quadrotor.radius_m", q.radius_m, " m");
}

/// Resets the named field to its default so the next `validate` call reports the next problem.
fn reset_pomcp(c: &mut PomcpConfig, name: &str) -> bool {
    let d = PomcpConfig::default();
    match name {
        "discount" => c.discount = d.discount,
        "c" => c.c = d.c,
        "iterations" => c.iterations = d.iterations,
        "max_time_ms" => c.max_time_ms = d.max_time_ms,
        "max_depth" => c.max_depth = d.max_depth,
        "max_nodes" => c.max_nodes = d.max_nodes,
        _ => return false,
    }
    true
}

fn reset_planner(c: &mut PlannerConfig, name: &str) -> bool {
    let d = PlannerConfig::default();
    match name {
        "alpha" => c.alpha = d.alpha,
        "p_eps" => c.p_eps = d.p_eps,
        "max_level" => c.max_level = d.max_level,
        "p_detect" => c.p_detect = d.p_detect,
        "raster_m" => c.raster_m = d.raster_m,
        "rollout.depth" => c.rollout = RolloutKind::Greedy { depth: 1 },
        _ => return false,
    }
    true
}

fn planner(v: &mut V, w: &World, grid_ok: bool) {
    // Search settings: report every bad field by resetting each one found and re-checking.
    let mut pomcp = w.planner.pomcp.clone();
    for _ in 0..8 {
        match pomcp.validate() {
            Ok(()) => break,
            Err(e) => {
                let i = Issue::from_planner("planner.pomcp", &e);
                v.err(i.path, i.message);
                let PlannerError::Param { name, .. } = &e else {
                    break;
                };
                if !reset_pomcp(&mut pomcp, name) {
                    break;
                }
            }
        }
    }
    // Height settings live in `mission`; an explicit, different `planner.height` is a conflict.
    let h = &w.planner.height;
    if *h != HeightParams::default() && *h != w.height_params() {
        v.err("planner.height", "differs from the mission section; set h_init_m, dh_m, h_max_m, tau and samples_per_side in `mission` and drop `planner.height`");
    }
    let mut rest = PlannerConfig { pomcp: PomcpConfig::default(), height: HeightParams::default(), ..w.planner.clone() };
    for _ in 0..8 {
        match rest.validate() {
            Ok(()) => break,
            Err(e) => {
                let i = Issue::from_planner("planner", &e);
                v.err(i.path, i.message);
                let PlannerError::Param { name, .. } = &e else {
                    break;
                };
                if !reset_planner(&mut rest, name) {
                    break;
                }
            }
        }
    }
    let r = w.planner.raster_m;
    if grid_ok && r.is_finite() && r >= 0.05 && w.map.size_m / r > MAX_RASTER_SIDE {
        v.err(
            "planner.raster_m",
            format!(
                "is {r} m: a {} m map would need {:.0} raster pixels per side; the limit is {MAX_RASTER_SIDE} (use raster_m >= {:.2})",
                w.map.size_m,
                w.map.size_m / r,
                w.map.size_m / MAX_RASTER_SIDE
            ),
        );
    }
}

/// The team: how many drones, their separation, and starts that keep it.
fn team(v: &mut V, w: &World) {
    let m = &w.mission;
    if let Some(s) = m.separation_m
        && !(s.is_finite() && s > 0.0)
    {
        v.err("mission.separation_m", format!("is {s} m; must be finite and > 0 (the least distance between two drones of a team)"));
    }
    if m.drones.len() > MAX_DRONES {
        v.err("mission.drones", format!("lists {} drones; a team flies 1 to {}", m.drones.len(), MAX_DRONES));
    }
    if let Some(crate::worldmodel::exchange::TeamBelief::Decentralised { range_m, delay_s, drop }) = m.team_belief {
        if !(range_m.is_finite() && range_m > 0.0) {
            v.err("mission.team_belief.range_m", format!("is {range_m} m; must be finite and > 0 (the drones' communication range)"));
        }
        if !(delay_s.is_finite() && delay_s >= 0.0) {
            v.err("mission.team_belief.delay_s", format!("is {delay_s} s; must be finite and >= 0 (the link's delay)"));
        }
        if !(0.0..=1.0).contains(&drop) {
            v.err("mission.team_belief.drop", format!("is {drop}; must be a probability in [0, 1] (of losing a frame)"));
        }
    }
    let sep = m.separation();
    if sep.is_finite() && sep > 0.0 {
        for (b, db) in m.drones.iter().enumerate() {
            for (a, da) in m.drones.iter().enumerate().take(b) {
                let d = distance(&da.position, &db.position);
                if d < sep {
                    v.err(
                        format!("mission.drones[{b}].position"),
                        format!("is {d:.2} m from mission.drones[{a}], closer than the separation {sep} m (mission.separation_m)"),
                    );
                }
            }
        }
    }
}
