//! The latency frontier's report: per metric, every arm's mean [95% CI] at each cost point with
//! the headline paired differences, then where each difference changes sign ([`BreakEven`]).

use super::cells::{fmt_paired, fmt_summary};
use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::Results;
use sarbox_sim::experiments::anytime::{budget_for_iterations, iterations_in_budget};
use sarbox_sim::experiments::break_even_ci::{BOOTSTRAP_REPLICATES, BreakEvenCi, Crossing};
use sarbox_sim::experiments::frontier::{
    BreakEven, FRONTIER_METRICS, FrontierArm, FrontierRecord, FrontierSeries, FrontierSpec, break_even,
};
use sarbox_sim::experiments::table::Better;
use sarbox_sim::metrics::stats::{Paired, Summary};
use std::fmt::Write as _;

/// The Markdown report: per metric a table of every arm's mean [95% CI] at each cost point
/// with the paired differences Shrinking − MCTS (on the spot and while flying), then where
/// the differences change sign.
pub fn markdown(r: &Results<FrontierSpec, FrontierRecord>) -> String {
    let (spec, records) = (&r.spec, &r.records);
    let mut s = String::new();
    let worlds: Vec<&str> = spec.worlds.iter().map(|w| w.0.as_str()).collect();
    if spec.anytime.is_some() {
        let _ = writeln!(
            s,
            "Anytime frontier (sarbox {}; worlds {}; {} seed(s) per world, arm and point, seed {}..). \
             Budget = search seconds per decision on a modelled platform: every searching planner runs the iterations \
             that fit in it there and each decision is charged their cost (plus the shortest-path fields it computes); \
             the drone hovers, camera on, while it plans. Lawnmower and Greedy do no search and are charged nothing. \
             Pairs: same world and seed. Latency counts a never-reported target at the time limit.\n",
            r.version,
            worlds.join(", "),
            spec.seeds.count,
            spec.seeds.base,
        );
    } else {
        let _ = writeln!(
            s,
            "Latency frontier (sarbox {}; worlds {}; {} seed(s) per world, arm and cost point, seed {}..). \
         Cost = mission seconds one {}-iteration search costs (modelled clock: per iteration cost/{}, per call {} s); \
         the drone hovers, camera on, while it plans. Lawnmower and Greedy do no search. \
         Pairs: same world and seed. Latency counts a never-reported target at the time limit.\n",
            r.version,
            worlds.join(", "),
            spec.seeds.count,
            spec.seeds.base,
            spec.reference_iterations,
            spec.reference_iterations,
            spec.per_call_s
        );
    }
    let arms: Vec<String> = spec.arms.iter().map(FrontierArm::label).collect();
    let pairs = spec.headline_pairs();
    for series in spec.series() {
        s.push_str(&series_report(spec, records, &arms, &pairs, &series));
    }
    s.push_str("Δ = mean paired difference [95% CI] (higher / lower / equal pairs); * = the CI excludes 0.\n");
    s.push_str(&reuse_table(spec, records));
    s
}

/// The x axis's name in tables: `Cost per search (s)` or `Budget per decision (s)`.
fn x_name(series: &FrontierSeries) -> &'static str {
    if series.platform.is_some() { "Budget per decision (s)" } else { "Cost per search (s)" }
}

