//! The rapier referee: the rapier sets agree with the parry scene about geometry (random points
//! in bundled and random worlds), swept steps cannot tunnel through thin obstacles, no-fly
//! sensors follow their windows, moving vehicles are where their routes put them and are hit.

use rand::{RngExt, SeedableRng};
use sarbox_planner::geom::{AtHeight, Vector2};
use sarbox_planner::{Point2, Point3, SimRng};
use sarbox_sim::mission::{RapierReferee, Referee, SceneReferee, ViolationKind};
use sarbox_sim::physics::rapier_world::RapierWorld;
use sarbox_sim::physics::scene::Scene;
use sarbox_sim::world::random::{RandSize, random_world};
use sarbox_sim::world::*;
use std::path::PathBuf;

fn bundled(name: &str) -> World {
    World::load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../worlds/{name}.ron"))).expect("bundled world")
}

fn empty() -> World {
    World::bare("referee-test", 100.0, 10)
}

/// Rapier's and the scene's verdicts on random points agree wherever the point is not within
/// 1 cm of a surface (f32 geometry on one side, f64 distances on the other).
fn agree_on_random_points(w: &World, samples: usize, seed: u64) -> (usize, usize) {
    let scene = Scene::build(w).expect("scene");
    let start = w.start.position.at_height(w.mission.h_init_m);
    let mut rapier = RapierWorld::build(w, &scene, start);
    let mut scene_ref = SceneReferee::new(&scene);
    let mut rng = SimRng::seed_from_u64(seed);
    let r = scene.drone_radius_m();
    let l = w.map.size_m;
    let (mut compared, mut inside_zones) = (0, 0);
    for _ in 0..samples {
        let p = Point3::new(rng.random_range(0.0..l), rng.random_range(0.0..l), rng.random_range(0.0..30.0));
        let t = rng.random_range(0.0..w.mission.time_limit_s);
        let near_obstacle = (scene.obstacle_distance(p) - r).abs() < 0.01;
        // Within 1 cm of a zone's surface, from outside (distance below 1 cm) or from inside (a
        // point 1 cm away along some axis is outside): f32 may say either.
        let offsets = [(0.01, 0.0, 0.0), (-0.01, 0.0, 0.0), (0.0, 0.01, 0.0), (0.0, -0.01, 0.0), (0.0, 0.0, 0.01), (0.0, 0.0, -0.01)];
        let near_zone = scene.no_fly().iter().any(|v| {
            let d = v.prism.distance(p);
            d > 0.0 && d < 0.01
                || d == 0.0 && offsets.iter().any(|o| v.prism.distance(p + sarbox_planner::Vector3::new(o.0, o.1, o.2)) > 0.0)
        });
        let near_window =
            scene.no_fly().iter().any(|v| [v.no_earlier_than_s, v.no_later_than_s].iter().flatten().any(|e| (e - t).abs() < 1e-6));
        if near_obstacle || near_zone || near_window {
            continue;
        }
        let v = rapier.judge(p, p, t);
        let scene_says = scene_ref.check(p, p, t);
        let rapier_collision = v.obstacle.is_some();
        assert_eq!(
            rapier_collision,
            scene_says == Some(ViolationKind::Collision) || scene.intersects_obstacle(p),
            "{}: point {p:?}",
            w.name
        );
        if !rapier_collision {
            let scene_no_fly = scene.in_no_fly(p, t);
            assert_eq!(v.no_fly, scene_no_fly, "{}: point {p:?} at t = {t:.2}", w.name);
            inside_zones += usize::from(scene_no_fly.is_some());
        }
        compared += 1;
    }
    (compared, inside_zones)
}

#[test]
fn rapier_sets_and_the_scene_agree_on_random_points() {
    let mut inside = 0;
    for name in ["neighborhood", "nofly_window", "dense", "small", "moving"] {
        let (compared, zone) = agree_on_random_points(&bundled(name), 3000, 7);
        assert!(compared > 2500, "{name}: only {compared} points compared");
        inside += zone;
    }
    for seed in 0..20 {
        inside += agree_on_random_points(&random_world(seed, RandSize::Full), 500, seed).1;
    }
    assert!(inside > 200, "the points must also test the inside of active zones: {inside}");
}

#[test]
fn a_swept_step_through_a_thin_trunk_is_a_collision_the_end_pose_check_misses() {
    let mut w = empty();
    w.trees.push(Tree {
        position: Point2::new(50.0, 50.0),
        trunk_radius_m: 0.3,
        trunk_height_m: 6.0,
        canopy_radius_m: 0.0,
        canopy_height_m: 0.0,
    });
    let scene = Scene::build(&w).unwrap();
    let (a, b) = (Point3::new(47.5, 50.0, 2.0), Point3::new(52.5, 50.0, 2.0));
    let mut referee = RapierReferee::new(&w, &scene, a);
    let mut end_pose = SceneReferee::new(&scene);
    // Both ends are free: 2.5 m from the trunk axis, the ball (0.6 m) clears the 0.3 m trunk.
    assert_eq!(end_pose.check(a, b, 1.0), None);
    assert!(!scene.intersects_obstacle(a) && !scene.intersects_obstacle(b));
    assert_eq!(referee.check(a, b, 1.0), Some(ViolationKind::Collision), "the swept capsule meets the trunk");
    // Passing 1 m beside it is free for both.
    let (c, d) = (Point3::new(47.5, 51.0, 2.0), Point3::new(52.5, 51.0, 2.0));
    assert_eq!(referee.check(c, d, 2.0), None);
    // Above the trunk is free too.
    assert_eq!(referee.check(a.xy().at_height(7.0), b.xy().at_height(7.0), 3.0), None);
}

