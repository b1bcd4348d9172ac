//! Moving vehicles: `Vehicle::position_at` / `yaw_deg_at` along a route, the exact
//! segment-vs-rotated-rectangle test that validation uses for route legs, and routes in
//! world files (parse, defaults, round trip).

use proptest::prelude::*;
use sarbox_planner::Point2;
use sarbox_planner::geom::{Vector2, distance};
use sarbox_sim::world::geometry::{in_rotated_rect, segment_hits_rotated_rect, segment_rect_overlap};
use sarbox_sim::world::{Colour, MissionSpec, Route, RouteMode, Vehicle, VehicleClass, World};

const SMALL: &str = include_str!("../../worlds/small.ron");

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

fn vehicle(x: f64, y: f64, route: Option<Route>) -> Vehicle {
    Vehicle { class: VehicleClass::Sedan, colour: Colour::Red, position: p(x, y), yaw_deg: 33.0, appears_at_s: 0.0, route }
}

fn route(waypoints: &[(f64, f64)], speed_mps: f64, mode: RouteMode, start_s: f64) -> Option<Route> {
    Some(Route { waypoints: waypoints.iter().map(|&(x, y)| p(x, y)).collect(), speed_mps, mode, start_s })
}

/// A 10 m square driven counter-clockwise from (0, 0) at 2 m/s: 40 m round, 20 s a lap.
fn square(mode: RouteMode, start_s: f64) -> Vehicle {
    vehicle(0.0, 0.0, route(&[(10.0, 0.0), (10.0, 10.0), (0.0, 10.0)], 2.0, mode, start_s))
}

fn close(a: Point2, b: Point2) {
    assert!(distance(&a, &b) < 1e-9, "{a:?} != {b:?}");
}

fn close_deg(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-9, "{a} != {b}");
}

/// The point at arc length `s` along the polyline (reference for the tests).
fn along(points: &[Point2], mut s: f64) -> Point2 {
    for w in points.windows(2) {
        let d = distance(&w[0], &w[1]);
        if s <= d {
            return w[0] + (w[1] - w[0]) * (s / d);
        }
        s -= d;
    }
    *points.last().unwrap()
}

#[test]
fn no_route_is_static() {
    let v = vehicle(12.0, 34.0, None);
    for t in [0.0, 1.0, 1e9, -5.0, f64::NAN, f64::INFINITY] {
        assert_eq!(v.position_at(t), p(12.0, 34.0));
        assert_eq!(v.yaw_deg_at(t), 33.0);
    }
    assert!(!v.is_moving());
}

#[test]
fn loop_drives_round_and_wraps() {
    let v = square(RouteMode::Loop, 0.0);
    assert!(v.is_moving());
    assert_eq!(v.route.as_ref().unwrap().length_m(v.position), 40.0);
    assert_eq!(v.route.as_ref().unwrap().leg_count(), 4);
    close(v.position_at(0.0), p(0.0, 0.0));
    close_deg(v.yaw_deg_at(0.0), 0.0);
    close(v.position_at(2.5), p(5.0, 0.0));
    // Exactly at a corner the vehicle is on the next leg.
    close(v.position_at(5.0), p(10.0, 0.0));
    close_deg(v.yaw_deg_at(5.0), 90.0);
    close(v.position_at(12.5), p(5.0, 10.0));
    close_deg(v.yaw_deg_at(12.5), 180.0);
    // The closing leg back to the start.
    close(v.position_at(17.5), p(0.0, 5.0));
    close_deg(v.yaw_deg_at(17.5), -90.0);
    // Round again.
    close(v.position_at(20.0), p(0.0, 0.0));
    close(v.position_at(21.0), p(2.0, 0.0));
    close(v.position_at(20.0 * 1000.0 + 7.5), p(10.0, 5.0));
    close_deg(v.yaw_deg_at(20.0 * 1000.0 + 7.5), 90.0);
    // Very late times stay on the path.
    let q = v.position_at(1e15);
    assert!(q.x.is_finite() && q.y.is_finite() && (0.0..=10.0).contains(&q.x) && (0.0..=10.0).contains(&q.y), "{q:?}");
}

