//! Exported missions are safe by construction. Every leg of a `.plan` (flown
//! or planned source) is parsed back from latitude/longitude and checked against the scene with
//! the drone radius, independently of the exporter's own check (ball tests every 0.1 m along the
//! leg instead of the exporter's shape cast). The cases are the ones a user found flying through
//! buildings with the planned source: neighborhood seed 0, one_peak with the lawnmower seed 3,
//! dense seed 1. Also: RTL or LAND at the end, the no-fly zones in the geofence, home altitude
//! from the world's origin, the altitude mode, no duplicate waypoints, and GeoJSON with zones,
//! regions of interest, targets and the altitude convention.

use sarbox::export::{GeoFrame, MIN_LEG_M, MissionEnd, PathSource, export_text, geojson, qgc_plan};
use sarbox_planner::{PlannerKind, Point3};
use sarbox_sim::mission::{MissionOptions, MissionReport, run_world};
use sarbox_sim::physics::scene::Scene;
use sarbox_sim::world::World;
use serde_json::Value;

fn world(name: &str) -> World {
    let text = sarbox::bundled::bundled_text(name).expect("bundled").1;
    let mut w = World::from_str(text, name).unwrap();
    if let Some(o) = w.map.origin.as_mut() {
        o.alt_m = 182.0;
    }
    w
}

fn fly(w: &World, planner: Option<PlannerKind>, seed: u64) -> MissionReport {
    run_world(w, planner, &MissionOptions { seed, ..Default::default() }).expect("mission flies")
}

/// The mission's waypoints back in map metres: (position, command), the take-off first.
fn legs(plan: &Value, frame: &GeoFrame) -> Vec<(Point3, u64)> {
    plan["mission"]["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|it| {
            let p = it["params"].as_array().unwrap();
            let xy = frame.to_map(p[4].as_f64().unwrap(), p[5].as_f64().unwrap());
            (Point3::new(xy.x, xy.y, p[6].as_f64().unwrap()), it["command"].as_u64().unwrap())
        })
        .collect()
}

/// Ball tests every 0.1 m along a - b against the obstacles (no-fly volumes aside: a `.plan`
/// has no clock; the geofence carries them).
fn leg_clear(scene: &Scene, a: Point3, b: Point3) -> bool {
    let n = ((b - a).norm() / 0.1).ceil().max(1.0) as usize;
    (0..=n).all(|k| !scene.intersects_obstacle(a + (b - a) * (k as f64 / n as f64)))
}

#[test]
fn every_exported_leg_is_clear_of_the_buildings_and_the_plan_is_complete() {
    for (name, planner, seed) in [("neighborhood", None, 0), ("one_peak", Some(PlannerKind::Lawnmower), 3), ("dense", None, 1)] {
        let w = world(name);
        let scene = Scene::build(&w).unwrap();
        let frame = GeoFrame::of_world(&w).unwrap();
        let report = fly(&w, planner, seed);
        for source in [PathSource::Flown, PathSource::Planned] {
            let plan = qgc_plan(&w, &report, source, MissionEnd::ReturnToLaunch).unwrap_or_else(|e| panic!("{name} {source:?}: {e}"));
            let items = legs(&plan, &frame);
            assert_eq!(items[0].1, 22, "take-off first");
            assert_eq!(items.last().unwrap().1, 20, "{name}: ends with return to launch");
            // Waypoint legs, from the top of the take-off climb.
            let home = w.start.position;
            let mut pts = vec![Point3::new(home.x, home.y, items[0].0.z)];
            pts.extend(items.iter().filter(|i| i.1 == 16).map(|i| i.0));
            let mut bad = 0;
            for (k, l) in pts.windows(2).enumerate() {
                assert!((l[1] - l[0]).norm() >= MIN_LEG_M - 0.02, "{name} {source:?}: leg {k} is a duplicate ({:?})", l);
                if !leg_clear(&scene, l[0], l[1]) {
                    bad += 1;
                    eprintln!("{name} {source:?}: leg {k} {:?} -> {:?} touches an obstacle", l[0], l[1]);
                }
            }
            assert_eq!(bad, 0, "{name} {source:?}: {bad} of {} legs not clear", pts.len() - 1);
            // Home altitude from the origin, relative altitudes, the zones as the fence.
            let m = &plan["mission"];
            assert_eq!(m["globalPlanAltitudeMode"], 1);
            assert_eq!(m["plannedHomePosition"][2].as_f64(), Some(182.0));
            let fence = &plan["geoFence"];
            let zones = fence["polygons"].as_array().unwrap().len() + fence["circles"].as_array().unwrap().len();
            assert_eq!(zones, w.no_fly.len(), "{name}: every no-fly zone in the geofence");
            assert!(fence["polygons"].as_array().unwrap().iter().all(|p| p["inclusion"] == false));
            assert_eq!(plan["sarbox"]["no_fly"].as_array().unwrap().len(), w.no_fly.len(), "windows and bands beside the fence");
        }
        let land = qgc_plan(&w, &report, PathSource::Flown, MissionEnd::Land).unwrap();
        assert_eq!(legs(&land, &frame).last().unwrap().1, 21, "LAND when asked");
    }
}

