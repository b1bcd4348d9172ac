//! Fly a bundled world from Rust in a few lines, then draw its path plot.
//!
//! `cargo run --example fly_mission [WORLD.ron] [SEED]` (default: worlds/small.ron, seed 1).

use sarbox_sim::mission::{MissionOptions, run_world};
use sarbox_sim::world::World;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/worlds/small.ron").to_string());
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;

    let world = World::load(&path)?; // errors print file:line:column
    let opts = MissionOptions { seed, ..MissionOptions::default() };
    let report = run_world(&world, None, &opts)?; // None = the world's own planner

    print!("{}", sarbox::runfolder::summary_text(&report));
    let out = std::env::temp_dir().join(format!("sarbox-fly-{}", world.name));
    std::fs::create_dir_all(&out)?;
    for f in sarbox::plot::path_figure(&out.join("path"), &world, &report)? {
        println!("figure: {}", f.display());
    }
    Ok(())
}
