//! The closed-loop 3D comparison as a library call: planners x worlds x seeds, whole missions.
//!
//! A [`Compare3dSpec`] expands into an ordered, deterministic job list — world, then planner,
//! then seed ([`Compare3dSpec::all_jobs`]) — and [`compare3d`] flies every job with
//! [`run_mission`] in parallel on the current rayon pool, collecting the results in job order,
//! so the output is the same on any number of threads. `shard: Some((k, n))` keeps only the
//! jobs whose global index is `k mod n`; [`merge`] joins the shards' results into the result
//! of the unsharded spec.
//!
//! # Seeds and pairing
//! Job seed = `seed_base + s` (wrapping) for seed number `s`, the same for every planner and
//! world. The targets are fixed by the world file; the seed drives the perception noise and the
//! planner's random stream ([`crate::mission::streams`]). The paired comparisons
//! ([`PairedRow3d`]) match runs of a planner and of the baseline on the same world and seed.
//!
//! # Planner configuration
//! A job's planner config is the world's own (`world.planner_config()`, the file's `planner`
//! section with the mission's height parameters) with `kind` replaced, then every matching
//! [`PlannerOverride`] applied in spec order ([`Compare3dSpec::config`]). Wall-time search
//! budgets (`pomcp.max_time_ms`) are refused: they would make a run depend on the machine.
//!
//! # Metrics and statistics
//! Per run: the COP metrics of [`CopMetrics`](crate::metrics::cop::CopMetrics) (completeness at the time
//! limit, accuracy, mean latency with never-reported targets at the penalty
//! `time_limit - scope_start`, never-reported count, found share, time to find all), mission
//! time, flight distance, decision epochs, invariant violations, and planner CPU time (a
//! measurement, excluded from equality via [`Compare3dResult::without_timing`]). Per planner
//! and world: [`crate::metrics::stats::Summary`] (mean, sd, Student-t 95% CI, box-plot numbers) of
//! every metric; an undefined value (accuracy without reports, time to find all when a target
//! was never found) is skipped and counted in `Summary::skipped`, never read as 0. Paired:
//! [`crate::metrics::stats::paired`] of `planner - baseline` per seed.
//!
//! No file I/O here: the formatting helpers return Strings and every type is serde
//! (de)serialisable; the CLI writes them (JSON with `serde_json`).

use crate::metrics::stats::{Paired, Summary, paired};
use crate::mission::{EndReason, MissionError, MissionOptions, MissionReport, run_mission};
use crate::sensing::camera::CoverageSampling;
use crate::world::World;
use rayon::prelude::*;
use sarbox_planner::{PlannerConfig, PlannerKind};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use thiserror::Error;

use crate::VERSION;

/// Why a comparison could not be run or merged (bad input, not a bad outcome).
#[derive(Debug, Error)]
pub enum Compare3dError {
    /// A field of the spec is invalid.
    #[error("3D comparison spec: {field}: {why}")]
    Spec {
        /// The offending field.
        field: String,
        /// What is wrong and what to change.
        why: String,
    },
    /// A mission could not be set up (its world or a component rejected its configuration).
    #[error("3D comparison: world {world}, planner {planner}, seed {seed}: {source}")]
    Mission {
        /// World name (spec label).
        world: String,
        /// Planner name.
        planner: String,
        /// The run's seed.
        seed: u64,
        /// The mission's error.
        #[source]
        source: Box<MissionError>,
    },
    /// Results cannot be merged.
    #[error("3D comparison merge: {0}")]
    Merge(String),
}

fn spec_err(field: impl Into<String>, why: impl Into<String>) -> Compare3dError {
    Compare3dError::Spec { field: field.into(), why: why.into() }
}

/// Per-world / per-planner planner hyperparameters applied on top of the world's own config.
///
/// `None` fields leave the value alone; `world` / `planner` `None` match every world / planner.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerOverride {
    /// Spec label of the world this applies to (None = every world).
    pub world: Option<String>,
    /// Planner this applies to (None = every planner).
    pub planner: Option<PlannerKind>,
    /// Discount factor gamma.
    pub discount: Option<f64>,
    /// Token weight alpha.
    pub alpha: Option<f64>,
    /// Search iterations per epoch.
    pub iterations: Option<u32>,
    /// UCT exploration constant c.
    pub c: Option<f64>,
    /// Sparsity threshold P_eps.
    pub p_eps: Option<f64>,
    /// Longest action sequence per epoch (Shrinking's max_level).
    pub max_level: Option<usize>,
    /// Maximum search depth.
    pub max_depth: Option<usize>,
}

impl PlannerOverride {
    /// True when this override applies to the world label and planner.
    pub fn matches(&self, world: &str, planner: PlannerKind) -> bool {
        self.world.as_deref().is_none_or(|w| w == world) && self.planner.is_none_or(|p| p == planner)
    }
    /// Writes the set fields into `cfg`.
    pub fn apply(&self, cfg: &mut PlannerConfig) {
        if let Some(v) = self.discount {
            cfg.pomcp.discount = v;
        }
        if let Some(v) = self.alpha {
            cfg.alpha = v;
        }
        if let Some(v) = self.iterations {
            cfg.pomcp.iterations = v;
        }
        if let Some(v) = self.c {
            cfg.pomcp.c = v;
        }
        if let Some(v) = self.p_eps {
            cfg.p_eps = v;
        }
        if let Some(v) = self.max_level {
            cfg.max_level = v;
        }
        if let Some(v) = self.max_depth {
            cfg.pomcp.max_depth = v;
        }
    }
}

