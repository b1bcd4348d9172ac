//! One comparison table for every experiment: per group (belief or world) and arm (planner,
//! or hyperparameter cell), a [`Summary`] of every metric and the success [`Proportion`];
//! paired differences `arm − baseline` on the same seeds; Markdown and CSV renderings.
//!
//! The experiment kinds supply only their records ([`Comparable`]) and metric lists
//! ([`MetricDef`]); grouping, statistics, pairing and formatting are written here once.

use crate::metrics::stats::{Bounds, IntervalMethod, Paired, Proportion, Summary, paired_bounded};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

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

    /// Markdown: per group, a table of every shown metric per arm (mean ± SE [95% CI]), the
    /// success rate (Wilson interval), violations, then the paired differences.
    pub fn to_markdown(&self, arm_title: &str) -> String {
        let mut s = String::new();
        let shown: Vec<usize> = (0..self.metrics.len()).filter(|&k| self.metrics[k].show).collect();
        for g in &self.groups {
            let rows: Vec<&Row> = self.rows.iter().filter(|r| &r.group == g).collect();
            if rows.is_empty() {
                continue;
            }
            let title = if g == ALL_GROUPS { "All groups pooled" } else { g };
            let _ = writeln!(s, "### {title}\n");
            let _ = write!(s, "| {arm_title} | Runs |");
            for &k in &shown {
                let _ = write!(s, " {} |", self.metrics[k].label);
            }
            s.push_str(" Success | Violations |\n|---|---:|");
            s.push_str(&"---:|".repeat(shown.len() + 2));
            s.push('\n');
            for r in rows {
                let _ = write!(s, "| {} | {} |", arm_display(&r.arm), r.runs);
                for &k in &shown {
                    let m = &self.metrics[k];
                    let _ = write!(s, " {} |", fmt_summary(r.metrics[k].as_ref(), m.precision, r.runs));
                }
                let _ = writeln!(s, " {} | {} |", fmt_proportion(&r.success), r.violations);
            }
            let ps: Vec<&PairedRow> = self.paired.iter().filter(|p| &p.group == g).collect();
            if let Some(p0) = ps.first() {
                let _ = writeln!(
                    s,
                    "\nPaired on the same seeds ({arm_title} − {}): mean difference [95% CI] (higher / lower / equal); * = the CI excludes 0\n",
                    arm_display(&p0.baseline)
                );
                let _ = write!(s, "| {arm_title} | Pairs |");
                for (name, _) in &p0.metrics {
                    let _ = write!(s, " Δ {} |", self.label_of(name));
                }
                s.push_str("\n|---|---:|");
                s.push_str(&"---:|".repeat(p0.metrics.len()));
                s.push('\n');
                for p in ps {
                    let _ = write!(s, "| {} | {} |", arm_display(&p.arm), p.pairs);
                    for (name, d) in &p.metrics {
                        let _ = write!(s, " {} |", fmt_paired(d, self.precision_of(name)));
                    }
                    s.push('\n');
                }
            }
            s.push('\n');
        }
        s.push_str(INTERVAL_NOTE);
        s
    }

    fn label_of<'a>(&'a self, name: &'a str) -> &'a str {
        self.metrics.iter().find(|m| m.name == name).map_or(name, |m| m.label.as_str())
    }

    fn precision_of(&self, name: &str) -> usize {
        self.metrics.iter().find(|m| m.name == name).map_or(2, |m| m.precision)
    }

    /// Per (group, arm): runs, success with its Wilson interval, violations, then n, skipped,
    /// mean, sd, CI and quartiles of every metric (header included; empty field = undefined).
    pub fn summary_csv(&self) -> String {
        let mut s = String::from("group,arm,runs,success_k,success_rate,success_ci_lo,success_ci_hi,violations");
        for m in &self.metrics {
            let n = &m.name;
            let _ = write!(s, ",{n}_n,{n}_skipped,{n}_mean,{n}_sd,{n}_ci_lo,{n}_ci_hi,{n}_min,{n}_q1,{n}_median,{n}_q3,{n}_max");
        }
        s.push('\n');
        for r in &self.rows {
            let ci = r.success.ci95;
            let _ = write!(
                s,
                "{},{},{},{},{},{},{},{}",
                csv_field(&r.group),
                csv_field(&r.arm),
                r.runs,
                r.success.k,
                opt(r.success.share, 4),
                opt(ci.map(|c| c.lo), 4),
                opt(ci.map(|c| c.hi), 4),
                r.violations
            );
            for x in &r.metrics {
                match x {
                    Some(x) => {
                        let _ = write!(
                            s,
                            ",{},{},{:.6},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6}",
                            x.n,
                            x.skipped,
                            x.mean,
                            opt(x.sd, 6),
                            opt(x.ci95.map(|c| c.lo), 6),
                            opt(x.ci95.map(|c| c.hi), 6),
                            x.min,
                            x.q1,
                            x.median,
                            x.q3,
                            x.max
                        );
                    }
                    None => s.push_str(",0,,,,,,,,,,"),
                }
            }
            s.push('\n');
        }
        s
    }

    /// The paired rows: per metric n, mean difference, CI, wins, losses, ties (header included).
    pub fn paired_csv(&self) -> String {
        let mut s = String::from("group,arm,baseline,pairs");
        if let Some(p0) = self.paired.first() {
            for (m, _) in &p0.metrics {
                let _ = write!(s, ",d_{m}_n,d_{m}_mean,d_{m}_ci_lo,d_{m}_ci_hi,d_{m}_wins,d_{m}_losses,d_{m}_ties");
            }
        }
        s.push('\n');
        for p in &self.paired {
            let _ = write!(s, "{},{},{},{}", csv_field(&p.group), csv_field(&p.arm), csv_field(&p.baseline), p.pairs);
            for (_, d) in &p.metrics {
                let _ = write!(
                    s,
                    ",{},{},{},{},{},{},{}",
                    d.n,
                    opt(d.mean_diff, 6),
                    opt(d.ci95.map(|c| c.lo), 6),
                    opt(d.ci95.map(|c| c.hi), 6),
                    d.wins,
                    d.losses,
                    d.ties
                );
            }
            s.push('\n');
        }
        s
    }
}