/// The tables of one series (the cost axis, or one platform of the anytime axis).
fn series_report(
    spec: &FrontierSpec,
    records: &[FrontierRecord],
    arms: &[String],
    pairs: &[(String, String)],
    series: &FrontierSeries,
) -> String {
    let mut s = String::new();
    let xs = spec.xs(series);
    if let Some(p) = &series.platform {
        let at_3000 = budget_for_iterations(p, spec.reference_iterations).unwrap_or(f64::NAN);
        let _ = writeln!(s, "## Platform {p} ({} iterations take {at_3000:.3} s here)\n", spec.reference_iterations);
    }
    for name in ["latency_mean_s", "completeness"] {
        let Some(m) = FRONTIER_METRICS.iter().find(|m| m.name == name) else { continue };
        match &series.platform {
            Some(p) => {
                let _ = writeln!(s, "### {} against the budget per decision on {p} (worlds pooled)\n", m.label);
            }
            None => {
                let _ = writeln!(s, "### {} against planning cost (worlds pooled)\n", m.label);
            }
        }
        let _ = write!(s, "| {} |", x_name(series));
        if series.platform.is_some() {
            s.push_str(" iterations per search |");
        }
        for a in arms {
            let _ = write!(s, " {a} |");
        }
        for (a, b) in pairs {
            let _ = write!(s, " Δ {a} − {b} |");
        }
        s.push_str("\n|---:|");
        s.push_str(&"---:|".repeat(arms.len() + pairs.len() + usize::from(series.platform.is_some())));
        s.push('\n');
        let curves: Vec<Vec<(f64, Summary)>> = arms.iter().map(|a| spec.arm_curve(records, a, name, series)).collect();
        let diffs: Vec<Vec<(f64, Paired)>> = pairs.iter().map(|(a, b)| spec.paired_curve(records, a, b, name, series)).collect();
        for c in &xs {
            let _ = write!(s, "| {c} |");
            if let Some(p) = &series.platform {
                let n = iterations_in_budget(p, *c).map_or("–".to_string(), |n| n.to_string());
                // What the searches actually ran at this point, every searching arm and run together.
                let at: Vec<&FrontierRecord> =
                    records.iter().filter(|r| r.platform.as_deref() == Some(p.as_str()) && r.budget_s == Some(*c)).collect();
                let searches: usize = at.iter().map(|r| r.run.searches).sum();
                let run: u64 = at.iter().map(|r| r.iterations_run).sum();
                let ran = if searches > 0 { format!("{:.0}", run as f64 / searches as f64) } else { "–".to_string() };
                let _ = write!(s, " {n} (ran {ran}) |");
            }
            for curve in &curves {
                let cell = curve.iter().find(|(x, _)| x == c).map_or("–".to_string(), |(_, sm)| fmt_summary(Some(sm), m.precision, sm.n));
                let _ = write!(s, " {cell} |");
            }
            for d in &diffs {
                let cell = d.iter().find(|(x, _)| x == c).map_or("–".to_string(), |(_, p)| fmt_paired(p, m.precision));
                let _ = write!(s, " {cell} |");
            }
            s.push('\n');
        }
        s.push('\n');
        let unit = if series.platform.is_some() { "s per decision" } else { "s per search" };
        for ((a, b), d) in pairs.iter().zip(&diffs) {
            let _ = writeln!(
                s,
                "- {a} − {b}: {}",
                describe_break_even(&break_even(d, m.better), m.better, m.label).replace("s per search", unit)
            );
        }
        s.push('\n');
        if name == "latency_mean_s" {
            s.push_str(&break_even_table(spec, records, pairs, name, series));
            s.push_str(&best_arms(spec, records, series));
        }
    }
    s
}

/// A crossing as table text.
pub fn fmt_crossing(c: Crossing, costs: &[f64]) -> String {
    match c {
        Crossing::BelowRange => format!("≤ {}", costs.first().copied().unwrap_or(0.0)),
        Crossing::At(x) => format!("{x:.2}"),
        Crossing::AboveRange => format!("> {}", costs.last().copied().unwrap_or(0.0)),
    }
}

/// A break-even with its interval: `0.69 [0.41, 1.02]`.
pub fn fmt_break_even(ci: &Option<BreakEvenCi>, costs: &[f64]) -> String {
    match ci {
        None => "–".to_string(),
        Some(c) => format!("{} [{}, {}]", fmt_crossing(c.estimate, costs), fmt_crossing(c.lo, costs), fmt_crossing(c.hi, costs)),
    }
}

/// The break-even of each headline pair with its 95% bootstrap interval, pooled and per world.
fn break_even_table(
    spec: &FrontierSpec,
    records: &[FrontierRecord],
    pairs: &[(String, String)],
    metric: &str,
    series: &FrontierSeries,
) -> String {
    let mut s = String::new();
    let xs = spec.xs(series);
    let (unit, what) = if series.platform.is_some() { ("decision", "budget") } else { ("search", "cost") };
    let _ = writeln!(
        s,
        "Break-even in seconds per {unit} (first {what} at which the mean latency difference turns in the first arm's favour; \
         95% CI: {BOOTSTRAP_REPLICATES} bootstrap replicates resampling seeds within each world; \
         `≤ c`: ahead already at the first point; `> c`: not ahead by the last):\n"
    );
    let intervals: Vec<_> = pairs.iter().map(|(a, b)| spec.break_even_intervals(records, a, b, metric, series)).collect();
    s.push_str("| world |");
    for (a, b) in pairs {
        let _ = write!(s, " {a} − {b} |");
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(pairs.len()));
    s.push('\n');
    s.push_str("| pooled (stratified by world) |");
    for (pooled, _) in &intervals {
        let _ = write!(s, " {} |", fmt_break_even(pooled, &xs));
    }
    s.push('\n');
    for (w, (label, _)) in spec.worlds.iter().enumerate() {
        let _ = write!(s, "| {label} |");
        for (_, per) in &intervals {
            let _ = write!(s, " {} |", per.get(w).map_or("–".to_string(), |p| fmt_break_even(&p.1, &xs)));
        }
        s.push('\n');
    }
    s.push('\n');
    s
}

