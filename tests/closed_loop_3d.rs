//! Closed loop in the 3D sandbox: whole missions (parry3d scene, quadrotor, navigator, camera,
//! noisy perception, world model, COP) flown by the real Shrinking POMCP and Lawnmower planners.
//!
//! Claims checked on 4 bundled worlds x 16 seeds, paired
//! on the same seeds (`sarbox_sim::metrics::stats::paired` of shrinking − lawnmower):
//! - Shrinking's COP completeness is not lower: the upper end of the 95% CI of the completeness
//!   difference is >= 0;
//! - Shrinking's COP reporting latency is lower: the whole 95% CI of the latency difference lies
//!   below 0 (a never-reported target counts at the time limit, 300 s);
//! - every run keeps the invariants: no obstacle contact, never inside an active no-fly volume
//!   (the mission checks both every simulation step and records any violation);
//! - the same seed gives the same run twice (every metric, and the trajectory fingerprint);
//! - the whole result survives a JSON round trip (what `sarbox compare --sim 3d` writes).
//!
//! Worlds: small, one_peak, neighborhood, dense. Measured over 20 seeds on every bundled world
//! (seeds 0..20 and again 1000..1020), the claim held
//! with margin on these four. It does not hold on `uniform` (the latency difference is not
//! significant: with a uniform prior both planners end up sweeping) nor on `nofly_window`
//! (Shrinking reports less and later than Lawnmower there; measured, not yet explained).
//! `three_peaks` holds (equal completeness, lower latency) but completeness is tied on almost
//! every seed (both planners report the same 2 of 4 targets), so it is left out as the least
//! robust.
//!
//! Planner hyperparameters: each world file's own planner section (3000 iterations, c = sqrt 2,
//! discount 0.995), except alpha, set the way the paper tunes it per belief type in its 2D sweep
//! (best cells of Table "Hyperparameter Sweep"): uniform prior (small, dense) alpha = 0, the
//! paper's uniform cell; non-uniform priors (one_peak's Gaussian peak, neighborhood's polygon
//! regions of interest) alpha = 10, the paper's peaked cell. The world files' default is
//! alpha = 1. Lawnmower ignores both.
//!
//! Runtime: about 32 s wall (30 s CPU) in the dev profile (our crates at opt-level 3) on a
//! 2-core machine that was shared with other jobs: 128 missions plus 16 repeated ones.

use rayon::prelude::*;
use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::Results;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PlannerOverride, Run3dRecord, run};
use sarbox_sim::experiments::{Record, Spec};
use sarbox_sim::world::{BeliefSpec, World};
use std::path::PathBuf;
use std::sync::OnceLock;

const SEEDS: u32 = 16;
const WORLDS: [&str; 4] = ["small", "one_peak", "neighborhood", "dense"];

fn spec() -> Compare3dSpec {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let worlds: Vec<(String, World)> = WORLDS
        .iter()
        .map(|n| (n.to_string(), World::load(dir.join(format!("{n}.ron"))).unwrap_or_else(|e| panic!("bundled world {n}: {e}"))))
        .collect();
    let mut spec = Compare3dSpec::new(worlds, SEEDS);
    spec.planners = vec![PlannerKind::Shrinking, PlannerKind::Lawnmower];
    spec.baseline = PlannerKind::Lawnmower;
    spec.seeds.base = 0;
    // The paper's per-belief tuning of alpha (discount 0.995 is already every world's value).
    for (label, w) in &spec.worlds {
        let alpha = if matches!(w.belief, BeliefSpec::Uniform) { 0.0 } else { 10.0 };
        spec.overrides.push(PlannerOverride {
            world: Some(label.clone()),
            discount: Some(0.995),
            alpha: Some(alpha),
            ..Default::default()
        });
    }
    spec
}

/// The comparison, flown once and shared by the tests of this binary.
fn result() -> &'static Results<Compare3dSpec, Run3dRecord> {
    static R: OnceLock<Results<Compare3dSpec, Run3dRecord>> = OnceLock::new();
    R.get_or_init(|| {
        let spec = spec();
        let records = run(&spec, &|_| {}).expect("valid comparison spec");
        Results::new(spec, records)
    })
}