/// What every table says about its intervals.
pub const INTERVAL_NOTE: &str = "Intervals: Student-t 95% CI of the mean; † = clipped to the metric's range ([0, 1] for \
completeness, accuracy and shares, >= 0 for times, distances and counts; differences of [0, 1] metrics to [-1, 1]); success: \
Wilson score interval. No interval for fewer than 2 runs (n/a) or when every value is equal, and then no difference is \
marked significant.\n";

/// Decimals that show an interval of half-width `half` as an interval: `p`, or up to three
/// more when `p` would round it to zero width (`206 ± 0 [206, 206]` claims a certainty the
/// data does not have; `205.9 ± 0.1 [205.7, 206.1]` says what it has).
fn precision_for(half: f64, p: usize) -> usize {
    let mut q = p;
    while q < p + 3 && half.is_finite() && half > 0.0 && half < 0.5 * 10f64.powi(-(q as i32)) {
        q += 1;
    }
    q
}

/// `mean ± SE [lo, hi]`, or what the data supports: `n/a` for the spread of fewer than two
/// values, `(all equal)` for a sample without spread, `–` when undefined for every run.
pub fn fmt_summary(s: Option<&Summary>, p: usize, runs: usize) -> String {
    let Some(s) = s else { return "–".to_string() };
    let skipped = if s.n < runs { format!(" ({} of {runs} runs)", s.n) } else { String::new() };
    let body = match (s.se, s.ci95) {
        (Some(se), Some(ci)) => {
            let p = precision_for(se.min(ci.half_width()), p);
            let clip = if ci.method == IntervalMethod::ClippedStudentT { "†" } else { "" };
            format!("{:.p$} ± {se:.p$} [{:.p$}, {:.p$}]{clip}", s.mean, ci.lo, ci.hi)
        }
        _ if s.all_equal() => format!("{:.p$} (all equal)", s.mean),
        _ => format!("{:.p$} ± n/a", s.mean),
    };
    body + &skipped
}

/// `47% [30, 64]` (Wilson), `100% (n = 1)` below two runs, `–` without runs.
pub fn fmt_proportion(p: &Proportion) -> String {
    match (p.share, p.ci95) {
        (Some(x), Some(ci)) => format!("{:.0}% [{:.0}, {:.0}]", 100.0 * x, 100.0 * ci.lo, 100.0 * ci.hi),
        (Some(x), None) => format!("{:.0}% (n = {})", 100.0 * x, p.n),
        _ => "–".to_string(),
    }
}

/// `+0.36 [+0.28, +0.43] * (20/5/5)`; `(all pairs equal)` without spread, `n/a` below two pairs.
pub fn fmt_paired(d: &Paired, p: usize) -> String {
    let counts = format!("({}/{}/{})", d.wins, d.losses, d.ties);
    match (d.mean_diff, d.ci95) {
        (Some(m), Some(ci)) => {
            let p = precision_for(ci.half_width(), p);
            let star = if ci.excludes_zero() { " *" } else { "" };
            format!("{m:+.p$} [{:+.p$}, {:+.p$}]{star} {counts}", ci.lo, ci.hi)
        }
        (Some(m), None) if d.n >= 2 => format!("{m:+.p$} (all pairs equal) {counts}"),
        (Some(m), None) => format!("{m:+.p$} ± n/a {counts}"),
        _ => "–".to_string(),
    }
}

/// A number with `p` decimals, or empty when undefined (CSV).
pub fn opt(x: Option<f64>, p: usize) -> String {
    x.map_or_else(String::new, |v| format!("{v:.p$}"))
}

/// Quotes a CSV field when it contains a comma, quote or newline.
pub fn csv_field(x: &str) -> String {
    if x.contains([',', '"', '\n', '\r']) { format!("\"{}\"", x.replace('"', "\"\"")) } else { x.to_string() }
}

/// An arm as a reader sees it: a built-in planner's name (`shrinking`, also before ` · `)
/// becomes its label (`Shrinking POMCP`); any other arm is shown as it is. Files (CSV, JSON)
/// keep the names, which the command line accepts.
pub fn arm_display(arm: &str) -> String {
    let (head, tail) = arm.split_once(" · ").map_or((arm, None), |(h, t)| (h, Some(t)));
    let head = sarbox_planner::PlannerKind::from_name(head).map_or(head, |k| k.label());
    match tail {
        Some(t) => format!("{head} · {t}"),
        None => head.to_string(),
    }
}
