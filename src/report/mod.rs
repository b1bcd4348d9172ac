//! The report layer: every table, CSV file and sentence of an experiment folder, made from the
//! values the sim crate computes (records, [`Comparison`]s of summaries and paired
//! differences, break-evens, the perception decomposition). The sim crate runs experiments and
//! does the statistics; this module only formats them, so each number is computed once and
//! every output shows the same one.
//!
//! | module | what it writes |
//! |---|---|
//! | [`cells`] | one table cell: a summary, a success rate, a paired difference; an arm's shown name |
//! | [`table`] | a [`Comparison`] as Markdown (per group, then the paired differences) |
//! | [`csv`] | `records.csv`, `summary.csv`, `paired.csv`, `curves.csv` from serde rows |
//! | [`sweep`] | the sweep in the paper's layout |
//! | [`mission3d`] | the 3D comparison's heading and its planner × perception decomposition |
//! | [`frontier`] | the latency frontier's tables and break-even sentences |
//!
//! [`Comparison`]: sarbox_sim::experiments::Comparison

pub mod cells;
pub mod csv;
pub mod frontier;
pub mod mission3d;
pub mod sweep;
pub mod table;

pub use cells::{INTERVAL_NOTE, arm_display, fmt_paired, fmt_proportion, fmt_summary};
pub use csv::{curves_csv, paired_csv, records_csv, summary_csv};
pub use table::markdown as comparison_markdown;

use sarbox_sim::experiments::Outcome;

/// `summary.md` of an outcome (what the CLI prints): the sweep in the paper's layout, a
/// comparison's heading and table, the frontier's tables and break-evens.
pub fn summary_markdown(outcome: &Outcome) -> String {
    match outcome {
        Outcome::Sweep(r) => sweep::markdown(&r.spec.table(&r.records)),
        Outcome::Compare2d(r) => format!(
            "Planner comparison on the 2D simulator (sarbox {}, {} seed(s) per planner and group): epochs to find all targets count limit-hit runs as {}.\n\n{}",
            r.version,
            r.spec.seeds.count,
            r.spec.scenario.epoch_limit,
            table::markdown(&r.spec.table(&r.records), "Planner")
        ),
        Outcome::Compare3d(r) => mission3d::markdown(r),
        Outcome::Frontier(r) => frontier::markdown(r),
    }
}