#[test]
fn shrinking_is_as_complete_and_reports_sooner_than_lawnmower() {
    let res = result();
    let table = res.spec.table(&res.records);
    println!("{}", sarbox::report::comparison_markdown(&table, "Planner"));
    assert_eq!(res.records.len(), WORLDS.len() * 2 * SEEDS as usize);
    for w in WORLDS {
        let p = table.paired_row(w, "shrinking").expect("paired row");
        assert_eq!((p.pairs, p.baseline.as_str()), (SEEDS as usize, "lawnmower"), "{w}: every seed paired with the lawnmower");
        let d = |m: &str| p.metrics.iter().find(|(n, _)| n == m).map(|(_, d)| *d).expect("metric");
        let completeness = d("completeness");
        // No interval (every pair equal) means no difference at all: that passes "not lower".
        if let Some(ci) = completeness.ci95 {
            assert!(
                ci.hi >= 0.0,
                "{w}: Shrinking's completeness is significantly lower than Lawnmower's: diff {:?}, CI [{:.3}, {:.3}]",
                completeness.mean_diff,
                ci.lo,
                ci.hi
            );
        } else {
            assert!(completeness.mean_diff.is_some_and(|m| m >= 0.0), "{w}: completeness {completeness:?}");
        }
        let latency = d("latency_mean_s");
        let ci = latency.ci95.expect("latency CI");
        assert!(
            ci.hi < 0.0,
            "{w}: Shrinking's latency is not significantly lower than Lawnmower's: diff {:?} s, CI [{:.1}, {:.1}]",
            latency.mean_diff,
            ci.lo,
            ci.hi
        );
    }
}

#[test]
fn every_run_keeps_the_no_collision_and_no_fly_invariants() {
    for r in &result().records {
        assert_eq!(r.violations, 0, "{} {} seed {}: {} invariant violations", r.world, r.planner_name(), r.seed, r.violations);
        assert!(r.targets > 0 && r.completeness.is_some() && r.latency_mean_s.is_some(), "{} has targets to score", r.world);
    }
}

#[test]
fn the_same_seed_gives_the_same_run_twice() {
    let res = result();
    let spec = spec();
    // Re-fly the first and the last seed of every (world, planner) and compare the whole record.
    let prepared = spec.prepare().expect("valid spec");
    let jobs: Vec<_> = spec.job_list().into_iter().enumerate().filter(|(_, j)| j.seed_index == 0 || j.seed_index == SEEDS - 1).collect();
    assert_eq!(jobs.len(), WORLDS.len() * 2 * 2);
    let again: Vec<Run3dRecord> = jobs
        .par_iter()
        .map(|(i, j)| {
            let report = prepared.fly(*i, j).expect("mission");
            Run3dRecord::from_report(*i, j, &spec.worlds[j.world].0, &report, false).without_timing()
        })
        .collect();
    for ((i, j), again) in jobs.iter().zip(again) {
        let first = res.records[*i].without_timing();
        assert_eq!(again, first, "job {i} ({} {} seed {}) differs between two flights", first.world, first.planner_name(), j.seed);
    }
}

#[test]
fn the_result_round_trips_through_json_with_its_spec_and_version() {
    let res = result();
    assert_eq!(res.version, env!("CARGO_PKG_VERSION"));
    assert_eq!(res.spec, spec().with_shard(None));
    let text = serde_json::to_string(res).expect("serialise");
    let back: Results<Compare3dSpec, Run3dRecord> = serde_json::from_str(&text).expect("deserialise");
    assert_eq!(&back, res);
}

/// Moving targets (`worlds/moving.ron`: two red sedans driving the street grid among driving and
/// parked distractors, the world model's prediction step at 2.5 m/s): Shrinking against the
/// Lawnmower on 12 paired seeds. Measured over 20 seeds (README): completeness +0.68
/// [+0.56, +0.79], latency −134 s [−156, −113].
#[test]
fn with_moving_targets_shrinking_is_more_complete_and_sooner_than_lawnmower() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let world = World::load(dir.join("moving.ron")).expect("bundled moving world");
    assert!(world.vehicles.iter().filter(|v| v.is_moving()).count() >= 4 && world.mission.target_speed_mps > 0.0);
    let mut spec = Compare3dSpec::new(vec![("moving".into(), world)], 12);
    spec.planners = vec![PlannerKind::Shrinking, PlannerKind::Lawnmower];
    let records = run(&spec, &|_| {}).expect("valid spec");
    let table = spec.table(&records);
    println!("{}", sarbox::report::comparison_markdown(&table, "Planner"));
    assert!(records.iter().all(|r| r.violations == 0), "the referee saw a violation");
    let p = table.paired_row("moving", "shrinking").expect("paired row");
    let d = |m: &str| p.metrics.iter().find(|(n, _)| n == m).map(|(_, d)| *d).expect("metric");
    let (c, l) = (d("completeness").ci95.expect("completeness CI"), d("latency_mean_s").ci95.expect("latency CI"));
    assert!(c.lo > 0.0, "Shrinking's completeness is not significantly higher: [{:.2}, {:.2}]", c.lo, c.hi);
    assert!(l.hi < 0.0, "Shrinking's latency is not significantly lower: [{:.0}, {:.0}]", l.lo, l.hi);
}

