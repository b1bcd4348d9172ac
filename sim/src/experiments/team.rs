//! The team comparison: worlds × team planners × team sizes K × seeds, whole team missions,
//! paired on the seeds across K and planners.
//!
//! Job seed = `seeds.base + s` for seed number `s`, the same for every planner and K: on one
//! seed drone 0 flies the same perception stream in every arm (drone k > 0 its child seed k,
//! [`crate::mission::drone_seed`]), so a paired difference compares team plans on the same noise.
//! Jobs run in parallel (rayon) and come back in job order: the same records on any thread count.

use crate::experiments::Seeds;
use crate::metrics::stats::{Bounds, Paired, paired, paired_bounded};
use crate::mission::{MissionOptions, MissionSetup, TeamError, TeamOptions, TeamReport};
use rayon::prelude::*;
use sarbox_planner::TeamPlannerKind;
use serde::{Deserialize, Serialize};

/// The outcome of one team run: one row of the records, with its `drones` column.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeamRecord {
    /// World label.
    pub world: String,
    /// Team planner name.
    pub planner: String,
    /// Drones flown (K).
    pub drones: usize,
    /// Seed number.
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
    /// Team COP completeness at the time limit (None without targets).
    pub completeness: Option<f64>,
    /// Team COP accuracy (None without reports).
    pub accuracy: Option<f64>,
    /// Team COP mean reporting latency, never-reported targets at the penalty, seconds.
    pub latency_s: Option<f64>,
    /// Mission time by which every target was correctly reported (None if one never was).
    pub time_to_find_all_s: Option<f64>,
    /// Mission time at the end, seconds.
    pub duration_s: f64,
    /// Violations against the world, every drone's.
    pub violations: usize,
    /// Separation breaches between drones.
    pub separation_breaches: usize,
    /// Share of the seen cells that more than one drone saw.
    pub duplicated_coverage: f64,
    /// Distance each drone flew, metres.
    pub distance_per_drone_m: Vec<f64>,
    /// Planner time of each drone, seconds (a measurement, not part of the fingerprint).
    pub planning_s_per_drone: Vec<f64>,
    /// Fingerprint of the whole team report without its timings.
    pub fingerprint: u64,
}

impl TeamRecord {
    /// The record of `report`, flown as seed number `seed_index` of `world`.
    pub fn of(world: &str, seed_index: u32, report: &TeamReport) -> Self {
        Self {
            world: world.to_string(),
            planner: report.planner.clone(),
            drones: report.drones,
            seed_index,
            seed: report.seed,
            completeness: report.cop.completeness,
            accuracy: report.cop.accuracy,
            latency_s: report.cop.latency_mean_s,
            time_to_find_all_s: report.cop.time_to_find_all_s,
            duration_s: report.duration_s,
            violations: report.members.iter().map(|m| m.violations.len()).sum(),
            separation_breaches: report.separation_breaches.len(),
            duplicated_coverage: report.duplicated_coverage,
            distance_per_drone_m: report.distance_per_drone_m(),
            planning_s_per_drone: report.planning_s_per_drone(),
            fingerprint: report.fingerprint(),
        }
    }

    /// The CSV header of [`csv_row`](Self::csv_row).
    pub const CSV_HEADER: &'static str = "world,planner,drones,seed_index,seed,completeness,accuracy,latency_s,time_to_find_all_s,duration_s,violations,separation_breaches,duplicated_coverage,mean_distance_per_drone_m,mean_planning_s_per_drone,fingerprint";

    /// One CSV line (no newline); an undefined value is an empty field.
    pub fn csv_row(&self) -> String {
        let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        let mean = |v: &[f64]| if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 };
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:016x}",
            self.world,
            self.planner,
            self.drones,
            self.seed_index,
            self.seed,
            o(self.completeness),
            o(self.accuracy),
            o(self.latency_s),
            o(self.time_to_find_all_s),
            self.duration_s,
            self.violations,
            self.separation_breaches,
            self.duplicated_coverage,
            mean(&self.distance_per_drone_m),
            mean(&self.planning_s_per_drone),
            self.fingerprint
        )
    }
}

/// What a team comparison flies.
#[derive(Clone, Debug)]
pub struct TeamCompareSpec {
    /// Team sizes K.
    pub drones: Vec<usize>,
    /// Team planners.
    pub planners: Vec<TeamPlannerKind>,
    /// Seeds (the same for every arm).
    pub seeds: Seeds,
    /// Options of every run but the seed.
    pub options: MissionOptions,
}