#[test]
fn once_clamps_at_the_last_waypoint_and_stays() {
    let v = square(RouteMode::Once, 0.0);
    assert_eq!(v.route.as_ref().unwrap().leg_count(), 3);
    assert_eq!(v.route.as_ref().unwrap().length_m(v.position), 30.0);
    close(v.position_at(12.5), p(5.0, 10.0));
    for t in [15.0, 15.000001, 16.0, 100.0, 1e12, 1e300, f64::MAX] {
        close(v.position_at(t), p(0.0, 10.0));
        close_deg(v.yaw_deg_at(t), 180.0);
    }
}

#[test]
fn start_delay_waits_at_the_position_facing_the_first_leg() {
    let v = square(RouteMode::Loop, 10.0);
    for t in [-1.0, 0.0, 5.0, 9.999, 10.0] {
        close(v.position_at(t), p(0.0, 0.0));
        close_deg(v.yaw_deg_at(t), 0.0);
    }
    close(v.position_at(12.0), p(4.0, 0.0));
    close(v.position_at(15.0), p(10.0, 0.0));
    close(v.position_at(31.0), p(2.0, 0.0));
    // The first leg heads north: waiting, the vehicle already faces north.
    let north = vehicle(5.0, 5.0, route(&[(5.0, 50.0)], 1.0, RouteMode::Once, 30.0));
    close_deg(north.yaw_deg_at(0.0), 90.0);
    close(north.position_at(40.0), p(5.0, 15.0));
    close(north.position_at(1000.0), p(5.0, 50.0));
    close_deg(north.yaw_deg_at(1000.0), 90.0);
}

#[test]
fn zero_length_paths_and_legs() {
    // Every waypoint on the position: the vehicle stays put with its own yaw.
    for mode in [RouteMode::Loop, RouteMode::Once] {
        let v = vehicle(3.0, 4.0, route(&[(3.0, 4.0), (3.0, 4.0)], 5.0, mode, 0.0));
        assert!(!v.is_moving());
        for t in [0.0, 1.0, 1e9] {
            assert_eq!(v.position_at(t), p(3.0, 4.0));
            assert_eq!(v.yaw_deg_at(t), 33.0);
        }
    }
    // A repeated waypoint (zero-length middle leg) is passed through.
    let v = vehicle(0.0, 0.0, route(&[(10.0, 0.0), (10.0, 0.0), (10.0, 10.0)], 1.0, RouteMode::Once, 0.0));
    close(v.position_at(10.0), p(10.0, 0.0));
    close_deg(v.yaw_deg_at(10.0), 90.0);
    close(v.position_at(15.0), p(10.0, 5.0));
    // A Once route ending in a zero-length leg keeps the previous leg's direction.
    let v = vehicle(0.0, 0.0, route(&[(0.0, 10.0), (0.0, 10.0)], 1.0, RouteMode::Once, 0.0));
    close(v.position_at(50.0), p(0.0, 10.0));
    close_deg(v.yaw_deg_at(50.0), 90.0);
    // A zero-length first leg while waiting: no previous direction, so `yaw_deg`.
    let v = vehicle(0.0, 0.0, route(&[(0.0, 0.0), (10.0, 0.0)], 1.0, RouteMode::Once, 5.0));
    close_deg(v.yaw_deg_at(0.0), 33.0);
    close(v.position_at(8.0), p(3.0, 0.0));
    close_deg(v.yaw_deg_at(8.0), 0.0);
}

#[test]
fn speed_times_time_is_the_distance_along_the_path() {
    let pos = p(3.25, 1.5);
    let wps = [(40.7, 9.3), (22.1, 31.9), (-4.4, 17.77), (12.0, 12.0)];
    let speed = 3.7;
    let start = 2.5;
    let mut path = vec![pos];
    path.extend(wps.iter().map(|&(x, y)| p(x, y)));
    let once_len: f64 = path.windows(2).map(|w| distance(&w[0], &w[1])).sum();
    let mut closed = path.clone();
    closed.push(pos);
    let loop_len: f64 = closed.windows(2).map(|w| distance(&w[0], &w[1])).sum();
    let once = vehicle(pos.x, pos.y, route(&wps, speed, RouteMode::Once, start));
    let looped = vehicle(pos.x, pos.y, route(&wps, speed, RouteMode::Loop, start));
    assert!((looped.route.as_ref().unwrap().length_m(pos) - loop_len).abs() < 1e-9);
    for k in 0..2000 {
        let t = start + k as f64 * 0.173;
        let s = (t - start) * speed;
        close(once.position_at(t), along(&path, s.min(once_len)));
        close(looped.position_at(t), along(&closed, s % loop_len));
        // Short steps on one leg cover exactly speed * dt.
        let dt = 1e-3;
        let (a, b) = (looped.position_at(t), looped.position_at(t + dt));
        let same_leg = (looped.yaw_deg_at(t) - looped.yaw_deg_at(t + dt)).abs() < 1e-12;
        if same_leg {
            assert!((distance(&a, &b) - speed * dt).abs() < 1e-9, "t = {t}");
        }
    }
}

