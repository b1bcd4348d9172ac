//! The camera frustum, occlusion, cell coverage and the seeded perception model.

use rand::SeedableRng;
use sarbox_planner::geom::AtHeight;
use sarbox_planner::geom::Vector2;
use sarbox_planner::{Cell, Point2, Point3, SimRng};
use sarbox_sim::physics::scene::Scene;
use sarbox_sim::sensing::camera::{Camera, CoverageSampling, TARGET_SIGHT_HEIGHT_M};
use sarbox_sim::sensing::perception::PerceptionModel;
use sarbox_sim::world::{self, *};

fn world() -> World {
    World::bare("sensing-test", 100.0, 10)
}

fn vehicle(x: f64, y: f64, class: VehicleClass, colour: Colour) -> Vehicle {
    Vehicle { class, colour, position: Point2::new(x, y), yaw_deg: 0.0, appears_at_s: 0.0, route: None }
}

fn ground(x: f64, y: f64) -> Point3 {
    Point2::new(x, y).at_height(TARGET_SIGHT_HEIGHT_M)
}

/// The default camera (hfov 90, vfov 60, pitch -45, range 60) at (50, 50, 10) looking east.
fn camera() -> Camera {
    let mut c = Camera::new(&world::CameraSpec::default()).unwrap();
    c.set_pose(Point3::new(50.0, 50.0, 10.0), 0.0);
    c
}

#[test]
fn camera_sees_ahead_not_behind_nor_beyond_range_nor_through_a_building() {
    let s = Scene::build(&world()).unwrap();
    let c = camera();
    // Straight ahead on the ground, 43.5 degrees below the horizon (axis at 45, half vfov 30).
    assert!(c.sees(&s, ground(60.0, 50.0)));
    // Behind and to the side beyond the half hfov.
    assert!(!c.in_frustum(ground(40.0, 50.0)));
    // Side planes in the camera's own frame: 44 degrees off-axis in, 46 out (half hfov 45).
    let side = |deg: f64| {
        let (f, r) = (c.forward(), c.right());
        let t = deg.to_radians().tan();
        Point3::new(50.0 + 20.0 * (f.x + t * r.x), 50.0 + 20.0 * (f.y + t * r.y), 10.0 + 20.0 * (f.z + t * r.z))
    };
    assert!(c.in_frustum(side(44.0)) && c.in_frustum(side(-44.0)));
    assert!(!c.in_frustum(side(46.0)) && !c.in_frustum(side(-46.0)));
    assert!(c.in_frustum(ground(60.0, 62.0)), "pitched pinhole: wider on the ground than 45 degrees of yaw");
    // Too close under the drone (more than 75 degrees down) and too near the horizon.
    assert!(!c.in_frustum(ground(51.0, 50.0)));
    assert!(!c.in_frustum(ground(90.0, 50.0)));
    // Out of range: a short-range camera along its own axis.
    let mut short = Camera::new(&world::CameraSpec { range_m: 10.0, ..world::CameraSpec::default() }).unwrap();
    short.set_pose(Point3::new(50.0, 50.0, 10.0), 0.0);
    let f = short.forward();
    let along = |d: f64| Point3::new(50.0 + f.x * d, 50.0 + f.y * d, 10.0 + f.z * d);
    assert!(short.in_frustum(along(9.0)));
    assert!(!short.in_frustum(along(11.0)));
    // The camera yaws with the drone.
    let mut north = camera();
    north.set_pose(Point3::new(50.0, 50.0, 10.0), std::f64::consts::FRAC_PI_2);
    assert!(north.sees(&s, ground(50.0, 60.0)));
    assert!(!north.in_frustum(ground(60.0, 50.0)));
    // Occlusion: a building between the camera and the point.
    let mut w = world();
    w.buildings.push(Building { center: Point2::new(60.0, 50.0), size: Vector2::new(4.0, 10.0), height_m: 8.0, yaw_deg: 0.0 });
    let s = Scene::build(&w).unwrap();
    assert!(c.in_frustum(ground(65.0, 50.0)));
    assert!(!c.sees(&s, ground(65.0, 50.0)));
    // A no-fly volume does not occlude.
    let mut w = world();
    w.no_fly.push(NoFlyZone {
        name: "nf".into(),
        shape: NoFlyShape::Cylinder { center: Point2::new(58.0, 50.0), radius_m: 3.0 },
        z_min_m: 0.0,
        z_max_m: 50.0,
        no_earlier_than_s: None,
        no_later_than_s: None,
    });
    assert!(c.sees(&Scene::build(&w).unwrap(), ground(65.0, 50.0)));
}

