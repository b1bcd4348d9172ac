//! The closed-loop 3D comparison on the engine: planners x worlds x seeds, whole missions.
//!
//! Jobs: world, then planner, then perception model, then seed ([`Compare3dSpec::job_list`]). Each world is set up
//! once ([`MissionSetup`]: scene, grid, prior, sensors, the planners' shortest-path cache)
//! and shared by every job on it.
//!
//! # Seeds and pairing
//! Job seed = `seed_base + s` (wrapping) for seed number `s`, the same for every planner and
//! world. The targets are fixed by the world file; the seed drives the perception noise and
//! the planner's random stream ([`crate::seed`]). Paired rows match runs of a planner and of
//! the baseline on the same world and seed.
//!
//! # Planner configuration
//! A job's planner config is the world's own (`world.planner_config()`, the file's `planner`
//! section with the mission's height parameters) with `kind` replaced, then every matching
//! [`PlannerOverride`] applied in spec order ([`Compare3dSpec::config`]). Wall-time search
//! budgets (`pomcp.max_time_ms`) are refused: they would make a run depend on the machine.
//!
//! # Metrics ([`METRICS_3D`])
//! Per run: the COP metrics of [`CopMetrics`](crate::metrics::cop::CopMetrics) (completeness
//! at the time limit, accuracy, mean latency with never-reported targets at the penalty
//! `time_limit - scope_start`, never-reported count, found share, time to find all), mission
//! time, flight distance, decision epochs, and planner CPU time (a measurement). An undefined
//! value (accuracy without reports, time to find all when a target was never found) is
//! skipped and counted, never read as 0. Success = every target correctly reported.

use super::engine::{self, Experiment, Record, Shard, Spec, check_seeds_and_shard};
use super::table::{Better, Comparable, Comparison, MetricDef};
use super::{ExperimentError, JobDone};
use crate::metrics::stats::Bounds;
use crate::mission::{EndReason, MissionOptions, MissionReport, MissionSetup, MissionSink};
use crate::sensing::camera::CoverageSampling;
use crate::world::{PerceptionProfile, World};
use sarbox_planner::{Planner, PlannerConfig, PlannerError, PlannerKind, RolloutKind};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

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
    /// Leaf evaluation of the POMCP planners.
    pub rollout: Option<RolloutKind>,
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
        if let Some(v) = self.rollout {
            cfg.rollout = v;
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
    /// Run only this shard of the job list.
    #[serde(default)]
    pub shard: Option<Shard>,
    /// Hyperparameter overrides, applied in order (see the module doc).
    #[serde(default)]
    pub overrides: Vec<PlannerOverride>,
    /// Keep every run's probability-of-success and running-completeness curves (bigger files).
    #[serde(default)]
    pub keep_curves: bool,
    /// Camera ground-coverage sampling of every mission.
    #[serde(default)]
    pub coverage: CoverageSampling,
    /// Perception models every planner flies with (default: the world's own). With more than
    /// one, each (planner, perception) pair is an arm, labelled `planner · perception`.
    #[serde(default = "world_perception")]
    pub perceptions: Vec<PerceptionProfile>,
    /// Names of user planners ([`UserPlanner`]) flown after `planners`, in this order. The
    /// spec holds only the names (so it can be written, merged and resumed); the planners
    /// themselves are given to [`Compare3dSpec::prepare_with`] / [`run_with`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub user_planners: Vec<String>,
}

/// Which planner flies an arm: a built-in one, or the user planner at this index of
/// [`Compare3dSpec::user_planners`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ArmPlanner {
    /// A built-in planner.
    BuiltIn(PlannerKind),
    /// A user planner (index into `user_planners`).
    User(usize),
}

impl From<PlannerKind> for ArmPlanner {
    fn from(k: PlannerKind) -> Self {
        ArmPlanner::BuiltIn(k)
    }
}

/// What builds a user planner for one mission: called once per job with the world's setup
/// (grid, scene, world, prior), so the planner can size itself to the world.
pub type BuildPlanner = dyn Fn(&MissionSetup) -> Result<Box<dyn Planner + Send>, PlannerError> + Send + Sync;

