//! Long soak: `cargo run --release -p sarbox-sim --example soak -- [missions] [seed] [small|full] [examples per kind]`.
//!
//! Flies random missions with every planner (see `sarbox_sim::experiments::soak`) and prints the counts
//! and examples as JSON-like debug text.

use sarbox_sim::experiments::soak::{SoakSpec, soak};
use sarbox_sim::world::random::RandSize;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let missions = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let seed = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let size = match args.get(3).map(String::as_str) {
        Some("full") => RandSize::Full,
        _ => RandSize::Small,
    };
    let examples_per_kind = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(10);
    let spec = SoakSpec { missions, seed, size, examples_per_kind, ..SoakSpec::default() };
    let r = soak(&spec);
    println!("{r:#?}");
    println!(
        "missions {} collisions {} no_fly {} panics {} stuck {} nan {} fallbacks {} errors {} | boxed_in {} unexplained {} | sim {:.0} s, epochs {}, wall {:.1} s",
        r.missions,
        r.collisions,
        r.no_fly_incursions,
        r.panics,
        r.stuck,
        r.nan,
        r.planner_fallbacks,
        r.errors,
        r.boxed_in,
        r.unexplained,
        r.sim_seconds,
        r.epochs,
        r.wall_s
    );
}
