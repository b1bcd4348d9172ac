//! Costs of the 3D sandbox's queries on the bundled neighbourhood (64 buildings, 48 trees,
//! 3 no-fly zones): ball tests, rays, sweeps, one camera frame with occlusion, the
//! navigator's raster and a cross-map navigator query, and the rapier referee per simulated
//! second with 0, 16 and 64 moving vehicles.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use sarbox_planner::{Point3, SimRng};
use sarbox_sim::physics::navigator::{Navigator, NavigatorConfig, rasterize};
use sarbox_sim::physics::quadrotor::QuadrotorLimits;
use sarbox_sim::physics::scene::Scene;
use sarbox_sim::sensing::camera::{Camera, CoverageSampling};
use sarbox_sim::sensing::perception::PerceptionModel;
use sarbox_sim::world::World;
use std::hint::black_box;

fn world() -> World {
    World::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/neighborhood.ron")).expect("bundled world loads")
}

fn points(n: usize, z: (f64, f64), seed: u64) -> Vec<Point3> {
    let mut rng = SimRng::seed_from_u64(seed);
    (0..n).map(|_| Point3::new(rng.random_range(0.0..400.0), rng.random_range(0.0..400.0), rng.random_range(z.0..=z.1))).collect()
}

fn bench_queries(c: &mut Criterion) {
    let w = world();
    let s = Scene::build(&w).unwrap();
    let ps = points(1024, (1.0, 25.0), 1);
    let qs = points(1024, (0.5, 25.0), 2);
    let mut g = c.benchmark_group("scene");
    g.bench_function("is_free x1024", |b| b.iter(|| ps.iter().filter(|p| s.is_free(**p, 60.0)).count()));
    g.bench_function("ray_blocked x1024 (random, up to 400 m)", |b| {
        b.iter(|| ps.iter().zip(&qs).filter(|(p, q)| s.ray_blocked(**p, **q)).count())
    });
    let near: Vec<Point3> = ps.iter().map(|p| Point3::new((p.x + 30.0).min(400.0), p.y, 0.5)).collect();
    g.bench_function("ray_blocked x1024 (camera-like, 30 m down)", |b| {
        b.iter(|| ps.iter().zip(&near).filter(|(p, q)| s.ray_blocked(**p, **q)).count())
    });
    let ends: Vec<Point3> = ps.iter().map(|p| Point3::new((p.x + 20.0).min(400.0), p.y, p.z)).collect();
    g.bench_function("sweep_free x1024 (20 m)", |b| b.iter(|| ps.iter().zip(&ends).filter(|(p, q)| s.sweep_free(**p, **q, 60.0)).count()));
    g.bench_function("build scene", |b| b.iter(|| Scene::build(black_box(&w)).unwrap()));
    g.finish();
}

fn bench_camera(c: &mut Criterion) {
    let w = world();
    let s = Scene::build(&w).unwrap();
    let grid = w.grid();
    let model = PerceptionModel::new(&w.perception).unwrap();
    let mut cam = Camera::new(&w.camera).unwrap();
    let poses: Vec<(Point3, f64)> = points(64, (10.0, 10.0), 3).into_iter().enumerate().map(|(k, p)| (p, k as f64 * 0.7)).collect();
    let mut g = c.benchmark_group("camera");
    g.bench_function("seen_cells, one frame (mean of 64 poses)", |b| {
        let mut k = 0;
        b.iter(|| {
            let (p, yaw) = poses[k % poses.len()];
            k += 1;
            cam.set_pose(p, yaw);
            cam.seen_cells(&s, &grid, &CoverageSampling::default(), |r| model.p_detect(r)).len()
        })
    });
    g.bench_function("perception observe, one frame (16 vehicles)", |b| {
        let mut rng = SimRng::seed_from_u64(9);
        let mut k = 0;
        b.iter(|| {
            let (p, yaw) = poses[k % poses.len()];
            k += 1;
            cam.set_pose(p, yaw);
            model.observe(&cam, &s, &w.vehicles, 60.0, &mut rng).len()
        })
    });
    g.finish();
}