/// A user's own [`Planner`] entered into the comparison next to the built-in ones: paired on
/// the same worlds and seeds, flown by the same mission loop (fallback, planning-cost clock,
/// referee), reported in the same tables under `name`.
///
/// ```
/// use sarbox_planner::{Lawnmower, PlannerConfig, PlannerKind, Planner};
/// use sarbox_sim::experiments::mission3d::{Compare3dSpec, UserPlanner};
/// use sarbox_sim::world::World;
///
/// let world = World::from_str(include_str!("../../../worlds/small.ron"), "small.ron")?;
/// // A user planner that is the built-in lawnmower under another name: it must fly exactly
/// // as the built-in one does, seed for seed.
/// let mine = UserPlanner::new("my_lawnmower", |setup| {
///     let cfg = PlannerConfig { kind: PlannerKind::Lawnmower, ..setup.world().planner_config() };
///     Ok(Box::new(Lawnmower::new(cfg)) as Box<dyn Planner + Send>)
/// });
/// let mut spec = Compare3dSpec::new(vec![("small".into(), world)], 2);
/// spec.planners = vec![PlannerKind::Lawnmower];
/// spec.user_planners = vec!["my_lawnmower".into()];
/// let records = sarbox_sim::experiments::mission3d::run_with(&spec, &[mine], &|_| {}, &sarbox_sim::experiments::engine::NoStore)?;
/// assert_eq!(records.len(), 4);
/// assert_eq!(records[2].arm, "my_lawnmower");
/// assert_eq!(records[0].fingerprint, records[2].fingerprint, "same planner, same seed, same flight");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct UserPlanner {
    name: String,
    build: Box<BuildPlanner>,
}

impl UserPlanner {
    /// A user planner called `name` (its arm label), built for each mission by `build`.
    pub fn new(
        name: impl Into<String>,
        build: impl Fn(&MissionSetup) -> Result<Box<dyn Planner + Send>, PlannerError> + Send + Sync + 'static,
    ) -> Self {
        Self { name: name.into(), build: Box::new(build) }
    }
    /// The planner's name (arm label, `user_planners` entry).
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl std::fmt::Debug for UserPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UserPlanner").field("name", &self.name).finish_non_exhaustive()
    }
}

fn world_perception() -> Vec<PerceptionProfile> {
    vec![PerceptionProfile::World]
}

fn yes() -> bool {
    true
}

fn default_baseline() -> PlannerKind {
    PlannerKind::Lawnmower
}