/// The 3D comparison: which worlds, planners and seeds, and how.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Compare3dSpec {
    /// Worlds with their labels (label = the name used in tables and overrides; must be unique).
    pub worlds: Vec<(String, World)>,
    /// Planners, in table order.
    pub planners: Vec<PlannerKind>,
    /// Reference of the paired comparisons (default Lawnmower); compared only if in `planners`.
    #[serde(default = "default_baseline")]
    pub baseline: PlannerKind,
    /// Seeds per (world, planner).
    pub seeds: u32,
    /// Seed of seed number 0; seed number s uses `seed_base + s` (wrapping).
    #[serde(default)]
    pub seed_base: u64,
    /// Keep only jobs with global index % n == k.
    #[serde(default)]
    pub shard: Option<(usize, usize)>,
    /// Hyperparameter overrides, applied in order (see the module doc).
    #[serde(default)]
    pub overrides: Vec<PlannerOverride>,
    /// Keep every run's probability-of-success and running-completeness curves (bigger files).
    #[serde(default)]
    pub keep_curves: bool,
    /// Camera ground-coverage sampling of every mission.
    #[serde(default)]
    pub coverage: CoverageSampling,
}

fn default_baseline() -> PlannerKind {
    PlannerKind::Lawnmower
}

impl Compare3dSpec {
    /// A spec over the given worlds with every planner, Lawnmower as baseline, no overrides.
    pub fn new(worlds: Vec<(String, World)>, seeds: u32) -> Self {
        Self {
            worlds,
            planners: PlannerKind::ALL.to_vec(),
            baseline: PlannerKind::Lawnmower,
            seeds,
            seed_base: 0,
            shard: None,
            overrides: Vec::new(),
            keep_curves: false,
            coverage: CoverageSampling::default(),
        }
    }

    /// Every job in order: world, then planner, then seed (ignores `shard`).
    pub fn all_jobs(&self) -> Vec<Job3d> {
        let mut out = Vec::with_capacity(self.worlds.len() * self.planners.len() * self.seeds as usize);
        for w in 0..self.worlds.len() {
            for &planner in &self.planners {
                for s in 0..self.seeds {
                    out.push(Job3d { index: out.len(), world: w, planner, seed_index: s, seed: self.seed_base.wrapping_add(u64::from(s)) });
                }
            }
        }
        out
    }

    /// The jobs this spec runs: [`Compare3dSpec::all_jobs`] filtered by `shard`, in order.
    pub fn jobs(&self) -> Vec<Job3d> {
        self.all_jobs().into_iter().filter(|j| in_shard(j.index, self.shard)).collect()
    }

    /// The planner config of `planner` on world number `world` (world config, kind, overrides).
    /// None when `world` is out of range.
    pub fn config(&self, world: usize, planner: PlannerKind) -> Option<PlannerConfig> {
        let (label, w) = self.worlds.get(world)?;
        let mut cfg = w.planner_config();
        cfg.kind = planner;
        for o in self.overrides.iter().filter(|o| o.matches(label, planner)) {
            o.apply(&mut cfg);
        }
        Some(cfg)
    }

    /// The mission options of a job's seed.
    pub fn mission_options(&self, seed: u64) -> MissionOptions {
        MissionOptions { seed, coverage: self.coverage, ..MissionOptions::default() }
    }

