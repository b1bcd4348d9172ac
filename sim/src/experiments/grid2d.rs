//! The paper's 2D experiments as library calls: the hyperparameter sweep and the planner comparison.
//!
//! Both expand a spec into an ordered, deterministic job list (one job = one
//! planner configuration on one belief with one seed), run the jobs in
//! parallel with rayon and collect the results in job order, so the output is
//! the same on any number of threads. A `shard: Some((k, n))` keeps only the
//! jobs whose global index is `k mod n`; the [`RunRecord`]s of all shards can
//! later be merged with `SweepTable::from_records` / `CompareTable::from_records`.
//!
//! Seeds: job seed = `seed_base + s` for seed number `s`, independent of the
//! planner and its hyperparameters. Because a run's target placement depends
//! on the seed only (see [`crate::grid2d::streams`]), every planner and every
//! hyperparameter cell faces the same hidden targets on seed `s`: the paired
//! differences in [`CompareTable`] use that.
//!
//! Statistics: mean, sample standard deviation, standard error sd/sqrt(n) and
//! a Student-t 95% confidence interval mean ± t(0.975, n-1)·SE, with the quantile
//! of [`crate::metrics::stats::t95`] (a table for df ≤ 30, Cornish–Fisher beyond).
//! Epochs to find all targets count a run that did not find them all (epoch
//! limit hit, planner failure or empty plan) as the epoch limit (paper: 100).
//!
//! No file I/O here: formatting helpers return Strings; the CLI writes them.

use crate::grid2d::{BeliefKind, EndReason, Run2d, Scenario2d, World2d};
use rayon::prelude::*;
use sarbox_planner::rollout::DistanceCache;
use sarbox_planner::{Grid, Planner, PlannerConfig, PlannerError, PlannerKind, ShrinkingPomcp};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::sync::Arc;

/// Builds a planner from a config: [`sarbox_planner::build_planner`] or a test double.
pub type PlannerFactory = dyn Fn(&PlannerConfig, &Grid) -> Result<Box<dyn Planner + Send>, PlannerError> + Sync;

/// Two-sided 95% Student-t quantile t(0.975, df): the one in [`crate::metrics::stats`].
pub use crate::metrics::stats::t95;

/// Mean, spread and 95% confidence interval of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Sample size.
    pub n: usize,
    /// Mean (0 for an empty sample).
    pub mean: f64,
    /// Sample standard deviation (n - 1 denominator; 0 when n < 2).
    pub sd: f64,
    /// Standard error of the mean, sd / sqrt(n).
    pub se: f64,
    /// Lower end of the Student-t 95% CI (= mean when n < 2).
    pub ci_lo: f64,
    /// Upper end of the Student-t 95% CI (= mean when n < 2).
    pub ci_hi: f64,
}

impl Summary {
    /// Summarises a sample (never NaN for finite inputs; an empty sample gives all zeros).
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len();
        if n == 0 {
            return Self { n, mean: 0.0, sd: 0.0, se: 0.0, ci_lo: 0.0, ci_hi: 0.0 };
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        if n < 2 {
            return Self { n, mean, sd: 0.0, se: 0.0, ci_lo: mean, ci_hi: mean };
        }
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sd = var.sqrt();
        let se = sd / (n as f64).sqrt();
        let h = t95(n - 1) * se;
        Self { n, mean, sd, se, ci_lo: mean - h, ci_hi: mean + h }
    }
    /// Half-width of the 95% CI.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.ci_hi - self.ci_lo)
    }
    /// True when the 95% CI excludes 0 (for paired differences: a significant difference).
    pub fn excludes_zero(&self) -> bool {
        self.n >= 2 && (self.ci_hi < 0.0 || self.ci_lo > 0.0)
    }
}

/// The outcome of one job, small enough to keep for every run and to merge across shards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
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
    /// Seed number (0-based, without `seed_base`).
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
    /// Decision epochs to find all targets (the epoch limit when not all were found).
    pub epochs_to_find_all: u32,
    /// Decision epochs used.
    pub epochs: u32,
    /// Moves flown.
    pub steps: u32,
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