/// One job: a planner on a world with one seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Job3d {
    /// Index into `spec.worlds`.
    pub world: usize,
    /// Planner.
    pub planner: ArmPlanner,
    /// Perception model.
    #[serde(default)]
    pub perception: PerceptionProfile,
    /// Seed number (0-based, without `seed_base`).
    pub seed_index: u32,
    /// The run's seed.
    pub seed: u64,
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
            perceptions: world_perception(),
            user_planners: Vec::new(),
        }
    }

    /// Every arm's planner in table order: the built-in `planners`, then the user planners.
    pub fn arm_planners(&self) -> Vec<ArmPlanner> {
        self.planners.iter().map(|&k| ArmPlanner::BuiltIn(k)).chain((0..self.user_planners.len()).map(ArmPlanner::User)).collect()
    }

    /// The name of an arm's planner: the built-in planner's name or the user planner's.
    pub fn planner_name(&self, planner: ArmPlanner) -> &str {
        match planner {
            ArmPlanner::BuiltIn(k) => k.name(),
            ArmPlanner::User(i) => self.user_planners.get(i).map_or("?", String::as_str),
        }
    }

    /// Every job in order: world, then planner, then perception, then seed (a job's index is
    /// its position).
    pub fn job_list(&self) -> Vec<Job3d> {
        let mut out = Vec::with_capacity(self.worlds.len() * self.planners.len() * self.perceptions.len() * self.seeds as usize);
        let arms = self.arm_planners();
        for w in 0..self.worlds.len() {
            for &planner in &arms {
                for &perception in &self.perceptions {
                    for s in 0..self.seeds {
                        out.push(Job3d { world: w, planner, perception, seed_index: s, seed: self.seed_base.wrapping_add(u64::from(s)) });
                    }
                }
            }
        }
        out
    }

    /// The arm label of a planner flying with a perception model: the planner's name, with
    /// ` · perception` when the spec compares several.
    pub fn arm_label(&self, planner: impl Into<ArmPlanner>, perception: PerceptionProfile) -> String {
        let name = self.planner_name(planner.into());
        if self.perceptions.len() > 1 { format!("{name} · {}", perception.name()) } else { name.to_string() }
    }

    /// Every arm label in table order (planner, then perception).
    pub fn arm_labels(&self) -> Vec<String> {
        self.arm_planners()
            .into_iter()
            .flat_map(|p| self.perceptions.iter().map(move |&q| (p, q)))
            .map(|(p, q)| self.arm_label(p, q))
            .collect()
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
    pub fn validate(&self) -> Result<(), ExperimentError> {
        fn err(field: impl Into<String>, why: impl Into<String>) -> ExperimentError {
            ExperimentError::spec(field, why)
        }
        if self.worlds.is_empty() {
            return Err(err("worlds", "needs at least one world"));
        }
        if self.planners.is_empty() {
            return Err(err("planners", "needs at least one planner"));
        }
        for (i, p) in self.planners.iter().enumerate() {
            if self.planners[..i].contains(p) {
                return Err(err("planners", format!("{} is listed twice", p.name())));
            }
        }
        for (i, name) in self.user_planners.iter().enumerate() {
            let field = format!("user_planners[{i}]");
            if name.trim().is_empty() {
                return Err(err(field, "the name is empty"));
            }
            if PlannerKind::from_name(name).is_some() {
                return Err(err(field, format!("{name:?} is the name of a built-in planner; give the user planner its own name")));
            }
            if self.user_planners[..i].contains(name) {
                return Err(err(field, format!("{name:?} is listed twice")));
            }
        }
        check_seeds_and_shard(self.seeds, self.shard)?;
        if self.perceptions.is_empty() {
            return Err(err("perceptions", "needs at least one perception model (World = the world's own)"));
        }
        for (i, p) in self.perceptions.iter().enumerate() {
            if self.perceptions[..i].contains(p) {
                return Err(err("perceptions", format!("{} is listed twice", p.name())));
            }
        }
        for (i, (label, w)) in self.worlds.iter().enumerate() {
            if label.is_empty() {
                return Err(err(format!("worlds[{i}]"), "the label is empty"));
            }
            if self.worlds[..i].iter().any(|(l, _)| l == label) {
                return Err(err(format!("worlds[{i}]"), format!("label {label:?} is used twice; labels must be unique")));
            }
            w.validate().map_err(|e| err(format!("worlds[{i}] ({label})"), e.to_string()))?;
        }
        for (i, o) in self.overrides.iter().enumerate() {
            if let Some(w) = &o.world
                && !self.worlds.iter().any(|(l, _)| l == w)
            {
                return Err(err(format!("overrides[{i}].world"), format!("no world labelled {w:?} in the spec")));
            }
        }
        for (wi, (label, _)) in self.worlds.iter().enumerate() {
            for &p in &self.planners {
                let Some(cfg) = self.config(wi, p) else { continue };
                let field = format!("planner {} on world {label}", p.name());
                cfg.validate().map_err(|e| err(field.clone(), e.to_string()))?;
                // A measured clock opts into machine-dependent results (flagged in every output).
                let measured = self.worlds[wi].1.planning_clock().is_ok_and(|c| !c.is_deterministic());
                if cfg.pomcp.max_time_ms.is_some() && !measured {
                    return Err(err(
                        field,
                        "pomcp.max_time_ms is set: a wall-time budget makes runs machine-dependent; use an iteration budget",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The comparison table of these records (per world, pooled over worlds when there are several).
    pub fn table(&self, records: &[Run3dRecord]) -> Comparison {
        let groups: Vec<String> = self.worlds.iter().map(|(l, _)| l.clone()).collect();
        let baseline = self.arm_label(self.baseline, self.perceptions.first().copied().unwrap_or_default());
        Comparison::build(records, &groups, &self.arm_labels(), Some(&baseline), &METRICS_3D)
    }

    /// With two or more perception models, the planner × perception decomposition (worlds
    /// pooled, pairs = same world and seed): every arm's mean, the planner effect within each
    /// perception, the perception effect within each planner, and the paper's comparison
    /// (each planner with the first perception against the baseline with the second) split
    /// into its planner and perception parts. Empty otherwise.
    pub fn perception_markdown(&self, records: &[Run3dRecord]) -> String {
        use super::table::{fmt_paired, fmt_summary};
        use crate::metrics::stats::{Summary, paired_bounded};
        let mut s = String::new();
        if self.perceptions.len() < 2 || !self.planners.contains(&self.baseline) {
            return s;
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
        let _ = writeln!(
            s,
            "### Planner × perception (worlds pooled; pairs = same world and seed)
"
        );
        for name in ["accuracy", "completeness", "latency_mean_s"] {
            let Some(m) = METRICS_3D.iter().find(|m| m.name == name) else { continue };
            let _ = writeln!(
                s,
                "**{}**
",
                m.label
            );
            let _ = writeln!(
                s,
                "| planner | {} | {} | Δ perception ({} − {}) |
|---|---:|---:|---:|",
                pa.name(),
                pb.name(),
                pa.name(),
                pb.name()
            );
            for &p in &self.planners {
                let cell = |q| {
                    let v: Vec<Option<f64>> = runs(&arm(p, q)).iter().map(|r| (m.value)(r)).collect();
                    fmt_summary(Summary::of_options(&v, m.bounds).as_ref(), m.precision, v.len())
                };
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} |",
                    p.label(),
                    cell(pa),
                    cell(pb),
                    fmt_paired(&pair(&arm(p, pa), &arm(p, pb), m), m.precision)
                );
            }
            for &p in self.planners.iter().filter(|p| **p != base) {
                let d = |q| fmt_paired(&pair(&arm(p, q), &arm(base, q), m), m.precision);
                let _ = writeln!(s, "| Δ planner ({} − {}) | {} | {} | |", p.label(), base.label(), d(pa), d(pb));
            }
            s.push('\n');
            for &p in self.planners.iter().filter(|p| **p != base) {
                let total = pair(&arm(p, pa), &arm(base, pb), m);
                let planner_at_a = pair(&arm(p, pa), &arm(base, pa), m);
                let planner_at_b = pair(&arm(p, pb), &arm(base, pb), m);
                let _ = write!(
                    s,
                    "- The paper's comparison, {} − {}: {}",
                    super::table::arm_display(&arm(p, pa)),
                    super::table::arm_display(&arm(base, pb)),
                    fmt_paired(&total, m.precision)
                );
                match (total.mean_diff, planner_at_a.mean_diff, planner_at_b.mean_diff) {
                    (Some(t), Some(x), Some(y)) if total.excludes_zero() && t != 0.0 => {
                        let (lo, hi) = ((x / t).min(y / t), (x / t).max(y / t));
                        let _ = writeln!(
                            s,
                            "; the planner accounts for {:.0}% to {:.0}% of it (its effect under {} or under {} perception; the rest is perception and their interaction).",
                            100.0 * lo,
                            100.0 * hi,
                            pb.name(),
                            pa.name()
                        );
                    }
                    _ => {
                        let _ = writeln!(s, "; no confidence interval excludes 0 (or there is none), so no share is given.");
                    }
                }
            }
            s.push('\n');
        }
        s
    }

    /// Sets every world up once (scene, prior, caches) for [`run`] or [`Compare3dRun::fly`].
    /// A spec with user planners needs them: use [`prepare_with`](Self::prepare_with).
    pub fn prepare(&self) -> Result<Compare3dRun<'_>, ExperimentError> {
        self.prepare_with(&[])
    }

    /// [`prepare`](Self::prepare) with the user planners the spec names (by
    /// [`UserPlanner::name`]; every name in `user_planners` must be given, extra ones are
    /// refused so a typo cannot silently drop an arm).
    pub fn prepare_with<'a>(&'a self, users: &'a [UserPlanner]) -> Result<Compare3dRun<'a>, ExperimentError> {
        self.validate()?;
        let mut arms_users = Vec::with_capacity(self.user_planners.len());
        for (i, name) in self.user_planners.iter().enumerate() {
            let u = users.iter().find(|u| &u.name == name).ok_or_else(|| {
                ExperimentError::spec(
                    format!("user_planners[{i}]"),
                    format!("no planner called {name:?} was given (given: {})", names_of(users)),
                )
            })?;
            arms_users.push(u);
        }
        if let Some(u) = users.iter().find(|u| !self.user_planners.contains(&u.name)) {
            return Err(ExperimentError::spec(
                "user_planners",
                format!("a planner called {:?} was given but the spec does not list it", u.name),
            ));
        }
        // One setup per (world, perception): the perception model is part of the setup.
        let mut setups = Vec::with_capacity(self.worlds.len() * self.perceptions.len());
        for (i, (label, w)) in self.worlds.iter().enumerate() {
            for p in &self.perceptions {
                let mut world = w.clone();
                world.perception = p.spec(&w.perception);
                let setup = MissionSetup::new(&world).map_err(|e| ExperimentError::Mission {
                    job: i,
                    label: format!("world {label} ({} perception)", p.name()),
                    source: Box::new(e),
                })?;
                setups.push(setup);
            }
        }
        Ok(Compare3dRun { spec: self, setups, users: arms_users })
    }
}

fn names_of(users: &[UserPlanner]) -> String {
    if users.is_empty() { "none".into() } else { users.iter().map(|u| format!("{:?}", u.name)).collect::<Vec<_>>().join(", ") }
}

impl Spec for Compare3dSpec {
    fn shard(&self) -> Option<Shard> {
        self.shard
    }
    fn with_shard(&self, shard: Option<Shard>) -> Self {
        Self { shard, ..self.clone() }
    }
}

/// A 3D comparison with its worlds set up, ready to fly jobs.
pub struct Compare3dRun<'a> {
    spec: &'a Compare3dSpec,
    setups: Vec<MissionSetup>,
    users: Vec<&'a UserPlanner>,
}

impl Compare3dRun<'_> {
    /// Flies one job and returns the whole mission report (trajectory, epochs, reports, belief
    /// snapshots: what the path plot and belief-map figures need), exactly as [`run`] flies it.
    pub fn fly(&self, index: usize, job: &Job3d) -> Result<MissionReport, ExperimentError> {
        self.fly_with(index, job, &mut ())
    }

    /// [`fly`](Self::fly), with `sink` seeing every event (a replay's belief frames, say); a
    /// sink only observes, so the report and its fingerprint are the same as without it.
    pub fn fly_with(&self, index: usize, job: &Job3d, sink: &mut dyn MissionSink) -> Result<MissionReport, ExperimentError> {
        let spec = self.spec;
        let label = spec.worlds.get(job.world).map_or("?", |w| w.0.as_str());
        let err = |e| ExperimentError::Mission {
            job: index,
            label: format!("{} on {label}, seed {}", spec.planner_name(job.planner), job.seed),
            source: Box::new(e),
        };
        let k = spec
            .perceptions
            .iter()
            .position(|p| *p == job.perception)
            .ok_or_else(|| ExperimentError::spec("job.perception", "not in the spec"))?;
        let setup = self
            .setups
            .get(job.world * spec.perceptions.len() + k)
            .ok_or_else(|| ExperimentError::spec("job.world", format!("{} is out of range", job.world)))?;
        let mut planner = match job.planner {
            ArmPlanner::BuiltIn(kind) => {
                let cfg = spec.config(job.world, kind).ok_or_else(|| ExperimentError::spec("job.world", "out of range"))?;
                setup.planner_with(&cfg).map_err(err)?
            }
            ArmPlanner::User(i) => {
                let user = self.users.get(i).ok_or_else(|| ExperimentError::spec("job.planner", format!("no user planner {i}")))?;
                (user.build)(setup).map_err(|e| err(e.into()))?
            }
        };
        setup.fly(planner.as_mut(), &spec.mission_options(job.seed), sink).map_err(err)
    }
}

impl Experiment for Compare3dRun<'_> {
    type Job = Job3d;
    type Record = Run3dRecord;
    fn jobs(&self) -> Vec<Job3d> {
        self.spec.job_list()
    }
    fn run_job(&self, index: usize, job: &Job3d) -> Result<Run3dRecord, ExperimentError> {
        let r = self.fly(index, job)?;
        let mut rec = Run3dRecord::from_report(index, job, &self.spec.worlds[job.world].0, &r, self.spec.keep_curves);
        rec.arm = self.spec.arm_label(job.planner, job.perception);
        if let ArmPlanner::User(i) = job.planner {
            rec.user_planner = self.spec.user_planners.get(i).cloned();
        }
        Ok(rec)
    }
}

/// Runs the comparison (its shard) in parallel on the current rayon pool; records in job order.
pub fn run(spec: &Compare3dSpec, progress: &(dyn Fn(&JobDone) + Sync)) -> Result<Vec<Run3dRecord>, ExperimentError> {
    run_stored(spec, progress, &engine::NoStore)
}

/// [`run`], resuming from and keeping finished jobs in `store`.
pub fn run_stored(
    spec: &Compare3dSpec,
    progress: &(dyn Fn(&JobDone) + Sync),
    store: &dyn engine::JobStore,
) -> Result<Vec<Run3dRecord>, ExperimentError> {
    engine::run_stored(&spec.prepare()?, spec.shard, progress, store)
}

/// [`run_stored`] with the user planners the spec names (see [`UserPlanner`]).
pub fn run_with(
    spec: &Compare3dSpec,
    users: &[UserPlanner],
    progress: &(dyn Fn(&JobDone) + Sync),
    store: &dyn engine::JobStore,
) -> Result<Vec<Run3dRecord>, ExperimentError> {
    engine::run_stored(&spec.prepare_with(users)?, spec.shard, progress, store)
}

/// Per-run curves for figures: probability of success over time and the running COP completeness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunCurves {
    /// (mission time s, probability of success: belief mass swept, weighted by detection probability), about 1 Hz.
    pub success: Vec<(f64, f64)>,
    /// Running COP completeness at t = 0, 1, 2, ... s up to the time limit (None while no target is in scope).
    pub completeness: Vec<Option<f64>>,
}

