//! The paper's 2D experiments on the engine: what the sweep ([`super::sweep`]) and the planner
//! comparison ([`Compare2dSpec`]) share — records, metrics, the runner — and the comparison.
//!
//! Jobs: the sweep runs discount, then alpha, then belief, then seed; the comparison belief,
//! then planner, then seed. Job seed = `seeds.base + s`
//! for seed number `s`, independent of planner and hyperparameters; a run's target placement
//! depends on the seed only (see [`crate::seed`]), so every planner and every cell faces the
//! same hidden targets on seed `s`, which the paired differences use.
//!
//! Metrics ([`METRICS_2D`]): decision epochs to find all targets (a run that did not find
//! them all — epoch limit, planner failure, empty plan — counts as the epoch limit, the
//! paper's convention), moves, flight distance, planner CPU time (a measurement); success =
//! every target found.

use super::engine::{self, Experiment, Record, Spec};
use super::seeds::Seeds;
use super::table::{Better, Comparable, Comparison, MetricDef};
use super::{ExperimentError, JobDone};
use crate::grid2d::{BeliefKind, EndReason, Run2d, Scenario2d, World2d};
use crate::metrics::stats::Bounds;
use sarbox_planner::{DistanceCache, Grid, Planner, PlannerConfig, PlannerError, PlannerKind, build_planner_sharing};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Builds a planner from a config: [`build_planner_sharing`] or a test double.
pub type PlannerFactory = dyn Fn(&PlannerConfig, &Grid) -> Result<Box<dyn Planner + Send>, PlannerError> + Sync;

/// The outcome of one 2D job, small enough to keep for every run and to merge across shards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run2dRecord {
    /// Global job index.
    pub job: usize,
    /// Planner that flew the run.
    pub planner: PlannerKind,
    /// Prior belief type.
    pub belief: BeliefKind,
    /// Discount factor of the planner.
    pub discount: f64,
    /// Token weight alpha of the planner.
    pub alpha: f64,
    /// Arm label: the planner (comparison) or the (discount, alpha) cell (sweep).
    pub arm: String,
    /// Seed number (0-based, without the seed base).
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
    /// Decision epochs to find all targets (the epoch limit when not all were found).
    pub epochs_to_find_all: u32,
    /// Decision epochs used.
    pub epochs: u32,
    /// Moves flown.
    pub steps: u32,
    /// The most moves the run could fly: the epoch limit times the planner's longest action
    /// sequence (Shrinking's max_level, 1 for the others). None in records of older versions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<u64>,
    /// Flight distance, metres.
    pub distance_m: f64,
    /// Planner CPU time, seconds (a measurement: differs between runs of the same job).
    pub planner_time_s: f64,
    /// Search iterations over the run.
    pub iterations: u64,
    /// Targets found.
    pub targets_found: usize,
    /// True when every target was found.
    pub found_all: bool,
    /// True when the planner failed or returned an empty plan.
    pub planner_stuck: bool,
    /// Rejected plan steps (entering an obstacle / no-fly cell etc.).
    pub violations: usize,
    /// [`Run2d::fingerprint`] of the run.
    pub fingerprint: u64,
}

impl Run2dRecord {
    fn new(job: usize, cfg: &PlannerConfig, belief: BeliefKind, arm: String, seed_index: u32, run: &Run2d) -> Self {
        Self {
            job,
            planner: cfg.kind,
            belief,
            discount: cfg.pomcp.discount,
            alpha: cfg.alpha,
            arm,
            seed_index,
            seed: run.seed,
            epochs_to_find_all: run.epochs_to_find_all(),
            epochs: run.epochs,
            steps: run.steps,
            max_steps: Some(u64::from(run.epoch_limit) * cfg.max_sequence_len() as u64),
            distance_m: run.distance_m,
            planner_time_s: run.planner_time_s,
            iterations: run.iterations,
            targets_found: run.targets_found,
            found_all: run.found_all,
            planner_stuck: matches!(run.end, EndReason::PlannerFailed(_) | EndReason::EmptyPlan),
            violations: run.violations.len(),
            fingerprint: run.fingerprint(),
        }
    }
}