impl RunRecord {
    fn new(job: usize, cfg: &PlannerConfig, belief: BeliefKind, seed_index: u32, run: &Run2d) -> Self {
        Self {
            job,
            planner: cfg.kind,
            belief,
            discount: cfg.pomcp.discount,
            alpha: cfg.alpha,
            seed_index,
            seed: run.seed,
            epochs_to_find_all: run.epochs_to_find_all(),
            epochs: run.epochs,
            steps: run.steps,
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

/// Makes the scenario and config agree on world facts: the planner's p_detect, raster and
/// height parameters are taken from the scenario.
fn align(cfg: &mut PlannerConfig, sc: &Scenario2d) {
    cfg.p_detect = sc.p_detect;
    cfg.raster_m = sc.raster_m;
    cfg.height = sc.height.clone();
}

fn check_shard(shard: Option<(usize, usize)>) -> Result<(), PlannerError> {
    if let Some((k, n)) = shard
        && (n == 0 || k >= n)
    {
        return Err(PlannerError::param("shard", format!("({k}, {n}) needs n >= 1 and 0 <= k < n")));
    }
    Ok(())
}

fn in_shard(index: usize, shard: Option<(usize, usize)>) -> bool {
    shard.is_none_or(|(k, n)| n > 0 && index % n == k)
}

fn worlds(sc: &Scenario2d, beliefs: &[BeliefKind]) -> Result<Vec<(BeliefKind, World2d)>, PlannerError> {
    if beliefs.is_empty() {
        return Err(PlannerError::param("beliefs", "needs at least one belief type"));
    }
    beliefs.iter().map(|b| Ok((*b, World2d::new(&sc.clone().with_belief(*b))?))).collect()
}

fn world_of(worlds: &[(BeliefKind, World2d)], b: BeliefKind) -> &World2d {
    // `worlds` is built from the same belief list the jobs come from, so the lookup succeeds;
    // fall back to the first world rather than panic.
    worlds.iter().find(|(k, _)| *k == b).map_or(&worlds[0].1, |(_, w)| w)
}

fn run_job(
    factory: &PlannerFactory,
    world: &World2d,
    cfg: &PlannerConfig,
    job: usize,
    belief: BeliefKind,
    seed_index: u32,
    seed: u64,
) -> Result<RunRecord, PlannerError> {
    let mut planner = factory(cfg, &world.scenario().grid)?;
    let run = world.run(planner.as_mut(), seed);
    Ok(RunRecord::new(job, cfg, belief, seed_index, &run))
}

/// The crate's planners for every job of one scenario: [`sarbox_planner::build_planner`], except
/// that Shrinking and MCTS share one precomputed shortest-path table of the scenario's static
/// airspace (the A* rollout's lengths; identical values, computed once instead of once per run).
///
/// Every run still gets a fresh planner, so no state leaks between runs. The table is built for
/// the scenario's raster, lattice and mission height, which the experiments copy into every
/// planner config; a planner whose config differs simply computes its own lengths.
pub fn shared_factory(sc: &Scenario2d) -> Result<Box<PlannerFactory>, PlannerError> {
    let world = World2d::new(sc)?;
    let _ = world;
    let cache = Arc::new(DistanceCache::new());
    Ok(Box::new(move |cfg: &PlannerConfig, grid: &Grid| -> Result<Box<dyn Planner + Send>, PlannerError> {
        match cfg.kind {
            PlannerKind::Shrinking | PlannerKind::Mcts => {
                grid.validate()?;
                Ok(Box::new(ShrinkingPomcp::new(cfg.clone())?.with_distance_cache(Arc::clone(&cache))))
            }
            _ => sarbox_planner::build_planner(cfg, grid),
        }
    }))
}

fn fmt_num(x: f64) -> String {
    format!("{x:.1}")
}

// ---------------------------------------------------------------------------------------------
// Sweep
// ---------------------------------------------------------------------------------------------

/// The paper's hyperparameter sweep: discount x alpha x belief, Shrinking POMCP, many seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SweepSpec {
    /// The map; its `belief` is replaced by each entry of `beliefs`.
    pub scenario: Scenario2d,
    /// Belief types (table column groups).
    pub beliefs: Vec<BeliefKind>,
    /// Discount factors (paper: 0.8, 0.9, 0.995).
    pub discounts: Vec<f64>,
    /// Token weights alpha (paper: 0, 1, 10).
    pub alphas: Vec<f64>,
    /// Planner settings other than discount and alpha (paper: Shrinking, 3000 iterations, c = sqrt 2).
    pub base: PlannerConfig,
    /// Seeds per cell (paper table: at least 30).
    pub seeds: u32,
    /// Seed of seed number 0; seed number s uses `seed_base + s`.
    pub seed_base: u64,
    /// Keep only jobs with index % n == k.
    pub shard: Option<(usize, usize)>,
}

impl Default for SweepSpec {
    fn default() -> Self {
        let mut base = PlannerConfig::of(PlannerKind::Shrinking);
        base.pomcp.iterations = 3000;
        base.pomcp.c = std::f64::consts::SQRT_2;
        Self {
            scenario: Scenario2d::paper(BeliefKind::Uniform),
            beliefs: BeliefKind::ALL.to_vec(),
            discounts: vec![0.8, 0.9, 0.995],
            alphas: vec![0.0, 1.0, 10.0],
            base,
            seeds: 30,
            seed_base: 0,
            shard: None,
        }
    }
}

/// One sweep job: a (discount, alpha, belief) cell and one seed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepJob {
    /// Global job index (before sharding).
    pub index: usize,
    /// Discount factor.
    pub discount: f64,
    /// Token weight alpha.
    pub alpha: f64,
    /// Belief type.
    pub belief: BeliefKind,
    /// Seed number.
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
}

impl SweepSpec {
    /// Every job in order: discount, then alpha, then belief, then seed (ignores `shard`).
    pub fn all_jobs(&self) -> Vec<SweepJob> {
        let mut out = Vec::new();
        for &discount in &self.discounts {
            for &alpha in &self.alphas {
                for &belief in &self.beliefs {
                    for s in 0..self.seeds {
                        out.push(SweepJob {
                            index: out.len(),
                            discount,
                            alpha,
                            belief,
                            seed_index: s,
                            seed: self.seed_base.wrapping_add(s as u64),
                        });
                    }
                }
            }
        }
        out
    }
    /// The jobs this spec runs: [`SweepSpec::all_jobs`] filtered by `shard`, in order.
    pub fn jobs(&self) -> Vec<SweepJob> {
        self.all_jobs().into_iter().filter(|j| in_shard(j.index, self.shard)).collect()
    }
    /// The planner configuration of a job (scenario facts aligned, see the module doc).
    pub fn config(&self, job: &SweepJob) -> PlannerConfig {
        let mut c = self.base.clone();
        c.pomcp.discount = job.discount;
        c.alpha = job.alpha;
        align(&mut c, &self.scenario);
        c
    }
    /// Checks the spec (scenario, every cell's planner config, seeds, shard), naming the bad field.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check_shard(self.shard)?;
        if self.seeds == 0 {
            return Err(PlannerError::param("seeds", "must be at least 1"));
        }
        if self.discounts.is_empty() {
            return Err(PlannerError::param("discounts", "needs at least one value"));
        }
        if self.alphas.is_empty() {
            return Err(PlannerError::param("alphas", "needs at least one value"));
        }
        for &discount in &self.discounts {
            for &alpha in &self.alphas {
                let job = SweepJob { index: 0, discount, alpha, belief: BeliefKind::Uniform, seed_index: 0, seed: 0 };
                self.config(&job).validate()?;
            }
        }
        worlds(&self.scenario, &self.beliefs).map(|_| ())
    }
}

