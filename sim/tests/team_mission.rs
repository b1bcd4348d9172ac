//! Several drones, one search: a team of one is the single-drone mission exactly, the
//! separation referee records two drones flown together, and every team planner flies.

use sarbox_planner::geom::AtHeight;
use sarbox_planner::{Cell, Observation, Plan, PlanStep, Planner, PlannerError, PlannerKind, SimRng, TeamPlannerKind};
use sarbox_sim::mission::{MissionOptions, MissionSetup, TeamMission, TeamOptions, TeamReport, altitude_band, team_starts};
use sarbox_sim::world::{Start, World};
use sarbox_sim::worldmodel::exchange::TeamBelief;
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

/// The small world without obstacles, two drones hovering far apart in opposite corners
/// (127 m: each camera's 60 m reach sees nothing of the other's corner), the team's belief as
/// given. Returns both drones' beliefs at mission time `t_s`, and the prior.
fn hover_apart(team_belief: Option<TeamBelief>, t_s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, TeamReport) {
    let mut world = bundled("small");
    world.buildings.clear();
    world.polygon_buildings.clear();
    world.trees.clear();
    world.mission.time_limit_s = t_s;
    world.mission.team_belief = team_belief;
    world.mission.drones = vec![
        Start { position: sarbox_planner::Point2::new(5.0, 5.0), heading_deg: 0.0 },
        Start { position: sarbox_planner::Point2::new(95.0, 95.0), heading_deg: 180.0 },
    ];
    let setup = MissionSetup::new(&world).unwrap();
    let starts = team_starts(&setup, 2).unwrap();
    let grid = *setup.grid();
    let mut planners: Vec<Box<dyn Planner + Send>> =
        starts.iter().map(|(p, _)| Box::new(ToCell(grid.cell_of(p.xy()).unwrap(), p.z)) as Box<dyn Planner + Send>).collect();
    let mut team =
        TeamMission::new(&setup, &MissionOptions::default(), &starts, TeamPlannerKind::Independent, &["to-cell", "to-cell"]).unwrap();
    team.run(&mut planners);
    let (b0, b1) = (team.belief(0).values().to_vec(), team.belief(1).values().to_vec());
    (b0, b1, setup.world_model().belief.values().to_vec(), team.finish())
}

#[test]
fn a_drone_learns_another_drones_frames_only_in_range_and_after_the_delay() {
    let link = |range_m| Some(TeamBelief::Decentralised { range_m, delay_s: 2.0, drop: 0.0 });
    // The cells drone 0 has searched by 4 s, near its corner (drone 1 cannot see them).
    let (b0, b1, prior, far) = hover_apart(link(50.0), 4.0);
    let grid = sarbox_planner::Grid::new(10, 100.0);
    let near0: Vec<usize> = (0..grid.len()).filter(|k| grid.center(grid.cell(*k)).coords.norm() < 30.0 && b0[*k] < prior[*k]).collect();
    assert!(near0.len() >= 2, "drone 0 searched {near0:?}");
    // Out of range (127 m > 50 m): drone 1 never hears of them.
    assert!(
        near0.iter().all(|k| b1[*k] == prior[*k]),
        "out of range, drone 1 learnt {:?}",
        near0.iter().map(|k| b1[*k]).collect::<Vec<_>>()
    );
    assert_eq!(far.exchange.map(|x| x.frames_sent), Some(0));
    // In range (200 m): nothing before the 2 s delay has passed since the first frame ...
    let (_, early, _, _) = hover_apart(link(200.0), 1.9);
    assert!(near0.iter().all(|k| early[*k] == prior[*k]));
    // ... then drone 0's "nothing found" reaches drone 1's belief.
    let (_, late, _, near) = hover_apart(link(200.0), 4.0);
    assert!(near0.iter().all(|k| late[*k] < prior[*k]), "{:?}", near0.iter().map(|k| (late[*k], prior[*k])).collect::<Vec<_>>());
    let x = near.exchange.unwrap();
    assert!(x.frames_delivered > 0 && x.frames_delivered < x.frames_sent, "frames of the last 2 s still in flight: {x:?}");
}

#[test]
fn a_link_that_drops_every_frame_is_no_link_at_all() {
    let drop_all = hover_apart(Some(TeamBelief::Decentralised { range_m: 1000.0, delay_s: 0.5, drop: 1.0 }), 6.0);
    let out_of_range = hover_apart(Some(TeamBelief::Decentralised { range_m: 1.0, delay_s: 0.5, drop: 0.0 }), 6.0);
    assert_eq!((&drop_all.0, &drop_all.1), (&out_of_range.0, &out_of_range.1), "beliefs differ");
    assert_eq!(drop_all.3.cop, out_of_range.3.cop);
    assert_eq!(
        drop_all.3.members.iter().map(|m| m.fingerprint()).collect::<Vec<_>>(),
        out_of_range.3.members.iter().map(|m| m.fingerprint()).collect::<Vec<_>>()
    );
    // And each drone's belief is what it would hold alone: drone 0's own searching shows in
    // its belief, not in drone 1's, whose corner drone 0's camera never reached.
    assert!(drop_all.0 != drop_all.1);
    let x = drop_all.3.exchange.unwrap();
    assert!(x.frames_sent > 0 && x.frames_delivered == 0, "{x:?}");
}

/// A planner that always fails: its drone flies the lawnmower fallback every epoch.
struct Failing;

impl Planner for Failing {
    fn name(&self) -> &str {
        "failing"
    }
    fn plan(&mut self, _obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        Err(PlannerError::param("test", "always fails"))
    }
}

#[test]
fn a_team_drone_falling_back_on_the_lawnmower_flies_in_its_own_band() {
    let mut world = bundled("small");
    world.mission.time_limit_s = 30.0;
    let setup = MissionSetup::new(&world).unwrap();
    let starts = team_starts(&setup, 3).unwrap();
    let mut planners: Vec<Box<dyn Planner + Send>> = (0..3).map(|_| Box::new(Failing) as Box<dyn Planner + Send>).collect();
    let mut team = TeamMission::new(&setup, &MissionOptions::default(), &starts, TeamPlannerKind::Independent, &["failing"; 3]).unwrap();
    team.run(&mut planners);
    let report = team.finish();
    for (k, m) in report.members.iter().enumerate() {
        let (lo, hi) = altitude_band(&setup, k, 3);
        let fell_back: Vec<_> = m.epochs.iter().filter(|e| e.fallback.is_some()).collect();
        assert!(!fell_back.is_empty(), "drone {k} never fell back");
        for e in fell_back {
            for w in &e.waypoints {
                assert!((lo - 1e-9..=hi + 1e-9).contains(&w.z), "drone {k}: lawnmower waypoint {w:?} outside its band [{lo}, {hi}]");
            }
        }
    }
    assert!(altitude_band(&setup, 1, 3).0 > world.mission.h_init_m, "the bands differ");
}