#[test]
fn no_fly_sensors_follow_their_windows_and_the_drone_centre() {
    let mut w = empty();
    w.no_fly.push(NoFlyZone {
        name: "window".into(),
        shape: NoFlyShape::Box { center: Point2::new(50.0, 50.0), size: Vector2::new(20.0, 20.0), yaw_deg: 0.0 },
        z_min_m: 0.0,
        z_max_m: 40.0,
        no_earlier_than_s: Some(10.0),
        no_later_than_s: Some(20.0),
    });
    w.no_fly.push(NoFlyZone {
        name: "stadium".into(),
        shape: NoFlyShape::Polygon { points: vec![Point2::new(70.0, 70.0), Point2::new(90.0, 70.0), Point2::new(80.0, 90.0)] },
        z_min_m: 0.0,
        z_max_m: 40.0,
        no_earlier_than_s: None,
        no_later_than_s: None,
    });
    let scene = Scene::build(&w).unwrap();
    let inside = Point3::new(50.0, 50.0, 10.0);
    let mut referee = RapierReferee::new(&w, &scene, inside);
    let no_fly = |n: &str| Some(ViolationKind::NoFly(n.into()));
    assert_eq!(referee.check(inside, inside, 5.0), None, "before the window");
    assert_eq!(referee.check(inside, inside, 15.0), no_fly("window"));
    assert_eq!(referee.check(inside, inside, 25.0), None, "after the window");
    // Crossing the open window within one step, both ends outside: seen by the sweep.
    let (a, b) = (Point3::new(35.0, 50.0, 10.0), Point3::new(65.0, 50.0, 10.0));
    assert_eq!(referee.check(a, b, 12.0), no_fly("window"));
    assert_eq!(SceneReferee::new(&scene).check(a, b, 12.0), None, "the end-pose check cannot see it");
    // The centre decides, as in the scene: a drone whose ball only touches the zone is outside.
    let edge = Point3::new(39.7, 50.0, 10.0);
    assert_eq!(referee.check(edge, edge, 15.0), None);
    // A polygon prism sensor (ear-clipped parts).
    let p = Point3::new(80.0, 75.0, 5.0);
    assert_eq!(referee.check(p, p, 0.0), no_fly("stadium"));
    assert_eq!(referee.check(p.xy().at_height(45.0), p.xy().at_height(45.0), 0.0), None, "above the altitude band");
}

#[test]
fn moving_vehicles_are_where_their_routes_put_them_and_can_be_hit() {
    let mut w = empty();
    w.vehicles.push(Vehicle {
        class: VehicleClass::Van,
        colour: Colour::White,
        position: Point2::new(10.0, 50.0),
        yaw_deg: 0.0,
        appears_at_s: 0.0,
        route: Some(Route { waypoints: vec![Point2::new(90.0, 50.0)], speed_mps: 4.0, mode: RouteMode::Once, start_s: 5.0 }),
    });
    let scene = Scene::build(&w).unwrap();
    let mut rapier = RapierWorld::build(&w, &scene, Point3::new(5.0, 5.0, 10.0));
    // At t = 10 s the van has driven 20 m: at (30, 50); the drone low over it hits it.
    let low = Point3::new(30.0, 50.0, 1.0);
    let v = rapier.judge(low, low, 10.0);
    assert_eq!(v.vehicle, Some(0));
    let at = rapier.vehicle_position(0).unwrap();
    let want = w.vehicles[0].position_at(10.0);
    assert!((at.x - want.x).abs() < 1e-4 && (at.y - want.y).abs() < 1e-4, "{at:?} vs {want:?}");
    // At t = 30 s it has moved on to (90, 50): the same spot is free, and 10 m up is always free.
    assert_eq!(rapier.judge(low, low, 30.0).vehicle, None);
    let high = Point3::new(90.0, 50.0, 10.0);
    assert_eq!(rapier.judge(high, high, 30.0).vehicle, None);
    assert_eq!(rapier.judge(high.xy().at_height(1.0), high.xy().at_height(1.0), 30.0).vehicle, Some(0));
}

#[test]
fn bundled_missions_have_no_referee_violations_and_no_disagreements() {
    use sarbox_sim::mission::{MissionOptions, run_world};
    for name in ["small", "moving", "nofly_window"] {
        let w = bundled(name);
        for seed in 0..2 {
            let r = run_world(&w, None, &MissionOptions { seed, ..Default::default() }).unwrap();
            assert!(
                r.violations.is_empty() && r.scene_violations.is_empty(),
                "{name} seed {seed}: {:?} {:?}",
                r.violations,
                r.scene_violations
            );
            assert_eq!(r.disagreement_count, 0, "{name} seed {seed}: {:?}", r.disagreements);
        }
    }
}