#[test]
fn seen_cells_cover_the_footprint_and_respect_occlusion() {
    let s = Scene::build(&world()).unwrap();
    let grid = world().grid();
    let mut c = Camera::new(&world::CameraSpec::default()).unwrap();
    c.set_pose(Point3::new(45.0, 45.0, 10.0), 0.0);
    let p = |r: f64| PerceptionModel::new(&PerceptionSpec::default()).unwrap().p_detect(r);
    let cells = c.seen_cells(&s, &grid, &CoverageSampling::default(), p);
    let has = |i: u16, j: u16| cells.iter().any(|sc| sc.cell == Cell::new(i, j));
    // Camera in cell (4, 4) looking east; the ground footprint is about x in 47.7..62, |y - 45| < 17.
    assert!(has(5, 4), "{cells:?}");
    assert!(!has(3, 4), "behind");
    assert!(!has(8, 4), "beyond the footprint");
    for sc in &cells {
        assert!(sc.visible_fraction >= 0.5 && sc.visible_fraction <= 1.0);
        assert!(sc.p_detect > 0.0 && sc.p_detect <= sc.visible_fraction * 0.95 + 1e-12);
    }
    // Row-major order, no duplicates.
    let idx: Vec<usize> = cells.iter().map(|sc| grid.index(sc.cell)).collect();
    assert!(idx.windows(2).all(|w| w[0] < w[1]));
    // A tall building right in front hides the cells behind it.
    let mut w = world();
    w.buildings.push(Building { center: Point2::new(49.0, 45.0), size: Vector2::new(1.0, 60.0), height_m: 30.0, yaw_deg: 0.0 });
    let s2 = Scene::build(&w).unwrap();
    let cells2 = c.seen_cells(&s2, &grid, &CoverageSampling::default(), p);
    assert!(cells2.is_empty(), "{cells2:?}");
}

#[test]
fn perception_is_deterministic_for_a_seed() {
    let mut w = world();
    w.perception.class_confusion = 0.2;
    w.perception.colour_confusion = 0.2;
    w.perception.false_positives_per_frame = 0.5;
    let s = Scene::build(&w).unwrap();
    let c = camera();
    let vs = vec![vehicle(60.0, 50.0, VehicleClass::Sedan, Colour::Red), vehicle(62.0, 45.0, VehicleClass::Van, Colour::Blue)];
    let m = PerceptionModel::new(&w.perception).unwrap();
    let run = |seed: u64| {
        let mut rng = SimRng::seed_from_u64(seed);
        (0..200).flat_map(|k| m.observe(&c, &s, &vs, k as f64 * 0.2, &mut rng)).collect::<Vec<_>>()
    };
    let a = run(7);
    assert_eq!(a, run(7));
    assert_ne!(a, run(8));
    assert!(a.iter().any(|d| d.true_vehicle.is_none()), "some false positives");
    assert!(a.iter().any(|d| d.true_vehicle == Some(1)));
    for d in &a {
        let p = d.position_estimate.at_height(TARGET_SIGHT_HEIGHT_M);
        if d.true_vehicle.is_none() {
            assert!(c.sees(&s, p), "false positives land on seen ground");
        }
    }
}

/// The empirical detection rate at a fixed range matches p(range).
///
/// Bound: with N Bernoulli(p) frames the rate's standard deviation is sqrt(p(1-p)/N);
/// the test allows 4 of them (a two-sided miss chance of 6e-5 for a fresh seed).
#[test]
fn detection_rate_matches_the_range_curve() {
    for range_half_m in [40.0, 10.0] {
        let mut w = world();
        w.perception = PerceptionSpec { range_half_m, false_positives_per_frame: 0.0, ..PerceptionSpec::default() };
        let s = Scene::build(&w).unwrap();
        let c = camera();
        let v = [vehicle(60.0, 50.0, VehicleClass::Sedan, Colour::Red)];
        let m = PerceptionModel::new(&w.perception).unwrap();
        let r = c.range_to(ground(60.0, 50.0));
        let p = m.p_detect(r);
        assert!((p - 0.95 / (1.0 + (r / range_half_m).powi(2))).abs() < 1e-12);
        let n = 20_000;
        let mut rng = SimRng::seed_from_u64(42);
        let hits = (0..n).filter(|_| !m.observe(&c, &s, &v, 1.0, &mut rng).is_empty()).count();
        let rate = hits as f64 / n as f64;
        let bound = 4.0 * (p * (1.0 - p) / n as f64).sqrt();
        assert!((rate - p).abs() <= bound, "range_half {range_half_m}: rate {rate} vs p {p} (bound {bound})");
    }
}