/// The outcome of one 3D run: small enough to keep for every run and to merge across shards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run3dRecord {
    /// Global job index.
    pub job: usize,
    /// World label.
    pub world: String,
    /// Built-in planner (None for a user planner, named in `user_planner`).
    #[serde(default)]
    pub planner: Option<PlannerKind>,
    /// The user planner's name (None for a built-in planner).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub user_planner: Option<String>,
    /// The arm label: the planner's name (with ` · perception` when several are compared).
    pub arm: String,
    /// Perception model flown.
    #[serde(default)]
    pub perception: PerceptionProfile,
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
    /// Epochs in which the planner's plan was not flown (planner error or empty plan).
    pub fallback_epochs: usize,
    /// Waypoints the navigator found unreachable.
    pub unreachable: usize,
    /// Invariant violations (collision or active no-fly volume); 0 in a correct run.
    pub violations: usize,
    /// Planner CPU time over all epochs, seconds (a measurement: differs between runs of the same job).
    pub planner_time_s: f64,
    /// Mission seconds the planning-cost clock charged.
    #[serde(default)]
    pub planning_charged_s: f64,
    /// Mission seconds the drone hovered waiting for plans.
    #[serde(default)]
    pub planning_waited_s: f64,
    /// False when the run used a measured planning clock (machine-dependent).
    #[serde(default = "yes")]
    pub deterministic: bool,
    /// [`MissionReport::fingerprint`] of the run (same run, same value).
    pub fingerprint: u64,
    /// The run's curves, when the spec keeps them.
    pub curves: Option<RunCurves>,
}