impl Record for Run2dRecord {
    fn job(&self) -> usize {
        self.job
    }
    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }
    fn describe(&self) -> String {
        format!("{} on {}, seed {}", self.arm, self.belief.name(), self.seed)
    }
    fn without_timing(&self) -> Self {
        Self { planner_time_s: 0.0, ..self.clone() }
    }
}

impl Comparable for Run2dRecord {
    fn group(&self) -> &str {
        self.belief.label()
    }
    fn arm(&self) -> &str {
        &self.arm
    }
    fn pair_key(&self) -> u64 {
        self.seed
    }
    fn success(&self) -> bool {
        self.found_all
    }
    fn violations(&self) -> usize {
        self.violations
    }
}

/// The 2D metrics, in table order.
pub const METRICS_2D: [MetricDef<Run2dRecord>; 4] = [
    MetricDef::new("epochs", "Epochs", Bounds::NonNegative, Better::Lower, 1, true, true, |r| Some(r.epochs_to_find_all as f64)),
    MetricDef::new("steps", "Steps", Bounds::NonNegative, Better::Lower, 1, true, true, |r: &Run2dRecord| Some(r.steps as f64))
        .bounded_by(|r| r.max_steps.map(|m| m as f64)),
    MetricDef::new("distance_m", "Distance (m)", Bounds::NonNegative, Better::Lower, 0, true, true, |r| Some(r.distance_m)),
    MetricDef::new("planning_time_s", "Planning time (s)", Bounds::NonNegative, Better::Lower, 3, true, true, |r: &Run2dRecord| {
        Some(r.planner_time_s)
    })
    .measured(),
];

/// [`METRICS_2D`] with the epochs bounded by the scenario's epoch cap: a run that hits the
/// cap counts as `epoch_limit` epochs, so no mean or interval can lie above it.
pub fn metrics_2d(epoch_limit: u32) -> [MetricDef<Run2dRecord>; 4] {
    let mut m = METRICS_2D;
    for d in m.iter_mut().filter(|d| d.name == "epochs") {
        d.bounds = Bounds::Range { lo: 0.0, hi: f64::from(epoch_limit) };
    }
    m
}

/// Makes the scenario and config agree on world facts: the planner's p_detect, raster and
/// height parameters are taken from the scenario.
pub(super) fn align(cfg: &mut PlannerConfig, sc: &Scenario2d) {
    cfg.p_detect = sc.p_detect;
    cfg.raster_m = sc.raster_m;
    cfg.height = sc.height.clone();
}

pub(super) fn planner_err(e: PlannerError) -> ExperimentError {
    match e {
        PlannerError::Param { name, why } => ExperimentError::Spec { field: name, why },
        other => ExperimentError::Spec { field: "scenario".into(), why: other.to_string() },
    }
}

pub(super) fn worlds(sc: &Scenario2d, beliefs: &[BeliefKind]) -> Result<Vec<(BeliefKind, World2d)>, ExperimentError> {
    if beliefs.is_empty() {
        return Err(ExperimentError::spec("beliefs", "needs at least one belief type"));
    }
    beliefs.iter().map(|b| Ok((*b, World2d::new(&sc.clone().with_belief(*b)).map_err(planner_err)?))).collect()
}

/// The crate's planners for every job of one scenario: every POMCP planner shares one
/// shortest-path cache of the scenario's airspace (fields computed once, values unchanged).
pub fn shared_factory() -> Box<PlannerFactory> {
    let cache = Arc::new(DistanceCache::new());
    Box::new(move |cfg: &PlannerConfig, grid: &Grid| build_planner_sharing(cfg, grid, &cache))
}

/// The sweep or the comparison, prepared to run: the spec, a world per belief and the planners.
pub struct Grid2dRun<'a, S> {
    spec: &'a S,
    worlds: Vec<(BeliefKind, World2d)>,
    factory: &'a PlannerFactory,
}

