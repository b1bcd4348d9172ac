//! Quadrotor limits and the navigator: paths around walls, unreachable goals, timed
//! no-fly volumes, altitude changes, and flying the paths without a violation.

use proptest::prelude::*;
use sarbox_planner::geom::Vector2;
use sarbox_planner::{Point2, Point3, Vector3};
use sarbox_sim::physics::navigator::{FollowStatus, NavError, NavPath, Navigator, NavigatorConfig, PathFollower, UnreachableReason};
use sarbox_sim::physics::quadrotor::{Quadrotor, QuadrotorLimits};
use sarbox_sim::physics::scene::Scene;
use sarbox_sim::world::*;

fn world() -> World {
    World::bare("motion-test", 100.0, 10)
}

fn building(cx: f64, cy: f64, w: f64, d: f64, h: f64) -> Building {
    Building { center: Point2::new(cx, cy), size: Vector2::new(w, d), height_m: h, yaw_deg: 0.0 }
}

fn limits() -> QuadrotorLimits {
    QuadrotorLimits::from(&sarbox_sim::world::QuadrotorSpec::default())
}

fn navigator() -> Navigator {
    Navigator::new(limits(), NavigatorConfig::default()).unwrap()
}

/// Every segment of the path is free for the drone ball (real shape casts) over its window.
fn assert_sweep_free(s: &Scene, path: &NavPath) {
    let (t0, t1) = path.avoid_window_s;
    let active = s.active_during(t0, t1);
    for w in path.points.windows(2) {
        assert!(s.sweep_free_with(w[0], w[1], &active, 0.0), "segment {:?} -> {:?} is not sweep-free", w[0], w[1]);
    }
}

/// Flies the path at a fixed step; asserts no obstacle contact and no active no-fly entry at any step.
fn fly(s: &Scene, path: &NavPath, t0: f64) -> f64 {
    let dt = 0.05;
    let mut q = Quadrotor::new(path.points[0], 0.0, limits()).unwrap();
    let mut f = PathFollower::new(path);
    let mut t = t0;
    for _ in 0..20_000 {
        let st = f.step(&mut q, dt);
        t += dt;
        let p = q.position();
        assert!(!s.intersects_obstacle(p), "collision at t = {t:.2} at {p:?}");
        assert_eq!(s.in_no_fly(p, t), None, "no-fly entered at t = {t:.2} at {p:?}");
        if st == FollowStatus::Arrived {
            assert_eq!(q.position(), *path.points.last().unwrap());
            return t - t0;
        }
    }
    panic!("did not arrive");
}

fn check_step(prev: Vector3, q: &Quadrotor, l: &QuadrotorLimits, dt: f64) -> Result<(), TestCaseError> {
    let v = q.velocity();
    let eps = 1e-9;
    prop_assert!(v.x.hypot(v.y) <= l.max_speed_mps + eps, "speed {}", v.x.hypot(v.y));
    prop_assert!(v.z.abs() <= l.max_climb_mps + eps, "climb {}", v.z);
    let dv = v - prev;
    let acc = (dv.x * dv.x + dv.y * dv.y + dv.z * dv.z).sqrt() / dt;
    prop_assert!(acc <= l.max_accel_mps2 + 1e-6, "accel {}", acc);
    if v.x.hypot(v.y) > 1e-3 {
        let yaw = v.y.atan2(v.x);
        let d = (q.yaw_rad() - yaw).sin().abs();
        prop_assert!(d < 1e-9, "yaw {} does not follow velocity {}", q.yaw_rad(), yaw);
    }
    Ok(())
}

proptest! {
    #[test]
    fn quadrotor_never_exceeds_its_limits(
        cmds in prop::collection::vec((-30.0f64..30.0, -30.0f64..30.0, -10.0f64..10.0, 0usize..2, 1usize..40), 1..30),
        dt in 0.01f64..0.2,
    ) {
        let l = limits();
        let mut q = Quadrotor::new(Point3::new(50.0, 50.0, 10.0), 0.3, l).unwrap();
        for (x, y, z, kind, steps) in cmds {
            for _ in 0..steps {
                let prev = q.velocity();
                if kind == 0 {
                    q.step_velocity(Vector3::new(x, y, z), dt);
                } else {
                    q.step_toward(Point3::new(50.0 + x, 50.0 + y, 10.0 + z), dt);
                }
                check_step(prev, &q, &l, dt)?;
            }
        }
    }
}

