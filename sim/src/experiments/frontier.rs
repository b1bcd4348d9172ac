//! The latency frontier: whole 3D missions under a modelled planning-cost clock, swept from
//! free planning to seconds per decision, to find when Shrinking's fewer planner calls pay off.
//!
//! The x axis is the cost of one search of `reference_iterations` iterations (the paper's
//! 3000): point `c` charges every planner call `per_call_s + (c / reference_iterations) x
//! iterations` of mission time, during which the drone hovers with its camera on
//! ([`crate::clock`]). Shrinking plans a whole action sequence per call, MCTS one move, so at
//! the same cost per search MCTS pays more often; with plan-while-flying (`+pwf` arms) the
//! search overlaps the last leg of the previous plan and only the part the leg does not
//! cover is lost. Lawnmower and Greedy do no search: their charge is `per_call_s` at every
//! point, so they fly once per seed and stand for every point.
//!
//! Jobs: world, then arm, then cost point (searching arms only), then seed. Pairs match the
//! same world and seed; rows pool the worlds at each cost point.

use super::anytime::AnytimeAxis;
use super::break_even_ci::{BOOTSTRAP_REPLICATES, BOOTSTRAP_SEED, BreakEvenCi, break_even_ci};
use super::engine::{self, Experiment, Record, Spec};
use super::mission3d::Run3dRecord;
use super::seeds::{Seeds, validate_worlds};
use super::table::{Better, Comparable, Comparison, MetricDef};
use super::{ExperimentError, JobDone};
use crate::clock::{PlanAheadStart, PlanningClock, PlanningCost};
use crate::metrics::stats::{Bounds, Paired, Summary, paired_bounded};
use crate::mission::{MissionOptions, MissionSetup};
use crate::sensing::camera::CoverageSampling;
use crate::world::World;
use sarbox_planner::PlannerKind;
use sarbox_planner::hash::Fnv;
use serde::{Deserialize, Serialize};

/// One arm of the frontier: a planner, planning on the spot or while flying (just in time, or
/// from the leg's start).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrontierArm {
    /// The planner.
    pub planner: PlannerKind,
    /// Search the next plan while flying the last leg.
    #[serde(default)]
    pub plan_while_flying: bool,
    /// When that search starts (ignored on the spot).
    #[serde(default)]
    pub start: PlanAheadStart,
}

impl FrontierArm {
    /// A planner planning on the spot.
    pub const fn on_the_spot(planner: PlannerKind) -> Self {
        Self { planner, plan_while_flying: false, start: PlanAheadStart::JustInTime }
    }
    /// A planner planning while flying, just in time.
    pub const fn while_flying(planner: PlannerKind) -> Self {
        Self { planner, plan_while_flying: true, start: PlanAheadStart::JustInTime }
    }
    /// A planner planning while flying, from the start of the last leg.
    pub const fn from_leg_start(planner: PlannerKind) -> Self {
        Self { planner, plan_while_flying: true, start: PlanAheadStart::LegStart }
    }
    fn suffix(&self) -> &'static str {
        match (self.plan_while_flying, self.start) {
            (false, _) => "",
            (true, PlanAheadStart::JustInTime) => "+pwf",
            (true, PlanAheadStart::LegStart) => "+pwf@leg",
        }
    }
    /// `shrinking`, `mcts+pwf` (just in time), `mcts+pwf@leg` (from the leg's start): the arm's
    /// label in tables and files.
    pub fn label(&self) -> String {
        format!("{}{}", self.planner.name(), self.suffix())
    }
    /// The arm as a reader sees it, for figures: `Shrinking POMCP, planning while flying`.
    pub fn display(&self) -> String {
        let how = match (self.plan_while_flying, self.start) {
            (false, _) => "",
            (true, PlanAheadStart::JustInTime) => ", planning while flying",
            (true, PlanAheadStart::LegStart) => ", planning while flying from the leg's start",
        };
        format!("{}{how}", self.planner.label())
    }
    /// Parses a label (`mcts+pwf`, `mcts+pwf@leg`).
    pub fn parse(s: &str) -> Option<Self> {
        let (name, arm): (&str, fn(PlannerKind) -> Self) = if let Some(n) = s.strip_suffix("+pwf@leg") {
            (n, Self::from_leg_start)
        } else if let Some(n) = s.strip_suffix("+pwf") {
            (n, Self::while_flying)
        } else {
            (s, Self::on_the_spot)
        };
        PlannerKind::from_name(name).map(arm)
    }
    /// True when the planner searches (its charge depends on the cost point).
    pub fn searches(&self) -> bool {
        matches!(self.planner, PlannerKind::Shrinking | PlannerKind::Mcts)
    }
}

