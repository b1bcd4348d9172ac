//! Golden test: a fixed set of 2D and 3D runs, every planner, hashed over their metrics and
//! trajectories; the hashes are checked in at `tests/golden/hash.txt`.
//!
//! When this test fails, behaviour changed. If the change is intended (a planner, the
//! simulator or a default changed on purpose), review which runs moved (the failure lists
//! them), then re-bless and commit the new file with the change:
//!
//! ```text
//! SARBOX_BLESS=1 cargo test --test golden
//! git diff tests/golden/hash.txt
//! ```
//!
//! Hashes are FNV-1a over each run's serde form (`Run2d::fingerprint` for 2D,
//! `MissionReport::fingerprint` for 3D: every field the record serialises, f64s exactly);
//! wall-clock fields (`timing`, `PlanStats::time_s`, `Run2d::planner_time_s`) are cleared
//! first. See docs/determinism.md.

use rayon::prelude::*;
use sarbox_planner::{PlannerConfig, PlannerKind, build_planner};
use sarbox_sim::grid2d::{BeliefKind, Scenario2d, run_2d};
use sarbox_sim::mission::{MissionOptions, run_world};
use sarbox_sim::world::World;
use sarbox_sim::world::random::{RandSize, random_world};
use std::path::PathBuf;

const SMALL: &str = include_str!("../worlds/small.ron");
const MOVING: &str = include_str!("../worlds/moving.ron");
/// Seed of the random world in the golden set.
const RANDOM_WORLD_SEED: u64 = 42;

/// One golden run.
#[derive(Clone, Debug)]
enum Case {
    TwoD { kind: PlannerKind, belief: BeliefKind, seed: u64 },
    ThreeD { kind: PlannerKind, world: &'static str, seed: u64 },
}

impl Case {
    fn name(&self) -> String {
        match self {
            Case::TwoD { kind, belief, seed } => format!("2d/{}/{}/seed{seed}", kind.name(), belief.name()),
            Case::ThreeD { kind, world, seed } => format!("3d/{}/{world}/seed{seed}", kind.name()),
        }
    }
    fn run(&self) -> u64 {
        match self {
            Case::TwoD { kind, belief, seed } => {
                let mut cfg = PlannerConfig::of(*kind);
                cfg.pomcp.iterations = 500;
                let sc = Scenario2d::paper(*belief);
                let mut p = build_planner(&cfg, &sc.grid).expect("planner");
                run_2d(&sc, p.as_mut(), *seed).expect("2d run").fingerprint()
            }
            Case::ThreeD { kind, world, seed } => {
                let w = match *world {
                    "small" => World::from_str(SMALL, "small.ron").expect("small.ron"),
                    "moving" => World::from_str(MOVING, "moving.ron").expect("moving.ron"),
                    _ => random_world(RANDOM_WORLD_SEED, RandSize::Small),
                };
                let r = run_world(&w, Some(*kind), &MissionOptions { seed: *seed, ..MissionOptions::default() }).expect("3d run");
                r.fingerprint()
            }
        }
    }
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for kind in PlannerKind::ALL {
        for belief in BeliefKind::ALL {
            for seed in [1, 2] {
                v.push(Case::TwoD { kind, belief, seed });
            }
        }
        for seed in [1, 2] {
            v.push(Case::ThreeD { kind, world: "small", seed });
        }
        v.push(Case::ThreeD { kind, world: "random42", seed: 1 });
        v.push(Case::ThreeD { kind, world: "moving", seed: 1 });
    }
    v
}

fn run_all() -> Vec<(String, u64)> {
    cases().par_iter().map(|c| (c.name(), c.run())).collect()
}

fn render(runs: &[(String, u64)]) -> String {
    let mut s = String::from(
        "# Golden hashes of tests/golden.rs (FNV-1a over each run's serde form, timing cleared).\n\
         # Regenerate on purpose with: SARBOX_BLESS=1 cargo test --test golden\n",
    );
    for (name, h) in runs {
        s.push_str(&format!("{name} {h:016x}\n"));
    }
    s
}

fn hash_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/hash.txt")
}

#[test]
fn golden_hashes_match() {
    let runs = run_all();
    let path = hash_file();
    if std::env::var_os("SARBOX_BLESS").is_some_and(|v| v != "0") {
        std::fs::write(&path, render(&runs)).expect("write hash file");
        eprintln!("blessed {} runs into {}", runs.len(), path.display());
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let want: Vec<(&str, &str)> =
        text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()).filter_map(|l| l.split_once(' ')).collect();
    let mut diffs = Vec::new();
    for (name, h) in &runs {
        let got = format!("{h:016x}");
        match want.iter().find(|(n, _)| n == name) {
            Some((_, w)) if *w == got => {}
            Some((_, w)) => diffs.push(format!("  {name}: expected {w}, got {got}")),
            None => diffs.push(format!("  {name}: not in the file (got {got})")),
        }
    }
    for (n, _) in &want {
        if !runs.iter().any(|(m, _)| m == n) {
            diffs.push(format!("  {n}: in the file but no longer run"));
        }
    }
    assert!(
        diffs.is_empty(),
        "behaviour changed: {} of {} golden runs differ from {}:\n{}\n\n\
         If this change is intended, review it (which planners/worlds moved, and why), then run\n\
         \n    SARBOX_BLESS=1 cargo test --test golden\n\n\
         and commit tests/golden/hash.txt together with the change. If it is not intended, a\n\
         run stopped being a function of (world, planner config, seed): see docs/determinism.md.",
        diffs.len(),
        runs.len(),
        path.display(),
        diffs.join("\n")
    );
}

#[test]
fn runs_are_identical_twice_and_on_one_or_two_threads() {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    // A subset keeps this test quick: every planner, 2D and 3D.
    let subset: Vec<Case> = cases()
        .into_iter()
        .filter(|c| matches!(c, Case::TwoD { seed: 1, belief: BeliefKind::ThreePeaks, .. } | Case::ThreeD { seed: 1, .. }))
        .collect();
    let go = |pool: &rayon::ThreadPool| pool.install(|| subset.par_iter().map(|c| (c.name(), c.run())).collect::<Vec<_>>());
    let a = go(&one);
    let b = go(&two);
    let c = go(&two);
    assert_eq!(a, b, "1 vs 2 threads");
    assert_eq!(b, c, "same inputs twice");
    // Full reports too, not only their hashes (timing zeroed).
    let w = World::from_str(SMALL, "small.ron").unwrap();
    let opts = MissionOptions { seed: 3, ..MissionOptions::default() };
    let r1 = run_world(&w, Some(PlannerKind::Shrinking), &opts).unwrap().without_timing();
    let r2 = two.install(|| run_world(&w, Some(PlannerKind::Shrinking), &opts).unwrap()).without_timing();
    assert_eq!(r1, r2);
    let sc = Scenario2d::paper(BeliefKind::OnePeak);
    let mut p1 = build_planner(&PlannerConfig::of(PlannerKind::Shrinking), &sc.grid).unwrap();
    let mut p2 = build_planner(&PlannerConfig::of(PlannerKind::Shrinking), &sc.grid).unwrap();
    assert_eq!(run_2d(&sc, p1.as_mut(), 9).unwrap().without_timing(), run_2d(&sc, p2.as_mut(), 9).unwrap().without_timing());
}