#[test]
fn non_finite_times_and_bad_routes_never_give_nan() {
    let v = square(RouteMode::Loop, 0.0);
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(v.position_at(t), v.position);
        assert!(v.yaw_deg_at(t).is_finite());
    }
    // Routes validation would refuse still give finite answers.
    let bad = [
        route(&[], 2.0, RouteMode::Loop, 0.0),
        route(&[(10.0, 0.0)], 0.0, RouteMode::Loop, 0.0),
        route(&[(10.0, 0.0)], -1.0, RouteMode::Once, 0.0),
        route(&[(10.0, 0.0)], f64::NAN, RouteMode::Loop, 0.0),
        route(&[(10.0, 0.0)], f64::INFINITY, RouteMode::Loop, 0.0),
        route(&[(10.0, 0.0)], 1e308, RouteMode::Loop, 0.0),
        route(&[(10.0, 0.0)], 2.0, RouteMode::Loop, f64::NAN),
        route(&[(10.0, 0.0)], 2.0, RouteMode::Loop, -1e308),
        route(&[(f64::NAN, 0.0)], 2.0, RouteMode::Loop, 0.0),
        route(&[(f64::INFINITY, 0.0)], 2.0, RouteMode::Once, 0.0),
        route(&[(1e308, 1e308), (-1e308, -1e308)], 1e300, RouteMode::Loop, 0.0),
    ];
    for r in bad {
        let v = vehicle(0.0, 0.0, r);
        for t in [0.0, 1.0, 1e10, 1e308, f64::MAX, -1.0] {
            let q = v.position_at(t);
            assert!(q.x.is_finite() && q.y.is_finite(), "{v:?} at {t}: {q:?}");
            assert!(v.yaw_deg_at(t).is_finite(), "{v:?} at {t}");
        }
        let _ = v.is_moving();
    }
}

// Segment against rotated rectangle.

const UNIT: Vector2 = Vector2::new(2.0, 2.0);

#[test]
fn segment_crossing_a_rectangle() {
    let (t0, t1) = segment_rect_overlap(p(-5.0, 0.0), p(5.0, 0.0), p(0.0, 0.0), UNIT, 0.0, 0.0).unwrap();
    assert!((t0 - 0.4).abs() < 1e-12 && (t1 - 0.6).abs() < 1e-12, "{t0} {t1}");
    // Diagonal, and the reverse direction.
    assert!(segment_hits_rotated_rect(p(-3.0, -2.0), p(3.0, 2.5), p(0.0, 0.0), UNIT, 0.0, 0.0));
    assert!(segment_hits_rotated_rect(p(5.0, 0.0), p(-5.0, 0.0), p(0.0, 0.0), UNIT, 0.0, 0.0));
    // Stopping short, or starting past it.
    assert!(!segment_hits_rotated_rect(p(-5.0, 0.0), p(-1.1, 0.0), p(0.0, 0.0), UNIT, 0.0, 0.0));
    assert!(!segment_hits_rotated_rect(p(1.1, 0.0), p(5.0, 0.0), p(0.0, 0.0), UNIT, 0.0, 0.0));
    // A margin grows the rectangle.
    assert!(segment_hits_rotated_rect(p(-5.0, 0.0), p(-1.1, 0.0), p(0.0, 0.0), UNIT, 0.0, 0.2));
}

