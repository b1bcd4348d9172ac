//! A [`Comparison`] as Markdown: per group, every shown metric per arm, the success rate,
//! violations, then the paired differences against the baseline.

use super::cells::{INTERVAL_NOTE, arm_display, fmt_paired, fmt_proportion, fmt_summary};
use sarbox_sim::experiments::table::{ALL_GROUPS, Comparison, PairedRow, Row};
use std::fmt::Write as _;

/// Markdown: per group, a table of every shown metric per arm (mean ± SE [95% CI]), the
/// success rate (Wilson interval), violations, then the paired differences; `arm_title` heads
/// the arm column ("Planner").
pub fn markdown(t: &Comparison, arm_title: &str) -> String {
    let mut s = String::new();
    let shown: Vec<usize> = (0..t.metrics.len()).filter(|&k| t.metrics[k].show).collect();
    for g in &t.groups {
        let rows: Vec<&Row> = t.rows.iter().filter(|r| &r.group == g).collect();
        if rows.is_empty() {
            continue;
        }
        let title = if g == ALL_GROUPS { "All groups pooled" } else { g };
        let _ = writeln!(s, "### {title}\n");
        let _ = write!(s, "| {arm_title} | Runs |");
        for &k in &shown {
            let _ = write!(s, " {} |", t.metrics[k].label);
        }
        s.push_str(" Success | Violations |\n|---|---:|");
        s.push_str(&"---:|".repeat(shown.len() + 2));
        s.push('\n');
        for r in rows {
            let _ = write!(s, "| {} | {} |", arm_display(&r.arm), r.runs);
            for &k in &shown {
                let _ = write!(s, " {} |", fmt_summary(r.metrics[k].as_ref(), t.metrics[k].precision, r.runs));
            }
            let _ = writeln!(s, " {} | {} |", fmt_proportion(&r.success), r.violations);
        }
        let ps: Vec<&PairedRow> = t.paired.iter().filter(|p| &p.group == g).collect();
        if let Some(p0) = ps.first() {
            let _ = writeln!(
                s,
                "\nPaired on the same seeds ({arm_title} − {}): mean difference [95% CI] (higher / lower / equal); * = the CI excludes 0\n",
                arm_display(&p0.baseline)
            );
            let _ = write!(s, "| {arm_title} | Pairs |");
            for (name, _) in &p0.metrics {
                let _ = write!(s, " Δ {} |", t.metric(name).map_or(name.as_str(), |m| m.label.as_str()));
            }
            s.push_str("\n|---|---:|");
            s.push_str(&"---:|".repeat(p0.metrics.len()));
            s.push('\n');
            for p in ps {
                let _ = write!(s, "| {} | {} |", arm_display(&p.arm), p.pairs);
                for (name, d) in &p.metrics {
                    let _ = write!(s, " {} |", fmt_paired(d, t.metric(name).map_or(2, |m| m.precision)));
                }
                s.push('\n');
            }
        }
        s.push('\n');
    }
    s.push_str(INTERVAL_NOTE);
    s
}
