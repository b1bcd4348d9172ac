//! The 2D experiments on the engine: job lists and sharding, identical output on 1 and 2
//! threads, shards that merge into the unsharded records, and the tables (their Markdown and
//! CSV are tested with the report layer, `tests/report.rs`).

use sarbox_planner::{PlannerKind, build_planner};
use sarbox_sim::experiments::grid2d::{
    Compare2dSpec, Grid2dSpec, PlannerFactory, Run2dRecord, SweepSpec, Tuned, run, run_with, shared_factory,
};
use sarbox_sim::experiments::{ExperimentError, Record, Results, Seeds, Shard, Spec as _, engine};
use sarbox_sim::grid2d::{BeliefKind, Scenario2d};

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap()
}

/// A small sweep: 2 x 2 cells, three beliefs, 3 seeds, 150 iterations, 30-epoch limit.
fn small_sweep() -> SweepSpec {
    let seeds = Seeds { count: 3, base: 100, shard: None };
    let mut s = SweepSpec { discounts: vec![0.9, 0.995], alphas: vec![0.0, 10.0], seeds, ..SweepSpec::default() };
    s.base.pomcp.iterations = 150;
    s.scenario.epoch_limit = 30;
    s
}

fn small_compare() -> Compare2dSpec {
    let mut s = Compare2dSpec { seeds: Seeds { count: 4, base: 40, shard: None }, ..Compare2dSpec::default() };
    s.base.pomcp.iterations = 150;
    s.scenario.epoch_limit = 30;
    s
}

fn strip(rs: &[Run2dRecord]) -> Vec<Run2dRecord> {
    rs.iter().map(Record::without_timing).collect()
}

fn records<S: Grid2dSpec>(spec: &S) -> Vec<Run2dRecord> {
    run(spec, &|_| {}).unwrap()
}

#[test]
fn job_lists_are_ordered_and_shards_partition_them() {
    let spec = SweepSpec::default();
    let all = spec.job_list();
    assert_eq!(all.len(), 3 * 3 * 3 * 30);
    assert_eq!((all[0].config.pomcp.discount, all[0].config.alpha, all[0].belief, all[0].seed), (0.8, 0.0, BeliefKind::Uniform, 0));
    assert_eq!(all[30].belief, BeliefKind::OnePeak);
    assert_eq!(all[0].arm, "γ = 0.8, α = 0");
    let mut seen = vec![0; all.len()];
    for k in 0..4 {
        let s = Shard::new(k, 4).unwrap();
        (0..all.len()).filter(|i| s.contains(*i)).for_each(|i| seen[i] += 1);
    }
    assert!(seen.iter().all(|c| *c == 1));

    let c = Compare2dSpec::default();
    let cj = c.job_list();
    assert_eq!(cj.len(), 3 * 4 * 30);
    // Same seeds for every planner and belief: paired comparisons line up.
    let seeds = |p: PlannerKind| cj.iter().filter(|j| j.config.kind == p).map(|j| (j.belief, j.seed)).collect::<Vec<_>>();
    assert_eq!(seeds(PlannerKind::Shrinking), seeds(PlannerKind::Greedy));
    // Tuned values per belief reach the config; scenario facts override the base.
    let cfg = c.config(PlannerKind::Mcts, BeliefKind::ThreePeaks);
    assert_eq!((cfg.kind, cfg.pomcp.discount, cfg.alpha), (PlannerKind::Mcts, 0.995, 10.0));
    assert_eq!(c.config(PlannerKind::Shrinking, BeliefKind::Uniform).alpha, 0.0);
    assert_eq!(cfg.p_detect, c.scenario.p_detect);
    assert_eq!(c.baseline, PlannerKind::Lawnmower, "one convention: planner − lawnmower unless told otherwise");
}

#[test]
fn bad_specs_are_errors_naming_the_field_not_panics() {
    let field = |e: ExperimentError| match e {
        ExperimentError::Spec { field, .. } => field,
        other => panic!("unexpected {other}"),
    };
    let sweep = |s: &SweepSpec| run(s, &|_| {}).unwrap_err();
    let mut s = small_sweep();
    s.seeds.shard = Some(Shard { index: 2, count: 2 });
    assert_eq!(field(sweep(&s)), "shard");
    let mut s = small_sweep();
    s.seeds.count = 0;
    assert_eq!(field(sweep(&s)), "seeds");
    let s = SweepSpec { discounts: vec![1.5], ..small_sweep() };
    assert_eq!(field(sweep(&s)), "discount");
    let mut s = small_sweep();
    s.scenario.grid.n = 0;
    assert_eq!(field(sweep(&s)), "grid.n");
    let compare = |c: &Compare2dSpec| run(c, &|_| {}).unwrap_err();
    let c = Compare2dSpec { planners: vec![], ..small_compare() };
    assert_eq!(field(compare(&c)), "planners");
    let c = Compare2dSpec { planners: vec![PlannerKind::Greedy, PlannerKind::Greedy], ..small_compare() };
    assert_eq!(field(compare(&c)), "planners");
    let mut c = small_compare();
    c.scenario.p_detect = 0.0;
    assert_eq!(field(compare(&c)), "p_detect");
}

