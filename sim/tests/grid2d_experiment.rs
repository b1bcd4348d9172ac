//! The 2D experiments: statistics, job lists and sharding, identical output on 1 and 2 threads,
//! and the Markdown / CSV formatting.

use sarbox_planner::{PlannerError, PlannerKind, build_planner};
use sarbox_sim::experiments::grid2d::{
    CompareSpec, CompareTable, Summary, SweepSpec, SweepTable, Tuned, compare, compare_with, sweep, sweep_with, t95,
};
use sarbox_sim::grid2d::{BeliefKind, Scenario2d};

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap()
}

/// A small sweep: 2 x 2 cells, three beliefs, 3 seeds, 150 iterations, 30-epoch limit.
fn small_sweep() -> SweepSpec {
    let mut s = SweepSpec { discounts: vec![0.9, 0.995], alphas: vec![0.0, 10.0], seeds: 3, seed_base: 100, ..SweepSpec::default() };
    s.base.pomcp.iterations = 150;
    s.scenario.epoch_limit = 30;
    s
}

fn small_compare() -> CompareSpec {
    let mut s = CompareSpec { seeds: 4, seed_base: 40, ..CompareSpec::default() };
    s.base.pomcp.iterations = 150;
    s.scenario.epoch_limit = 30;
    s
}

#[test]
fn summary_and_t_quantiles() {
    for (df, t) in [(1, 12.706), (29, 2.045), (30, 2.042), (35, 2.030), (2000, 1.961)] {
        assert!((t95(df) - t).abs() < 1e-3, "t95({df}) = {}", t95(df));
    }
    let s = Summary::of(&[1.0, 2.0, 3.0, 4.0]);
    assert_eq!(s.n, 4);
    assert!((s.mean - 2.5).abs() < 1e-12);
    assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert!((s.se - s.sd / 2.0).abs() < 1e-12);
    assert!((s.half_width() - t95(3) * s.se).abs() < 1e-9 && (t95(3) - 3.182).abs() < 1e-3);
    let one = Summary::of(&[7.0]);
    assert_eq!((one.mean, one.se, one.ci_lo, one.ci_hi), (7.0, 0.0, 7.0, 7.0));
    let none = Summary::of(&[]);
    assert_eq!(none.n, 0);
    assert!(!none.mean.is_nan());
    assert!(Summary::of(&[1.0, 1.1, 0.9, 1.0]).excludes_zero());
    assert!(!Summary::of(&[1.0, -1.0, 0.5, -0.5]).excludes_zero());
}

#[test]
fn job_lists_are_ordered_and_shards_partition_them() {
    let spec = SweepSpec::default();
    let all = spec.all_jobs();
    assert_eq!(all.len(), 3 * 3 * 3 * 30);
    assert!(all.iter().enumerate().all(|(k, j)| j.index == k));
    assert_eq!(spec.jobs(), all);
    assert_eq!((all[0].discount, all[0].alpha, all[0].belief, all[0].seed), (0.8, 0.0, BeliefKind::Uniform, 0));
    assert_eq!(all[30].belief, BeliefKind::OnePeak);
    let mut union = Vec::new();
    for k in 0..4 {
        let sh = SweepSpec { shard: Some((k, 4)), ..spec.clone() }.jobs();
        assert!(sh.iter().all(|j| j.index % 4 == k));
        union.extend(sh);
    }
    union.sort_by_key(|j| j.index);
    assert_eq!(union, all);

    let c = CompareSpec::default();
    let cj = c.all_jobs();
    assert_eq!(cj.len(), 3 * 4 * 30);
    // Same seeds for every planner and belief: paired comparisons line up.
    let seeds = |p: PlannerKind| cj.iter().filter(|j| j.planner == p).map(|j| (j.belief, j.seed)).collect::<Vec<_>>();
    assert_eq!(seeds(PlannerKind::Shrinking), seeds(PlannerKind::Greedy));
    // Tuned values per belief reach the config; scenario facts override the base.
    let cfg = c.config(PlannerKind::Mcts, BeliefKind::ThreePeaks);
    assert_eq!((cfg.kind, cfg.pomcp.discount, cfg.alpha), (PlannerKind::Mcts, 0.995, 10.0));
    assert_eq!(c.config(PlannerKind::Shrinking, BeliefKind::Uniform).alpha, 0.0);
    assert_eq!(cfg.p_detect, c.scenario.p_detect);
}

