//! Measurement runs of the 3D comparison (ignored by default; they fly hundreds of missions).
//!
//! ```text
//! cargo test --release -p sarbox-sim --test experiment3d_measure -- --ignored --nocapture
//! ```
//! Environment (all optional):
//! - `SARBOX_WORLDS`: comma-separated bundled world names (default: every world in `worlds/`);
//! - `SARBOX_SEEDS`: seeds per (world, planner) (default 20); `SARBOX_SEED_BASE` (default 0);
//! - `SARBOX_PLANNERS`: comma-separated planner names (default: all four);
//! - `SARBOX_TUNED=1`: the paper's 2D-sweep cells per belief type — uniform prior: discount
//!   0.995, alpha 0; peaked and polygon priors: discount 0.995, alpha 10 — for every planner
//!   (only Shrinking and MCTS read them);
//! - `SARBOX_OUT`: a directory to write `summary.md`, `runs.csv`, `summary.csv`, `paired.csv` into.

use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PlannerOverride, compare3d};
use sarbox_sim::world::{BeliefSpec, World};
use std::path::PathBuf;
use std::time::Instant;

fn worlds_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../worlds")
}

fn env_or(name: &str, default: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| default.to_string())
}

#[test]
#[ignore = "measurement: flies hundreds of 3D missions; run with --ignored --nocapture"]
fn measure_bundled_worlds() {
    let mut names: Vec<String> = match std::env::var("SARBOX_WORLDS") {
        Ok(s) => s.split(',').map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect(),
        Err(_) => std::fs::read_dir(worlds_dir())
            .expect("worlds/")
            .filter_map(|e| e.ok())
            .filter_map(|e| e.path().file_stem().map(|s| s.to_string_lossy().into_owned()))
            .collect(),
    };
    names.sort();
    names.dedup();
    let worlds: Vec<(String, World)> =
        names.iter().map(|n| (n.clone(), World::load(worlds_dir().join(format!("{n}.ron"))).expect("bundled world"))).collect();
    let mut spec = Compare3dSpec::new(worlds, env_or("SARBOX_SEEDS", "20").parse().expect("SARBOX_SEEDS"));
    spec.seed_base = env_or("SARBOX_SEED_BASE", "0").parse().expect("SARBOX_SEED_BASE");
    if let Ok(p) = std::env::var("SARBOX_PLANNERS") {
        spec.planners = p.split(',').map(|x| PlannerKind::from_name(x.trim()).expect("planner name")).collect();
    }
    if env_or("SARBOX_TUNED", "0") == "1" {
        for (label, w) in &spec.worlds {
            let alpha = if matches!(w.belief, BeliefSpec::Uniform) { 0.0 } else { 10.0 };
            spec.overrides.push(PlannerOverride {
                world: Some(label.clone()),
                discount: Some(0.995),
                alpha: Some(alpha),
                ..Default::default()
            });
        }
    }
    let t0 = Instant::now();
    let res = compare3d(&spec).expect("valid spec");
    let wall = t0.elapsed().as_secs_f64();
    let md = res.to_markdown();
    println!("{md}");
    println!(
        "wall time {wall:.1} s for {} runs on {} rayon threads (SARBOX_TUNED={})",
        res.runs.len(),
        rayon::current_num_threads(),
        env_or("SARBOX_TUNED", "0")
    );
    if let Ok(dir) = std::env::var("SARBOX_OUT") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).expect("SARBOX_OUT");
        std::fs::write(dir.join("summary.md"), format!("{md}\nwall time {wall:.1} s, {} threads\n", rayon::current_num_threads()))
            .expect("write");
        std::fs::write(dir.join("runs.csv"), res.runs_csv()).expect("write");
        std::fs::write(dir.join("summary.csv"), res.summary_csv()).expect("write");
        std::fs::write(dir.join("paired.csv"), res.paired_csv()).expect("write");
    }
}

/// Prints the invariant violations and unreachable waypoints of one world's runs (diagnosis).
///
/// `SARBOX_WORLD` (default nofly_window), `SARBOX_PLANNER` (default shrinking), `SARBOX_SEEDS` (default 3).
#[test]
#[ignore = "diagnosis: run with --ignored --nocapture"]
fn print_violations() {
    use sarbox_sim::experiments::mission3d::fly;
    let name = env_or("SARBOX_WORLD", "nofly_window");
    let world = World::load(worlds_dir().join(format!("{name}.ron"))).expect("bundled world");
    let planner = PlannerKind::from_name(&env_or("SARBOX_PLANNER", "shrinking")).expect("planner");
    let mut spec = Compare3dSpec::new(vec![(name.clone(), world)], env_or("SARBOX_SEEDS", "3").parse().expect("seeds"));
    spec.planners = vec![planner];
    for job in spec.jobs() {
        let r = fly(&spec, &job).expect("mission");
        println!(
            "{name} {} seed {}: {} violations, {} unreachable, {} epochs, fallbacks {}",
            planner.name(),
            job.seed,
            r.violations.len(),
            r.unreachable.len(),
            r.epochs.len(),
            r.epochs.iter().filter(|e| e.fallback.is_some()).count()
        );
        for v in r.violations.iter().take(8) {
            println!("  t {:.2} at ({:.1}, {:.1}, {:.1}): {:?}", v.t_s, v.position.x, v.position.y, v.position.z, v.kind);
        }
        for e in r.epochs.iter().filter(|e| e.fallback.is_some()).take(4) {
            println!("  fallback at t {:.1}: {:?}", e.t_s, e.fallback);
        }
    }
}