/// One (discount, alpha, belief) cell of the sweep table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Discount factor.
    pub discount: f64,
    /// Token weight alpha.
    pub alpha: f64,
    /// Belief type.
    pub belief: BeliefKind,
    /// Decision epochs to find all targets (limit-hit runs count as the limit).
    pub epochs: Summary,
    /// Moves flown.
    pub steps: Summary,
    /// Flight distance, metres.
    pub distance_m: Summary,
    /// Share of runs that found every target.
    pub success_rate: f64,
    /// Rejected plan steps over all runs of the cell.
    pub violations: usize,
}

/// The sweep's result: one row per cell, plus every run's record (for merging shards).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepTable {
    /// The scenario's epoch limit.
    pub epoch_limit: u32,
    /// Belief types in column order.
    pub beliefs: Vec<BeliefKind>,
    /// Rows in job order (discount, alpha, belief); cells without records are left out.
    pub rows: Vec<SweepRow>,
    /// Every run, sorted by job index.
    pub records: Vec<RunRecord>,
}

/// Runs the sweep with the crate's planners (see [`shared_factory`]).
pub fn sweep(spec: &SweepSpec) -> Result<SweepTable, PlannerError> {
    spec.validate()?;
    let f = shared_factory(&spec.scenario)?;
    sweep_with(spec, &*f)
}

