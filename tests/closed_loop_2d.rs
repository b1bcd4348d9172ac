//! Closed loop on the paper's 2D surrogate: the real planners (from `build_planner`, with the
//! experiments' shared shortest-path table) fly the paper-style map over 20 seeds.
//!
//! Claims checked:
//! - on the one-peak and three-peak beliefs Shrinking POMCP needs fewer decision epochs to find
//!   the target than MCTS and than Lawnmower (means; and paired over the same seeds, where the
//!   target is the same for every planner: the mean paired difference is positive and its 95%
//!   CI excludes 0);
//! - no planner ever enters an obstacle or no-fly cell (the simulator records any such step as
//!   a violation and refuses to fly it), fails, or returns an empty plan.
//!
//! Settings: the paper's — 3000 iterations, c = sqrt 2, and the paper's best sweep cell for both
//! beliefs (discount 0.995, alpha 10; Table "Hyperparameter Sweep"); every other parameter is
//! `PlannerConfig::of(kind)`'s default. One target, epoch limit 100 (runs that hit it count 100).

use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::Seeds;
use sarbox_sim::experiments::grid2d::{Compare2dSpec, Run2dRecord, run};
use sarbox_sim::experiments::table::Comparison;
use sarbox_sim::grid2d::{BeliefKind, Scenario2d, World2d};

const SEEDS: u32 = 20;

/// The comparison with Shrinking as the baseline: every paired row is `other − shrinking`.
fn table() -> (Comparison, Vec<Run2dRecord>) {
    let spec = Compare2dSpec {
        scenario: Scenario2d::paper(BeliefKind::OnePeak),
        beliefs: vec![BeliefKind::OnePeak, BeliefKind::ThreePeaks],
        planners: PlannerKind::ALL.to_vec(),
        seeds: Seeds { count: SEEDS, base: 2024, shard: None },
        baseline: PlannerKind::Shrinking,
        ..Compare2dSpec::default()
    };
    assert_eq!(spec.base.pomcp.iterations, 3000);
    assert_eq!(spec.config(PlannerKind::Shrinking, BeliefKind::OnePeak).alpha, 10.0);
    assert_eq!(spec.config(PlannerKind::Mcts, BeliefKind::ThreePeaks).pomcp.discount, 0.995);
    let records = run(&spec, &|_| {}).expect("valid comparison spec");
    (spec.table(&records), records)
}

#[test]
fn shrinking_needs_fewer_epochs_and_no_planner_enters_a_no_fly_cell() {
    let (t, records) = table();
    println!("{}", sarbox::report::comparison_markdown(&t, "Planner"));

    // Safety: every step of every planner entered an adjacent, legal cell.
    assert_eq!(records.len(), 2 * 4 * SEEDS as usize);
    for r in &records {
        assert_eq!(r.violations, 0, "{} on {:?} seed {}: entered an illegal cell", r.planner.name(), r.belief, r.seed);
        assert!(!r.planner_stuck, "{} on {:?} seed {} failed or returned an empty plan", r.planner.name(), r.belief, r.seed);
    }

    for b in [BeliefKind::OnePeak, BeliefKind::ThreePeaks] {
        let epochs = |p: PlannerKind| t.summary(t.row(b.label(), p.name()).unwrap(), "epochs").unwrap();
        let shrinking = epochs(PlannerKind::Shrinking);
        assert_eq!(shrinking.n, SEEDS as usize);
        for other in [PlannerKind::Mcts, PlannerKind::Lawnmower] {
            let o = epochs(other);
            assert!(shrinking.mean < o.mean, "{:?}: Shrinking {:.1} epochs vs {} {:.1}", b, shrinking.mean, other.name(), o.mean);
            let p = t.paired_row(b.label(), other.name()).unwrap();
            assert_eq!(p.baseline, "shrinking");
            let d = p.metrics.iter().find(|(m, _)| m == "epochs").unwrap().1;
            assert_eq!(d.n, SEEDS as usize);
            assert!(
                d.mean_diff.is_some_and(|m| m > 0.0) && d.excludes_zero(),
                "{:?}: paired {} − Shrinking epochs {:?} [{:?}] does not show Shrinking ahead",
                b,
                other.name(),
                d.mean_diff,
                d.ci95
            );
        }
    }
}

#[test]
fn the_paper_map_is_flyable_and_every_target_is_reachable() {
    for b in BeliefKind::ALL {
        let w = World2d::new(&Scenario2d::paper(b)).unwrap();
        for seed in 0..50 {
            for c in w.sample_targets(seed) {
                assert!(w.is_legal(c));
                assert!(w.initial_belief().get(c) > 0.0);
            }
        }
    }
}