#[test]
fn quadrotor_reaches_a_target_along_the_straight_segment() {
    let l = limits();
    let a = Point3::new(10.0, 10.0, 10.0);
    let b = Point3::new(60.0, 40.0, 16.0);
    let mut q = Quadrotor::new(a, 0.0, l).unwrap();
    let dt = 0.05;
    let d = [b.x - a.x, b.y - a.y, b.z - a.z];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let mut steps = 0;
    while !q.step_toward(b, dt) {
        steps += 1;
        assert!(steps < 10_000, "never arrived");
        // Distance of the position from the line a -> b.
        let p = q.position();
        let w = [p.x - a.x, p.y - a.y, p.z - a.z];
        let t = (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) / (len * len);
        assert!((-1e-9..=1.0 + 1e-9).contains(&t), "overshoot t = {t}");
        let off = ((w[0] - t * d[0]).powi(2) + (w[1] - t * d[1]).powi(2) + (w[2] - t * d[2]).powi(2)).sqrt();
        assert!(off < 1e-6, "left the segment by {off}");
    }
    assert_eq!(q.position(), b);
    assert_eq!(q.velocity(), Vector3::zeros());
    // Yaw follows the horizontal direction of travel.
    assert!((q.yaw_rad() - (30.0f64).atan2(50.0)).abs() < 1e-9);
    // Took about the rest-to-rest time the navigator estimates (within a few steps).
    let dir = Vector3::new(d[0] / len, d[1] / len, d[2] / len);
    let est = l.segment_time_s(len, dir);
    let flown = steps as f64 * dt;
    assert!((flown - est).abs() < 0.5, "flown {flown} vs estimated {est}");
}

#[test]
fn navigator_goes_around_a_wall() {
    let mut w = world();
    // A wall across the middle, x = 48..52, y = 0..80, 20 m tall: the gap is at the north.
    w.buildings.push(building(50.0, 40.0, 4.0, 80.0, 20.0));
    let s = Scene::build(&w).unwrap();
    let mut nav = navigator();
    let (a, b) = (Point3::new(20.0, 20.0, 10.0), Point3::new(80.0, 20.0, 10.0));
    let path = nav.plan(&s, a, b, 0.0).unwrap();
    assert_eq!(path.points[0], a);
    assert_eq!(*path.points.last().unwrap(), b);
    assert!(path.length_m > 2.0 * (30.0f64).hypot(60.0), "must detour north of the wall end: {}", path.length_m);
    // Near-shortest: the taut string over the wall end (50 +- 2.x, 80 + k), k = radius +
    // clearance + slack, is about 2 * hypot(28, 60 + k) + 4.
    let k = s.drone_radius_m() + s.clearance_m() + nav.config().slack_m;
    assert!(s.clearance_m() > 1.0, "the default clearance applies");
    let taut = 2.0 * (28.0f64).hypot(60.0 + k) + 4.0;
    assert!(path.length_m < taut * 1.05, "{} vs taut {}", path.length_m, taut);
    assert!(path.points.len() <= 6, "smoothing leaves few corners: {:?}", path.points);
    assert!(path.points.iter().all(|p| p.z == 10.0));
    assert_sweep_free(&s, &path);
    fly(&s, &path, 0.0);
    assert_eq!(nav.stats().astar_runs, 1);
    // The same query again reuses the raster.
    nav.plan(&s, a, b, 0.0).unwrap();
    assert_eq!(nav.stats().rasters_built, 1);
    assert!(nav.stats().cache_hits >= 1);
}

#[test]
fn navigator_flies_straight_when_clear_and_handles_altitude_changes() {
    let mut w = world();
    w.buildings.push(building(50.0, 50.0, 10.0, 10.0, 15.0));
    let s = Scene::build(&w).unwrap();
    let mut nav = navigator();
    // Up: climb first at the start, then fly over the building at 20 m.
    let (a, b) = (Point3::new(20.0, 50.0, 10.0), Point3::new(80.0, 50.0, 20.0));
    let p = nav.plan(&s, a, b, 0.0).unwrap();
    assert_eq!(p.points, vec![a, Point3::new(20.0, 50.0, 20.0), b]);
    assert_sweep_free(&s, &p);
    fly(&s, &p, 0.0);
    // Down: fly at 20 m, then descend at the end.
    let p = nav.plan(&s, b, a, 0.0).unwrap();
    assert_eq!(p.points, vec![b, Point3::new(20.0, 50.0, 20.0), a]);
    // Both low: must go around the building at 10 m.
    let (c, d) = (Point3::new(20.0, 50.0, 10.0), Point3::new(80.0, 50.0, 10.0));
    let p = nav.plan(&s, c, d, 0.0).unwrap();
    assert!(p.points.len() > 2);
    assert_sweep_free(&s, &p);
    fly(&s, &p, 0.0);
    assert_eq!(nav.stats().direct, 2);
}