#[test]
fn sweep_is_identical_on_one_and_two_threads_and_shards_merge() {
    let spec = small_sweep();
    let one = pool(1).install(|| records(&spec));
    let two = pool(2).install(|| records(&spec));
    assert_eq!(strip(&one), strip(&two));
    assert_eq!(one.len(), 2 * 2 * 3 * 3);
    let table = spec.table(&one);
    assert_eq!(spec.table(&strip(&one)), spec.table(&strip(&two)));
    for r in table.table.rows.iter().filter(|r| r.group != "(all)") {
        let e = table.table.summary(r, "epochs").unwrap();
        assert_eq!(e.n, 3);
        assert!(e.mean >= 0.0 && e.mean <= 30.0);
        assert_eq!(r.violations, 0, "Shrinking entered an illegal cell: {r:?}");
    }

    // Shards run separately, then merged, give the same records.
    let parts: Vec<Results<SweepSpec, Run2dRecord>> = (0..3)
        .map(|k| {
            let sh = spec.with_shard(Some(Shard::new(k, 3).unwrap()));
            let rs = pool(2).install(|| records(&sh));
            assert!(rs.iter().all(|r| r.job % 3 == k));
            Results::new(sh, rs)
        })
        .rev()
        .collect();
    let merged = engine::merge(parts).unwrap();
    assert_eq!(merged.spec, spec);
    assert_eq!(strip(&merged.records), strip(&one));

    // The numbers of the paper-style table: a best cell per belief, the lowest mean epochs.
    assert_eq!(table.cells.len(), 4);
    let best = table.best(BeliefKind::OnePeak).unwrap();
    let best_mean = table.epochs(best.0, best.1, BeliefKind::OnePeak).unwrap().mean;
    assert!(spec.cells().iter().all(|(d, a)| table.epochs(*d, *a, BeliefKind::OnePeak).unwrap().mean >= best_mean));
    assert_eq!(Tuned::from_sweep(&table).len(), 3);
}

#[test]
fn compare_is_identical_on_one_and_two_threads_with_paired_differences() {
    let spec = small_compare();
    let one = pool(1).install(|| records(&spec));
    let two = pool(2).install(|| records(&spec));
    assert_eq!(strip(&one), strip(&two));
    let t = spec.table(&one);
    assert_eq!(t.rows.len(), 4 * (3 + 1), "4 planners x 3 beliefs, plus the pooled rows");
    assert_eq!(t.paired.len(), 3 * (3 + 1), "3 planners against the lawnmower per belief and pooled");
    for r in &t.rows {
        assert_eq!(r.violations, 0, "{} entered an illegal cell on {}", r.arm, r.group);
        let ci = r.success.ci95.unwrap();
        assert!(0.0 <= ci.lo && ci.hi <= 1.0);
    }
    // Paired differences are differences of the per-seed values: planner − baseline.
    let g = BeliefKind::OnePeak.label();
    let p = t.paired_row(g, "shrinking").unwrap();
    assert_eq!(p.baseline, "lawnmower");
    let mean = |arm: &str, m: &str| t.summary(t.row(g, arm).unwrap(), m).unwrap().mean;
    let d = |m: &str| p.metrics.iter().find(|(n, _)| n == m).unwrap().1.mean_diff.unwrap();
    assert!((d("epochs") - (mean("shrinking", "epochs") - mean("lawnmower", "epochs"))).abs() < 1e-9);
    assert!((d("distance_m") - (mean("shrinking", "distance_m") - mean("lawnmower", "distance_m"))).abs() < 1e-6);

    let parts: Vec<_> = (0..2)
        .map(|k| {
            let sh = spec.with_shard(Some(Shard::new(k, 2).unwrap()));
            Results::new(sh.clone(), records(&sh))
        })
        .collect();
    assert_eq!(strip(&engine::merge(parts).unwrap().records), strip(&one));
    assert_eq!(t.groups.last().map(String::as_str), Some(sarbox_sim::experiments::table::ALL_GROUPS));
}