/// Runs the sweep with planners from `factory`, in parallel on the current rayon pool.
pub fn sweep_with(spec: &SweepSpec, factory: &PlannerFactory) -> Result<SweepTable, PlannerError> {
    spec.validate()?;
    let worlds = worlds(&spec.scenario, &spec.beliefs)?;
    let jobs = spec.jobs();
    let records = jobs
        .par_iter()
        .map(|j| {
            let w = world_of(&worlds, j.belief);
            run_job(factory, w, &spec.config(j), j.index, j.belief, j.seed_index, j.seed)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(SweepTable::from_records(spec, records))
}

impl SweepTable {
    /// Aggregates records (from one run or from merged shards) into the table; sorts and dedups by job.
    pub fn from_records(spec: &SweepSpec, mut records: Vec<RunRecord>) -> Self {
        records.sort_by_key(|r| r.job);
        records.dedup_by_key(|r| r.job);
        let mut rows = Vec::new();
        for &discount in &spec.discounts {
            for &alpha in &spec.alphas {
                for &belief in &spec.beliefs {
                    let rs: Vec<&RunRecord> =
                        records.iter().filter(|r| r.discount == discount && r.alpha == alpha && r.belief == belief).collect();
                    if rs.is_empty() {
                        continue;
                    }
                    rows.push(SweepRow {
                        discount,
                        alpha,
                        belief,
                        epochs: Summary::of(&rs.iter().map(|r| r.epochs_to_find_all as f64).collect::<Vec<_>>()),
                        steps: Summary::of(&rs.iter().map(|r| r.steps as f64).collect::<Vec<_>>()),
                        distance_m: Summary::of(&rs.iter().map(|r| r.distance_m).collect::<Vec<_>>()),
                        success_rate: rs.iter().filter(|r| r.found_all).count() as f64 / rs.len() as f64,
                        violations: rs.iter().map(|r| r.violations).sum(),
                    });
                }
            }
        }
        Self { epoch_limit: spec.scenario.epoch_limit, beliefs: spec.beliefs.clone(), rows, records }
    }
    /// The row of a cell.
    pub fn row(&self, discount: f64, alpha: f64, belief: BeliefKind) -> Option<&SweepRow> {
        self.rows.iter().find(|r| r.discount == discount && r.alpha == alpha && r.belief == belief)
    }
    /// The best cell of a belief type: lowest mean epochs (first in table order on ties).
    pub fn best(&self, belief: BeliefKind) -> Option<&SweepRow> {
        let mut best: Option<&SweepRow> = None;
        for r in self.rows.iter().filter(|r| r.belief == belief) {
            if best.is_none_or(|b| r.epochs.mean < b.epochs.mean) {
                best = Some(r);
            }
        }
        best
    }
    /// The table with planner CPU times zeroed (what must be equal across thread counts).
    pub fn without_timing(&self) -> Self {
        let mut t = self.clone();
        t.records.iter_mut().for_each(|r| r.planner_time_s = 0.0);
        t
    }
    /// The paper's table as Markdown: DF, RA, then Mean and SE of epochs per belief; best per belief in bold.
    /// A second table gives mean steps and flight distance.
    pub fn to_markdown(&self) -> String {
        let mut keys: Vec<(f64, f64)> = Vec::new();
        for r in &self.rows {
            if !keys.contains(&(r.discount, r.alpha)) {
                keys.push((r.discount, r.alpha));
            }
        }
        let best: Vec<Option<(f64, f64)>> = self.beliefs.iter().map(|b| self.best(*b).map(|r| (r.discount, r.alpha))).collect();
        let n = self.rows.first().map_or(0, |r| r.epochs.n);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Decision epochs to find all targets ({p}; limit {l}, runs that hit it count as {l}; {n} seeds per cell; bold = best mean per belief)\n",
            p = self.records.first().map_or("shrinking", |r| r.planner.name()),
            l = self.epoch_limit
        );
        s.push_str("| DF | RA |");
        for b in &self.beliefs {
            let _ = write!(s, " {} Mean | SE |", b.label());
        }
        s.push_str("\n|---|---|");
        for _ in &self.beliefs {
            s.push_str("---:|---:|");
        }
        s.push('\n');
        for &(d, a) in &keys {
            let _ = write!(s, "| {d} | {a} |");
            for (bi, b) in self.beliefs.iter().enumerate() {
                match self.row(d, a, *b) {
                    Some(r) if best[bi] == Some((d, a)) => {
                        let _ = write!(s, " **{}** | **{}** |", fmt_num(r.epochs.mean), fmt_num(r.epochs.se));
                    }
                    Some(r) => {
                        let _ = write!(s, " {} | {} |", fmt_num(r.epochs.mean), fmt_num(r.epochs.se));
                    }
                    None => s.push_str(" – | – |"),
                }
            }
            s.push('\n');
        }
        s.push_str("\nMean steps and flight distance (m)\n\n| DF | RA |");
        for b in &self.beliefs {
            let _ = write!(s, " {} steps | distance m |", b.label());
        }
        s.push_str("\n|---|---|");
        for _ in &self.beliefs {
            s.push_str("---:|---:|");
        }
        s.push('\n');
        for &(d, a) in &keys {
            let _ = write!(s, "| {d} | {a} |");
            for b in &self.beliefs {
                match self.row(d, a, *b) {
                    Some(r) => {
                        let _ = write!(s, " {} | {:.0} |", fmt_num(r.steps.mean), r.distance_m.mean);
                    }
                    None => s.push_str(" – | – |"),
                }
            }
            s.push('\n');
        }
        s
    }
    /// One CSV line per cell (header included).
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "discount,alpha,belief,n,epochs_mean,epochs_se,epochs_ci_lo,epochs_ci_hi,steps_mean,steps_se,distance_m_mean,distance_m_se,success_rate,violations\n",
        );
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.3},{:.3},{:.4},{}",
                r.discount,
                r.alpha,
                r.belief.name(),
                r.epochs.n,
                r.epochs.mean,
                r.epochs.se,
                r.epochs.ci_lo,
                r.epochs.ci_hi,
                r.steps.mean,
                r.steps.se,
                r.distance_m.mean,
                r.distance_m.se,
                r.success_rate,
                r.violations
            );
        }
        s
    }
    /// Every run as CSV (header included), for merging or plotting.
    pub fn records_csv(&self) -> String {
        records_csv(&self.records)
    }
}