    /// Checks the spec, naming the bad field: worlds (non-empty, unique labels, valid), planners,
    /// seeds, shard, overrides (known worlds) and every planner config (valid, no wall-time budget).
    pub fn validate(&self) -> Result<(), Compare3dError> {
        if self.worlds.is_empty() {
            return Err(spec_err("worlds", "needs at least one world"));
        }
        if self.planners.is_empty() {
            return Err(spec_err("planners", "needs at least one planner"));
        }
        for (i, p) in self.planners.iter().enumerate() {
            if self.planners[..i].contains(p) {
                return Err(spec_err("planners", format!("{} is listed twice", p.name())));
            }
        }
        if self.seeds == 0 {
            return Err(spec_err("seeds", "must be at least 1"));
        }
        if let Some((k, n)) = self.shard
            && (n == 0 || k >= n)
        {
            return Err(spec_err("shard", format!("({k}, {n}) needs n >= 1 and 0 <= k < n")));
        }
        for (i, (label, w)) in self.worlds.iter().enumerate() {
            if label.is_empty() {
                return Err(spec_err(format!("worlds[{i}]"), "the label is empty"));
            }
            if self.worlds[..i].iter().any(|(l, _)| l == label) {
                return Err(spec_err(format!("worlds[{i}]"), format!("label {label:?} is used twice; labels must be unique")));
            }
            w.validate().map_err(|e| spec_err(format!("worlds[{i}] ({label})"), e.to_string()))?;
        }
        for (i, o) in self.overrides.iter().enumerate() {
            if let Some(w) = &o.world
                && !self.worlds.iter().any(|(l, _)| l == w)
            {
                return Err(spec_err(format!("overrides[{i}].world"), format!("no world labelled {w:?} in the spec")));
            }
        }
        for (wi, (label, _)) in self.worlds.iter().enumerate() {
            for &p in &self.planners {
                let Some(cfg) = self.config(wi, p) else { continue };
                let field = format!("planner {} on world {label}", p.name());
                cfg.validate().map_err(|e| spec_err(&field, e.to_string()))?;
                if cfg.pomcp.max_time_ms.is_some() {
                    return Err(spec_err(
                        field,
                        "pomcp.max_time_ms is set: a wall-time budget makes runs machine-dependent; use an iteration budget",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The spec with the shard filter removed (what shards of one comparison share).
    pub fn unsharded(&self) -> Self {
        Self { shard: None, ..self.clone() }
    }
}

fn in_shard(index: usize, shard: Option<(usize, usize)>) -> bool {
    shard.is_none_or(|(k, n)| n > 0 && index % n == k)
}

/// One job: a planner on a world with one seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Job3d {
    /// Global job index (before sharding).
    pub index: usize,
    /// Index into `spec.worlds`.
    pub world: usize,
    /// Planner.
    pub planner: PlannerKind,
    /// Seed number (0-based, without `seed_base`).
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
}

/// Flies one job and returns the whole mission report (trajectory, epochs, reports, belief
/// snapshots: what the path plot and belief-map figures need), exactly as [`compare3d`] flies it.
pub fn fly(spec: &Compare3dSpec, job: &Job3d) -> Result<MissionReport, Compare3dError> {
    let (label, world) = spec.worlds.get(job.world).ok_or_else(|| spec_err("job.world", format!("{} is out of range", job.world)))?;
    let cfg = spec.config(job.world, job.planner).ok_or_else(|| spec_err("job.world", "out of range"))?;
    let mission_err = |source: MissionError| Compare3dError::Mission {
        world: label.clone(),
        planner: job.planner.name().to_string(),
        seed: job.seed,
        source: Box::new(source),
    };
    let mut planner = sarbox_planner::build_planner(&cfg, &world.grid()).map_err(|e| mission_err(MissionError::Planner(e)))?;
    run_mission(world, planner.as_mut(), &spec.mission_options(job.seed)).map_err(mission_err)
}

/// Per-run curves for figures: probability of success over time and the running COP completeness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunCurves {
    /// (mission time s, probability of success: belief mass swept, weighted by detection probability), about 1 Hz.
    pub success: Vec<(f64, f64)>,
    /// Running COP completeness at t = 0, 1, 2, ... s up to the time limit (None while no target is in scope).
    pub completeness: Vec<Option<f64>>,
}

/// The outcome of one run: small enough to keep for every run and to merge across shards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run3d {
    /// Global job index.
    pub job: usize,
    /// World label.
    pub world: String,
    /// Planner.
    pub planner: PlannerKind,
    /// Seed number.
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
    /// Targets in scope by the time limit.
    pub targets: usize,
    /// COP completeness at the time limit (None without targets).
    pub completeness: Option<f64>,
    /// Time-average of the running completeness.
    pub completeness_time_mean: Option<f64>,
    /// COP accuracy: correct reports / reports (None without reports).
    pub accuracy: Option<f64>,
    /// Reports in the final COP.
    pub reports: usize,
    /// Mean reporting latency, seconds, never-reported targets at the penalty (None without targets).
    pub latency_mean_s: Option<f64>,
    /// Targets never correctly reported.
    pub never_reported: usize,
    /// Share of targets correctly reported at least once.
    pub found_share: Option<f64>,
    /// Time by which every target had been correctly reported, seconds (None if some never was).
    pub time_to_find_all_s: Option<f64>,
    /// Why the mission ended.
    pub end: EndReason,
    /// Mission time at the end, seconds.
    pub duration_s: f64,
    /// Distance flown, metres.
    pub distance_m: f64,
    /// Decision epochs.
    pub epochs: usize,
    /// Epochs in which the fallback planner planned instead (planner error or empty plan).
    pub fallback_epochs: usize,
    /// Waypoints the navigator found unreachable.
    pub unreachable: usize,
    /// Invariant violations (collision or active no-fly volume); 0 in a correct run.
    pub violations: usize,
    /// Planner CPU time over all epochs, seconds (a measurement: differs between runs of the same job).
    pub planner_time_s: f64,
    /// FNV-1a hash of the flown trajectory, the epochs' cells and the reports (same run, same value).
    pub fingerprint: u64,
    /// The run's curves, when the spec keeps them.
    pub curves: Option<RunCurves>,
}

impl Run3d {
    /// The record of a flown job.
    pub fn from_report(job: &Job3d, world: &str, r: &MissionReport, keep_curves: bool) -> Self {
        let c = &r.cop;
        Self {
            job: job.index,
            world: world.to_string(),
            planner: job.planner,
            seed_index: job.seed_index,
            seed: job.seed,
            targets: c.targets,
            completeness: c.completeness,
            completeness_time_mean: c.completeness_time_mean,
            accuracy: c.accuracy,
            reports: c.reports,
            latency_mean_s: c.latency_mean_s,
            never_reported: c.never_reported,
            found_share: c.found_share,
            time_to_find_all_s: c.time_to_find_all_s,
            end: r.end,
            duration_s: r.duration_s,
            distance_m: r.distance_m,
            epochs: r.epochs.len(),
            fallback_epochs: r.epochs.iter().filter(|e| e.fallback.is_some()).count(),
            unreachable: r.unreachable.len(),
            violations: r.violations.len(),
            planner_time_s: r.planner_time_s(),
            fingerprint: r.fingerprint(),
            curves: keep_curves.then(|| RunCurves { success: r.success_curve.clone(), completeness: c.completeness_series.clone() }),
        }
    }
}

/// A per-run metric, for summaries, paired comparisons and figure data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Metric {
    /// COP completeness at the time limit (higher is better).
    Completeness,
    /// Time-average of the running COP completeness (higher is better).
    CompletenessTimeMean,
    /// COP accuracy (higher is better; undefined without reports).
    Accuracy,
    /// Mean COP reporting latency, seconds, with the never-reported penalty (lower is better).
    LatencyMean,
    /// Targets never reported (lower is better).
    NeverReported,
    /// Share of targets found (higher is better).
    FoundShare,
    /// Time to find every target, seconds (lower is better; undefined when one was never found).
    TimeToFindAll,
    /// Mission time, seconds.
    Duration,
    /// Flight distance, metres.
    Distance,
    /// Decision epochs.
    Epochs,
    /// Planner CPU time, seconds (a measurement).
    PlannerTime,
}

impl Metric {
    /// Every metric, in table order.
    pub const ALL: [Metric; 11] = [
        Metric::Completeness,
        Metric::CompletenessTimeMean,
        Metric::Accuracy,
        Metric::LatencyMean,
        Metric::NeverReported,
        Metric::FoundShare,
        Metric::TimeToFindAll,
        Metric::Duration,
        Metric::Distance,
        Metric::Epochs,
        Metric::PlannerTime,
    ];
    /// snake_case name (CSV columns, CLI).
    pub fn name(self) -> &'static str {
        match self {
            Metric::Completeness => "completeness",
            Metric::CompletenessTimeMean => "completeness_time_mean",
            Metric::Accuracy => "accuracy",
            Metric::LatencyMean => "latency_mean_s",
            Metric::NeverReported => "never_reported",
            Metric::FoundShare => "found_share",
            Metric::TimeToFindAll => "time_to_find_all_s",
            Metric::Duration => "duration_s",
            Metric::Distance => "distance_m",
            Metric::Epochs => "epochs",
            Metric::PlannerTime => "planner_time_s",
        }
    }
    /// Human label with unit (tables and figure axes).
    pub fn label(self) -> &'static str {
        match self {
            Metric::Completeness => "COP completeness",
            Metric::CompletenessTimeMean => "COP completeness (time mean)",
            Metric::Accuracy => "COP accuracy",
            Metric::LatencyMean => "COP latency (s)",
            Metric::NeverReported => "Never reported",
            Metric::FoundShare => "Found share",
            Metric::TimeToFindAll => "Time to find all (s)",
            Metric::Duration => "Mission time (s)",
            Metric::Distance => "Distance (m)",
            Metric::Epochs => "Epochs",
            Metric::PlannerTime => "Planner CPU (s)",
        }
    }
    /// True when a larger value is better (completeness, accuracy, found share).
    pub fn higher_is_better(self) -> bool {
        matches!(self, Metric::Completeness | Metric::CompletenessTimeMean | Metric::Accuracy | Metric::FoundShare)
    }
    /// The run's value (None = undefined for this run).
    pub fn of(self, r: &Run3d) -> Option<f64> {
        match self {
            Metric::Completeness => r.completeness,
            Metric::CompletenessTimeMean => r.completeness_time_mean,
            Metric::Accuracy => r.accuracy,
            Metric::LatencyMean => r.latency_mean_s,
            Metric::NeverReported => Some(r.never_reported as f64),
            Metric::FoundShare => r.found_share,
            Metric::TimeToFindAll => r.time_to_find_all_s,
            Metric::Duration => Some(r.duration_s),
            Metric::Distance => Some(r.distance_m),
            Metric::Epochs => Some(r.epochs as f64),
            Metric::PlannerTime => Some(r.planner_time_s),
        }
    }
}