/// Which arm is each planner's best at each cost point (the `:best` arms).
fn best_arms(spec: &FrontierSpec, records: &[FrontierRecord], series: &FrontierSeries) -> String {
    let planners = [PlannerKind::Shrinking, PlannerKind::Mcts];
    let mut s = String::new();
    let rows: Vec<(f64, Vec<Option<String>>)> =
        series.points.iter().map(|&k| (spec.point_x(k), planners.iter().map(|p| spec.best_arm(records, *p, k)).collect())).collect();
    if rows.iter().all(|r| r.1.iter().all(Option::is_none)) {
        return s;
    }
    let _ = write!(
        s,
        "Each planner's best arm (lowest mean latency, worlds pooled; chosen on the same runs, so its interval is a little optimistic):\n\n| {} | shrinking:best | mcts:best |\n|---:|---|---|\n",
        x_name(series)
    );
    for (c, best) in rows {
        let cell = |b: &Option<String>| b.clone().unwrap_or_else(|| "–".to_string());
        let _ = writeln!(s, "| {c} | {} | {} |", cell(&best[0]), cell(&best[1]));
    }
    s.push('\n');
    s
}

/// Tree reuse per world and searching arm: the share of searches that started from a kept node
/// and the simulations those nodes brought, pooled over cost points and seeds.
fn reuse_table(spec: &FrontierSpec, records: &[FrontierRecord]) -> String {
    let mut s = String::new();
    let searching: Vec<String> = spec.arms.iter().filter(|a| a.searches()).map(FrontierArm::label).collect();
    if records.iter().all(|r| r.run.reused_searches == 0) {
        return s;
    }
    s.push_str("\nTree reuse (all cost points and seeds): searches that started from a kept node, and the simulations they inherited per search:\n\n| world | arm | searches | reused | inherited simulations per search |\n|---|---|---:|---:|---:|\n");
    for (label, _) in &spec.worlds {
        for arm in &searching {
            let rs: Vec<&FrontierRecord> = records.iter().filter(|r| &r.run.world == label && &r.arm == arm).collect();
            let searches: usize = rs.iter().map(|r| r.run.searches).sum();
            if searches == 0 {
                continue;
            }
            let reused: usize = rs.iter().map(|r| r.run.reused_searches).sum();
            let saved: u64 = rs.iter().map(|r| r.run.simulations_saved).sum();
            let _ = writeln!(
                s,
                "| {label} | {arm} | {searches} | {:.0}% | {:.0} |",
                100.0 * reused as f64 / searches as f64,
                saved as f64 / searches as f64
            );
        }
    }
    s
}

/// A break-even as a sentence about the first arm of the pair (metric `label`, direction `better`).
pub fn describe_break_even(b: &BreakEven, better: Better, label: &str) -> String {
    let side = match better {
        Better::Lower => "lower",
        _ => "higher",
    };
    match b {
        BreakEven::AlwaysBetter => format!("the first arm has the {side} mean {label} at every cost point"),
        BreakEven::NeverBetter => format!("the first arm never has the {side} mean {label} in the swept range"),
        BreakEven::Until { cost_s, between } => format!(
            "the first arm has the {side} mean {label} only below ≈ {cost_s:.2} s per search (the sign changes between {} and {} s)",
            between.0, between.1
        ),
        BreakEven::Mixed => format!("the sign of the mean {label} difference changes more than once: no single break-even"),
        BreakEven::At { cost_s, between, significant_from } => format!(
            "break-even at ≈ {cost_s:.2} s per search (the mean difference changes sign between {} and {} s; linear interpolation); {}",
            between.0,
            between.1,
            match significant_from {
                Some(c) => format!("the first arm is significantly {side} (CI excludes 0) from {c} s"),
                None => "the difference is significant at no cost point".to_string(),
            }
        ),
    }
}
