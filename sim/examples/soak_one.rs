//! Replays one soak mission: `cargo run --release -p sarbox-sim --example soak_one -- <seed> <planner> [small|full] [--ron]`.
//!
//! Prints the world (with `--ron`), the decision epochs, unreachable cells, violations and
//! the soak's checks of that mission.

use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::soak::check_mission;
use sarbox_sim::mission::{MissionOptions, run_world};
use sarbox_sim::world::random::{RandSize, random_world};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).expect("usage: soak_one <seed> <planner> [small|full] [--ron]");
    let kind = args.get(2).and_then(|s| PlannerKind::from_name(s)).unwrap_or(PlannerKind::Shrinking);
    let size = if args.iter().any(|a| a == "full") { RandSize::Full } else { RandSize::Small };
    let world = random_world(seed, size);
    if args.iter().any(|a| a == "--ron") {
        println!("{}", world.to_ron().expect("serialise"));
    }
    let r = run_world(&world, Some(kind), &MissionOptions { seed, ..MissionOptions::default() }).expect("mission");
    for e in &r.epochs {
        println!(
            "epoch t={:.2} pos=({:.1},{:.1},{:.1}) cells={:?} fallback={:?}",
            e.t_s,
            e.position.x,
            e.position.y,
            e.position.z,
            e.cells.iter().map(|c| (c.i, c.j)).collect::<Vec<_>>(),
            e.fallback
        );
    }
    println!("unreachable: {:?}", r.unreachable.iter().map(|(t, c)| (format!("{t:.2}"), c.i, c.j)).collect::<Vec<_>>());
    for v in &r.violations {
        println!("violation t={:.2} ({:.2},{:.2},{:.2}) {:?}", v.t_s, v.position.x, v.position.y, v.position.z, v.kind);
    }
    println!("{:#?}", check_mission(&world, kind, seed));
}