/// Flies every job of `spec` on every `(label, setup)` world; records in job order (world,
/// planner, K, seed). The first error stops the comparison.
pub fn run_team_compare(worlds: &[(String, &MissionSetup)], spec: &TeamCompareSpec) -> Result<Vec<TeamRecord>, TeamError> {
    let mut jobs = Vec::new();
    for (w, (_, _)) in worlds.iter().enumerate() {
        for &planner in &spec.planners {
            for &drones in &spec.drones {
                for (index, seed) in spec.seeds.iter() {
                    jobs.push((w, planner, drones, index, seed));
                }
            }
        }
    }
    jobs.par_iter()
        .map(|&(w, planner, drones, index, seed)| {
            let (label, setup) = &worlds[w];
            let opts = MissionOptions { seed, ..spec.options.clone() };
            let report = setup.fly_team(&opts, &TeamOptions { drones, planner })?;
            Ok(TeamRecord::of(label, index, &report))
        })
        .collect()
}

/// One arm of a team comparison against its baseline, paired on the seeds of one world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeamPairing {
    /// World label.
    pub world: String,
    /// The arm's planner.
    pub planner: String,
    /// The arm's K.
    pub drones: usize,
    /// Mean latency of the arm, seconds.
    pub latency_s: Option<f64>,
    /// Mean completeness of the arm.
    pub completeness: Option<f64>,
    /// Latency, arm − baseline, paired.
    pub latency_diff: Paired,
    /// Completeness, arm − baseline, paired.
    pub completeness_diff: Paired,
    /// Runs of the arm with a violation or a separation breach.
    pub unsafe_runs: usize,
    /// Mean duplicated coverage of the arm.
    pub duplicated_coverage: f64,
}

/// Every arm of `records` paired with the arm (`baseline_planner`, `baseline_drones`) of the
/// same world on the same seeds.
pub fn pair_against(records: &[TeamRecord], baseline_planner: &str, baseline_drones: usize) -> Vec<TeamPairing> {
    let mut arms: Vec<(String, String, usize)> = Vec::new();
    for r in records {
        let key = (r.world.clone(), r.planner.clone(), r.drones);
        if !arms.contains(&key) {
            arms.push(key);
        }
    }
    let series = |world: &str, planner: &str, drones: usize, f: &dyn Fn(&TeamRecord) -> Option<f64>| -> Vec<f64> {
        let mut rows: Vec<&TeamRecord> =
            records.iter().filter(|r| r.world == world && r.planner == planner && r.drones == drones).collect();
        rows.sort_by_key(|r| r.seed_index);
        rows.iter().map(|r| f(r).unwrap_or(f64::NAN)).collect()
    };
    let mean = |v: &[f64]| {
        let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        (!f.is_empty()).then(|| f.iter().sum::<f64>() / f.len() as f64)
    };
    arms.iter()
        .map(|(world, planner, drones)| {
            let lat = series(world, planner, *drones, &|r| r.latency_s);
            let comp = series(world, planner, *drones, &|r| r.completeness);
            let rows: Vec<&TeamRecord> =
                records.iter().filter(|r| &r.world == world && &r.planner == planner && r.drones == *drones).collect();
            TeamPairing {
                world: world.clone(),
                planner: planner.clone(),
                drones: *drones,
                latency_s: mean(&lat),
                completeness: mean(&comp),
                latency_diff: paired(&lat, &series(world, baseline_planner, baseline_drones, &|r| r.latency_s)),
                completeness_diff: paired_bounded(
                    &comp,
                    &series(world, baseline_planner, baseline_drones, &|r| r.completeness),
                    Bounds::Unit,
                ),
                unsafe_runs: rows.iter().filter(|r| r.violations + r.separation_breaches > 0).count(),
                duplicated_coverage: rows.iter().map(|r| r.duplicated_coverage).sum::<f64>() / rows.len().max(1) as f64,
            }
        })
        .collect()
}

/// The pairings as a Markdown table.
pub fn pairing_table(rows: &[TeamPairing], baseline: &str) -> String {
    let f = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |x| format!("{x:.p$}"));
    let ci = |p: &Paired, d: usize| match (p.mean_diff, p.ci95) {
        (Some(m), Some(c)) => format!("{m:+.d$} [{:+.d$}, {:+.d$}]", c.lo, c.hi),
        (Some(m), None) => format!("{m:+.d$}"),
        _ => "–".into(),
    };
    let mut out = format!(
        "| world | planner | K | latency s | Δ latency vs {baseline} (95% CI) | completeness | Δ completeness (95% CI) | duplicated coverage | unsafe runs |\n|---|---|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        out += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} | {} |\n",
            r.world,
            r.planner,
            r.drones,
            f(r.latency_s, 1),
            ci(&r.latency_diff, 1),
            f(r.completeness, 2),
            ci(&r.completeness_diff, 2),
            r.duplicated_coverage,
            r.unsafe_runs
        );
    }
    out
}
