//! The planner × perception decomposition of a comparison flown with two or more perception
//! models (worlds pooled, pairs = same world and seed): how much of "planner A with perception
//! P against planner B with perception Q" is the planner and how much the perception.

use super::{Compare3dSpec, METRICS_3D, Run3dRecord};
use crate::experiments::table::MetricDef;
use crate::metrics::stats::{Paired, Summary, paired_bounded};
use crate::world::PerceptionProfile;
use sarbox_planner::PlannerKind;

/// The metrics decomposed, in order.
pub const DECOMPOSED_METRICS: [&str; 3] = ["accuracy", "completeness", "latency_mean_s"];

/// The decomposition over the spec's first two perception models.
#[derive(Clone, Debug, PartialEq)]
pub struct PerceptionDecomposition {
    /// The two perception models (the spec's first and second).
    pub perceptions: [PerceptionProfile; 2],
    /// The baseline planner.
    pub baseline: PlannerKind,
    /// One per metric of [`DECOMPOSED_METRICS`].
    pub metrics: Vec<PerceptionMetric>,
}

/// The decomposition of one metric.
#[derive(Clone, Debug, PartialEq)]
pub struct PerceptionMetric {
    /// snake_case name.
    pub name: &'static str,
    /// Label with unit.
    pub label: &'static str,
    /// Decimals shown.
    pub precision: usize,
    /// Every built-in planner of the spec, in order.
    pub planners: Vec<PlannerByPerception>,
    /// Every built-in planner but the baseline, against the baseline.
    pub effects: Vec<PlannerEffect>,
}

/// A metric's runs of one arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmSummary {
    /// The summary (None when no run has a value).
    pub summary: Option<Summary>,
    /// Runs of the arm.
    pub runs: usize,
}

/// One planner under both perception models.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerByPerception {
    /// The planner.
    pub planner: PlannerKind,
    /// Its runs under the first and the second perception model.
    pub under: [ArmSummary; 2],
    /// The perception effect: this planner with the first model − with the second.
    pub perception_effect: Paired,
}

/// One planner against the baseline.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerEffect {
    /// The planner.
    pub planner: PlannerKind,
    /// The planner effect, planner − baseline, under the first and the second perception model.
    pub under: [Paired; 2],
    /// The paper's comparison: this planner with the first model − the baseline with the second.
    pub paper: Paired,
    /// The arm labels of the paper's comparison (planner · first, baseline · second).
    pub paper_arms: (String, String),
}

impl PlannerEffect {
    /// The share of the paper's comparison the planner accounts for, as the range of the planner
    /// effect under either perception over the total (lo, hi); None unless the total's interval
    /// excludes 0 and every mean exists.
    pub fn planner_share(&self) -> Option<(f64, f64)> {
        match (self.paper.mean_diff, self.under[0].mean_diff, self.under[1].mean_diff) {
            (Some(t), Some(x), Some(y)) if self.paper.excludes_zero() && t != 0.0 => Some(((x / t).min(y / t), (x / t).max(y / t))),
            _ => None,
        }
    }
}

impl Compare3dSpec {
    /// The planner × perception decomposition of these records; None with fewer than two
    /// perception models or without the baseline among the planners.
    pub fn perception_decomposition(&self, records: &[Run3dRecord]) -> Option<PerceptionDecomposition> {
        if self.perceptions.len() < 2 || !self.planners.contains(&self.baseline) {
            return None;
        }
        let (pa, pb) = (self.perceptions[0], self.perceptions[1]);
        let base = self.baseline;
        let arm = |p: PlannerKind, q: PerceptionProfile| self.arm_label(p, q);
        let runs = |a: &str| records.iter().filter(|r| r.arm == a).collect::<Vec<_>>();
        let pair = |a: &str, b: &str, m: &MetricDef<Run3dRecord>| {
            let (ra, rb) = (runs(a), runs(b));
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for r in &ra {
                if let Some(q) = rb.iter().find(|q| q.world == r.world && q.seed == r.seed) {
                    x.push((m.value)(r).unwrap_or(f64::NAN));
                    y.push((m.value)(q).unwrap_or(f64::NAN));
                }
            }
            paired_bounded(&x, &y, m.bounds)
        };
        let metrics = DECOMPOSED_METRICS
            .iter()
            .filter_map(|name| METRICS_3D.iter().find(|m| m.name == *name))
            .map(|m| {
                let cell = |p: PlannerKind, q: PerceptionProfile| {
                    let v: Vec<Option<f64>> = runs(&arm(p, q)).iter().map(|r| (m.value)(r)).collect();
                    ArmSummary { summary: Summary::of_options(&v, m.bounds), runs: v.len() }
                };
                let planners = self
                    .planners
                    .iter()
                    .map(|&p| PlannerByPerception {
                        planner: p,
                        under: [cell(p, pa), cell(p, pb)],
                        perception_effect: pair(&arm(p, pa), &arm(p, pb), m),
                    })
                    .collect();
                let effects = self
                    .planners
                    .iter()
                    .filter(|p| **p != base)
                    .map(|&p| PlannerEffect {
                        planner: p,
                        under: [pair(&arm(p, pa), &arm(base, pa), m), pair(&arm(p, pb), &arm(base, pb), m)],
                        paper: pair(&arm(p, pa), &arm(base, pb), m),
                        paper_arms: (arm(p, pa), arm(base, pb)),
                    })
                    .collect();
                PerceptionMetric { name: m.name, label: m.label, precision: m.precision, planners, effects }
            })
            .collect();
        Some(PerceptionDecomposition { perceptions: [pa, pb], baseline: base, metrics })
    }
}
