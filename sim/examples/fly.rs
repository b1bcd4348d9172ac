//! Flies one mission of a world file with each planner and prints a summary.
//!
//! `cargo run --release -p sarbox-sim --example fly -- worlds/small.ron`
use sarbox_planner::PlannerKind;
use sarbox_sim::mission::{MissionOptions, run_world};
use sarbox_sim::world::World;

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| "worlds/small.ron".into());
    let world = match World::load(&path) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    for kind in PlannerKind::ALL {
        let r = run_world(&world, Some(kind), &MissionOptions { seed: 1, ..Default::default() }).unwrap();
        println!(
            "{:10} end {:?} t {:.0}s dist {:.0}m epochs {} reports {} compl {:?} acc {:?} lat {:?} unreachable {} violations {} | wall {:.2}s cam {:.2} perc {:.2} belief {:.2} nav {:.2} plan {:.2}",
            kind.name(),
            r.end,
            r.duration_s,
            r.distance_m,
            r.epochs.len(),
            r.reports.len(),
            r.cop.completeness,
            r.cop.accuracy.map(|a| (a * 100.0).round() / 100.0),
            r.cop.latency_mean_s,
            r.unreachable.len(),
            r.violations.len(),
            r.timing.total_s,
            r.timing.camera_s,
            r.timing.perception_s,
            r.timing.belief_s,
            r.timing.navigator_s,
            r.timing.planner_s
        );
    }
}