#[test]
fn segment_touching_a_corner_counts_a_near_miss_does_not() {
    // The line x + y = 2 touches only the corner (1, 1).
    let (t0, t1) = segment_rect_overlap(p(0.0, 2.0), p(2.0, 0.0), p(0.0, 0.0), UNIT, 0.0, 0.0).unwrap();
    assert!((t0 - 0.5).abs() < 1e-12 && (t1 - 0.5).abs() < 1e-12, "{t0} {t1}");
    assert!(!segment_hits_rotated_rect(p(0.0, 2.001), p(2.001, 0.0), p(0.0, 0.0), UNIT, 0.0, 0.0));
    // Ending exactly on a corner.
    assert!(segment_hits_rotated_rect(p(5.0, 5.0), p(1.0, 1.0), p(0.0, 0.0), UNIT, 0.0, 0.0));
}

#[test]
fn segment_fully_inside_and_points() {
    assert_eq!(segment_rect_overlap(p(-0.5, 0.0), p(0.5, 0.2), p(0.0, 0.0), UNIT, 0.0, 0.0), Some((0.0, 1.0)));
    // A degenerate segment is a point test.
    assert!(segment_hits_rotated_rect(p(0.3, 0.3), p(0.3, 0.3), p(0.0, 0.0), UNIT, 0.0, 0.0));
    assert!(!segment_hits_rotated_rect(p(3.0, 0.3), p(3.0, 0.3), p(0.0, 0.0), UNIT, 0.0, 0.0));
}

#[test]
fn segment_parallel_to_a_side() {
    assert!(!segment_hits_rotated_rect(p(-5.0, 1.5), p(5.0, 1.5), p(0.0, 0.0), UNIT, 0.0, 0.0));
    assert!(!segment_hits_rotated_rect(p(1.5, -5.0), p(1.5, 5.0), p(0.0, 0.0), UNIT, 0.0, 0.0));
    // Running along a side touches it.
    assert!(segment_hits_rotated_rect(p(-5.0, 1.0), p(5.0, 1.0), p(0.0, 0.0), UNIT, 0.0, 0.0));
    // Collinear with a side but beyond its end.
    assert!(!segment_hits_rotated_rect(p(2.0, 1.0), p(5.0, 1.0), p(0.0, 0.0), UNIT, 0.0, 0.0));
}