#[test]
fn a_custom_planner_factory_plugs_in() {
    // Every planner replaced by Greedy: rows still come out per requested kind, runs are deterministic.
    let greedy = |cfg: &sarbox_planner::PlannerConfig, g: &sarbox_planner::Grid| {
        let mut c = cfg.clone();
        c.kind = PlannerKind::Greedy;
        build_planner(&c, g)
    };
    let spec =
        Compare2dSpec { planners: vec![PlannerKind::Shrinking, PlannerKind::Mcts], baseline: PlannerKind::Shrinking, ..small_compare() };
    let rs = run_with(&spec, &greedy, &|_| {}).unwrap();
    let t = spec.table(&rs);
    let g = BeliefKind::Uniform.label();
    // Every metric but the measured planning time.
    assert_eq!(t.row(g, "shrinking").unwrap().metrics[..3], t.row(g, "mcts").unwrap().metrics[..3]);
    let p = t.paired_row(g, "mcts").unwrap();
    let d = p.metrics.iter().find(|(n, _)| n == "epochs").unwrap().1;
    assert_eq!(d.mean_diff, Some(0.0));
    assert!(!d.excludes_zero(), "identical runs are never a significant difference");
    let s = SweepSpec { beliefs: vec![BeliefKind::ThreePeaks], ..small_sweep() };
    assert_eq!(run_with(&s, &greedy, &|_| {}).unwrap().len(), 4 * 3);
    let _ = Scenario2d::paper(BeliefKind::Uniform);
}

#[test]
fn the_shared_distance_cache_changes_nothing_but_speed() {
    let sc = Scenario2d::paper(BeliefKind::ThreePeaks);
    let w = sarbox_sim::grid2d::World2d::new(&sc).unwrap();
    let shared: Box<PlannerFactory> = shared_factory();
    let spec = Compare2dSpec::default();
    for kind in [PlannerKind::Shrinking, PlannerKind::Mcts] {
        let mut cfg = spec.config(kind, BeliefKind::ThreePeaks);
        cfg.pomcp.iterations = 300;
        for seed in 0..2 {
            let mut a = build_planner(&cfg, &sc.grid).unwrap();
            let mut b = shared(&cfg, &sc.grid).unwrap();
            let ra = w.run(a.as_mut(), seed);
            let rb = w.run(b.as_mut(), seed);
            assert_eq!(ra.without_timing(), rb.without_timing(), "{kind:?} seed {seed}");
        }
    }
}

/// Never print a number the data cannot support: under an epoch cap, no epochs or steps interval
/// may reach past what a run could fly (the README once printed 95.4 ± 3.5 [88.3, 102.5] steps
/// for a one-step planner capped at 100 epochs).
#[test]
fn capped_runs_keep_epoch_and_step_intervals_within_what_a_run_can_fly() {
    let mut spec = small_compare();
    spec.scenario.epoch_limit = 8; // most runs hit the cap
    spec.seeds.count = 6;
    let recs = records(&spec);
    for r in &recs {
        // One action per epoch, but Shrinking's sequences of up to max_level.
        let per_epoch = match r.planner {
            PlannerKind::Shrinking => spec.base.max_level as u64,
            _ => 1,
        };
        assert_eq!(r.max_steps, Some(8 * per_epoch), "{:?}", r.planner);
        assert!(u64::from(r.steps) <= r.max_steps.unwrap());
    }
    let table = spec.table(&recs);
    let mut clipped = 0;
    for row in &table.rows {
        let cap_steps = recs.iter().filter(|r| r.arm == row.arm).filter_map(|r| r.max_steps).max().unwrap() as f64;
        for (name, hi) in [("epochs", 8.0), ("steps", cap_steps)] {
            let Some(ci) = table.summary(row, name).and_then(|s| s.ci95) else { continue };
            assert!(ci.hi <= hi + 1e-9 && ci.lo >= 0.0, "{} {name}: {ci:?} past [0, {hi}]", row.arm);
            clipped += usize::from(ci.hi == hi);
        }
    }
    assert!(clipped > 0, "with most runs at the cap some interval is clipped there");
    for p in &table.paired {
        for (name, d) in &p.metrics {
            if let Some(ci) = d.ci95 {
                assert!(ci.lo.is_finite() && ci.hi.is_finite(), "{name}");
            }
        }
    }
}