/// Summary of every metric for one planner on one world (or on all worlds pooled).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row3d {
    /// World label, or [`ALL_WORLDS`] for the pooled rows.
    pub world: String,
    /// Planner.
    pub planner: PlannerKind,
    /// Runs.
    pub runs: usize,
    /// COP completeness (None when no run has a value).
    pub completeness: Option<Summary>,
    /// Time-mean of the running completeness.
    pub completeness_time_mean: Option<Summary>,
    /// COP accuracy over runs with at least one report (`skipped` = runs without reports).
    pub accuracy: Option<Summary>,
    /// Mean reporting latency, seconds (never-reported penalty included).
    pub latency_mean_s: Option<Summary>,
    /// Targets never reported.
    pub never_reported: Option<Summary>,
    /// Share of targets found.
    pub found_share: Option<Summary>,
    /// Time to find all, over the runs that found all (`skipped` = runs that did not).
    pub time_to_find_all_s: Option<Summary>,
    /// Share of runs in which every target was correctly reported.
    pub found_all_rate: f64,
    /// Mission time, seconds.
    pub duration_s: Option<Summary>,
    /// Flight distance, metres.
    pub distance_m: Option<Summary>,
    /// Decision epochs.
    pub epochs: Option<Summary>,
    /// Planner CPU time per run, seconds (a measurement).
    pub planner_time_s: Option<Summary>,
    /// Invariant violations over all runs.
    pub violations: usize,
    /// Runs with at least one violation.
    pub runs_with_violations: usize,
    /// Fallback epochs over all runs.
    pub fallback_epochs: usize,
}