/// The frontier's default arms: Shrinking and MCTS on the spot, while flying just in time and
/// while flying from the leg's start; Lawnmower, Greedy.
pub const DEFAULT_ARMS: [FrontierArm; 8] = [
    FrontierArm::on_the_spot(PlannerKind::Shrinking),
    FrontierArm::while_flying(PlannerKind::Shrinking),
    FrontierArm::from_leg_start(PlannerKind::Shrinking),
    FrontierArm::on_the_spot(PlannerKind::Mcts),
    FrontierArm::while_flying(PlannerKind::Mcts),
    FrontierArm::from_leg_start(PlannerKind::Mcts),
    FrontierArm::on_the_spot(PlannerKind::Lawnmower),
    FrontierArm::on_the_spot(PlannerKind::Greedy),
];

/// The default cost points, seconds per search of `reference_iterations` iterations.
pub const DEFAULT_COSTS_S: [f64; 7] = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0];

/// The latency-frontier experiment: which worlds, arms, cost points and seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontierSpec {
    /// Worlds with their labels (unique).
    pub worlds: Vec<(String, World)>,
    /// Arms, in table order.
    pub arms: Vec<FrontierArm>,
    /// Cost points: seconds one search of `reference_iterations` iterations costs, ascending.
    pub costs_s: Vec<f64>,
    /// Iterations of the search the cost points price (the paper's 3000).
    pub reference_iterations: u32,
    /// Seconds every call costs whatever the planner (0: only search iterations cost).
    pub per_call_s: f64,
    /// Seeds per (world, arm, cost point), their base and the shard this spec runs.
    pub seeds: Seeds,
    /// Camera ground-coverage sampling of every mission.
    #[serde(default)]
    pub coverage: CoverageSampling,
    /// The anytime axis in place of the cost axis: a search time per decision on modelled
    /// platforms (`costs_s` and `per_call_s` are then unused; see [`super::anytime`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anytime: Option<AnytimeAxis>,
}

/// One curve of the frontier: the points of one platform on the anytime axis, or every cost point.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontierSeries {
    /// The platform (anytime axis), None on the cost axis.
    pub platform: Option<String>,
    /// Point indices, ascending in x.
    pub points: Vec<usize>,
}

/// One job: an arm on a world at one cost point (None for arms that do not search) and seed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontierJob {
    /// Index into `spec.worlds`.
    pub world: usize,
    /// Index into `spec.arms`.
    pub arm: usize,
    /// Index of the axis point: into `spec.costs_s`, or the anytime axis's points (None: the
    /// arm's charge does not depend on it).
    pub cost: Option<usize>,
    /// Seed number.
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
}

impl FrontierSpec {
    /// The default frontier over these worlds: [`DEFAULT_ARMS`], [`DEFAULT_COSTS_S`], 3000
    /// reference iterations, no per-call cost.
    pub fn new(worlds: Vec<(String, World)>, seeds: u32) -> Self {
        Self {
            worlds,
            arms: DEFAULT_ARMS.to_vec(),
            costs_s: DEFAULT_COSTS_S.to_vec(),
            reference_iterations: 3000,
            per_call_s: 0.0,
            seeds: Seeds::new(seeds),
            coverage: CoverageSampling::default(),
            anytime: None,
        }
    }

    /// Number of points on the axis (cost points, or platforms x budgets).
    pub fn point_count(&self) -> usize {
        match &self.anytime {
            Some(a) => a.platforms.len() * a.budgets_s.len(),
            None => self.costs_s.len(),
        }
    }

    /// The x value of point `k`: seconds per reference search, or the budget per decision.
    pub fn point_x(&self, k: usize) -> f64 {
        match &self.anytime {
            Some(a) => a.budgets_s[k % a.budgets_s.len()],
            None => self.costs_s[k],
        }
    }

    /// The platform of point `k` on the anytime axis.
    pub fn point_platform(&self, k: usize) -> Option<&str> {
        self.anytime.as_ref().map(|a| a.platforms[k / a.budgets_s.len()].as_str())
    }

