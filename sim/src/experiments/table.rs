//! One comparison table for every experiment: per group (belief or world) and arm (planner,
//! or hyperparameter cell), a [`Summary`] of every metric and the success [`Proportion`];
//! paired differences `arm − baseline` on the same seeds.
//!
//! The experiment kinds supply only their records ([`Comparable`]) and metric lists
//! ([`MetricDef`]); grouping, statistics and pairing are written here once. The table holds
//! numbers only: its Markdown and CSV are written by the report layer of the `sarbox` crate.

use crate::metrics::stats::{Bounds, Paired, Proportion, Summary, paired_bounded};
use serde::{Deserialize, Serialize};

/// Group label of the pooled rows (every group together).
pub const ALL_GROUPS: &str = "(all)";

/// Whether larger or smaller values of a metric are better.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Better {
    /// Larger is better (completeness, accuracy).
    Higher,
    /// Smaller is better (latency, epochs).
    Lower,
    /// Neither (a cost shown for context, such as flight distance).
    Neither,
}

/// One metric of an experiment's records.
pub struct MetricDef<R> {
    /// snake_case name (CSV columns).
    pub name: &'static str,
    /// Label with unit (tables and figure axes).
    pub label: &'static str,
    /// The range the values lie in.
    pub bounds: Bounds,
    /// Which direction is better.
    pub better: Better,
    /// Decimals shown in tables.
    pub precision: usize,
    /// Shown in the Markdown table (all metrics are in the CSVs).
    pub show: bool,
    /// Compared pairwise against the baseline.
    pub paired: bool,
    /// A wall-clock measurement (not deterministic; zeroed by `without_timing`).
    pub measured: bool,
    /// The run's value (None = undefined for this run, e.g. accuracy without reports).
    pub value: fn(&R) -> Option<f64>,
    /// The largest value this run could have had, when the metric's range depends on the run
    /// (moves flown under an epoch cap): a row's intervals stay in [0, its runs' largest].
    pub upper: Option<fn(&R) -> Option<f64>>,
}

// Every field is Copy (a fn pointer, not an R), whatever R is.
impl<R> Clone for MetricDef<R> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<R> Copy for MetricDef<R> {}

impl<R> MetricDef<R> {
    /// A deterministic metric: `name`, `label`, value range, better direction, decimals, shown in
    /// the Markdown table, compared pairwise, and how to read it from a record.
    #[allow(clippy::too_many_arguments)]
    pub const fn new(
        name: &'static str,
        label: &'static str,
        bounds: Bounds,
        better: Better,
        precision: usize,
        show: bool,
        paired: bool,
        value: fn(&R) -> Option<f64>,
    ) -> Self {
        Self { name, label, bounds, better, precision, show, paired, measured: false, value, upper: None }
    }
    /// The same metric, with each run's own largest possible value (see [`MetricDef::upper`]).
    pub const fn bounded_by(self, upper: fn(&R) -> Option<f64>) -> Self {
        Self { upper: Some(upper), ..self }
    }
    /// The bounds of this metric over `runs`: [0, the largest of their upper values] when every
    /// run has one, else the metric's own bounds.
    fn bounds_over(&self, runs: &[&R]) -> Bounds {
        let Some(f) = self.upper else { return self.bounds };
        let his: Option<Vec<f64>> = runs.iter().map(|r| f(r)).collect();
        match his {
            Some(h) if !h.is_empty() => Bounds::Range { lo: 0.0, hi: h.into_iter().fold(0.0, f64::max) },
            _ => self.bounds,
        }
    }
    /// The same metric, marked as a wall-clock measurement (not deterministic).
    pub const fn measured(self) -> Self {
        Self { measured: true, ..self }
    }
}

/// A record that can be grouped, compared and paired.
pub trait Comparable {
    /// The group (a belief type, a world).
    fn group(&self) -> &str;
    /// The arm compared within a group (a planner, a hyperparameter cell).
    fn arm(&self) -> &str;
    /// What pairs runs of two arms (the seed).
    fn pair_key(&self) -> u64;
    /// True when the run reached its goal (every target found / reported).
    fn success(&self) -> bool;
    /// Invariant violations in the run.
    fn violations(&self) -> usize;
}

/// The name and presentation of a metric, as kept in a table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricInfo {
    /// snake_case name.
    pub name: String,
    /// Label with unit.
    pub label: String,
    /// Value range.
    pub bounds: Bounds,
    /// Better direction.
    pub better: Better,
    /// Decimals.
    pub precision: usize,
    /// In the Markdown table.
    pub show: bool,
    /// A measurement.
    pub measured: bool,
}

impl<R> From<&MetricDef<R>> for MetricInfo {
    fn from(m: &MetricDef<R>) -> Self {
        Self {
            name: m.name.into(),
            label: m.label.into(),
            bounds: m.bounds,
            better: m.better,
            precision: m.precision,
            show: m.show,
            measured: m.measured,
        }
    }
}