/// World label of the pooled rows (every world of the spec together).
pub const ALL_WORLDS: &str = "(all)";

impl Row3d {
    /// Summarises runs (all of one planner; one world or pooled).
    pub fn of(world: &str, planner: PlannerKind, runs: &[&Run3d]) -> Self {
        let s = |m: Metric| Summary::of_options(&runs.iter().map(|r| m.of(r)).collect::<Vec<_>>());
        let n = runs.len();
        Self {
            world: world.to_string(),
            planner,
            runs: n,
            completeness: s(Metric::Completeness),
            completeness_time_mean: s(Metric::CompletenessTimeMean),
            accuracy: s(Metric::Accuracy),
            latency_mean_s: s(Metric::LatencyMean),
            never_reported: s(Metric::NeverReported),
            found_share: s(Metric::FoundShare),
            time_to_find_all_s: s(Metric::TimeToFindAll),
            found_all_rate: if n == 0 { 0.0 } else { runs.iter().filter(|r| r.time_to_find_all_s.is_some()).count() as f64 / n as f64 },
            duration_s: s(Metric::Duration),
            distance_m: s(Metric::Distance),
            epochs: s(Metric::Epochs),
            planner_time_s: s(Metric::PlannerTime),
            violations: runs.iter().map(|r| r.violations).sum(),
            runs_with_violations: runs.iter().filter(|r| r.violations > 0).count(),
            fallback_epochs: runs.iter().map(|r| r.fallback_epochs).sum(),
        }
    }
    /// The summary of a metric.
    pub fn summary(&self, m: Metric) -> Option<&Summary> {
        match m {
            Metric::Completeness => self.completeness.as_ref(),
            Metric::CompletenessTimeMean => self.completeness_time_mean.as_ref(),
            Metric::Accuracy => self.accuracy.as_ref(),
            Metric::LatencyMean => self.latency_mean_s.as_ref(),
            Metric::NeverReported => self.never_reported.as_ref(),
            Metric::FoundShare => self.found_share.as_ref(),
            Metric::TimeToFindAll => self.time_to_find_all_s.as_ref(),
            Metric::Duration => self.duration_s.as_ref(),
            Metric::Distance => self.distance_m.as_ref(),
            Metric::Epochs => self.epochs.as_ref(),
            Metric::PlannerTime => self.planner_time_s.as_ref(),
        }
    }
}

/// Paired comparison `planner - baseline` on the same world and seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedRow3d {
    /// World label, or [`ALL_WORLDS`] (pairs of every world together).
    pub world: String,
    /// The planner compared.
    pub planner: PlannerKind,
    /// The baseline.
    pub baseline: PlannerKind,
    /// Seeds with a run of both planners.
    pub pairs: usize,
    /// Completeness difference (positive = the planner's COP is more complete; `wins` = planner better).
    pub completeness: Paired,
    /// Accuracy difference over the seeds where both have reports (positive = planner more accurate).
    pub accuracy: Paired,
    /// Latency difference, seconds (negative = the planner reports sooner; `losses` = planner better).
    pub latency_mean_s: Paired,
    /// Found-share difference.
    pub found_share: Paired,
    /// Flight distance difference, metres.
    pub distance_m: Paired,
    /// Mission time difference, seconds.
    pub duration_s: Paired,
}

impl PairedRow3d {
    /// Pairs the runs of `planner` and `baseline` by (world, seed) and compares them.
    pub fn of(world: &str, planner: PlannerKind, baseline: PlannerKind, runs: &[&Run3d], bases: &[&Run3d]) -> Self {
        let pairs: Vec<(&Run3d, &Run3d)> =
            runs.iter().filter_map(|r| bases.iter().find(|b| b.seed == r.seed && b.world == r.world).map(|b| (*r, *b))).collect();
        let d = |m: Metric| {
            let nan = f64::NAN;
            let a: Vec<f64> = pairs.iter().map(|(r, _)| m.of(r).unwrap_or(nan)).collect();
            let b: Vec<f64> = pairs.iter().map(|(_, q)| m.of(q).unwrap_or(nan)).collect();
            paired(&a, &b)
        };
        Self {
            world: world.to_string(),
            planner,
            baseline,
            pairs: pairs.len(),
            completeness: d(Metric::Completeness),
            accuracy: d(Metric::Accuracy),
            latency_mean_s: d(Metric::LatencyMean),
            found_share: d(Metric::FoundShare),
            distance_m: d(Metric::Distance),
            duration_s: d(Metric::Duration),
        }
    }
}

/// The comparison's result: the exact spec, the version, every run, summaries and paired rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Compare3dResult {
    /// The sarbox version that produced it.
    pub version: String,
    /// The exact spec (with its shard, if any).
    pub spec: Compare3dSpec,
    /// Every run, in job order.
    pub runs: Vec<Run3d>,
    /// Per (world, planner), in spec order; combinations without runs are left out.
    pub rows: Vec<Row3d>,
    /// Per planner over all worlds pooled (world = [`ALL_WORLDS`]); only with more than one world.
    pub overall: Vec<Row3d>,
    /// Every planner other than the baseline against the baseline, per world, then pooled.
    pub paired: Vec<PairedRow3d>,
}

