//! The report layer on real experiments: the Markdown tables and CSV files of small 2D and 3D
//! runs (what `summary.md`, `records.csv`, `summary.csv`, `paired.csv` and `curves.csv` hold).

use sarbox::report::{self, csv};
use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::grid2d::{Compare2dSpec, SweepSpec, run};
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PlannerOverride, Run3dRecord, run as run3d};
use sarbox_sim::experiments::{Outcome, Results, Seeds};
use sarbox_sim::world::{PerceptionProfile, World};
use std::path::PathBuf;

/// Every line of a CSV has as many fields as its header (none of these files quotes a comma).
fn rectangular(csv: &str) -> bool {
    let n = csv.lines().next().map_or(0, |h| h.split(',').count());
    csv.lines().all(|l| l.split(',').count() == n)
}

fn small() -> World {
    World::load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds/small.ron")).expect("bundled small world")
}

/// The small world, Shrinking (200 iterations) and Lawnmower, 2 seeds from 7, curves kept.
fn tiny() -> Compare3dSpec {
    let mut spec = Compare3dSpec::new(vec![("small".into(), small())], 2);
    spec.planners = vec![PlannerKind::Shrinking, PlannerKind::Lawnmower];
    spec.seeds.base = 7;
    spec.keep_curves = true;
    spec.overrides = vec![PlannerOverride { iterations: Some(200), ..Default::default() }];
    spec
}

#[test]
fn the_2d_comparison_prints_a_table_per_belief_and_pooled_with_paired_rows() {
    let mut spec = Compare2dSpec { seeds: Seeds { count: 4, base: 40, shard: None }, ..Compare2dSpec::default() };
    spec.base.pomcp.iterations = 150;
    spec.scenario.epoch_limit = 30;
    let records = run(&spec, &|_| {}).unwrap();
    let t = spec.table(&records);
    let md = report::comparison_markdown(&t, "Planner");
    assert!(md.contains("### One Peak") && md.contains("### All groups pooled"), "{md}");
    assert!(md.contains("| Shrinking POMCP |") && md.contains("| Greedy |"), "{md}");
    assert!(md.contains("Paired on the same seeds (Planner − Lawnmower)"), "{md}");
    assert!(md.ends_with(report::INTERVAL_NOTE), "the table says how its intervals were made: {md}");
    let (s, p) = (report::summary_csv(&t), report::paired_csv(&t));
    assert_eq!(s.lines().count(), 1 + 16, "4 planners x (3 beliefs + pooled)");
    assert_eq!(p.lines().count(), 1 + 12, "3 planners against the lawnmower x 4 groups");
    assert!(rectangular(&s) && rectangular(&p), "{s}\n{p}");
    assert_eq!(csv::records_2d_csv(&records).lines().count(), 1 + records.len());
    let outcome = Outcome::Compare2d(Results::new(spec, records));
    let summary = report::summary_markdown(&outcome);
    assert!(summary.starts_with("Planner comparison on the 2D simulator (sarbox ") && summary.ends_with(&md), "{summary}");
    assert_eq!(
        report::records_csv(&outcome),
        csv::records_2d_csv(match &outcome {
            Outcome::Compare2d(r) => &r.records,
            _ => unreachable!(),
        })
    );
}

#[test]
fn the_sweep_prints_the_papers_layout_and_quotes_its_cell_labels() {
    let seeds = Seeds { count: 3, base: 100, shard: None };
    let mut spec = SweepSpec { discounts: vec![0.9, 0.995], alphas: vec![0.0, 10.0], seeds, ..SweepSpec::default() };
    spec.base.pomcp.iterations = 150;
    spec.scenario.epoch_limit = 30;
    let records = run(&spec, &|_| {}).unwrap();
    let table = spec.table(&records);
    let md = report::sweep::markdown(&table);
    assert!(md.contains("| DF | RA | Uniform Belief Mean | SE | One Peak Mean | SE | Three Peaks Mean | SE |"), "{md}");
    assert_eq!(md.matches("**").count(), 3 * 2 * 2, "the best mean and its SE in bold per belief: {md}");
    assert_eq!(csv::records_2d_csv(&records).lines().count(), 1 + 36);
    // A cell's label has a comma: quoted in the CSV.
    let s = report::summary_csv(&table.table);
    assert!(s.lines().nth(1).is_some_and(|l| l.starts_with("Uniform Belief,\"γ = 0.9, α = 0\",3,")), "{s}");
    let outcome = Outcome::Sweep(Results::new(spec, records));
    assert_eq!(report::summary_markdown(&outcome), md);
}

#[test]
fn the_3d_comparison_writes_consistent_tables_records_and_curves() {
    let spec = tiny();
    let records = run3d(&spec, &|_| {}).unwrap();
    let t = spec.table(&records);
    let md = report::comparison_markdown(&t, "Planner");
    assert!(
        md.contains("### small") && md.contains("| Shrinking POMCP |") && md.contains("Paired on the same seeds (Planner − Lawnmower)"),
        "{md}"
    );
    let r = csv::records_3d_csv(&records);
    assert_eq!(r.lines().count(), 5);
    assert!(rectangular(&r), "{r}");
    let (s, p) = (report::summary_csv(&t), report::paired_csv(&t));
    assert!(rectangular(&s) && rectangular(&p), "{s}\n{p}");
    let curves = report::curves_csv(&records);
    assert_eq!(curves.lines().skip(1).filter(|l| l.starts_with("small,lawnmower,7,")).count(), 121, "0..=120 s");
    let outcome = Outcome::Compare3d(Results::new(spec, records));
    let summary = report::summary_markdown(&outcome);
    assert!(
        summary.starts_with("3D closed-loop comparison (sarbox ") && summary.contains("seed 7..") && summary.ends_with(&md),
        "{summary}"
    );
    assert!(!summary.contains("Planner × perception"), "one perception model: no decomposition");
}

#[test]
fn two_perception_models_add_the_planner_perception_decomposition() {
    let mut spec = tiny();
    spec.perceptions = vec![PerceptionProfile::Strong, PerceptionProfile::OpenVocabulary];
    spec.keep_curves = false;
    let records = run3d(&spec, &|_| {}).unwrap();
    let d = spec.perception_decomposition(&records).unwrap();
    let md = report::mission3d::perception_markdown(&d);
    assert!(md.starts_with("### Planner × perception") && md.contains("| Δ planner (Shrinking POMCP − Lawnmower) |"), "{md}");
    assert!(md.contains("The paper's comparison, Shrinking POMCP · strong − Lawnmower · open-vocabulary"), "{md}");
    assert!(md.contains("| planner | strong | open-vocabulary | Δ perception (strong − open-vocabulary) |"), "{md}");
    let outcome = Outcome::Compare3d(Results::new(spec, records));
    let summary = report::summary_markdown(&outcome);
    assert!(summary.contains(" Perception: strong, open-vocabulary.") && summary.ends_with(&md), "{summary}");
}

#[test]
fn rows_with_undefined_values_say_how_many_runs_they_cover() {
    let spec = Compare3dSpec::new(vec![("a".into(), small()), ("b".into(), small())], 3);
    let records: Vec<Run3dRecord> = run3d(&tiny(), &|_| {})
        .unwrap()
        .into_iter()
        .enumerate()
        .map(|(i, mut r)| {
            r.world = if i % 2 == 0 { "a" } else { "b" }.into();
            r.accuracy = (i != 0).then_some(1.0);
            r
        })
        .collect();
    let md = report::comparison_markdown(&spec.table(&records), "Planner");
    assert!(md.contains("### All groups pooled") && md.contains("(1 of 2 runs)"), "{md}");
}