/// Summaries of one arm in one group.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Group label, or [`ALL_GROUPS`].
    pub group: String,
    /// Arm label.
    pub arm: String,
    /// Runs.
    pub runs: usize,
    /// One per metric of the table, in order (None when no run has a value).
    pub metrics: Vec<Option<Summary>>,
    /// Runs that reached their goal.
    pub success: Proportion,
    /// Invariant violations over all runs.
    pub violations: usize,
}

/// Paired differences `arm − baseline` on one group.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedRow {
    /// Group label, or [`ALL_GROUPS`] (pairs of every group together).
    pub group: String,
    /// The arm compared.
    pub arm: String,
    /// The baseline arm.
    pub baseline: String,
    /// Seeds with a run of both.
    pub pairs: usize,
    /// One per paired metric of the table (`(metric name, difference)`), in order.
    pub metrics: Vec<(String, Paired)>,
}

/// The comparison table of an experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The metrics, in column order.
    pub metrics: Vec<MetricInfo>,
    /// Groups in order (pooled last when there is more than one).
    pub groups: Vec<String>,
    /// Per (group, arm), in group then arm order; combinations without runs left out.
    pub rows: Vec<Row>,
    /// The baseline of the paired rows (None = no pairing).
    pub baseline: Option<String>,
    /// Every arm but the baseline against the baseline, per group.
    pub paired: Vec<PairedRow>,
}

impl Comparison {
    /// Builds the table from records: `groups` and `arms` in display order; rows pooled over
    /// groups are added when there is more than one group.
    pub fn build<R: Comparable>(
        records: &[R],
        groups: &[String],
        arms: &[String],
        baseline: Option<&str>,
        metrics: &[MetricDef<R>],
    ) -> Self {
        let mut all_groups: Vec<String> = groups.to_vec();
        if groups.len() > 1 {
            all_groups.push(ALL_GROUPS.to_string());
        }
        let sel =
            |g: &str, a: &str| -> Vec<&R> { records.iter().filter(|r| r.arm() == a && (g == ALL_GROUPS || r.group() == g)).collect() };
        let baseline = baseline.filter(|b| arms.iter().any(|a| a == b));
        let mut rows = Vec::new();
        let mut paired = Vec::new();
        for g in &all_groups {
            for a in arms {
                let rs = sel(g, a);
                if rs.is_empty() {
                    continue;
                }
                rows.push(Row {
                    group: g.clone(),
                    arm: a.clone(),
                    runs: rs.len(),
                    metrics: metrics
                        .iter()
                        .map(|m| Summary::of_options(&rs.iter().map(|r| (m.value)(r)).collect::<Vec<_>>(), m.bounds_over(&rs)))
                        .collect(),
                    success: Proportion::of(rs.iter().map(|r| r.success())),
                    violations: rs.iter().map(|r| r.violations()).sum(),
                });
            }
            let Some(b) = baseline else { continue };
            let bs = sel(g, b);
            for a in arms.iter().filter(|a| *a != b) {
                let rs = sel(g, a);
                let pairs: Vec<(&R, &R)> = rs
                    .iter()
                    .filter_map(|r| bs.iter().find(|q| q.pair_key() == r.pair_key() && q.group() == r.group()).map(|q| (*r, *q)))
                    .collect();
                if pairs.is_empty() {
                    continue;
                }
                let diff = |m: &MetricDef<R>| {
                    let x: Vec<f64> = pairs.iter().map(|(r, _)| (m.value)(r).unwrap_or(f64::NAN)).collect();
                    let y: Vec<f64> = pairs.iter().map(|(_, q)| (m.value)(q).unwrap_or(f64::NAN)).collect();
                    // Both sides lie in [0, hi]: the difference in [-hi, hi].
                    let both: Vec<&R> = pairs.iter().flat_map(|(r, q)| [*r, *q]).collect();
                    (m.name.to_string(), paired_bounded(&x, &y, m.bounds_over(&both)))
                };
                paired.push(PairedRow {
                    group: g.clone(),
                    arm: a.clone(),
                    baseline: b.to_string(),
                    pairs: pairs.len(),
                    metrics: metrics.iter().filter(|m| m.paired).map(diff).collect(),
                });
            }
        }
        Self {
            metrics: metrics.iter().map(MetricInfo::from).collect(),
            groups: all_groups,
            rows,
            baseline: baseline.map(str::to_string),
            paired,
        }
    }

    /// The row of an arm in a group.
    pub fn row(&self, group: &str, arm: &str) -> Option<&Row> {
        self.rows.iter().find(|r| r.group == group && r.arm == arm)
    }

    /// The summary of metric `name` in a row.
    pub fn summary(&self, row: &Row, name: &str) -> Option<Summary> {
        let k = self.metrics.iter().position(|m| m.name == name)?;
        row.metrics.get(k).copied().flatten()
    }

    /// The paired row of an arm against the baseline in a group.
    pub fn paired_row(&self, group: &str, arm: &str) -> Option<&PairedRow> {
        self.paired.iter().find(|r| r.group == group && r.arm == arm)
    }

    /// The presentation of metric `name` (None when the table has no such metric).
    pub fn metric(&self, name: &str) -> Option<&MetricInfo> {
        self.metrics.iter().find(|m| m.name == name)
    }
}