/// What the two 2D specs share: a scenario, beliefs, and a planner config per job.
pub trait Grid2dSpec: Spec + Sync {
    /// Every job: (planner config, belief, arm label, seed number, seed), in order.
    fn job_list(&self) -> Vec<Job2d>;
    /// The map.
    fn scenario(&self) -> &Scenario2d;
    /// The belief types.
    fn beliefs(&self) -> &[BeliefKind];
    /// Checks the spec, naming the bad field.
    fn validate(&self) -> Result<(), ExperimentError>;
}

/// One 2D job: a planner configuration on a belief with one seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Job2d {
    /// The planner configuration (scenario facts aligned).
    pub config: PlannerConfig,
    /// Belief type.
    pub belief: BeliefKind,
    /// Arm label.
    pub arm: String,
    /// Seed number.
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
}

impl<S: Grid2dSpec> Experiment for Grid2dRun<'_, S> {
    type Job = Job2d;
    type Record = Run2dRecord;
    fn jobs(&self) -> Vec<Job2d> {
        self.spec.job_list()
    }
    fn run_job(&self, index: usize, j: &Job2d) -> Result<Run2dRecord, ExperimentError> {
        // `worlds` is built from the same belief list as the jobs; fall back to the first world rather than panic.
        let w = self.worlds.iter().find(|(k, _)| *k == j.belief).map_or(&self.worlds[0].1, |(_, w)| w);
        let mut planner = (self.factory)(&j.config, &w.scenario().grid).map_err(|e| ExperimentError::Planner {
            job: index,
            label: j.arm.clone(),
            source: e,
        })?;
        let run = w.run(planner.as_mut(), j.seed);
        Ok(Run2dRecord::new(index, &j.config, j.belief, j.arm.clone(), j.seed_index, &run))
    }
}

/// Runs a 2D spec with the crate's planners (see [`shared_factory`]).
pub fn run<S: Grid2dSpec>(spec: &S, progress: &(dyn Fn(&JobDone) + Sync)) -> Result<Vec<Run2dRecord>, ExperimentError> {
    run_stored(spec, progress, &engine::NoStore)
}

/// [`run`], resuming from and keeping finished jobs in `store`.
pub fn run_stored<S: Grid2dSpec>(
    spec: &S,
    progress: &(dyn Fn(&JobDone) + Sync),
    store: &dyn engine::JobStore,
) -> Result<Vec<Run2dRecord>, ExperimentError> {
    spec.validate()?;
    let worlds = worlds(spec.scenario(), spec.beliefs())?;
    engine::run_stored(&Grid2dRun { spec, worlds, factory: &*shared_factory() }, spec.shard(), progress, store)
}

/// Runs a 2D spec with planners from `factory`, in parallel on the current rayon pool.
pub fn run_with<S: Grid2dSpec>(
    spec: &S,
    factory: &PlannerFactory,
    progress: &(dyn Fn(&JobDone) + Sync),
) -> Result<Vec<Run2dRecord>, ExperimentError> {
    spec.validate()?;
    let worlds = worlds(spec.scenario(), spec.beliefs())?;
    engine::run(&Grid2dRun { spec, worlds, factory }, spec.shard(), progress)
}

pub(super) fn paper_base() -> PlannerConfig {
    let mut base = PlannerConfig::of(PlannerKind::Shrinking);
    base.pomcp.iterations = 3000;
    base.pomcp.c = std::f64::consts::SQRT_2;
    base
}

/// Hyperparameters used for the POMCP planners on one belief type.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tuned {
    /// Belief type.
    pub belief: BeliefKind,
    /// Discount factor.
    pub discount: f64,
    /// Token weight alpha.
    pub alpha: f64,
}

impl Tuned {
    /// The paper's Table bold entries: uniform (0.995, 0), one peak (0.995, 10), three peaks (0.995, 10).
    pub fn paper() -> Vec<Tuned> {
        vec![
            Tuned { belief: BeliefKind::Uniform, discount: 0.995, alpha: 0.0 },
            Tuned { belief: BeliefKind::OnePeak, discount: 0.995, alpha: 10.0 },
            Tuned { belief: BeliefKind::ThreePeaks, discount: 0.995, alpha: 10.0 },
        ]
    }
    /// The best cell per belief of a sweep table.
    pub fn from_sweep(t: &super::sweep::SweepTable) -> Vec<Tuned> {
        t.beliefs.iter().filter_map(|b| t.best(*b).map(|(discount, alpha)| Tuned { belief: *b, discount, alpha })).collect()
    }
}