#[test]
fn segment_against_a_rotated_rectangle() {
    // A 4 x 2 rectangle at (10, 10) turned 45°: its long axis runs along x = y and its tip
    // reaches x + y = 20 + 2 sqrt 2 = 22.83. The unrotated rectangle [8, 12] x [9, 11]
    // reaches x + y = 23.
    let (c, size) = (p(10.0, 10.0), Vector2::new(4.0, 2.0));
    assert!(segment_hits_rotated_rect(p(9.7, 13.0), p(13.0, 9.7), c, size, 45.0, 0.0));
    assert!(!segment_hits_rotated_rect(p(9.9, 13.0), p(13.0, 9.9), c, size, 45.0, 0.0));
    assert!(segment_hits_rotated_rect(p(9.9, 13.0), p(13.0, 9.9), c, size, 0.0, 0.0));
    // Turned 90° the rectangle is 2 wide and 4 tall.
    assert!(!segment_hits_rotated_rect(p(11.5, 0.0), p(11.5, 20.0), c, size, 90.0, 0.0));
    assert!(segment_hits_rotated_rect(p(0.0, 11.5), p(20.0, 11.5), c, size, 90.0, 0.0));
    // Non-finite input never hits.
    assert!(!segment_hits_rotated_rect(p(f64::NAN, 0.0), p(20.0, 11.5), c, size, 90.0, 0.0));
    assert!(!segment_hits_rotated_rect(p(0.0, 11.5), p(20.0, 11.5), c, size, f64::NAN, 0.0));
    assert!(!segment_hits_rotated_rect(p(0.0, 11.5), p(20.0, 11.5), c, Vector2::new(f64::INFINITY, 1.0), 0.0, 0.0));
    assert!(!segment_hits_rotated_rect(p(-1e308, -1e308), p(1e308, 1e308), c, size, 30.0, 0.0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// The exact test agrees with dense sampling of the segment.
    #[test]
    fn segment_test_agrees_with_sampling(
        ax in -20.0..20.0f64, ay in -20.0..20.0f64, bx in -20.0..20.0f64, by in -20.0..20.0f64,
        w in 0.5..10.0f64, h in 0.5..10.0f64, yaw in -180.0..180.0f64,
    ) {
        let (a, b, c, size) = (p(ax, ay), p(bx, by), p(1.0, -2.0), Vector2::new(w, h));
        let exact = segment_rect_overlap(a, b, c, size, yaw, 0.0);
        let n = 2000;
        let sampled = (0..=n).any(|k| in_rotated_rect(a + (b - a) * (k as f64 / n as f64), c, size, yaw, 0.0));
        if sampled {
            prop_assert!(exact.is_some(), "sampling found a hit, the exact test did not");
        }
        if let Some((t0, t1)) = exact {
            prop_assert!((0.0..=1.0).contains(&t0) && t0 <= t1 && t1 <= 1.0);
            // The clipped part lies in the rectangle (up to rounding).
            for t in [t0, (t0 + t1) / 2.0, t1] {
                prop_assert!(in_rotated_rect(a + (b - a) * t, c, size, yaw, 1e-9));
            }
        }
    }

    /// Loading and validating a route never panics, whatever its numbers; a world that loads
    /// gives finite positions.
    #[test]
    fn route_validation_never_panics(
        xs in prop::collection::vec(prop_oneof![
            Just("NaN"), Just("inf"), Just("-inf"), Just("1e308"), Just("-1e308"), Just("0"), Just("-1"),
            Just("30"), Just("50"), Just("90"), Just("100"), Just("1e-300"),
        ], 0..12),
        speed in prop_oneof![Just("0"), Just("-3"), Just("NaN"), Just("inf"), Just("1e308"), Just("4")],
        start in prop_oneof![Just("0"), Just("-1"), Just("NaN"), Just("1e308"), Just("12")],
        once in any::<bool>(),
    ) {
        let wps: Vec<String> = xs.chunks(2).map(|c| format!("(x: {}, y: {})", c[0], c.get(1).unwrap_or(&"50"))).collect();
        let mode = if once { "Once" } else { "Loop" };
        let text = small_with_route(&format!("(waypoints: [{}], speed_mps: {speed}, mode: {mode}, start_s: {start})", wps.join(", ")));
        if let Ok(w) = World::from_str(&text, "fuzz") {
            let v = &w.vehicles[0];
            for t in [0.0, 7.3, 1e6, f64::MAX] {
                let q = v.position_at(t);
                prop_assert!(q.x.is_finite() && q.y.is_finite() && v.yaw_deg_at(t).is_finite());
            }
        }
    }

    /// Positions stay on the path and are never NaN, whatever the time.
    #[test]
    fn positions_stay_on_the_path(
        pts in prop::collection::vec((0.0..100.0f64, 0.0..100.0f64), 1..6),
        speed in 0.01..50.0f64, start in 0.0..100.0f64, looped in any::<bool>(),
        t in prop_oneof![-10.0..1e4f64, 0.0..1e15f64, Just(f64::MAX)],
    ) {
        let mode = if looped { RouteMode::Loop } else { RouteMode::Once };
        let v = vehicle(50.0, 50.0, route(&pts, speed, mode, start));
        let q = v.position_at(t);
        prop_assert!(q.x.is_finite() && q.y.is_finite() && v.yaw_deg_at(t).is_finite());
        let r = v.route.as_ref().unwrap();
        let on_path = r.legs(v.position).any(|(a, b)| {
            let d = b - a;
            let l2 = d.norm_squared();
            let u = if l2 > 0.0 { ((q - a).dot(&d) / l2).clamp(0.0, 1.0) } else { 0.0 };
            distance(&(a + d * u), &q) < 1e-6
        });
        prop_assert!(on_path || q == v.position, "{q:?} is off the path");
    }
}

// Routes in world files.

/// small.ron with vehicles[0] (the red sedan at (50, 50)) driving a route.
fn small_with_route(route: &str) -> String {
    let from = "position: (x: 50, y: 50), yaw_deg: 90)";
    assert_eq!(SMALL.matches(from).count(), 1);
    SMALL.replace(from, &format!("position: (x: 50, y: 50), yaw_deg: 90, route: {route})"))
}

#[test]
fn world_with_a_route_parses_with_defaults_and_round_trips() {
    let text = small_with_route("(waypoints: [(x: 90, y: 50), (x: 90, y: 10), (x: 50, y: 10)], speed_mps: 4)");
    let w = World::from_str(&text, "small+route").unwrap_or_else(|e| panic!("{e}"));
    let v = &w.vehicles[0];
    let r = v.route.as_ref().unwrap();
    assert_eq!(r.mode, RouteMode::Loop);
    assert_eq!(r.start_s, 0.0);
    assert_eq!(r.speed_mps, 4.0);
    assert_eq!(r.waypoints, vec![p(90.0, 50.0), p(90.0, 10.0), p(50.0, 10.0)]);
    assert!(v.is_moving());
    assert!(w.vehicles[1..].iter().all(|v| v.route.is_none() && !v.is_moving()));
    close(v.position_at(5.0), p(70.0, 50.0));
    assert_eq!(w.mission.target_speed_mps, 0.0);

    let back = World::from_str(&w.to_ron().unwrap(), "roundtrip").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back, w);

    // Every field written, `Some(...)`, mode Once, and a target speed.
    let text = small_with_route("Some((waypoints: [(x: 90, y: 50), (x: 90, y: 10)], speed_mps: 2.5, mode: Once, start_s: 12))")
        .replace("mission: (time_limit_s: 120)", "mission: (time_limit_s: 120, target_speed_mps: 1.5)");
    let w = World::from_str(&text, "small+once").unwrap_or_else(|e| panic!("{e}"));
    let r = w.vehicles[0].route.as_ref().unwrap();
    assert_eq!((r.mode, r.start_s, r.speed_mps), (RouteMode::Once, 12.0, 2.5));
    assert_eq!(w.mission.target_speed_mps, 1.5);
    let back = World::from_str(&w.to_ron().unwrap(), "roundtrip").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back, w);

    // `route: None` is the static vehicle.
    let w = World::from_str(&small_with_route("None"), "small+none").unwrap();
    assert!(w.vehicles[0].route.is_none());
}

