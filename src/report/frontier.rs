//! The latency frontier's report: per metric, every arm's mean [95% CI] at each cost point with
//! the headline paired differences, then where each difference changes sign ([`BreakEven`]).

use super::cells::{fmt_paired, fmt_summary};
use sarbox_sim::experiments::Results;
use sarbox_sim::experiments::frontier::{BreakEven, FRONTIER_METRICS, FrontierArm, FrontierRecord, FrontierSpec, break_even};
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
    let arms: Vec<String> = spec.arms.iter().map(FrontierArm::label).collect();
    let pairs = spec.headline_pairs();
    for name in ["latency_mean_s", "completeness"] {
        let Some(m) = FRONTIER_METRICS.iter().find(|m| m.name == name) else { continue };
        let _ = writeln!(s, "### {} against planning cost (worlds pooled)\n", m.label);
        let _ = write!(s, "| Cost per search (s) |");
        for a in &arms {
            let _ = write!(s, " {a} |");
        }
        for (a, b) in &pairs {
            let _ = write!(s, " Δ {a} − {b} |");
        }
        s.push_str("\n|---:|");
        s.push_str(&"---:|".repeat(arms.len() + pairs.len()));
        s.push('\n');
        let curves: Vec<Vec<(f64, Summary)>> = arms.iter().map(|a| spec.arm_curve(records, a, name)).collect();
        let diffs: Vec<Vec<(f64, Paired)>> = pairs.iter().map(|(a, b)| spec.paired_curve(records, a, b, name)).collect();
        for c in &spec.costs_s {
            let _ = write!(s, "| {c} |");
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
        for ((a, b), d) in pairs.iter().zip(&diffs) {
            let _ = writeln!(s, "- {a} − {b}: {}", describe_break_even(&break_even(d, m.better), m.better, m.label));
        }
        s.push('\n');
    }
    s.push_str("Δ = mean paired difference [95% CI] (higher / lower / equal pairs); * = the CI excludes 0.\n");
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