#[test]
fn geojson_carries_zones_regions_targets_and_says_what_its_altitude_is() {
    let w = world("neighborhood");
    let report = fly(&w, None, 0);
    let g = geojson(&w, &report).unwrap();
    let kinds: Vec<&str> = g["features"].as_array().unwrap().iter().map(|f| f["properties"]["kind"].as_str().unwrap()).collect();
    let count = |k: &str| kinds.iter().filter(|x| **x == k).count();
    assert_eq!(count("no_fly_zone"), w.no_fly.len());
    assert_eq!(count("target"), w.targets().count());
    assert!(count("region_of_interest") >= 2 && count("flown_path") == 1 && count("planned_path") == 1);
    assert!(g["altitude"].as_str().unwrap().contains("above the take-off point"));
    for f in g["features"].as_array().unwrap() {
        if f["geometry"]["type"] == "Polygon" {
            let ring = f["geometry"]["coordinates"][0].as_array().unwrap();
            assert_eq!(ring.first(), ring.last(), "closed rings");
        }
    }
    // The text form is what `sarbox export` writes.
    let text = export_text(&w, &report, sarbox::export::Format::GeoJson, PathSource::Flown, MissionEnd::default()).unwrap();
    assert_eq!(serde_json::from_str::<Value>(&text).unwrap(), g);
}

/// The `.plan`'s `tallest_obstacle_m` (what a return altitude must clear) is the top of the
/// tallest solid in the scene: just below it at a tall tree's axis is blocked, just above is free
/// everywhere. It once took a tree's top as trunk + 2 x canopy radius.
#[test]
fn tallest_obstacle_is_the_top_of_the_scene() {
    let mut w = World::load(concat!(env!("CARGO_MANIFEST_DIR"), "/worlds/neighborhood.ron")).unwrap();
    let tall = sarbox_sim::world::Tree {
        position: sarbox_planner::Point2::new(12.0, 388.0),
        trunk_radius_m: 0.4,
        trunk_height_m: 30.0,
        canopy_radius_m: 2.0,
        canopy_height_m: 9.0,
    };
    w.trees.push(tall.clone());
    let top = sarbox::export::tallest_obstacle_m(&w);
    let scene = Scene::build(&w).unwrap();
    let (x, y) = (tall.position.x, tall.position.y);
    // The scene's test is a drone-sized ball: clear of a solid when its centre is a radius above.
    let r = scene.drone_radius_m();
    assert!(scene.intersects_obstacle(Point3::new(x, y, top + r - 0.05)), "solid just below {top} m");
    for p in w.buildings.iter().map(|b| b.center).chain(w.trees.iter().map(|t| t.position)) {
        assert!(!scene.intersects_obstacle(Point3::new(p.x, p.y, top + r + 0.05)), "free above {top} m at ({}, {})", p.x, p.y);
    }
}
