//! Measurement runs of the 3D comparison outside the test suite (hundreds of missions), and a
//! diagnosis printout of one world's violations and fallbacks.
//!
//! ```text
//! cargo run --release -p sarbox-bench --bin measure3d                # the comparison
//! cargo run --release -p sarbox-bench --bin measure3d -- violations  # diagnosis of one world
//! ```
//! Environment (all optional):
//! - `SARBOX_WORLDS`: comma-separated bundled world names (default: every world in `worlds/`);
//! - `SARBOX_SEEDS`: seeds per (world, planner) (default 20); `SARBOX_SEED_BASE` (default 0);
//! - `SARBOX_PLANNERS`: comma-separated planner names (default: all four);
//! - `SARBOX_TUNED=1`: the paper's 2D-sweep cells per belief type — uniform prior: discount
//!   0.995, alpha 0; peaked and polygon priors: discount 0.995, alpha 10 — for every planner
//!   (only Shrinking and MCTS read them);
//! - `SARBOX_OUT`: a directory to write `summary.md`, `records.csv`, `summary.csv`, `paired.csv` into;
//! - diagnosis: `SARBOX_WORLD` (default nofly_window), `SARBOX_PLANNER` (default shrinking).

use sarbox::report;
use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PlannerOverride, run};
use sarbox_sim::world::{BeliefSpec, World};
use std::path::PathBuf;
use std::time::Instant;

fn worlds_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../worlds")
}

fn env_or(name: &str, default: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| default.to_string())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if std::env::args().nth(1).as_deref() == Some("violations") {
        return print_violations();
    }
    let mut names: Vec<String> = match std::env::var("SARBOX_WORLDS") {
        Ok(s) => s.split(',').map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect(),
        Err(_) => std::fs::read_dir(worlds_dir())?
            .filter_map(|e| e.ok())
            .filter_map(|e| e.path().file_stem().map(|s| s.to_string_lossy().into_owned()))
            .collect(),
    };
    names.sort();
    names.dedup();
    let worlds = names
        .iter()
        .map(|n| Ok((n.clone(), World::load(worlds_dir().join(format!("{n}.ron")))?)))
        .collect::<Result<Vec<_>, Box<dyn std::error::Error>>>()?;
    let mut spec = Compare3dSpec::new(worlds, env_or("SARBOX_SEEDS", "20").parse()?);
    spec.seeds.base = env_or("SARBOX_SEED_BASE", "0").parse()?;
    if let Ok(p) = std::env::var("SARBOX_PLANNERS") {
        spec.planners =
            p.split(',').map(|x| PlannerKind::from_name(x.trim()).ok_or(format!("unknown planner {x}"))).collect::<Result<_, _>>()?;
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
    let records = run(&spec, &|_| {})?;
    let wall = t0.elapsed().as_secs_f64();
    let table = spec.table(&records);
    let md = report::comparison_markdown(&table, "Planner");
    println!("{md}");
    println!(
        "wall time {wall:.1} s for {} runs on {} rayon threads (SARBOX_TUNED={})",
        records.len(),
        rayon::current_num_threads(),
        env_or("SARBOX_TUNED", "0")
    );
    if let Ok(dir) = std::env::var("SARBOX_OUT") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join("summary.md"), format!("{md}\nwall time {wall:.1} s, {} threads\n", rayon::current_num_threads()))?;
        std::fs::write(dir.join("records.csv"), report::csv::records_3d_csv(&records))?;
        std::fs::write(dir.join("summary.csv"), report::summary_csv(&table))?;
        std::fs::write(dir.join("paired.csv"), report::paired_csv(&table))?;
    }
    Ok(())
}

/// Prints the invariant violations, unreachable waypoints and fallbacks of one world's runs.
fn print_violations() -> Result<(), Box<dyn std::error::Error>> {
    let name = env_or("SARBOX_WORLD", "nofly_window");
    let world = World::load(worlds_dir().join(format!("{name}.ron")))?;
    let planner = PlannerKind::from_name(&env_or("SARBOX_PLANNER", "shrinking")).ok_or("unknown planner")?;
    let mut spec = Compare3dSpec::new(vec![(name.clone(), world)], env_or("SARBOX_SEEDS", "3").parse()?);
    spec.planners = vec![planner];
    let prepared = spec.prepare()?;
    for (i, job) in spec.job_list().iter().enumerate() {
        let r = prepared.fly(i, job)?;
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
            println!("  fallback at t {:.1}: {}", e.t_s, e.fallback.as_ref().map_or(String::new(), |f| f.to_string()));
        }
    }
    Ok(())
}