impl Run3dRecord {
    /// The record of a flown job.
    pub fn from_report(index: usize, job: &Job3d, world: &str, r: &MissionReport, keep_curves: bool) -> Self {
        let c = &r.cop;
        Self {
            job: index,
            world: world.to_string(),
            planner: match job.planner {
                ArmPlanner::BuiltIn(k) => Some(k),
                ArmPlanner::User(_) => None,
            },
            user_planner: None,
            // The caller names user planners' arms (the job holds only their index).
            arm: match job.planner {
                ArmPlanner::BuiltIn(k) => k.name().to_string(),
                ArmPlanner::User(_) => String::new(),
            },
            perception: job.perception,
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
            planning_charged_s: r.planning.charged_s,
            planning_waited_s: r.planning.waited_s,
            deterministic: r.planning.deterministic,
            fingerprint: r.fingerprint(),
            curves: keep_curves.then(|| RunCurves { success: r.success_curve.clone(), completeness: c.completeness_series.clone() }),
        }
    }
}

impl Run3dRecord {
    /// The planner's name: the built-in planner's, or the user planner's.
    pub fn planner_name(&self) -> &str {
        match (self.planner, &self.user_planner) {
            (Some(k), _) => k.name(),
            (None, Some(u)) => u,
            (None, None) => "?",
        }
    }
}