#[test]
fn bad_specs_are_errors_not_panics() {
    let name = |e: PlannerError| match e {
        PlannerError::Param { name, .. } => name,
        other => panic!("unexpected {other}"),
    };
    let s = SweepSpec { shard: Some((2, 2)), ..small_sweep() };
    assert_eq!(name(sweep(&s).unwrap_err()), "shard");
    let s = SweepSpec { seeds: 0, ..small_sweep() };
    assert_eq!(name(sweep(&s).unwrap_err()), "seeds");
    let s = SweepSpec { discounts: vec![1.5], ..small_sweep() };
    assert_eq!(name(sweep(&s).unwrap_err()), "discount");
    let mut s = small_sweep();
    s.scenario.grid.n = 0;
    assert_eq!(name(sweep(&s).unwrap_err()), "grid.n");
    let c = CompareSpec { planners: vec![], ..small_compare() };
    assert_eq!(name(compare(&c).unwrap_err()), "planners");
    let mut c = small_compare();
    c.scenario.p_detect = 0.0;
    assert_eq!(name(compare(&c).unwrap_err()), "p_detect");
}

#[test]
fn sweep_is_identical_on_one_and_two_threads_and_shards_merge() {
    let spec = small_sweep();
    let one = pool(1).install(|| sweep(&spec)).unwrap();
    let two = pool(2).install(|| sweep(&spec)).unwrap();
    assert_eq!(one.without_timing(), two.without_timing());
    assert_eq!(one.to_markdown(), two.to_markdown());
    assert_eq!(one.to_csv(), two.to_csv());
    assert_eq!(one.records.len(), 2 * 2 * 3 * 3);
    assert_eq!(one.rows.len(), 2 * 2 * 3);
    for r in &one.rows {
        assert_eq!(r.epochs.n, 3);
        assert!(r.epochs.mean >= 0.0 && r.epochs.mean <= 30.0);
        assert_eq!(r.violations, 0, "Shrinking entered an illegal cell: {r:?}");
    }

    // Shards run separately, then merged, give the same table.
    let mut recs = Vec::new();
    for k in 0..3 {
        let sh = SweepSpec { shard: Some((k, 3)), ..spec.clone() };
        let t = pool(2).install(|| sweep(&sh)).unwrap();
        assert!(t.records.iter().all(|r| r.job % 3 == k));
        recs.extend(t.records);
    }
    recs.reverse();
    let merged = SweepTable::from_records(&spec, recs);
    assert_eq!(merged.without_timing(), one.without_timing());

    // The paper-style Markdown table: DF, RA, Mean/SE per belief, best in bold.
    let md = one.to_markdown();
    assert!(md.contains("| DF | RA | Uniform Belief Mean | SE | One Peak Mean | SE | Three Peaks Mean | SE |"), "{md}");
    assert_eq!(md.matches("**").count(), 3 * 2 * 2, "{md}");
    let csv = one.to_csv();
    assert_eq!(csv.lines().count(), 1 + 12);
    assert!(csv.starts_with("discount,alpha,belief,n,epochs_mean,epochs_se"));
    assert_eq!(one.records_csv().lines().count(), 1 + 36);
    let best = one.best(BeliefKind::OnePeak).unwrap();
    assert!(one.rows.iter().filter(|r| r.belief == BeliefKind::OnePeak).all(|r| r.epochs.mean >= best.epochs.mean));
    assert_eq!(Tuned::from_sweep(&one).len(), 3);
}

