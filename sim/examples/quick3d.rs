//! Quick 3D comparison over seeds (development aid): `cargo run --release -p sarbox-sim --example quick3d -- worlds/one_peak.ron 10`
use rayon::prelude::*;
use sarbox_planner::PlannerKind;
use sarbox_sim::mission::{MissionOptions, run_world};
use sarbox_sim::world::World;

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| "worlds/one_peak.ron".into());
    let n: u64 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let world = World::load(&path).unwrap_or_else(|e| panic!("{e}"));
    for kind in [PlannerKind::Shrinking, PlannerKind::Lawnmower, PlannerKind::Mcts, PlannerKind::Greedy] {
        let runs: Vec<_> = (0..n)
            .into_par_iter()
            .map(|s| run_world(&world, Some(kind), &MissionOptions { seed: s, ..Default::default() }).unwrap())
            .collect();
        let m = |f: &dyn Fn(&sarbox_sim::mission::MissionReport) -> f64| runs.iter().map(f).sum::<f64>() / n as f64;
        println!(
            "{:10} compl {:.2} acc {:.2} lat {:.0} found {:.2} t {:.0} epochs {:.0} viol {} wall {:.2}",
            kind.name(),
            m(&|r| r.cop.completeness.unwrap_or(0.0)),
            m(&|r| r.cop.accuracy.unwrap_or(0.0)),
            m(&|r| r.cop.latency_mean_s.unwrap_or(0.0)),
            m(&|r| r.cop.found_share.unwrap_or(0.0)),
            m(&|r| r.duration_s),
            m(&|r| r.epochs.len() as f64),
            runs.iter().map(|r| r.violations.len()).sum::<usize>(),
            m(&|r| r.timing.total_s)
        );
    }
}