/// The paper's comparison: several planners on several beliefs over the same seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Compare2dSpec {
    /// The map; its `belief` is replaced by each entry of `beliefs`.
    pub scenario: Scenario2d,
    /// Belief types.
    pub beliefs: Vec<BeliefKind>,
    /// Planners, in table order.
    pub planners: Vec<PlannerKind>,
    /// The baseline of the paired differences (planner − baseline); compared only if in `planners`.
    pub baseline: PlannerKind,
    /// Settings shared by all planners (its `kind` is replaced per planner).
    pub base: PlannerConfig,
    /// Discount and alpha per belief (applied to every planner; only the POMCP ones use them).
    pub tuned: Vec<Tuned>,
    /// Seeds per (planner, belief), their base and the shard this spec runs.
    pub seeds: Seeds,
}

impl Default for Compare2dSpec {
    fn default() -> Self {
        Self {
            scenario: Scenario2d::paper(BeliefKind::Uniform),
            beliefs: BeliefKind::ALL.to_vec(),
            planners: PlannerKind::ALL.to_vec(),
            baseline: PlannerKind::Lawnmower,
            base: paper_base(),
            tuned: Tuned::paper(),
            seeds: Seeds::new(30),
        }
    }
}

impl Compare2dSpec {
    /// The planner configuration for a planner on a belief (tuned values and scenario facts applied).
    pub fn config(&self, planner: PlannerKind, belief: BeliefKind) -> PlannerConfig {
        let mut c = self.base.clone();
        c.kind = planner;
        if let Some(t) = self.tuned.iter().find(|t| t.belief == belief) {
            c.pomcp.discount = t.discount;
            c.alpha = t.alpha;
        }
        align(&mut c, &self.scenario);
        c
    }
    /// The comparison table of these records.
    pub fn table(&self, records: &[Run2dRecord]) -> Comparison {
        let groups: Vec<String> = self.beliefs.iter().map(|b| b.label().to_string()).collect();
        let arms: Vec<String> = self.planners.iter().map(|p| p.name().to_string()).collect();
        Comparison::build(records, &groups, &arms, Some(self.baseline.name()), &metrics_2d(self.scenario.epoch_limit))
    }
}

impl Spec for Compare2dSpec {
    fn seeds(&self) -> &Seeds {
        &self.seeds
    }
    fn seeds_mut(&mut self) -> &mut Seeds {
        &mut self.seeds
    }
}

impl Grid2dSpec for Compare2dSpec {
    fn job_list(&self) -> Vec<Job2d> {
        let mut out = Vec::new();
        for &belief in &self.beliefs {
            for &p in &self.planners {
                for (seed_index, seed) in self.seeds.iter() {
                    out.push(Job2d { config: self.config(p, belief), belief, arm: p.name().to_string(), seed_index, seed });
                }
            }
        }
        out
    }
    fn scenario(&self) -> &Scenario2d {
        &self.scenario
    }
    fn beliefs(&self) -> &[BeliefKind] {
        &self.beliefs
    }
    fn validate(&self) -> Result<(), ExperimentError> {
        self.seeds.validate()?;
        if self.planners.is_empty() {
            return Err(ExperimentError::spec("planners", "needs at least one planner"));
        }
        for (i, p) in self.planners.iter().enumerate() {
            if self.planners[..i].contains(p) {
                return Err(ExperimentError::spec("planners", format!("{} is listed twice", p.name())));
            }
        }
        for &p in &self.planners {
            for &b in &self.beliefs {
                self.config(p, b).validate().map_err(planner_err)?;
            }
        }
        worlds(&self.scenario, &self.beliefs).map(|_| ())
    }
}

pub use super::sweep::{SweepSpec, SweepTable, cell_label};
