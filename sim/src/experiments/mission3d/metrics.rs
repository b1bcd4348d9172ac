//! The 3D metrics ([`METRICS_3D`]), the comparison table of a spec's records, and the mean
//! probability-of-success curve the figures draw.

use super::{Compare3dSpec, Run3dRecord, RunCurves};
use crate::experiments::table::{Better, Comparison, MetricDef};
use crate::metrics::stats::Bounds;

/// The 3D metrics, in table order.
pub const METRICS_3D: [MetricDef<Run3dRecord>; 12] = [
    MetricDef::new("completeness", "COP completeness", Bounds::Unit, Better::Higher, 2, true, true, |r| r.completeness),
    MetricDef::new("completeness_time_mean", "COP completeness (time mean)", Bounds::Unit, Better::Higher, 2, false, false, |r| {
        r.completeness_time_mean
    }),
    MetricDef::new("accuracy", "COP accuracy", Bounds::Unit, Better::Higher, 2, true, true, |r| r.accuracy),
    MetricDef::new("latency_mean_s", "COP latency (s)", Bounds::NonNegative, Better::Lower, 0, true, true, |r| r.latency_mean_s),
    MetricDef::new("never_reported", "Never reported", Bounds::NonNegative, Better::Lower, 2, true, false, |r| {
        Some(r.never_reported as f64)
    }),
    MetricDef::new("found_share", "Found share", Bounds::Unit, Better::Higher, 2, false, true, |r| r.found_share),
    MetricDef::new("time_to_find_all_s", "Time to find all (s)", Bounds::NonNegative, Better::Lower, 0, false, false, |r| {
        r.time_to_find_all_s
    }),
    MetricDef::new("duration_s", "Mission time (s)", Bounds::NonNegative, Better::Neither, 0, false, true, |r| Some(r.duration_s)),
    MetricDef::new("distance_m", "Distance (m)", Bounds::NonNegative, Better::Neither, 0, true, true, |r| Some(r.distance_m)),
    MetricDef::new("epochs", "Epochs", Bounds::NonNegative, Better::Neither, 1, true, false, |r| Some(r.epochs as f64)),
    MetricDef::new("planning_waited_s", "Hovering for plans (s)", Bounds::NonNegative, Better::Lower, 1, false, false, |r| {
        Some(r.planning_waited_s)
    }),
    MetricDef::new("planner_time_s", "Planner CPU (s)", Bounds::NonNegative, Better::Lower, 2, true, false, |r: &Run3dRecord| {
        Some(r.planner_time_s)
    })
    .measured(),
];

impl Compare3dSpec {
    /// The comparison table of these records (per world, pooled over worlds when there are several).
    pub fn table(&self, records: &[Run3dRecord]) -> Comparison {
        let groups: Vec<String> = self.worlds.iter().map(|(l, _)| l.clone()).collect();
        let baseline = self.arm_label(self.baseline, self.perceptions.first().copied().unwrap_or_default());
        Comparison::build(records, &groups, &self.arm_labels(), Some(&baseline), &METRICS_3D)
    }
}

/// Mean probability of success at t = 0, 1, ..., `limit_s` over the runs with curves; a run
/// that ended early keeps its last value. Empty without curves.
pub fn mean_success_curve(runs: &[&Run3dRecord], limit_s: f64) -> Vec<(f64, f64)> {
    let curves: Vec<&RunCurves> = runs.iter().filter_map(|r| r.curves.as_ref()).collect();
    if curves.is_empty() {
        return Vec::new();
    }
    let limit = limit_s.max(0.0).floor() as usize;
    (0..=limit)
        .map(|k| {
            let t = k as f64;
            let sum: f64 = curves.iter().map(|c| c.success_at(t)).sum();
            (t, sum / curves.len() as f64)
        })
        .collect()
}