#[test]
fn confusion_noise_and_appearance_time() {
    let mut w = world();
    w.perception = PerceptionSpec {
        p_detect_max: 1.0,
        range_half_m: 1e6,
        class_confusion: 0.3,
        colour_confusion: 0.1,
        false_positives_per_frame: 0.0,
        location_sigma_m: 2.0,
        conditions: Conditions::Clear,
    };
    let s = Scene::build(&w).unwrap();
    let c = camera();
    let v = [Vehicle { appears_at_s: 10.0, ..vehicle(60.0, 50.0, VehicleClass::Sedan, Colour::Red) }];
    let m = PerceptionModel::new(&w.perception).unwrap();
    let mut rng = SimRng::seed_from_u64(3);
    assert!(m.observe(&c, &s, &v, 9.9, &mut rng).is_empty(), "not there yet");
    let n = 10_000;
    let ds: Vec<_> = (0..n).flat_map(|_| m.observe(&c, &s, &v, 10.0, &mut rng)).collect();
    assert_eq!(ds.len(), n, "p_detect 1 at negligible range");
    let wrong_class = ds.iter().filter(|d| d.class != VehicleClass::Sedan).count() as f64 / n as f64;
    let wrong_colour = ds.iter().filter(|d| d.colour != Colour::Red).count() as f64 / n as f64;
    let b = |p: f64| 4.0 * (p * (1.0 - p) / n as f64).sqrt();
    assert!((wrong_class - 0.3).abs() <= b(0.3), "{wrong_class}");
    assert!((wrong_colour - 0.1).abs() <= b(0.1), "{wrong_colour}");
    // Every other class shows up when confused.
    for k in VehicleClass::ALL.iter().filter(|k| **k != VehicleClass::Sedan) {
        assert!(ds.iter().any(|d| d.class == *k));
    }
    // Location noise: per-axis sample standard deviation near 2 m, mean near the truth.
    let mx = ds.iter().map(|d| d.position_estimate.x).sum::<f64>() / n as f64;
    let sx = (ds.iter().map(|d| (d.position_estimate.x - mx).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    assert!((mx - 60.0).abs() < 4.0 * 2.0 / (n as f64).sqrt());
    assert!((sx - 2.0).abs() < 0.1, "{sx}");
    // Conditions scale the model: fog halves the range and raises confusion.
    let fog = PerceptionModel::new(&PerceptionSpec { conditions: Conditions::Fog, ..PerceptionSpec::default() }).unwrap();
    let clear = PerceptionModel::new(&PerceptionSpec::default()).unwrap();
    assert!(fog.p_detect(30.0) < clear.p_detect(30.0));
    assert!(fog.params().class_confusion > clear.params().class_confusion);
}

#[test]
fn false_positive_count_is_poisson_mean() {
    let mut w = world();
    w.perception = PerceptionSpec { false_positives_per_frame: 2.0, ..PerceptionSpec::default() };
    let s = Scene::build(&w).unwrap();
    let c = camera();
    let m = PerceptionModel::new(&w.perception).unwrap();
    let mut rng = SimRng::seed_from_u64(11);
    let n = 5_000;
    let total: usize = (0..n).map(|_| m.observe(&c, &s, &[], 0.0, &mut rng).len()).sum();
    let mean = total as f64 / n as f64;
    // Poisson: variance = mean, so 4 sigma of the mean over n frames is 4 sqrt(2 / n). The
    // whole image shows open ground in range here, so no draw is dropped.
    assert!((mean - 2.0).abs() <= 4.0 * (2.0 / n as f64).sqrt(), "{mean}");
}
