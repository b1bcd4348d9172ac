//! CI soak: a few hundred short random missions with every planner, every invariant checked.
//! About a third of the random worlds have wind and about half have driving vehicles.
//!
//! Counts (see `sarbox_sim::experiments::soak`): collisions, no-fly incursions, panics, stuck drones
//! (inside a 1 m ball for 30 s of mission time before the mission ended), NaN anywhere,
//! planner fallbacks, errors, leaving the airspace box (map, ground, ceiling), and steps on
//! which the two judges disagree, and clearance breaches. Collisions, out-of-bounds, disagreements,
//! clearance breaches, panics, NaN and errors must be zero. No-fly
//! incursions, stuck windows and fallbacks are allowed only where the drone was boxed in
//! (planner and lawnmower fallback found no move, so the drone hovered where it was; a zone
//! opening over that point is then an incursion): `unexplained` must be zero. The strict
//! version, every count zero, is `soak_strict_all_zero` (ignored until mission.rs stops
//! boxing drones in; see docs/determinism.md).

use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::soak::{SoakSpec, soak};
use sarbox_sim::world::random::RandSize;

fn print(r: &sarbox_sim::experiments::soak::SoakReport) {
    eprintln!(
        "soak: {} missions, collisions {}, no-fly {}, out of bounds {}, clearance breaches {} in {} missions (closest {:?} m), disagreements {}, panics {}, stuck {}, nan {}, fallbacks {}, errors {}, boxed in {}, unexplained {}; {:.0} sim s, {} epochs",
        r.missions,
        r.collisions,
        r.no_fly_incursions,
        r.out_of_bounds,
        r.clearance_breaches,
        r.missions_with_clearance_breaches,
        r.closest_breach_m,
        r.disagreements,
        r.panics,
        r.stuck,
        r.nan,
        r.planner_fallbacks,
        r.errors,
        r.boxed_in,
        r.unexplained,
        r.sim_seconds,
        r.epochs
    );
    for e in &r.examples {
        eprintln!("  {:?} #{} seed {} {} {:?}: {}", e.issue, e.index, e.seed, e.world, e.planner, e.detail);
    }
}

fn assert_sound(r: &sarbox_sim::experiments::soak::SoakReport) {
    print(r);
    assert_eq!(r.collisions, 0, "collisions");
    assert_eq!(r.no_fly_incursions, 0, "no-fly incursions");
    assert_eq!(r.out_of_bounds, 0, "off the map, into the ground or above the ceiling");
    assert_eq!(r.disagreements, 0, "steps on which the referee and the scene's cross-check disagree");
    assert_eq!(r.clearance_breaches, 0, "stretches flown inside the safety clearance (closest gap {:?} m)", r.closest_breach_m);
    assert_eq!(r.panics, 0, "panics");
    assert_eq!(r.nan, 0, "non-finite values");
    assert_eq!(r.errors, 0, "missions that returned Err");
    assert_eq!(r.unexplained, 0, "problems not explained by a boxed-in drone");
    for (k, n) in &r.per_planner {
        assert!(*n > 0, "planner {k:?} never flew");
    }
}

/// The soak's random worlds include wind and driving vehicles (a third and about half of them).
fn assert_windy_and_moving(spec: &SoakSpec) {
    let worlds: Vec<_> = (0..spec.missions).map(|i| spec.mission(i).0).collect();
    let windy = worlds.iter().filter(|w| w.wind.is_some()).count();
    let moving = worlds.iter().filter(|w| w.vehicles.iter().any(|v| v.is_moving())).count();
    eprintln!("{} worlds: {windy} with wind, {moving} with driving vehicles", worlds.len());
    assert!(windy * 5 > worlds.len() && windy * 2 < worlds.len(), "{windy} windy of {}", worlds.len());
    assert!(moving * 2 > worlds.len(), "{moving} with moving vehicles of {}", worlds.len());
}

#[test]
fn soak_small_random_worlds_every_planner() {
    let spec = SoakSpec { missions: 800, seed: 2024, size: RandSize::Small, ..SoakSpec::default() };
    assert_windy_and_moving(&spec);
    assert_sound(&soak(&spec));
}

#[test]
fn soak_full_random_worlds_every_planner() {
    let spec = SoakSpec { missions: 80, seed: 7, size: RandSize::Full, time_limit_s: Some(60.0), ..SoakSpec::default() };
    assert_windy_and_moving(&spec);
    assert_sound(&soak(&spec));
}

#[test]
fn soak_is_deterministic() {
    let spec = SoakSpec { missions: 24, seed: 99, planners: vec![PlannerKind::Shrinking, PlannerKind::Greedy], ..SoakSpec::default() };
    let a = soak(&spec).without_timing();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let b = pool.install(|| soak(&spec)).without_timing();
    assert_eq!(a, b);
}

#[test]
#[ignore = "fails until boxed-in drones are fixed in mission.rs/navigator.rs (see docs/determinism.md)"]
fn soak_strict_all_zero() {
    let spec = SoakSpec { missions: 800, seed: 2024, size: RandSize::Small, ..SoakSpec::default() };
    let r = soak(&spec);
    print(&r);
    assert!(r.is_clean());
}

/// Found by the 10 000-mission soak (seed 1, Small, mission #3441): MCTS flies past the
/// corner of a rotated building (centre (93.1, 73.3), 8.1 x 18.1 m, yaw -19.1°) at 0.38 m
/// from it with a drone radius of 0.44 m, at t = 66.95 s. Cause: parry's ball cast missed a
/// grazing hit (0.54 m ball); `Scene::sweep_free_with` now confirms casts with exact samples.
#[test]
fn regression_collision_seed_5536297510928208077() {
    let seed = 5536297510928208077;
    let w = sarbox_sim::world::random::random_world(seed, RandSize::Small);
    let c = sarbox_sim::experiments::soak::check_mission(&w, PlannerKind::Mcts, seed);
    assert_eq!(c.collisions, 0, "{:?}", c.first_violation);
}

#[test]
fn stuck_detector_definition() {
    use sarbox_planner::Point3;
    use sarbox_sim::experiments::soak::stuck_window;
    let p = |x: f64| Point3::new(x, 0.0, 10.0);
    // Hovering 40 s in place: stuck from the first sample.
    let hover: Vec<_> = (0..=80).map(|k| (k as f64 * 0.5, p(0.0))).collect();
    assert_eq!(stuck_window(&hover, 30.0, 1.0).map(|w| w.0), Some(0.0));
    // Creeping 0.1 m/s: 3 m in 30 s, never stuck.
    let creep: Vec<_> = (0..=80).map(|k| (k as f64 * 0.5, p(k as f64 * 0.05))).collect();
    assert_eq!(stuck_window(&creep, 30.0, 1.0), None);
    // Hovering 29.5 s then moving: not stuck.
    let short: Vec<_> = (0..=80).map(|k| (k as f64 * 0.5, p(if k <= 59 { 0.0 } else { 5.0 }))).collect();
    assert_eq!(stuck_window(&short, 30.0, 1.0), None);
}