    /// The curves of the axis: one per platform on the anytime axis, one on the cost axis.
    pub fn series(&self) -> Vec<FrontierSeries> {
        match &self.anytime {
            Some(a) => {
                let nb = a.budgets_s.len();
                a.platforms
                    .iter()
                    .enumerate()
                    .map(|(p, name)| FrontierSeries { platform: Some(name.clone()), points: (p * nb..(p + 1) * nb).collect() })
                    .collect()
            }
            None => vec![FrontierSeries { platform: None, points: (0..self.costs_s.len()).collect() }],
        }
    }

    /// The x values of a series' points.
    pub fn xs(&self, series: &FrontierSeries) -> Vec<f64> {
        series.points.iter().map(|k| self.point_x(*k)).collect()
    }

    /// Every job in order: world, arm, cost point (searching arms), seed.
    pub fn job_list(&self) -> Vec<FrontierJob> {
        let mut out = Vec::new();
        for world in 0..self.worlds.len() {
            for (arm, a) in self.arms.iter().enumerate() {
                let costs: Vec<Option<usize>> = if a.searches() { (0..self.point_count()).map(Some).collect() } else { vec![None] };
                for cost in costs {
                    for (seed_index, seed) in self.seeds.iter() {
                        out.push(FrontierJob { world, arm, cost, seed_index, seed });
                    }
                }
            }
        }
        out
    }

    /// The planning clock of a job. On the anytime axis a searching arm gets its platform's
    /// profile with the point's budget; an arm that does not search is charged nothing.
    pub fn clock(&self, job: &FrontierJob) -> Result<PlanningClock, ExperimentError> {
        let arm = self.arms[job.arm];
        if let Some(a) = &self.anytime {
            return match job.cost {
                Some(k) => a.points()[k].clock(arm.plan_while_flying, arm.start),
                None => Ok(PlanningClock {
                    cost: PlanningCost::Modelled { per_iteration_s: 0.0, per_call_s: 0.0 },
                    plan_while_flying: arm.plan_while_flying,
                    plan_ahead_start: arm.start,
                    budget_s: None,
                }),
            };
        }
        let per_iteration_s = job.cost.map_or(0.0, |k| self.costs_s[k] / f64::from(self.reference_iterations));
        Ok(PlanningClock {
            cost: PlanningCost::Modelled { per_iteration_s, per_call_s: self.per_call_s },
            plan_while_flying: arm.plan_while_flying,
            plan_ahead_start: arm.start,
            budget_s: None,
        })
    }