#[test]
fn compare_is_identical_on_one_and_two_threads_with_paired_differences() {
    let spec = small_compare();
    let one = pool(1).install(|| compare(&spec)).unwrap();
    let two = pool(2).install(|| compare(&spec)).unwrap();
    assert_eq!(one.without_timing(), two.without_timing());
    assert_eq!(one.rows.len(), 4 * 3);
    assert_eq!(one.paired.len(), 3 * 3);
    for r in &one.rows {
        assert_eq!(r.violations, 0, "{} entered an illegal cell on {:?}", r.planner.name(), r.belief);
        assert!((0.0..=1.0).contains(&r.success_rate));
        assert!(r.planning_time_s.mean >= 0.0);
    }
    // Paired differences are differences of the per-seed values.
    let p = one.paired_row(PlannerKind::Lawnmower, BeliefKind::OnePeak).unwrap();
    let a = one.row(PlannerKind::Lawnmower, BeliefKind::OnePeak).unwrap();
    let b = one.row(PlannerKind::Shrinking, BeliefKind::OnePeak).unwrap();
    assert_eq!(p.reference, PlannerKind::Shrinking);
    assert!((p.epochs.mean - (a.epochs.mean - b.epochs.mean)).abs() < 1e-9);
    assert!((p.distance_m.mean - (a.distance_m.mean - b.distance_m.mean)).abs() < 1e-6);

    let mut recs = Vec::new();
    for k in 0..2 {
        let sh = CompareSpec { shard: Some((k, 2)), ..spec.clone() };
        recs.extend(compare(&sh).unwrap().records);
    }
    assert_eq!(CompareTable::from_records(&spec, recs).without_timing(), one.without_timing());

    let md = one.to_markdown();
    assert!(md.contains("### One Peak"), "{md}");
    assert!(md.contains("| shrinking |") && md.contains("| greedy |"), "{md}");
    assert!(md.contains("Paired differences (planner − shrinking"), "{md}");
    assert_eq!(one.to_csv().lines().count(), 1 + 12);
    assert_eq!(one.paired_csv().lines().count(), 1 + 9);
}

#[test]
fn a_custom_planner_factory_plugs_in() {
    // Every planner replaced by Greedy: rows still come out per requested kind, runs are deterministic.
    let greedy = |cfg: &sarbox_planner::PlannerConfig, g: &sarbox_planner::Grid| {
        let mut c = cfg.clone();
        c.kind = PlannerKind::Greedy;
        build_planner(&c, g)
    };
    let spec = CompareSpec { planners: vec![PlannerKind::Shrinking, PlannerKind::Mcts], ..small_compare() };
    let t = compare_with(&spec, &greedy).unwrap();
    let a = t.row(PlannerKind::Shrinking, BeliefKind::Uniform).unwrap();
    let b = t.row(PlannerKind::Mcts, BeliefKind::Uniform).unwrap();
    assert_eq!(a.epochs, b.epochs);
    let p = t.paired_row(PlannerKind::Mcts, BeliefKind::Uniform).unwrap();
    assert_eq!(p.epochs.mean, 0.0);
    let s = SweepSpec { beliefs: vec![BeliefKind::ThreePeaks], ..small_sweep() };
    let t = sweep_with(&s, &greedy).unwrap();
    assert_eq!(t.rows.len(), 4);
    let _ = Scenario2d::paper(BeliefKind::Uniform);
}

#[test]
fn the_shared_distance_table_changes_nothing_but_speed() {
    let sc = Scenario2d::paper(BeliefKind::ThreePeaks);
    let w = sarbox_sim::grid2d::World2d::new(&sc).unwrap();
    let shared = sarbox_sim::experiments::grid2d::shared_factory(&sc).unwrap();
    let spec = CompareSpec::default();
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