/// Runs the comparison in parallel on the current rayon pool; results in job order.
pub fn compare3d(spec: &Compare3dSpec) -> Result<Compare3dResult, Compare3dError> {
    compare3d_with_progress(spec, &|_| {})
}

/// [`compare3d`], calling `progress` with every finished run (from worker threads, in
/// completion order; e.g. to advance a progress bar). The result does not depend on it.
pub fn compare3d_with_progress(spec: &Compare3dSpec, progress: &(dyn Fn(&Run3d) + Sync)) -> Result<Compare3dResult, Compare3dError> {
    spec.validate()?;
    let jobs = spec.jobs();
    let runs = jobs
        .par_iter()
        .map(|j| {
            let r = fly(spec, j)?;
            let run = Run3d::from_report(j, &spec.worlds[j.world].0, &r, spec.keep_curves);
            progress(&run);
            Ok(run)
        })
        .collect::<Result<Vec<_>, Compare3dError>>()?;
    Ok(Compare3dResult::from_runs(spec.clone(), runs))
}

/// Merges the results of shards of one comparison into the result of the unsharded spec.
///
/// The specs must agree apart from `shard`, and the versions must be equal; runs are sorted and
/// deduplicated by job index (a job present twice must have the same deterministic content).
pub fn merge(results: Vec<Compare3dResult>) -> Result<Compare3dResult, Compare3dError> {
    let Some(first) = results.first() else { return Err(Compare3dError::Merge("nothing to merge".into())) };
    let spec = first.spec.unsharded();
    let version = first.version.clone();
    let mut runs = Vec::new();
    for (i, r) in results.into_iter().enumerate() {
        if r.spec.unsharded() != spec {
            return Err(Compare3dError::Merge(format!("result {i} comes from a different spec (all but the shard must agree)")));
        }
        if r.version != version {
            return Err(Compare3dError::Merge(format!("result {i} has version {}, result 0 has {version}", r.version)));
        }
        runs.extend(r.runs);
    }
    runs.sort_by_key(|r| r.job);
    for w in runs.windows(2) {
        if w[0].job == w[1].job && w[0].fingerprint != w[1].fingerprint {
            return Err(Compare3dError::Merge(format!("job {} is present twice with different runs", w[0].job)));
        }
    }
    runs.dedup_by_key(|r| r.job);
    let mut out = Compare3dResult::from_runs(spec, runs);
    out.version = version;
    Ok(out)
}

fn fmt_opt(x: Option<f64>, p: usize) -> String {
    x.map_or_else(String::new, |v| format!("{v:.p$}"))
}

impl Compare3dResult {
    /// Aggregates runs (sorted and deduplicated by job) into rows and paired comparisons.
    pub fn from_runs(spec: Compare3dSpec, mut runs: Vec<Run3d>) -> Self {
        runs.sort_by_key(|r| r.job);
        runs.dedup_by_key(|r| r.job);
        let sel = |w: Option<&str>, p: PlannerKind| -> Vec<&Run3d> {
            runs.iter().filter(|r| r.planner == p && w.is_none_or(|w| r.world == w)).collect()
        };
        let mut rows = Vec::new();
        let mut paired = Vec::new();
        let mut overall = Vec::new();
        let base = spec.baseline;
        let compare_to_base = spec.planners.contains(&base);
        for (label, _) in &spec.worlds {
            for &p in &spec.planners {
                let rs = sel(Some(label), p);
                if !rs.is_empty() {
                    rows.push(Row3d::of(label, p, &rs));
                }
            }
            if compare_to_base {
                let bs = sel(Some(label), base);
                for &p in spec.planners.iter().filter(|&&p| p != base) {
                    let rs = sel(Some(label), p);
                    if !rs.is_empty() && !bs.is_empty() {
                        paired.push(PairedRow3d::of(label, p, base, &rs, &bs));
                    }
                }
            }
        }
        if spec.worlds.len() > 1 {
            for &p in &spec.planners {
                let rs = sel(None, p);
                if !rs.is_empty() {
                    overall.push(Row3d::of(ALL_WORLDS, p, &rs));
                }
            }
            if compare_to_base {
                let bs = sel(None, base);
                for &p in spec.planners.iter().filter(|&&p| p != base) {
                    let rs = sel(None, p);
                    if !rs.is_empty() && !bs.is_empty() {
                        paired.push(PairedRow3d::of(ALL_WORLDS, p, base, &rs, &bs));
                    }
                }
            }
        }
        Self { version: VERSION.to_string(), spec, runs, rows, overall, paired }
    }

    /// The row of a planner on a world label ([`ALL_WORLDS`] for the pooled row).
    pub fn row(&self, world: &str, planner: PlannerKind) -> Option<&Row3d> {
        self.rows.iter().chain(&self.overall).find(|r| r.world == world && r.planner == planner)
    }

    /// The paired comparison of a planner against the baseline on a world label (or [`ALL_WORLDS`]).
    pub fn paired_row(&self, world: &str, planner: PlannerKind) -> Option<&PairedRow3d> {
        self.paired.iter().find(|r| r.world == world && r.planner == planner)
    }

    /// The runs of a planner on a world label, in seed order.
    pub fn runs_of(&self, world: &str, planner: PlannerKind) -> Vec<&Run3d> {
        self.runs.iter().filter(|r| r.planner == planner && (world == ALL_WORLDS || r.world == world)).collect()
    }