    /// Checks the spec, naming the bad field.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        fn err(field: impl Into<String>, why: impl Into<String>) -> ExperimentError {
            ExperimentError::spec(field, why)
        }
        self.seeds.validate()?;
        validate_worlds(&self.worlds)?;
        if self.arms.is_empty() {
            return Err(err("arms", "needs at least one arm"));
        }
        for (i, a) in self.arms.iter().enumerate() {
            if self.arms[..i].contains(a) {
                return Err(err("arms", format!("{} is listed twice", a.label())));
            }
        }
        if let Some(a) = &self.anytime {
            a.validate()?;
        } else {
            if self.costs_s.is_empty() {
                return Err(err("costs_s", "needs at least one cost point"));
            }
            for (i, c) in self.costs_s.iter().enumerate() {
                if !(c.is_finite() && *c >= 0.0) {
                    return Err(err(format!("costs_s[{i}]"), format!("is {c}; must be finite and >= 0 s")));
                }
                if i > 0 && *c <= self.costs_s[i - 1] {
                    return Err(err("costs_s", "must be strictly ascending"));
                }
            }
        }
        if self.reference_iterations == 0 {
            return Err(err("reference_iterations", "must be at least 1"));
        }
        if !(self.per_call_s.is_finite() && self.per_call_s >= 0.0) {
            return Err(err("per_call_s", format!("is {}; must be finite and >= 0 s", self.per_call_s)));
        }
        for (label, w) in self.worlds.iter() {
            for a in &self.arms {
                let mut cfg = w.planner_config();
                cfg.kind = a.planner;
                cfg.validate().map_err(|e| err(format!("planner {} on world {label}", a.label()), e.to_string()))?;
                if cfg.pomcp.max_time_ms.is_some() {
                    return Err(err(
                        format!("planner {} on world {label}", a.label()),
                        "a wall-time budget has no place under a modelled clock",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Label of point `k`: `0.5 s` (cost axis), `companion 0.2 s` (anytime axis).
    pub fn point_label(&self, k: usize) -> String {
        match self.point_platform(k) {
            Some(p) => format!("{p} {} s", self.point_x(k)),
            None => format!("{} s", self.point_x(k)),
        }
    }

    /// Every record viewed at every cost point (records of arms that do not search appear at
    /// each), plus, for every planner flown in more than one arm, its best arm's records again
    /// under [`FrontierSpec::best_label`].
    fn rows(&self, records: &[FrontierRecord]) -> Vec<FrontierRow> {
        let mut out = Vec::new();
        for k in 0..self.point_count() {
            let at_k: Vec<&FrontierRecord> = records.iter().filter(|r| r.cost.is_none_or(|c| c == k)).collect();
            for r in &at_k {
                out.push(FrontierRow { group: self.point_label(k), record: (*r).clone() });
            }
            for planner in [PlannerKind::Shrinking, PlannerKind::Mcts] {
                let Some(best) = self.best_arm_among(&at_k, planner) else { continue };
                for r in at_k.iter().filter(|r| r.arm == best) {
                    let record = FrontierRecord { arm: Self::best_label(planner), ..(*r).clone() };
                    out.push(FrontierRow { group: self.point_label(k), record });
                }
            }
        }
        out
    }

    /// Label of the virtual arm standing for `planner`'s best arm at each cost point.
    pub fn best_label(planner: PlannerKind) -> String {
        format!("{}:best", planner.name())
    }

    /// The arm of `planner` with the lowest mean COP latency at cost point `k` (worlds pooled;
    /// ties to the earlier arm), when the spec flies it in more than one arm. The choice is
    /// made on the same runs it is then judged on, so the best arm's interval is a little
    /// optimistic.
    pub fn best_arm(&self, records: &[FrontierRecord], planner: PlannerKind, k: usize) -> Option<String> {
        let at_k: Vec<&FrontierRecord> = records.iter().filter(|r| r.cost.is_none_or(|c| c == k)).collect();
        self.best_arm_among(&at_k, planner)
    }

    fn best_arm_among(&self, at_k: &[&FrontierRecord], planner: PlannerKind) -> Option<String> {
        let arms: Vec<String> = self.arms.iter().filter(|a| a.planner == planner).map(FrontierArm::label).collect();
        if arms.len() < 2 {
            return None;
        }
        let mean = |arm: &str| {
            let v: Vec<f64> = at_k.iter().filter(|r| r.arm == arm).filter_map(|r| r.run.latency_mean_s).collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let mut best: Option<(String, f64)> = None;
        for a in arms {
            if let Some(m) = mean(&a)
                && best.as_ref().is_none_or(|b| m < b.1)
            {
                best = Some((a, m));
            }
        }
        best.map(|b| b.0)
    }

    /// The comparison table: one group per cost point (worlds pooled), arms against `mcts`
    /// (or the first arm when MCTS is not flown).
    pub fn table(&self, records: &[FrontierRecord]) -> Comparison {
        let groups: Vec<String> = (0..self.point_count()).map(|k| self.point_label(k)).collect();
        let arms: Vec<String> = self.arms.iter().map(FrontierArm::label).collect();
        let baseline = if arms.iter().any(|a| a == "mcts") { "mcts".to_string() } else { arms[0].clone() };
        let mut t = Comparison::build(&self.rows(records), &groups, &arms, Some(&baseline), &FRONTIER_METRICS);
        // Every cost point is its own question: pooling them would mix costs.
        t.groups.retain(|g| g != super::table::ALL_GROUPS);
        t.rows.retain(|r| r.group != super::table::ALL_GROUPS);
        t.paired.retain(|r| r.group != super::table::ALL_GROUPS);
        t
    }

    /// The frontier of the paired difference `a − b` of `metric` over the points of `series`.
    pub fn paired_curve(&self, records: &[FrontierRecord], a: &str, b: &str, metric: &str, series: &FrontierSeries) -> Vec<(f64, Paired)> {
        let Some(m) = FRONTIER_METRICS.iter().find(|m| m.name == metric) else { return Vec::new() };
        let rows = self.rows(records);
        series
            .points
            .iter()
            .copied()
            .filter_map(|k| {
                let g = self.point_label(k);
                let of = |arm: &str| rows.iter().filter(|r| r.group == g && r.record.arm == arm).collect::<Vec<_>>();
                let (xa, xb) = (of(a), of(b));
                if xa.is_empty() || xb.is_empty() {
                    return None;
                }
                let pairs: Vec<(f64, f64)> = xa
                    .iter()
                    .filter_map(|r| {
                        xb.iter()
                            .find(|q| q.pair_key() == r.pair_key())
                            .map(|q| ((m.value)(r).unwrap_or(f64::NAN), (m.value)(q).unwrap_or(f64::NAN)))
                    })
                    .collect();
                let (x, y): (Vec<f64>, Vec<f64>) = pairs.into_iter().unzip();
                Some((self.point_x(k), paired_bounded(&x, &y, m.bounds)))
            })
            .collect()
    }

    /// The paired differences `a − b` of `metric` by world and seed at every point of
    /// `series`: the world labels (spec order) and `diffs[world][seed][point]` (NaN where a
    /// pair or a value is missing), seeds in ascending order.
    pub fn paired_differences(
        &self,
        records: &[FrontierRecord],
        a: &str,
        b: &str,
        metric: &str,
        series: &FrontierSeries,
    ) -> (Vec<String>, Vec<Vec<Vec<f64>>>) {
        let worlds: Vec<String> = self.worlds.iter().map(|w| w.0.clone()).collect();
        let Some(m) = FRONTIER_METRICS.iter().find(|m| m.name == metric) else { return (worlds, Vec::new()) };
        let rows = self.rows(records);
        let n = series.points.len();
        let mut by: Vec<std::collections::BTreeMap<u64, Vec<f64>>> = vec![Default::default(); worlds.len()];
        for (i, &k) in series.points.iter().enumerate() {
            let g = self.point_label(k);
            let value = |arm: &str, world: &str, seed: u64| {
                rows.iter()
                    .find(|r| r.group == g && r.record.arm == arm && r.record.run.world == world && r.record.run.seed == seed)
                    .and_then(|r| (m.value)(r))
            };
            for r in rows.iter().filter(|r| r.group == g && r.record.arm == a) {
                let Some(w) = worlds.iter().position(|x| *x == r.record.run.world) else { continue };
                let d = match ((m.value)(r), value(b, &r.record.run.world, r.record.run.seed)) {
                    (Some(x), Some(y)) => x - y,
                    _ => f64::NAN,
                };
                by[w].entry(r.record.run.seed).or_insert_with(|| vec![f64::NAN; n])[i] = d;
            }
        }
        (worlds, by.into_iter().map(|m| m.into_values().collect()).collect())
    }

    /// The break-even of `a − b` in `metric` along `series` with its bootstrap interval (seeds
    /// resampled within each world, see [`super::break_even_ci`]): pooled over the worlds, then
    /// per world.
    pub fn break_even_intervals(
        &self,
        records: &[FrontierRecord],
        a: &str,
        b: &str,
        metric: &str,
        series: &FrontierSeries,
    ) -> (Option<BreakEvenCi>, Vec<(String, Option<BreakEvenCi>)>) {
        let Some(m) = FRONTIER_METRICS.iter().find(|m| m.name == metric) else { return (None, Vec::new()) };
        let (worlds, diffs) = self.paired_differences(records, a, b, metric, series);
        let xs = self.xs(series);
        let ci = |d: &[Vec<Vec<f64>>]| {
            let d: Vec<Vec<Vec<f64>>> = d.iter().filter(|w| !w.is_empty()).cloned().collect();
            break_even_ci(&xs, &d, m.better, BOOTSTRAP_REPLICATES, BOOTSTRAP_SEED)
        };
        let pooled = ci(&diffs);
        let per = worlds.into_iter().zip(&diffs).map(|(w, d)| (w, ci(std::slice::from_ref(d)))).collect();
        (pooled, per)
    }

    /// The summary of `metric` for `arm` at every point of `series` (worlds pooled).
    pub fn arm_curve(&self, records: &[FrontierRecord], arm: &str, metric: &str, series: &FrontierSeries) -> Vec<(f64, Summary)> {
        let Some(m) = FRONTIER_METRICS.iter().find(|m| m.name == metric) else { return Vec::new() };
        let rows = self.rows(records);
        series
            .points
            .iter()
            .copied()
            .filter_map(|k| {
                let g = self.point_label(k);
                let v: Vec<Option<f64>> = rows.iter().filter(|r| r.group == g && r.record.arm == arm).map(|r| (m.value)(r)).collect();
                Summary::of_options(&v, m.bounds).map(|s| (self.point_x(k), s))
            })
            .collect()
    }

    /// The paired differences the report leads with: Shrinking against MCTS, on the spot and
    /// while flying, when both arms are flown; and each planner's best arm against the other's.
    pub fn headline_pairs(&self) -> Vec<(String, String)> {
        let arms: Vec<String> = self.arms.iter().map(FrontierArm::label).collect();
        let several = |p: PlannerKind| self.arms.iter().filter(|a| a.planner == p).count() > 1;
        let mut out: Vec<(String, String)> = [("shrinking", "mcts"), ("shrinking+pwf", "mcts+pwf"), ("shrinking", "mcts+pwf")]
            .into_iter()
            .filter(|(a, b)| arms.iter().any(|x| x == a) && arms.iter().any(|x| x == b))
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        if several(PlannerKind::Shrinking) && several(PlannerKind::Mcts) {
            out.push((Self::best_label(PlannerKind::Shrinking), Self::best_label(PlannerKind::Mcts)));
        }
        out
    }

    /// Sets every world up once, ready to fly jobs.
    pub fn prepare(&self) -> Result<FrontierRun<'_>, ExperimentError> {
        self.validate()?;
        let setups = self
            .worlds
            .iter()
            .enumerate()
            .map(|(i, (label, w))| {
                MissionSetup::new(w).map_err(|e| ExperimentError::Mission { job: i, label: format!("world {label}"), source: Box::new(e) })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(FrontierRun { spec: self, setups })
    }
}

/// Where a paired difference `a − b` changes from "b better" to "a better" over the cost points.
#[derive(Clone, Debug, PartialEq)]
pub enum BreakEven {
    /// `a` is better (mean difference on its better side) at every cost point.
    AlwaysBetter,
    /// `a` is never better at any cost point.
    NeverBetter,
    /// The mean difference crosses to `a`'s side between two cost points: the linear
    /// interpolation of the crossing, and the first cost point whose CI excludes 0 on `a`'s side.
    At {
        /// Interpolated cost of the crossing, seconds.
        cost_s: f64,
        /// The cost points around it.
        between: (f64, f64),
        /// First cost point from which `a` is significantly better (None: at none).
        significant_from: Option<f64>,
    },
    /// `a` is better at the cheap cost points and loses that between two points (interpolated).
    Until {
        /// Interpolated cost of the crossing, seconds.
        cost_s: f64,
        /// The cost points around it.
        between: (f64, f64),
    },
    /// The sign changes more than once: no single break-even.
    Mixed,
}

/// The break-even of a paired curve (metric direction `better`).
pub fn break_even(curve: &[(f64, Paired)], better: Better) -> BreakEven {
    let sign = match better {
        Better::Lower => -1.0,
        _ => 1.0,
    };
    // Positive = a better.
    let pts: Vec<(f64, f64, &Paired)> = curve.iter().filter_map(|(c, p)| p.mean_diff.map(|d| (*c, sign * d, p))).collect();
    if pts.is_empty() {
        return BreakEven::NeverBetter;
    }
    let better_at: Vec<bool> = pts.iter().map(|p| p.1 > 0.0).collect();
    if better_at.iter().all(|b| *b) {
        return BreakEven::AlwaysBetter;
    }
    if better_at.iter().all(|b| !*b) {
        return BreakEven::NeverBetter;
    }
    let changes = better_at.windows(2).filter(|w| w[0] != w[1]).count();
    if changes != 1 {
        return BreakEven::Mixed;
    }
    let k = better_at.windows(2).position(|w| w[0] != w[1]).expect("one change") + 1;
    let (c0, d0, _) = pts[k - 1];
    let (c1, d1, _) = pts[k];
    let cost_s = c0 + (c1 - c0) * (-d0) / (d1 - d0);
    if better_at[0] {
        return BreakEven::Until { cost_s, between: (c0, c1) };
    }
    let significant_from = pts.iter().find(|p| p.2.ci95.is_some_and(|ci| if sign > 0.0 { ci.lo > 0.0 } else { ci.hi < 0.0 }));
    BreakEven::At { cost_s, between: (c0, c1), significant_from: significant_from.map(|p| p.0) }
}

impl Spec for FrontierSpec {
    fn seeds(&self) -> &Seeds {
        &self.seeds
    }
    fn seeds_mut(&mut self) -> &mut Seeds {
        &mut self.seeds
    }
}

/// A frontier with its worlds set up.
pub struct FrontierRun<'a> {
    spec: &'a FrontierSpec,
    setups: Vec<MissionSetup>,
}

impl Experiment for FrontierRun<'_> {
    type Job = FrontierJob;
    type Record = FrontierRecord;
    fn jobs(&self) -> Vec<FrontierJob> {
        self.spec.job_list()
    }
    fn run_job(&self, index: usize, job: &FrontierJob) -> Result<FrontierRecord, ExperimentError> {
        let spec = self.spec;
        let (label, world) = spec.worlds.get(job.world).ok_or_else(|| ExperimentError::spec("job.world", "out of range"))?;
        let arm = *spec.arms.get(job.arm).ok_or_else(|| ExperimentError::spec("job.arm", "out of range"))?;
        let err = |e| ExperimentError::Mission {
            job: index,
            label: format!("{} on {label}, seed {}", arm.label(), job.seed),
            source: Box::new(e),
        };
        let setup = &self.setups[job.world];
        let mut cfg = world.planner_config();
        cfg.kind = arm.planner;
        let clock = spec.clock(job)?;
        // The anytime budget, if any, becomes the search's iteration count.
        let mut planner = setup.planner_with_clock(&cfg, &clock).map_err(err)?;
        let opts = MissionOptions { seed: job.seed, coverage: spec.coverage, planning: Some(clock), ..MissionOptions::default() };
        let report = setup.fly(planner.as_mut(), &opts, &mut ()).map_err(err)?;
        let job3d = super::mission3d::Job3d {
            world: job.world,
            planner: arm.planner.into(),
            perception: Default::default(),
            seed_index: job.seed_index,
            seed: job.seed,
        };
        let mut run = Run3dRecord::from_report(index, &job3d, label, &report, false);
        run.arm = arm.label();
        let anytime = spec.anytime.is_some();
        Ok(FrontierRecord {
            job: index,
            cost: job.cost,
            cost_s: job.cost.filter(|_| !anytime).map(|k| spec.costs_s[k]),
            arm: arm.label(),
            platform: job.cost.and_then(|k| spec.point_platform(k)).map(str::to_string),
            budget_s: job.cost.filter(|_| anytime).map(|k| spec.point_x(k)),
            iterations_run: report.tree_reuse().simulations_run,
            run,
        })
    }
}

/// Runs the frontier (its shard) in parallel on the current rayon pool; records in job order.
pub fn run(spec: &FrontierSpec, progress: &(dyn Fn(&JobDone) + Sync)) -> Result<Vec<FrontierRecord>, ExperimentError> {
    run_stored(spec, progress, &engine::NoStore)
}

/// [`run`], resuming from and keeping finished jobs in `store`.
pub fn run_stored(
    spec: &FrontierSpec,
    progress: &(dyn Fn(&JobDone) + Sync),
    store: &dyn engine::JobStore,
) -> Result<Vec<FrontierRecord>, ExperimentError> {
    engine::run_stored(&spec.prepare()?, spec.seeds.shard, progress, store)
}

/// One frontier run: the 3D record with its arm and cost point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontierRecord {
    /// Global job index.
    pub job: usize,
    /// Cost point index (None: an arm that does not search, standing for every point).
    pub cost: Option<usize>,
    /// Cost per reference search, seconds (None as above, and on the anytime axis).
    pub cost_s: Option<f64>,
    /// Arm label.
    pub arm: String,
    /// The platform of the anytime point (None on the cost axis and for arms that do not search).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform: Option<String>,
    /// Search seconds per decision of the anytime point (None as above).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget_s: Option<f64>,
    /// Search iterations the mission's planner calls actually ran, all calls together.
    #[serde(default)]
    pub iterations_run: u64,
    /// The mission's record.
    pub run: Run3dRecord,
}

impl Record for FrontierRecord {
    fn job(&self) -> usize {
        self.job
    }
    fn fingerprint(&self) -> u64 {
        self.run.fingerprint
    }
    fn describe(&self) -> String {
        match (self.cost_s, &self.platform, self.budget_s) {
            (Some(c), _, _) => format!("{} on {} at {c} s, seed {}", self.arm, self.run.world, self.run.seed),
            (None, Some(p), Some(b)) => {
                format!("{} on {} with {b} s per decision on {p}, seed {}", self.arm, self.run.world, self.run.seed)
            }
            _ => format!("{} on {}, seed {}", self.arm, self.run.world, self.run.seed),
        }
    }
    fn without_timing(&self) -> Self {
        Self { run: self.run.without_timing(), ..self.clone() }
    }
}

/// A record seen at one cost point (the table's group).
#[derive(Clone, Debug)]
pub struct FrontierRow {
    group: String,
    record: FrontierRecord,
}

impl Comparable for FrontierRow {
    fn group(&self) -> &str {
        &self.group
    }
    fn arm(&self) -> &str {
        &self.record.arm
    }
    fn pair_key(&self) -> u64 {
        // Worlds are pooled within a cost point: a pair is the same world and seed.
        let mut h = Fnv::new();
        h.str(&self.record.run.world);
        h.u64(self.record.run.seed);
        h.finish()
    }
    fn success(&self) -> bool {
        self.record.run.time_to_find_all_s.is_some()
    }
    fn violations(&self) -> usize {
        self.record.run.violations
    }
}

/// The frontier's metrics, in table order.
pub const FRONTIER_METRICS: [MetricDef<FrontierRow>; 6] = [
    MetricDef::new("latency_mean_s", "COP latency (s)", Bounds::NonNegative, Better::Lower, 0, true, true, |r| r.record.run.latency_mean_s),
    MetricDef::new("completeness", "COP completeness", Bounds::Unit, Better::Higher, 2, true, true, |r| r.record.run.completeness),
    MetricDef::new("accuracy", "COP accuracy", Bounds::Unit, Better::Higher, 2, false, true, |r| r.record.run.accuracy),
    MetricDef::new("planning_waited_s", "Hovering for plans (s)", Bounds::NonNegative, Better::Lower, 1, true, true, |r| {
        Some(r.record.run.planning_waited_s)
    }),
    MetricDef::new("epochs", "Epochs", Bounds::NonNegative, Better::Neither, 1, true, false, |r| Some(r.record.run.epochs as f64)),
    MetricDef::new("distance_m", "Distance (m)", Bounds::NonNegative, Better::Neither, 0, false, false, |r| Some(r.record.run.distance_m)),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::stats::paired;

    fn curve(points: &[(f64, &[f64])]) -> Vec<(f64, Paired)> {
        points.iter().map(|(c, d)| (*c, paired(d, &vec![0.0; d.len()]))).collect()
    }

    #[test]
    fn break_even_interpolates_the_sign_change_of_a_lower_is_better_metric() {
        // a − b latency: +10 at 0 s (a worse), −10 at 1 s (a better): crossing at 0.5 s.
        let c = curve(&[(0.0, &[9.0, 10.0, 11.0]), (1.0, &[-9.0, -10.0, -11.0]), (2.0, &[-20.0, -21.0, -19.0])]);
        match break_even(&c, Better::Lower) {
            BreakEven::At { cost_s, between, significant_from } => {
                assert!((cost_s - 0.5).abs() < 1e-12);
                assert_eq!(between, (0.0, 1.0));
                assert_eq!(significant_from, Some(1.0));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(break_even(&c, Better::Higher), BreakEven::Until { cost_s: 0.5, between: (0.0, 1.0) });
        let mixed = curve(&[(0.0, &[1.0, 2.0]), (1.0, &[-1.0, -2.0]), (2.0, &[1.0, 3.0])]);
        assert_eq!(break_even(&mixed, Better::Lower), BreakEven::Mixed);
        let always = curve(&[(0.0, &[-1.0, -2.0]), (1.0, &[-3.0, -1.0])]);
        assert_eq!(break_even(&always, Better::Lower), BreakEven::AlwaysBetter);
        assert_eq!(break_even(&always, Better::Higher), BreakEven::NeverBetter);
    }

    #[test]
    fn arm_labels_round_trip() {
        for a in DEFAULT_ARMS {
            assert_eq!(FrontierArm::parse(&a.label()), Some(a));
        }
        assert_eq!(FrontierArm::parse("nope+pwf"), None);
        assert_eq!(FrontierArm::parse("mcts+pwf@leg"), Some(FrontierArm::from_leg_start(PlannerKind::Mcts)));
        assert_eq!(FrontierArm::parse("mcts+pwf").map(|a| a.start), Some(PlanAheadStart::JustInTime));
    }
}