/// Runs as CSV, one line per record (header included).
pub fn records_csv(records: &[RunRecord]) -> String {
    let mut s = String::from(
        "job,planner,belief,discount,alpha,seed_index,seed,epochs_to_find_all,epochs,steps,distance_m,planner_time_s,iterations,targets_found,found_all,planner_stuck,violations,fingerprint\n",
    );
    for r in records {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{:.3},{:.6},{},{},{},{},{},{:016x}",
            r.job,
            r.planner.name(),
            r.belief.name(),
            r.discount,
            r.alpha,
            r.seed_index,
            r.seed,
            r.epochs_to_find_all,
            r.epochs,
            r.steps,
            r.distance_m,
            r.planner_time_s,
            r.iterations,
            r.targets_found,
            r.found_all,
            r.planner_stuck,
            r.violations,
            r.fingerprint
        );
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Compare
// ---------------------------------------------------------------------------------------------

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
    pub fn from_sweep(t: &SweepTable) -> Vec<Tuned> {
        t.beliefs.iter().filter_map(|b| t.best(*b).map(|r| Tuned { belief: *b, discount: r.discount, alpha: r.alpha })).collect()
    }
}

/// The paper's comparison: several planners on several beliefs over the same seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompareSpec {
    /// The map; its `belief` is replaced by each entry of `beliefs`.
    pub scenario: Scenario2d,
    /// Belief types.
    pub beliefs: Vec<BeliefKind>,
    /// Planners; the first is the reference of the paired differences (default Shrinking).
    pub planners: Vec<PlannerKind>,
    /// Settings shared by all planners (its `kind` is replaced per planner).
    pub base: PlannerConfig,
    /// Discount and alpha per belief (applied to every planner; only the POMCP ones use them).
    pub tuned: Vec<Tuned>,
    /// Seeds per (planner, belief).
    pub seeds: u32,
    /// Seed of seed number 0.
    pub seed_base: u64,
    /// Keep only jobs with index % n == k.
    pub shard: Option<(usize, usize)>,
}

