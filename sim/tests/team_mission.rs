//! Several drones, one search: a team of one is the single-drone mission exactly, the
//! separation referee records two drones flown together, and every team planner flies.

use sarbox_planner::geom::AtHeight;
use sarbox_planner::{Cell, Observation, Plan, PlanStep, Planner, PlannerError, PlannerKind, SimRng, TeamPlannerKind};
use sarbox_sim::mission::{MissionOptions, MissionSetup, TeamMission, TeamOptions, altitude_band, team_starts};
use sarbox_sim::world::{Start, World};
use std::path::PathBuf;

fn bundled(name: &str) -> World {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../worlds");
    World::load(dir.join(format!("{name}.ron"))).unwrap_or_else(|e| panic!("bundled world {name}: {e}"))
}

#[test]
fn a_team_of_one_flies_the_single_drone_mission_exactly() {
    let mut world = bundled("small");
    world.mission.time_limit_s = 60.0;
    let setup = MissionSetup::new(&world).unwrap();
    for seed in [3, 11] {
        let opts = MissionOptions { seed, ..Default::default() };
        let mut planner = setup.planner(Some(PlannerKind::Shrinking)).unwrap();
        let single = setup.fly(planner.as_mut(), &opts, &mut ()).unwrap();
        let team = setup.fly_team(&opts, &TeamOptions { drones: 1, planner: TeamPlannerKind::Independent }).unwrap();
        assert_eq!(team.members.len(), 1);
        assert_eq!(team.members[0].fingerprint(), single.fingerprint(), "seed {seed}");
        assert_eq!(team.cop, single.cop);
        assert!(team.separation_breaches.is_empty() && team.duplicated_coverage == 0.0);
    }
}

/// Flies every decision straight to one cell's centre at one altitude (whatever the drone's band).
struct ToCell(Cell, f64);

impl Planner for ToCell {
    fn name(&self) -> &str {
        "to-cell"
    }
    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let grid = obs.belief.grid();
        let waypoint = grid.center(self.0).at_height(self.1);
        Ok(Plan { steps: vec![PlanStep { cell: self.0, waypoint }], ..Default::default() })
    }
}

#[test]
fn two_drones_sent_to_one_cell_breach_the_separation_and_it_is_recorded() {
    // The small world without its houses and trees: nothing in the way but each other.
    let mut world = bundled("small");
    world.buildings.clear();
    world.polygon_buildings.clear();
    world.trees.clear();
    world.mission.time_limit_s = 30.0;
    world.mission.separation_m = Some(5.0);
    world.mission.drones = vec![
        Start { position: sarbox_planner::Point2::new(5.0, 5.0), heading_deg: 0.0 },
        Start { position: sarbox_planner::Point2::new(25.0, 5.0), heading_deg: 0.0 },
    ];
    let setup = MissionSetup::new(&world).unwrap();
    let starts = team_starts(&setup, 2).unwrap();
    assert_eq!(starts.len(), 2);
    let h = world.mission.h_init_m;
    let mut planners: Vec<Box<dyn Planner + Send>> = vec![Box::new(ToCell(Cell::new(1, 0), h)), Box::new(ToCell(Cell::new(1, 0), h))];
    let opts = MissionOptions::default();
    let mut team = TeamMission::new(&setup, &opts, &starts, TeamPlannerKind::Independent, &["to-cell", "to-cell"]).unwrap();
    team.run(&mut planners);
    let report = team.finish();

    assert!(!report.separation_breaches.is_empty(), "{:?}", report.separation_breaches);
    let b = &report.separation_breaches[0];
    assert_eq!(b.drones, (0, 1));
    assert!(b.closest_m < 5.0 && b.t_s > 0.0 && b.end_t_s >= b.t_s, "{b:?}");
    assert!(report.violations() >= report.separation_breaches.len());
    // The same two drones sent to cells far apart (each at the one altitude) keep the separation.
    let mut planners: Vec<Box<dyn Planner + Send>> = vec![Box::new(ToCell(Cell::new(0, 8), h)), Box::new(ToCell(Cell::new(9, 8), h))];
    let mut team = TeamMission::new(&setup, &opts, &starts, TeamPlannerKind::Independent, &["to-cell", "to-cell"]).unwrap();
    team.run(&mut planners);
    assert!(team.finish().separation_breaches.is_empty());
}