fn bench_navigator(c: &mut Criterion) {
    let w = world();
    let s = Scene::build(&w).unwrap();
    let limits = QuadrotorLimits::from(&w.quadrotor);
    let cfg = NavigatorConfig::default();
    let mut g = c.benchmark_group("navigator");
    g.sample_size(20);
    let active = s.active_at(60.0);
    let r_inf = Navigator::new(limits, cfg).unwrap().inflation_radius_m(&s);
    g.bench_function("rasterize 400x400 at 10 m", |b| b.iter(|| rasterize(&s, 1.0, 10.0, &active, r_inf)));
    // Corner to corner at 10 m, through the streets and around the houses.
    let (a, z) = (Point3::new(5.0, 5.0, 10.0), Point3::new(395.0, 385.0, 10.0));
    g.bench_function("plan across the map, cold (raster build + A* + smoothing)", |b| {
        b.iter_batched(|| Navigator::new(limits, cfg).unwrap(), |mut nav| nav.plan(&s, a, z, 60.0).unwrap(), BatchSize::SmallInput)
    });
    let mut nav = Navigator::new(limits, cfg).unwrap();
    nav.plan(&s, a, z, 60.0).unwrap();
    g.bench_function("plan across the map, cached raster", |b| b.iter(|| nav.plan(&s, a, z, 60.0).unwrap()));
    // A typical epoch: the next cell, 20 m away.
    let (p, q) = (Point3::new(110.0, 110.0, 10.0), Point3::new(130.0, 110.0, 10.0));
    g.bench_function("plan to the adjacent cell", |b| b.iter(|| nav.plan(&s, p, q, 60.0).unwrap()));
    g.finish();
}

/// The neighbourhood with `n` vehicles driving loops around its blocks (streets at 100, 200, 300 m).
fn with_moving_vehicles(n: usize) -> World {
    use sarbox_planner::Point2;
    use sarbox_sim::world::{Colour, Route, RouteMode, Vehicle, VehicleClass};
    let mut w = world();
    w.vehicles = (0..n)
        .map(|k| {
            let (x0, y0) = (100.0 * (1 + k % 3) as f64, 100.0 * (1 + (k / 3) % 3) as f64);
            let d = 100.0 * if k % 2 == 0 { 1.0 } else { -1.0 };
            let corner = |dx: f64, dy: f64| Point2::new((x0 + dx).clamp(1.0, 399.0), (y0 + dy).clamp(1.0, 399.0));
            Vehicle {
                class: VehicleClass::Sedan,
                colour: Colour::Blue,
                position: Point2::new(x0, y0),
                yaw_deg: 0.0,
                appears_at_s: 0.0,
                route: Some(Route {
                    waypoints: vec![corner(d, 0.0), corner(d, d), corner(0.0, d)],
                    speed_mps: 3.0 + (k % 5) as f64,
                    mode: RouteMode::Loop,
                    start_s: 0.0,
                }),
            }
        })
        .collect();
    w
}

/// The referee: rapier's collision pipeline judging one simulated second (20 steps of 0.05 s) of a
/// drone crossing the neighbourhood at 10 m/s, with 0, 16 and 64 moving vehicles, at the search
/// height (12 m, above every roof), at the vehicles' roof height and, the worst case, at 1 m
/// among the cars.
fn bench_referee(c: &mut Criterion) {
    use sarbox_sim::physics::rapier_world::{self, RapierWorld};
    let mut g = c.benchmark_group("referee_per_simulated_second");
    // Heights: the search height (above every roof, so the vehicles are not moved), the
    // tallest vehicle's roof (the body's underside 5 cm below it, so every vehicle is moved each
    // step), and 1 m, below the roofs, among the cars.
    let roof = |w: &World| w.vehicles.iter().map(|v| 2.0 * rapier_world::vehicle_half_extents(v.class)[2]).fold(0.0, f64::max);
    for (level, n) in
        [("search", 0), ("search", 16), ("search", 64), ("roof", 0), ("roof", 16), ("roof", 64), ("low", 0), ("low", 16), ("low", 64)]
    {
        let w = with_moving_vehicles(n);
        let z = match level {
            "search" => 12.0,
            // Without vehicles the roof row flies where the 16-vehicle world's roof is.
            "roof" => roof(&with_moving_vehicles(16)) + w.quadrotor.radius_m - 0.05,
            _ => 1.0,
        };
        let scene = Scene::build(&w).unwrap();
        let mut rapier = RapierWorld::build(&w, &scene, Point3::new(5.0, 5.0, z));
        let mut t = 0.0_f64;
        g.bench_function(format!("{n} vehicles, drone at {z:.2} m ({level})"), |b| {
            b.iter(|| {
                let mut hits = 0;
                for _ in 0..20 {
                    let x = |t: f64| 5.0 + (10.0 * t) % 390.0;
                    let (a, p) = (Point3::new(x(t), 100.0, z), Point3::new(x(t + 0.05), 100.0, z));
                    t += 0.05;
                    hits += usize::from(rapier.judge(a, p, t).obstacle.is_some());
                }
                black_box(hits)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_queries, bench_camera, bench_navigator, bench_referee);
criterion_main!(benches);