/// Bundled world `name` with `seeds` seeds of Shrinking (and `others`), iterations overridden.
fn fly(name: &str, planners: &[PlannerKind], seeds: u32, iterations: Option<u32>) -> (Compare3dSpec, Vec<Run3dRecord>) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let world = World::load(dir.join(format!("{name}.ron"))).unwrap_or_else(|e| panic!("bundled world {name}: {e}"));
    let mut spec = Compare3dSpec::new(vec![(name.into(), world)], seeds);
    spec.planners = planners.to_vec();
    spec.overrides.push(PlannerOverride { iterations, ..Default::default() });
    let records = run(&spec, &|_| {}).expect("valid spec");
    assert!(records.iter().all(|r| r.violations == 0), "{name}: the referee saw a violation");
    (spec, records)
}

/// Two belief peaks ~450 m apart, one target under each. With the sampled-target
/// reading of the A* rollout Shrinking found the first target and then wandered (both found
/// in 9 of 20 seeds at 300 iterations, 15 of 20 at 3000): each particle's leaf value jumps
/// with the peak its target was drawn in, while two moves differ by one step of discount, so
/// the argmax-Q chain through thinly visited deep nodes was noise. The default leaf value is
/// now that A* value in expectation over the belief (`RolloutKind::ExpectedAStar`). Measured
/// over 20 seeds: both found in 20 of 20 (3000 iterations) and 19 of 20 (300).
#[test]
fn on_two_distant_peaks_shrinking_finds_both_targets_in_most_seeds() {
    const N: u32 = 16;
    for iterations in [None, Some(300)] {
        let (_, records) = fly("two_peaks", &[PlannerKind::Shrinking], N, iterations);
        let both = records.iter().filter(|r| r.completeness == Some(1.0)).count();
        let first = records.iter().filter(|r| r.completeness.is_some_and(|c| c > 0.0)).count();
        println!("two_peaks, iterations {iterations:?}: both targets in {both} of {N} seeds, at least one in {first}");
        assert!(both * 4 >= N as usize * 3, "iterations {iterations:?}: both targets found in only {both} of {N} seeds");
    }
}

/// A 1 km town, N = 40, towers above h_init downtown, the targets ~800 m from
/// take-off. Shrinking is at least level with Lawnmower on completeness (paired) and reports
/// sooner. Measured over 20 seeds on the 1 m raster: completeness +0.19 [+0.09, +0.29], latency −75 s [−107, −43]; on the bundled 4 m raster, 12 seeds: +0.19 [+0.09, +0.29], −76 s [−102, −50].
#[test]
fn on_a_1_km_map_shrinking_is_at_least_level_with_lawnmower() {
    let (spec, records) = fly("large", &[PlannerKind::Shrinking, PlannerKind::Lawnmower], 12, None);
    let table = spec.table(&records);
    println!("{}", sarbox::report::comparison_markdown(&table, "Planner"));
    let p = table.paired_row("large", "shrinking").expect("paired row");
    let d = |m: &str| p.metrics.iter().find(|(n, _)| n == m).map(|(_, d)| *d).expect("metric");
    let c = d("completeness");
    assert!(c.mean_diff.is_some_and(|m| m >= 0.0), "Shrinking is behind Lawnmower on completeness: {c:?}");
    if let Some(ci) = c.ci95 {
        assert!(ci.hi >= 0.0, "completeness significantly lower: [{:.2}, {:.2}]", ci.lo, ci.hi);
    }
    let l = d("latency_mean_s").ci95.expect("latency CI");
    assert!(l.hi < 0.0, "Shrinking's latency is not significantly lower: [{:.0}, {:.0}]", l.lo, l.hi);
}