#[test]
fn navigator_says_unreachable_for_an_enclosed_goal() {
    let mut w = world();
    // A closed courtyard around (50, 50): four 30 m walls.
    w.buildings.push(building(50.0, 40.0, 22.0, 2.0, 30.0));
    w.buildings.push(building(50.0, 60.0, 22.0, 2.0, 30.0));
    w.buildings.push(building(40.0, 50.0, 2.0, 22.0, 30.0));
    w.buildings.push(building(60.0, 50.0, 2.0, 22.0, 30.0));
    let s = Scene::build(&w).unwrap();
    let mut nav = navigator();
    let r = nav.plan(&s, Point3::new(10.0, 10.0, 10.0), Point3::new(50.0, 50.0, 10.0), 0.0);
    match r {
        Err(NavError::Unreachable { reason, .. }) => assert_eq!(reason, UnreachableReason::NoPath),
        other => panic!("expected Unreachable, got {other:?}"),
    }
    // A goal inside a wall is unreachable too, with its own reason.
    let r = nav.plan(&s, Point3::new(10.0, 10.0, 10.0), Point3::new(50.0, 40.0, 10.0), 0.0);
    assert!(matches!(r, Err(NavError::Unreachable { reason: UnreachableReason::GoalBlocked, .. })), "{r:?}");
    // Above the walls it is reachable.
    let p = nav.plan(&s, Point3::new(10.0, 10.0, 35.0), Point3::new(50.0, 50.0, 35.0), 0.0).unwrap();
    assert_sweep_free(&s, &p);
}

#[test]
fn navigator_avoids_no_fly_volumes_active_on_the_way() {
    let mut w = world();
    let wall = |name: &str, t0: Option<f64>, t1: Option<f64>| NoFlyZone {
        name: name.into(),
        shape: NoFlyShape::Box { center: Point2::new(50.0, 40.0), size: Vector2::new(6.0, 80.0), yaw_deg: 0.0 },
        z_min_m: 0.0,
        z_max_m: 100.0,
        no_earlier_than_s: t0,
        no_later_than_s: t1,
    };
    // Active from t = 20 s on: a flight starting at 15 s would meet it.
    w.no_fly.push(wall("later", Some(20.0), None));
    let s = Scene::build(&w).unwrap();
    let mut nav = navigator();
    let (a, b) = (Point3::new(20.0, 20.0, 10.0), Point3::new(80.0, 20.0, 10.0));
    // Long before: the straight line (about 9 s of flight) finishes before the zone opens.
    let p = nav.plan(&s, a, b, 0.0).unwrap();
    assert_eq!(p.points.len(), 2, "{:?}", p.points);
    fly(&s, &p, 0.0);
    // Shortly before: conservative, the zone is avoided.
    let p = nav.plan(&s, a, b, 15.0).unwrap();
    assert!(p.points.len() > 2 && p.length_m > 100.0, "{:?}", p.points);
    assert_sweep_free(&s, &p);
    fly(&s, &p, 15.0);
    // Closing zone: active until 5 s; leaving at 10 s flies straight.
    let mut w2 = world();
    w2.no_fly.push(wall("early", None, Some(5.0)));
    let s2 = Scene::build(&w2).unwrap();
    let p = nav.plan(&s2, a, b, 10.0).unwrap();
    assert_eq!(p.points.len(), 2);
    let p = nav.plan(&s2, a, b, 0.0).unwrap();
    assert!(p.points.len() > 2);
}

#[test]
fn navigator_rejects_bad_config() {
    let cfg = NavigatorConfig { raster_res_m: 0.0, ..NavigatorConfig::default() };
    assert!(matches!(Navigator::new(limits(), cfg), Err(NavError::BadInput { .. })));
    let mut nav = navigator();
    let s = Scene::build(&world()).unwrap();
    assert!(matches!(nav.plan(&s, Point3::new(f64::NAN, 1.0, 1.0), Point3::new(1.0, 1.0, 1.0), 0.0), Err(NavError::BadInput { .. })));
}