impl Record for Run3dRecord {
    fn job(&self) -> usize {
        self.job
    }
    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }
    fn describe(&self) -> String {
        format!("{} on {}, seed {}", self.arm, self.world, self.seed)
    }
    fn without_timing(&self) -> Self {
        Self { planner_time_s: 0.0, ..self.clone() }
    }
}

impl Comparable for Run3dRecord {
    fn group(&self) -> &str {
        &self.world
    }
    fn arm(&self) -> &str {
        &self.arm
    }
    fn pair_key(&self) -> u64 {
        self.seed
    }
    fn success(&self) -> bool {
        self.time_to_find_all_s.is_some()
    }
    fn violations(&self) -> usize {
        self.violations
    }
}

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
            let sum: f64 = curves.iter().map(|c| value_at(&c.success, t)).sum();
            (t, sum / curves.len() as f64)
        })
        .collect()
}

/// Every run as CSV, one line per run (header included; empty field = undefined).
pub fn records_csv(records: &[Run3dRecord]) -> String {
    use super::table::{csv_field, opt};
    let mut s = String::from(
        "job,world,planner,seed_index,seed,targets,completeness,completeness_time_mean,accuracy,reports,latency_mean_s,never_reported,found_share,time_to_find_all_s,end,duration_s,distance_m,epochs,fallback_epochs,unreachable,violations,planner_time_s,planning_charged_s,planning_waited_s,fingerprint\n",
    );
    for r in records {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:?},{:.3},{:.3},{},{},{},{},{:.6},{:.3},{:.3},{:016x}",
            r.job,
            csv_field(&r.world),
            csv_field(r.planner_name()),
            r.seed_index,
            r.seed,
            r.targets,
            opt(r.completeness, 6),
            opt(r.completeness_time_mean, 6),
            opt(r.accuracy, 6),
            r.reports,
            opt(r.latency_mean_s, 3),
            r.never_reported,
            opt(r.found_share, 6),
            opt(r.time_to_find_all_s, 3),
            r.end,
            r.duration_s,
            r.distance_m,
            r.epochs,
            r.fallback_epochs,
            r.unreachable,
            r.violations,
            r.planner_time_s,
            r.planning_charged_s,
            r.planning_waited_s,
            r.fingerprint
        );
    }
    s
}

/// Long-format CSV of the kept curves: world, planner, seed, t_s, probability of success,
/// running completeness (empty when undefined or not sampled at that time). Header only without curves.
pub fn curves_csv(records: &[Run3dRecord]) -> String {
    use super::table::{csv_field, opt};
    let mut s = String::from("world,planner,seed,t_s,p_success,completeness\n");
    for r in records {
        let Some(c) = &r.curves else { continue };
        let limit = c.completeness.len().saturating_sub(1).max(c.success.last().map_or(0.0, |x| x.0).ceil() as usize);
        for k in 0..=limit {
            let t = k as f64;
            let _ = writeln!(
                s,
                "{},{},{},{},{:.6},{}",
                csv_field(&r.world),
                csv_field(r.planner_name()),
                r.seed,
                k,
                value_at(&c.success, t),
                opt(c.completeness.get(k).copied().flatten(), 6)
            );
        }
    }
    s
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