impl Default for CompareSpec {
    fn default() -> Self {
        let mut base = PlannerConfig::of(PlannerKind::Shrinking);
        base.pomcp.iterations = 3000;
        base.pomcp.c = std::f64::consts::SQRT_2;
        Self {
            scenario: Scenario2d::paper(BeliefKind::Uniform),
            beliefs: BeliefKind::ALL.to_vec(),
            planners: PlannerKind::ALL.to_vec(),
            base,
            tuned: Tuned::paper(),
            seeds: 30,
            seed_base: 0,
            shard: None,
        }
    }
}

/// One comparison job: a planner on a belief with one seed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareJob {
    /// Global job index (before sharding).
    pub index: usize,
    /// Planner.
    pub planner: PlannerKind,
    /// Belief type.
    pub belief: BeliefKind,
    /// Seed number.
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
}

impl CompareSpec {
    /// Every job in order: belief, then planner, then seed (ignores `shard`).
    pub fn all_jobs(&self) -> Vec<CompareJob> {
        let mut out = Vec::new();
        for &belief in &self.beliefs {
            for &planner in &self.planners {
                for s in 0..self.seeds {
                    out.push(CompareJob { index: out.len(), planner, belief, seed_index: s, seed: self.seed_base.wrapping_add(s as u64) });
                }
            }
        }
        out
    }
    /// The jobs this spec runs: [`CompareSpec::all_jobs`] filtered by `shard`, in order.
    pub fn jobs(&self) -> Vec<CompareJob> {
        self.all_jobs().into_iter().filter(|j| in_shard(j.index, self.shard)).collect()
    }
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
    /// Checks the spec, naming the bad field.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check_shard(self.shard)?;
        if self.seeds == 0 {
            return Err(PlannerError::param("seeds", "must be at least 1"));
        }
        if self.planners.is_empty() {
            return Err(PlannerError::param("planners", "needs at least one planner"));
        }
        for &p in &self.planners {
            for &b in &self.beliefs {
                self.config(p, b).validate()?;
            }
        }
        worlds(&self.scenario, &self.beliefs).map(|_| ())
    }
}

/// One (planner, belief) row of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareRow {
    /// Planner.
    pub planner: PlannerKind,
    /// Belief type.
    pub belief: BeliefKind,
    /// Decision epochs to find all targets (limit-hit runs count as the limit).
    pub epochs: Summary,
    /// Moves flown.
    pub steps: Summary,
    /// Flight distance, metres.
    pub distance_m: Summary,
    /// Planner CPU time per run, seconds (a measurement).
    pub planning_time_s: Summary,
    /// Share of runs that found every target.
    pub success_rate: f64,
    /// Rejected plan steps over all runs.
    pub violations: usize,
}

/// Per-seed differences `planner - reference` on one belief.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedRow {
    /// The planner compared.
    pub planner: PlannerKind,
    /// The reference planner (the spec's first).
    pub reference: PlannerKind,
    /// Belief type.
    pub belief: BeliefKind,
    /// Difference in epochs to find all targets (positive = the reference needs fewer).
    pub epochs: Summary,
    /// Difference in steps.
    pub steps: Summary,
    /// Difference in flight distance, metres.
    pub distance_m: Summary,
    /// Difference in planner CPU time, seconds (a measurement).
    pub planning_time_s: Summary,
}

/// The comparison's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareTable {
    /// The scenario's epoch limit.
    pub epoch_limit: u32,
    /// Rows in job order (belief, planner).
    pub rows: Vec<CompareRow>,
    /// Paired differences against the first planner, per other planner and belief.
    pub paired: Vec<PairedRow>,
    /// Every run, sorted by job index.
    pub records: Vec<RunRecord>,
}

/// Runs the comparison with the crate's planners (see [`shared_factory`]).
pub fn compare(spec: &CompareSpec) -> Result<CompareTable, PlannerError> {
    spec.validate()?;
    let f = shared_factory(&spec.scenario)?;
    compare_with(spec, &*f)
}