    /// Per-run values of a metric for a planner on a world (box plots); undefined values left out.
    pub fn values(&self, world: &str, planner: PlannerKind, m: Metric) -> Vec<f64> {
        self.runs_of(world, planner).into_iter().filter_map(|r| m.of(r)).collect()
    }

    /// Mean probability of success at t = 0, 1, ..., time limit s over the runs with curves of a
    /// planner on a world; a run that ended early keeps its last value. Empty without curves.
    pub fn mean_success_curve(&self, world: &str, planner: PlannerKind) -> Vec<(f64, f64)> {
        let Some((_, w)) = self.spec.worlds.iter().find(|(l, _)| l == world) else { return Vec::new() };
        let curves: Vec<&RunCurves> = self.runs_of(world, planner).into_iter().filter_map(|r| r.curves.as_ref()).collect();
        if curves.is_empty() {
            return Vec::new();
        }
        let limit = w.mission.time_limit_s.max(0.0).floor() as usize;
        (0..=limit)
            .map(|k| {
                let t = k as f64;
                let sum: f64 = curves.iter().map(|c| value_at(&c.success, t)).sum();
                (t, sum / curves.len() as f64)
            })
            .collect()
    }

    /// The result with every planner-time measurement zeroed (what must be equal across runs and thread counts).
    pub fn without_timing(&self) -> Self {
        let mut t = self.clone();
        t.runs.iter_mut().for_each(|r| r.planner_time_s = 0.0);
        t.rows.iter_mut().chain(t.overall.iter_mut()).for_each(|r| r.planner_time_s = None);
        t
    }

