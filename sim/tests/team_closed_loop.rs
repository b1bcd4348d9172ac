//! Closed loop with a team: on two bundled worlds, three coordinated drones report the targets
//! significantly sooner than one drone (paired on the same seeds: the whole 95% CI of the
//! latency difference below 0), with no violation against the world and no separation breach.
//!
//! Worlds: small (100 m, 2 targets) and courtyard (200 m, polygon buildings), each world's own
//! planner section, 8 seeds, time limits as in the files. `SARBOX_TEAM_TABLE=1` prints the
//! paired table with the independent, strips and greedy teams too.

use sarbox_planner::TeamPlannerKind;
use sarbox_sim::experiments::Seeds;
use sarbox_sim::experiments::team::{TeamCompareSpec, pair_against, pairing_table, run_team_compare};
use sarbox_sim::mission::{MissionOptions, MissionSetup};
use sarbox_sim::world::World;
use std::path::PathBuf;

#[test]
fn three_coordinated_drones_report_sooner_than_one_and_keep_apart() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../worlds");
    let names = ["small", "courtyard"];
    let setups: Vec<MissionSetup> =
        names.iter().map(|n| MissionSetup::new(&World::load(dir.join(format!("{n}.ron"))).unwrap()).unwrap()).collect();
    let worlds: Vec<(String, &MissionSetup)> = names.iter().map(|n| n.to_string()).zip(setups.iter()).collect();
    let all = std::env::var_os("SARBOX_TEAM_TABLE").is_some();
    let planners = if all { TeamPlannerKind::ALL.to_vec() } else { vec![TeamPlannerKind::Coordinated] };
    let spec = TeamCompareSpec { drones: vec![1, 3], planners, seeds: Seeds::new(8), options: MissionOptions::default() };
    let records = run_team_compare(&worlds, &spec).unwrap();
    let pairs = pair_against(&records, "coordinated", 1);
    if all {
        println!("{}", pairing_table(&pairs, "coordinated K=1"));
    }
    for p in pairs.iter().filter(|p| p.planner == "coordinated" && p.drones == 3) {
        assert!(p.latency_diff.a_smaller(), "{}: three drones not significantly sooner: {:?}", p.world, p.latency_diff);
        assert!(p.completeness_diff.mean_diff.is_some_and(|d| d >= 0.0), "{}: {:?}", p.world, p.completeness_diff);
    }
    for r in records.iter().filter(|r| r.planner == "coordinated") {
        assert_eq!((r.violations, r.separation_breaches), (0, 0), "{} K={} seed {}", r.world, r.drones, r.seed);
    }
}