#[test]
fn static_worlds_are_unchanged() {
    let w = World::from_str(SMALL, "small").unwrap();
    assert!(w.vehicles.iter().all(|v| v.route.is_none()));
    assert_eq!(MissionSpec::default().target_speed_mps, 0.0);
    assert_eq!(w.mission.target_speed_mps, 0.0);
    // A static vehicle writes no `route` field.
    assert!(!w.to_ron().unwrap().contains("route"));
}

#[test]
fn the_prediction_step_spreads_the_belief_conserving_mass_and_static_worlds_are_untouched() {
    use sarbox_planner::{Belief, Cell, Grid};
    use sarbox_sim::worldmodel::{WorldModel, WorldModelConfig};
    let grid = Grid::new(10, 100.0);
    let mut p = vec![0.0; 100];
    p[grid.index(Cell::new(5, 5))] = 0.9;
    p[grid.index(Cell::new(0, 0))] = 0.4;
    let prior = Belief::from_probabilities(&grid, p).unwrap();
    // Speed 0: the prediction step does nothing, bit for bit.
    let mut still = WorldModel::new(prior.clone(), vec![], WorldModelConfig::default());
    still.predict(5.0);
    assert_eq!(still.belief, prior);
    // 2 m/s over 1 s on 10 m cells: a fifth of each cell's occupancy flows to its neighbours.
    let mut wm = WorldModel::new(prior.clone(), vec![], WorldModelConfig { target_speed_mps: 2.0, ..WorldModelConfig::default() });
    wm.predict(1.0);
    let b = &wm.belief;
    let total = |b: &Belief| b.values().iter().sum::<f64>();
    assert!((total(b) - total(&prior)).abs() < 1e-12, "mass is conserved: {} vs {}", total(b), total(&prior));
    assert!((b.get(Cell::new(5, 5)) - 0.9 * 0.8).abs() < 1e-12);
    for n in [Cell::new(4, 5), Cell::new(6, 5), Cell::new(5, 4), Cell::new(5, 6)] {
        assert!((b.get(n) - 0.9 * 0.05).abs() < 1e-12, "{n:?}: {}", b.get(n));
    }
    // The corner cell has two neighbours: it loses only across the two edges it has.
    assert!((b.get(Cell::new(0, 0)) - 0.4 * (1.0 - 0.2 * 0.5)).abs() < 1e-12);
    assert!(b.values().iter().all(|x| (0.0..=1.0).contains(x)));
    // Long gaps saturate (every cell's whole occupancy moves out) and stay in [0, 1].
    wm.predict(1e6);
    assert!(wm.belief.values().iter().all(|x| (0.0..=1.0).contains(x)));
    assert!((total(&wm.belief) - total(&prior)).abs() < 1e-9);
}