/// Runs the comparison with planners from `factory`, in parallel on the current rayon pool.
pub fn compare_with(spec: &CompareSpec, factory: &PlannerFactory) -> Result<CompareTable, PlannerError> {
    spec.validate()?;
    let worlds = worlds(&spec.scenario, &spec.beliefs)?;
    let jobs = spec.jobs();
    let records = jobs
        .par_iter()
        .map(|j| {
            let w = world_of(&worlds, j.belief);
            run_job(factory, w, &spec.config(j.planner, j.belief), j.index, j.belief, j.seed_index, j.seed)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(CompareTable::from_records(spec, records))
}

fn metric(rs: &[&RunRecord], f: impl Fn(&RunRecord) -> f64) -> Summary {
    Summary::of(&rs.iter().map(|r| f(r)).collect::<Vec<_>>())
}

impl CompareTable {
    /// Aggregates records (from one run or merged shards); sorts and dedups by job.
    pub fn from_records(spec: &CompareSpec, mut records: Vec<RunRecord>) -> Self {
        records.sort_by_key(|r| r.job);
        records.dedup_by_key(|r| r.job);
        let mut rows = Vec::new();
        let mut paired = Vec::new();
        let sel =
            |p: PlannerKind, b: BeliefKind| -> Vec<&RunRecord> { records.iter().filter(|r| r.planner == p && r.belief == b).collect() };
        for &b in &spec.beliefs {
            for &p in &spec.planners {
                let rs = sel(p, b);
                if rs.is_empty() {
                    continue;
                }
                rows.push(CompareRow {
                    planner: p,
                    belief: b,
                    epochs: metric(&rs, |r| r.epochs_to_find_all as f64),
                    steps: metric(&rs, |r| r.steps as f64),
                    distance_m: metric(&rs, |r| r.distance_m),
                    planning_time_s: metric(&rs, |r| r.planner_time_s),
                    success_rate: rs.iter().filter(|r| r.found_all).count() as f64 / rs.len() as f64,
                    violations: rs.iter().map(|r| r.violations).sum(),
                });
            }
            let Some(&reference) = spec.planners.first() else { continue };
            let refs = sel(reference, b);
            for &p in spec.planners.iter().skip(1) {
                let pairs: Vec<(&RunRecord, &RunRecord)> =
                    sel(p, b).into_iter().filter_map(|r| refs.iter().find(|q| q.seed == r.seed).map(|q| (r, *q))).collect();
                if pairs.is_empty() {
                    continue;
                }
                let d = |f: &dyn Fn(&RunRecord) -> f64| Summary::of(&pairs.iter().map(|(r, q)| f(r) - f(q)).collect::<Vec<_>>());
                paired.push(PairedRow {
                    planner: p,
                    reference,
                    belief: b,
                    epochs: d(&|r| r.epochs_to_find_all as f64),
                    steps: d(&|r| r.steps as f64),
                    distance_m: d(&|r| r.distance_m),
                    planning_time_s: d(&|r| r.planner_time_s),
                });
            }
        }
        Self { epoch_limit: spec.scenario.epoch_limit, rows, paired, records }
    }
    /// The row of a planner on a belief.
    pub fn row(&self, planner: PlannerKind, belief: BeliefKind) -> Option<&CompareRow> {
        self.rows.iter().find(|r| r.planner == planner && r.belief == belief)
    }
    /// The paired differences of a planner against the reference on a belief.
    pub fn paired_row(&self, planner: PlannerKind, belief: BeliefKind) -> Option<&PairedRow> {
        self.paired.iter().find(|r| r.planner == planner && r.belief == belief)
    }
    /// The table with every planner-time measurement zeroed (what must be equal across thread counts).
    pub fn without_timing(&self) -> Self {
        let zero = Summary::of(&[]);
        let mut t = self.clone();
        t.records.iter_mut().for_each(|r| r.planner_time_s = 0.0);
        t.rows.iter_mut().for_each(|r| r.planning_time_s = zero);
        t.paired.iter_mut().for_each(|r| r.planning_time_s = zero);
        t
    }
    /// Markdown: per belief, mean ± SE [95% CI] of epochs, steps, distance, planning time and the
    /// success rate per planner, then the paired differences against the reference planner.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let n = self.rows.first().map_or(0, |r| r.epochs.n);
        let _ = writeln!(
            s,
            "Planner comparison on the 2D simulator: mean ± SE [Student-t 95% CI] over {n} seeds; epochs to find all targets count limit-hit runs as {}.\n",
            self.epoch_limit
        );
        let cell = |m: &Summary, prec: usize| format!("{:.p$} ± {:.p$} [{:.p$}, {:.p$}]", m.mean, m.se, m.ci_lo, m.ci_hi, p = prec);
        let mut beliefs: Vec<BeliefKind> = Vec::new();
        for r in &self.rows {
            if !beliefs.contains(&r.belief) {
                beliefs.push(r.belief);
            }
        }
        for b in beliefs {
            let _ = writeln!(s, "### {}\n", b.label());
            s.push_str("| Planner | Epochs | Steps | Distance (m) | Planning time (s) | Success |\n");
            s.push_str("|---|---:|---:|---:|---:|---:|\n");
            let best = self.rows.iter().filter(|r| r.belief == b).map(|r| r.epochs.mean).fold(f64::INFINITY, f64::min);
            for r in self.rows.iter().filter(|r| r.belief == b) {
                let ep = cell(&r.epochs, 1);
                let ep = if r.epochs.mean == best { format!("**{ep}**") } else { ep };
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {:.0}% |",
                    r.planner.name(),
                    ep,
                    cell(&r.steps, 1),
                    cell(&r.distance_m, 0),
                    cell(&r.planning_time_s, 3),
                    100.0 * r.success_rate
                );
            }
            let ps: Vec<&PairedRow> = self.paired.iter().filter(|p| p.belief == b).collect();
            if !ps.is_empty() {
                let _ = writeln!(s, "\nPaired differences (planner − {}, same seeds): mean [95% CI]\n", ps[0].reference.name());
                s.push_str("| Planner | Δ Epochs | Δ Steps | Δ Distance (m) | Δ Planning time (s) |\n");
                s.push_str("|---|---:|---:|---:|---:|\n");
                let pc = |m: &Summary, prec: usize| {
                    let star = if m.excludes_zero() { " *" } else { "" };
                    format!("{:.p$} [{:.p$}, {:.p$}]{star}", m.mean, m.ci_lo, m.ci_hi, p = prec)
                };
                for p in ps {
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} | {} |",
                        p.planner.name(),
                        pc(&p.epochs, 1),
                        pc(&p.steps, 1),
                        pc(&p.distance_m, 0),
                        pc(&p.planning_time_s, 3)
                    );
                }
                s.push_str("\n(* = the 95% CI excludes 0)\n");
            }
            s.push('\n');
        }
        s
    }
    /// CSV: one line per (planner, belief) with every metric's mean, SE and CI (header included).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("planner,belief,n");
        for m in ["epochs", "steps", "distance_m", "planning_time_s"] {
            let _ = write!(s, ",{m}_mean,{m}_se,{m}_ci_lo,{m}_ci_hi");
        }
        s.push_str(",success_rate,violations\n");
        for r in &self.rows {
            let _ = write!(s, "{},{},{}", r.planner.name(), r.belief.name(), r.epochs.n);
            for m in [&r.epochs, &r.steps, &r.distance_m, &r.planning_time_s] {
                let _ = write!(s, ",{:.6},{:.6},{:.6},{:.6}", m.mean, m.se, m.ci_lo, m.ci_hi);
            }
            let _ = writeln!(s, ",{:.4},{}", r.success_rate, r.violations);
        }
        s
    }
    /// CSV of the paired differences (header included).
    pub fn paired_csv(&self) -> String {
        let mut s = String::from("planner,reference,belief,n");
        for m in ["epochs", "steps", "distance_m", "planning_time_s"] {
            let _ = write!(s, ",d_{m}_mean,d_{m}_se,d_{m}_ci_lo,d_{m}_ci_hi");
        }
        s.push('\n');
        for p in &self.paired {
            let _ = write!(s, "{},{},{},{}", p.planner.name(), p.reference.name(), p.belief.name(), p.epochs.n);
            for m in [&p.epochs, &p.steps, &p.distance_m, &p.planning_time_s] {
                let _ = write!(s, ",{:.6},{:.6},{:.6},{:.6}", m.mean, m.se, m.ci_lo, m.ci_hi);
            }
            s.push('\n');
        }
        s
    }
    /// Every run as CSV (header included).
    pub fn records_csv(&self) -> String {
        records_csv(&self.records)
    }
}