#[test]
fn launch_edge_starts_spread_along_the_nearest_edge_and_keep_the_separation() {
    let world = bundled("neighborhood");
    let setup = MissionSetup::new(&world).unwrap();
    let starts = team_starts(&setup, 4).unwrap();
    assert_eq!(starts[0].0, world.start.position.at_height(world.mission.h_init_m));
    let sep = world.mission.separation();
    for (k, (p, _)) in starts.iter().enumerate() {
        // The world's start is at (5, 5): south edge (tie with west goes south), so along x.
        assert!((p.y - world.start.position.y).abs() < 1e-9, "drone {k} at {p:?}");
        let (lo, hi) = altitude_band(&setup, k, 4);
        assert_eq!(p.z, lo, "drone {k} takes off at its band's floor");
        for j in 0..k {
            let (lo_j, hi_j) = altitude_band(&setup, j, 4);
            assert!(lo - hi_j >= sep - 1e-9 || lo_j - hi >= sep - 1e-9, "bands {j} and {k} overlap");
        }
        for (q, _) in &starts[..k] {
            assert!((p - q).norm() >= sep, "{p:?} {q:?}");
        }
        setup.check_start_at(*p).unwrap();
    }
    assert!(team_starts(&setup, 0).is_err() && team_starts(&setup, 9).is_err());
}

#[test]
fn every_team_planner_flies_three_drones_and_repeats_itself() {
    let mut world = bundled("small");
    world.mission.time_limit_s = 40.0;
    let setup = MissionSetup::new(&world).unwrap();
    for planner in TeamPlannerKind::ALL {
        let opts = MissionOptions { seed: 5, ..Default::default() };
        let team = TeamOptions { drones: 3, planner };
        let a = setup.fly_team(&opts, &team).unwrap();
        let b = setup.fly_team(&opts, &team).unwrap();
        assert_eq!(a.fingerprint(), b.fingerprint(), "{}", planner.name());
        assert_eq!(a.members.len(), 3);
        assert!(a.members.iter().all(|m| m.distance_m > 0.0 && !m.epochs.is_empty()), "{}", planner.name());
        assert!(
            a.members.iter().all(|m| m.violations.is_empty()),
            "{}: {:?}",
            planner.name(),
            a.members.iter().map(|m| &m.violations).collect::<Vec<_>>()
        );
        assert!(a.separation_breaches.is_empty(), "{}: {:?}", planner.name(), a.separation_breaches);
        assert!((0.0..=1.0).contains(&a.duplicated_coverage) && a.seen_cells > 0);
    }
}

/// The fingerprints of a team of two on the small world (60 s), one per team planner that
/// existed before the Dec-MCTS planner and the decentralised belief: options added since must
/// leave these runs bit for bit as they were (re-bless only for an intended change, and say so).
#[test]
fn the_existing_team_planners_fly_as_before() {
    let mut world = bundled("small");
    world.mission.time_limit_s = 60.0;
    let setup = MissionSetup::new(&world).unwrap();
    let expected: [(TeamPlannerKind, u64); 4] = [
        (TeamPlannerKind::Coordinated, 12875228188523280102),
        (TeamPlannerKind::Independent, 17214612282236847310),
        (TeamPlannerKind::Strips, 16471293181938343641),
        (TeamPlannerKind::Greedy, 1717226052857959833),
    ];
    let mut got = Vec::new();
    for (planner, _) in expected {
        let opts = MissionOptions { seed: 7, ..Default::default() };
        got.push((planner, setup.fly_team(&opts, &TeamOptions { drones: 2, planner }).unwrap().fingerprint()));
    }
    assert_eq!(got, expected.to_vec());
}