#[test]
fn climbing_over_a_low_courtyard_wall_does_not_go_up_to_the_tallest_tower() {
    let mut w = world();
    // A closed courtyard around (50, 50) with 14 m walls, and a 60 m tower in a corner of the map.
    w.buildings.push(building(50.0, 40.0, 22.0, 2.0, 14.0));
    w.buildings.push(building(50.0, 60.0, 22.0, 2.0, 14.0));
    w.buildings.push(building(40.0, 50.0, 2.0, 22.0, 14.0));
    w.buildings.push(building(60.0, 50.0, 2.0, 22.0, 14.0));
    w.buildings.push(building(90.0, 90.0, 8.0, 8.0, 60.0));
    let s = Scene::build(&w).unwrap();
    let cfg = NavigatorConfig { ceiling_m: Some(80.0), ..NavigatorConfig::default() };
    let mut nav = Navigator::new(limits(), cfg).unwrap();
    let (a, b) = (Point3::new(50.0, 50.0, 10.0), Point3::new(10.0, 10.0, 10.0));
    let p = nav.plan(&s, a, b, 0.0).unwrap();
    let top = p.points.iter().map(|q| q.z).fold(f64::MIN, f64::max);
    let wall_level = 14.0 + s.drone_radius_m() + s.clearance_m() + 2.0 * cfg.slack_m;
    assert!(top >= wall_level - 1e-9, "the path must clear the walls: top {top} < {wall_level}");
    assert!(top <= wall_level.ceil() + 1e-9, "the path climbs to {top} m, above the lowest roof level {}", wall_level.ceil());
    assert_sweep_free(&s, &p);
    fly(&s, &p, 0.0);
    // With the tower between the courtyard and the goal, the lowest level goes around it.
    let far = Point3::new(95.0, 80.0, 10.0);
    let p = nav.plan(&s, a, far, 0.0).unwrap();
    let top = p.points.iter().map(|q| q.z).fold(f64::MIN, f64::max);
    assert!(top < 60.0, "the path climbs over the tower ({top} m) instead of around it");
    assert_sweep_free(&s, &p);
    fly(&s, &p, 0.0);
}

#[test]
fn a_drone_inside_the_clearance_leaves_it_without_coming_closer() {
    let mut w = world();
    // A block x, y = 40..60, 20 m tall. The drone hovers 1.0 m off its west face (inside the
    // 2 m clearance, e.g. pushed there by a gust) just south of the north-west corner; the goal
    // is north of the block. The straight line passes the corner 0.30 m off the drone's skin:
    // free for the bare radius, but closer than where the drone started.
    w.buildings.push(building(50.0, 50.0, 20.0, 20.0, 20.0));
    let s = Scene::build(&w).unwrap();
    let r = s.drone_radius_m();
    let start_gap = 1.0;
    assert!(start_gap < s.clearance_m());
    let (a, b) = (Point3::new(40.0 - r - start_gap, 58.0, 10.0), Point3::new(43.0, 72.0, 10.0));
    let straight_gap = (0..=1000).map(|i| s.obstacle_distance(a + (b - a) * (i as f64 / 1000.0)) - r).fold(f64::INFINITY, f64::min);
    assert!(straight_gap < 0.5 && straight_gap > 0.0, "the straight line is free but grazes the corner: {straight_gap}");
    let path = navigator().plan(&s, a, b, 0.0).unwrap();
    assert_sweep_free(&s, &path);
    // The gap along the flown path, at 1 cm steps: never below the start's (less the sweeps' 1 cm slack).
    let mut closest = f64::INFINITY;
    for seg in path.points.windows(2) {
        let n = ((seg[1] - seg[0]).norm() / 0.01).ceil().max(1.0) as usize;
        for i in 0..=n {
            closest = closest.min(s.obstacle_distance(seg[0] + (seg[1] - seg[0]) * (i as f64 / n as f64)) - r);
        }
    }
    assert!(closest >= start_gap - 0.02, "the way out came to {closest:.3} m of the block, from {start_gap} m: {:?}", path.points);
    fly(&s, &path, 0.0);
}