    /// Markdown: per world, mean [95% CI] of the main metrics per planner, then the paired
    /// differences against the baseline; then the same over all worlds pooled.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let seeds = self.spec.seeds;
        let _ = writeln!(
            s,
            "3D closed-loop comparison (sarbox {}): mean [Student-t 95% CI] over {} seeds (seed {}..); latency counts a never-reported target at the time limit.\n",
            self.version, seeds, self.spec.seed_base
        );
        let cell = |m: Option<&Summary>, p: usize| match m {
            None => "–".to_string(),
            Some(m) => match (m.ci95_lo, m.ci95_hi) {
                (Some(lo), Some(hi)) => format!("{:.p$} [{lo:.p$}, {hi:.p$}]", m.mean),
                _ => format!("{:.p$}", m.mean),
            },
        };
        let pc = |d: &Paired, p: usize| match (d.mean_diff, d.ci95) {
            (Some(m), Some((lo, hi))) => {
                let star = if lo > 0.0 || hi < 0.0 { " *" } else { "" };
                format!("{m:+.p$} [{lo:+.p$}, {hi:+.p$}]{star} ({}/{}/{})", d.wins, d.losses, d.ties)
            }
            (Some(m), None) => format!("{m:+.p$} ({}/{}/{})", d.wins, d.losses, d.ties),
            _ => "–".to_string(),
        };
        let mut worlds: Vec<&str> = self.spec.worlds.iter().map(|(l, _)| l.as_str()).collect();
        if !self.overall.is_empty() {
            worlds.push(ALL_WORLDS);
        }
        for w in worlds {
            let rows: Vec<&Row3d> = self.rows.iter().chain(&self.overall).filter(|r| r.world == w).collect();
            if rows.is_empty() {
                continue;
            }
            let title = if w == ALL_WORLDS { "All worlds pooled".to_string() } else { w.to_string() };
            let _ = writeln!(s, "### {title}\n");
            s.push_str("| Planner | Runs | Completeness | Accuracy | Latency (s) | Never rep. | Found all | Distance (m) | Epochs | Planner CPU (s) | Violations |\n");
            s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
            for r in rows {
                let acc_note = match r.accuracy {
                    Some(a) if a.skipped > 0 => format!(" ({} w/o reports)", a.skipped),
                    None => format!(" ({} w/o reports)", r.runs),
                    _ => String::new(),
                };
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {}{} | {} | {} | {:.0}% | {} | {} | {} | {} |",
                    r.planner.name(),
                    r.runs,
                    cell(r.completeness.as_ref(), 2),
                    cell(r.accuracy.as_ref(), 2),
                    acc_note,
                    cell(r.latency_mean_s.as_ref(), 0),
                    r.never_reported.map_or("–".into(), |m| format!("{:.2}", m.mean)),
                    100.0 * r.found_all_rate,
                    r.distance_m.map_or("–".into(), |m| format!("{:.0}", m.mean)),
                    r.epochs.map_or("–".into(), |m| format!("{:.1}", m.mean)),
                    r.planner_time_s.map_or("–".into(), |m| format!("{:.2}", m.mean)),
                    r.violations
                );
            }
            let ps: Vec<&PairedRow3d> = self.paired.iter().filter(|p| p.world == w).collect();
            if let Some(p0) = ps.first() {
                let _ = writeln!(
                    s,
                    "\nPaired on the same seeds (planner − {}): mean [95% CI] (planner > / < / = baseline); * = CI excludes 0\n",
                    p0.baseline.name()
                );
                s.push_str("| Planner | Pairs | Δ Completeness | Δ Accuracy | Δ Latency (s) |\n|---|---:|---:|---:|---:|\n");
                for p in ps {
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} | {} |",
                        p.planner.name(),
                        p.pairs,
                        pc(&p.completeness, 2),
                        pc(&p.accuracy, 2),
                        pc(&p.latency_mean_s, 0)
                    );
                }
            }
            s.push('\n');
        }
        s
    }

    /// Every run as CSV, one line per run (header included; empty field = undefined).
    pub fn runs_csv(&self) -> String {
        let mut s = String::from(
            "job,world,planner,seed_index,seed,targets,completeness,completeness_time_mean,accuracy,reports,latency_mean_s,never_reported,found_share,time_to_find_all_s,end,duration_s,distance_m,epochs,fallback_epochs,unreachable,violations,planner_time_s,fingerprint\n",
        );
        for r in &self.runs {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:?},{:.3},{:.3},{},{},{},{},{:.6},{:016x}",
                r.job,
                csv_field(&r.world),
                r.planner.name(),
                r.seed_index,
                r.seed,
                r.targets,
                fmt_opt(r.completeness, 6),
                fmt_opt(r.completeness_time_mean, 6),
                fmt_opt(r.accuracy, 6),
                r.reports,
                fmt_opt(r.latency_mean_s, 3),
                r.never_reported,
                fmt_opt(r.found_share, 6),
                fmt_opt(r.time_to_find_all_s, 3),
                r.end,
                r.duration_s,
                r.distance_m,
                r.epochs,
                r.fallback_epochs,
                r.unreachable,
                r.violations,
                r.planner_time_s,
                r.fingerprint
            );
        }
        s
    }

    /// Per (world, planner) summaries as CSV: n, skipped, mean, sd, CI and quartiles of every
    /// metric (header included; empty field = undefined). Pooled rows come last.
    pub fn summary_csv(&self) -> String {
        let mut s = String::from("world,planner,runs,found_all_rate,violations");
        for m in Metric::ALL {
            let n = m.name();
            let _ = write!(s, ",{n}_n,{n}_skipped,{n}_mean,{n}_sd,{n}_ci_lo,{n}_ci_hi,{n}_min,{n}_q1,{n}_median,{n}_q3,{n}_max");
        }
        s.push('\n');
        for r in self.rows.iter().chain(&self.overall) {
            let _ = write!(s, "{},{},{},{:.4},{}", csv_field(&r.world), r.planner.name(), r.runs, r.found_all_rate, r.violations);
            for m in Metric::ALL {
                match r.summary(m) {
                    Some(x) => {
                        let _ = write!(
                            s,
                            ",{},{},{:.6},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6}",
                            x.n,
                            x.skipped,
                            x.mean,
                            fmt_opt(x.sd, 6),
                            fmt_opt(x.ci95_lo, 6),
                            fmt_opt(x.ci95_hi, 6),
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

    /// The paired comparisons as CSV (header included; empty field = undefined).
    pub fn paired_csv(&self) -> String {
        let mut s = String::from("world,planner,baseline,pairs");
        for m in ["completeness", "accuracy", "latency_mean_s", "found_share", "distance_m", "duration_s"] {
            let _ = write!(s, ",d_{m}_n,d_{m}_mean,d_{m}_ci_lo,d_{m}_ci_hi,d_{m}_wins,d_{m}_losses,d_{m}_ties");
        }
        s.push('\n');
        for p in &self.paired {
            let _ = write!(s, "{},{},{},{}", csv_field(&p.world), p.planner.name(), p.baseline.name(), p.pairs);
            for d in [&p.completeness, &p.accuracy, &p.latency_mean_s, &p.found_share, &p.distance_m, &p.duration_s] {
                let _ = write!(
                    s,
                    ",{},{},{},{},{},{},{}",
                    d.n,
                    fmt_opt(d.mean_diff, 6),
                    fmt_opt(d.ci95.map(|c| c.0), 6),
                    fmt_opt(d.ci95.map(|c| c.1), 6),
                    d.wins,
                    d.losses,
                    d.ties
                );
            }
            s.push('\n');
        }
        s
    }

    /// Long-format CSV of the kept curves: world, planner, seed, t_s, probability of success,
    /// running completeness (empty when undefined or not sampled at that time). Header only without curves.
    pub fn curves_csv(&self) -> String {
        let mut s = String::from("world,planner,seed,t_s,p_success,completeness\n");
        for r in &self.runs {
            let Some(c) = &r.curves else { continue };
            let limit = c.completeness.len().saturating_sub(1).max(c.success.last().map_or(0.0, |x| x.0).ceil() as usize);
            for k in 0..=limit {
                let t = k as f64;
                let _ = writeln!(
                    s,
                    "{},{},{},{},{:.6},{}",
                    csv_field(&r.world),
                    r.planner.name(),
                    r.seed,
                    k,
                    value_at(&c.success, t),
                    fmt_opt(c.completeness.get(k).copied().flatten(), 6)
                );
            }
        }
        s
    }
}

/// The value of a time series at `t`: the last sample at or before `t` (+1e-6 s), else the first.
fn value_at(series: &[(f64, f64)], t: f64) -> f64 {
    let mut v = series.first().map_or(0.0, |x| x.1);
    for &(ts, x) in series {
        if ts <= t + 1e-6 {
            v = x;
        } else {
            break;
        }
    }
    v
}

/// Quotes a CSV field when it contains a comma, quote or newline.
fn csv_field(x: &str) -> String {
    if x.contains([',', '"', '\n', '\r']) { format!("\"{}\"", x.replace('"', "\"\"")) } else { x.to_string() }
}
