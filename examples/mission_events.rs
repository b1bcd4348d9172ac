//! Set a world up once, fly several seeds, and watch a mission's events through a sink.
//!
//! `MissionSetup` holds what depends on the world only (scene, grid, prior, sensors, COP
//! truth, the planners' shortest-path cache); `Mission::advance` flies one simulation step of
//! decide -> fly -> referee -> sense -> update, or stops at a decision epoch for the caller's
//! plan (`Mission::submit`), and every event goes to a `MissionSink`.
//!
//! `cargo run --release --example mission_events [WORLD.ron]` (default: worlds/small.ron).

use sarbox_sim::mission::{Advance, EpochRecord, Frame, Mission, MissionOptions, MissionSetup, MissionSink};
use sarbox_sim::world::World;
use sarbox_sim::worldmodel::ModelReport;

/// Counts what happens between decision epochs.
#[derive(Default)]
struct EpochLog {
    frames: usize,
    detections: usize,
}

impl MissionSink for EpochLog {
    fn epoch(&mut self, e: &EpochRecord) {
        println!(
            "  t = {:6.1} s  epoch: {} cell(s) planned{}  ({} frames, {} detections since the last)",
            e.t_s,
            e.cells.len(),
            e.fallback.as_ref().map_or(String::new(), |f| format!(", fallback: {f}")),
            self.frames,
            self.detections
        );
        (self.frames, self.detections) = (0, 0);
    }
    fn frame(&mut self, f: &Frame<'_>) {
        self.frames += 1;
        self.detections += f.detections.len();
    }
    fn reports(&mut self, reports: &[ModelReport]) {
        for r in reports {
            println!("  t = {:6.1} s  COP report: {:?} {:?} at ({:.0}, {:.0})", r.time_s, r.colour, r.class, r.position.x, r.position.y);
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/worlds/small.ron").to_string());
    let world = World::load(&path)?;
    let setup = MissionSetup::new(&world)?; // once per world
    for seed in 0..3 {
        println!("seed {seed}:");
        let mut planner = setup.planner(None)?; // the world's planner, sharing the setup's caches
        let report = setup.fly(planner.as_mut(), &MissionOptions { seed, ..Default::default() }, &mut EpochLog::default())?;
        println!("  -> {:?} after {:.0} s, COP completeness {:?}\n", report.end, report.duration_s, report.cop.completeness);
    }
    // Or drive a mission yourself: you get control back at every decision epoch.
    let mut planner = setup.planner(None)?;
    let mut mission: Mission<'_> = setup.start(&MissionOptions::default())?;
    while mission.time_s() < 10.0 {
        let plan = match mission.advance(&mut ()) {
            Advance::Decide(d) => {
                println!(
                    "  decision at t = {:.1} s from ({:.0}, {:.0})",
                    d.observation.time_s, d.observation.position.x, d.observation.position.y
                );
                planner.plan(&d.observation, d.rng)
            }
            Advance::Flying => continue,
            Advance::Ended(_) => break,
        };
        mission.submit(plan)?;
    }
    println!("driven to t = {:.1} s: drone at {:?}", mission.time_s(), mission.position());
    Ok(())
}
