//! Closed loop on the paper's 2D surrogate: the real planners (from `build_planner`, with the
//! experiments' shared shortest-path table) fly the paper-style map over 20 seeds.
//!
//! Claims checked (issue 2, "Tests"):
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
use sarbox_sim::experiments::grid2d::{CompareSpec, CompareTable, compare};
use sarbox_sim::grid2d::{BeliefKind, Scenario2d, World2d};

const SEEDS: u32 = 20;

fn table() -> CompareTable {
    let spec = CompareSpec {
        scenario: Scenario2d::paper(BeliefKind::OnePeak),
        beliefs: vec![BeliefKind::OnePeak, BeliefKind::ThreePeaks],
        planners: PlannerKind::ALL.to_vec(),
        seeds: SEEDS,
        seed_base: 2024,
        ..CompareSpec::default()
    };
    assert_eq!(spec.base.pomcp.iterations, 3000);
    assert_eq!(spec.config(PlannerKind::Shrinking, BeliefKind::OnePeak).alpha, 10.0);
    assert_eq!(spec.config(PlannerKind::Mcts, BeliefKind::ThreePeaks).pomcp.discount, 0.995);
    compare(&spec).expect("valid comparison spec")
}

#[test]
fn shrinking_needs_fewer_epochs_and_no_planner_enters_a_no_fly_cell() {
    let t = table();
    println!("{}", t.to_markdown());

    // Safety: every step of every planner entered an adjacent, legal cell.
    assert_eq!(t.records.len(), 2 * 4 * SEEDS as usize);
    for r in &t.records {
        assert_eq!(r.violations, 0, "{} on {:?} seed {}: entered an illegal cell", r.planner.name(), r.belief, r.seed);
        assert!(!r.planner_stuck, "{} on {:?} seed {} failed or returned an empty plan", r.planner.name(), r.belief, r.seed);
    }

    for b in [BeliefKind::OnePeak, BeliefKind::ThreePeaks] {
        let shrinking = t.row(PlannerKind::Shrinking, b).unwrap();
        assert_eq!(shrinking.epochs.n, SEEDS as usize);
        for other in [PlannerKind::Mcts, PlannerKind::Lawnmower] {
            let o = t.row(other, b).unwrap();
            assert!(
                shrinking.epochs.mean < o.epochs.mean,
                "{:?}: Shrinking {:.1} epochs vs {} {:.1}",
                b,
                shrinking.epochs.mean,
                other.name(),
                o.epochs.mean
            );
            let d = t.paired_row(other, b).unwrap();
            assert_eq!(d.epochs.n, SEEDS as usize);
            assert!(
                d.epochs.mean > 0.0 && d.epochs.excludes_zero(),
                "{:?}: paired {} - Shrinking epochs {:.1} [{:.1}, {:.1}] does not show Shrinking ahead",
                b,
                other.name(),
                d.epochs.mean,
                d.epochs.ci_lo,
                d.epochs.ci_hi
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
