//! Experiments: one engine, several job lists.
//!
//! ```text
//! spec (SweepSpec | Compare2dSpec | Compare3dSpec | FrontierSpec | SoakSpec)
//!   --jobs()-->  ordered job list (the whole experiment; a shard keeps index % N == K)
//!   --engine::run-->  records in job order, parallel on rayon, one progress callback
//!   --merge-->  shards joined (same spec and version; a repeated job must match)
//!   --table::Comparison::build-->  summaries, success rates, paired (arm − baseline)
//! ```
//!
//! [`engine`] runs any [`engine::Experiment`]; [`table`] turns any [`table::Comparable`]
//! records into one table of numbers with the statistics of [`crate::metrics::stats`].
//! [`grid2d`] (the paper's sweep and planner comparison on the 2D surrogate), [`mission3d`]
//! (whole 3D missions scored on COP metrics), [`frontier`] (the latency frontier, with its
//! [`anytime`] axis) and [`soak`]
//! (random worlds, invariant counts) supply only their jobs, records and metric lists; every
//! spec takes its seeds and shard from [`seeds::Seeds`]. The [`ExperimentSpec`] / [`Outcome`]
//! pair is what an experiment folder holds; its Markdown and CSV files are written by the
//! report layer of the `sarbox` crate (this crate keeps numbers, not their formatting).

pub mod anytime;
pub mod break_even_ci;
pub mod engine;
pub mod frontier;
pub mod grid2d;
pub mod mission3d;
pub mod seeds;
pub mod soak;
pub mod sweep;
pub mod table;
pub mod team;

pub use engine::{JobDone, MergeError, Record, Results, Shard, Spec};
pub use seeds::Seeds;
pub use table::Comparison;

use crate::mission::MissionError;
use frontier::{FrontierRecord, FrontierSpec};
use grid2d::{Compare2dSpec, Run2dRecord};
use mission3d::{Compare3dSpec, Run3dRecord};
use sarbox_planner::PlannerError;
use serde::{Deserialize, Serialize};
use sweep::SweepSpec;
use thiserror::Error;

/// Why an experiment could not be run or merged (bad input, not a bad outcome).
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// A field of the spec is invalid.
    #[error("experiment spec: {field}: {why}")]
    Spec {
        /// The offending field.
        field: String,
        /// What is wrong and what to change.
        why: String,
    },
    /// A 3D mission could not be set up (its world or a component rejected its configuration).
    #[error("job {job} ({label}): {source}")]
    Mission {
        /// Job index (or world index when a world's setup failed).
        job: usize,
        /// What the job was.
        label: String,
        /// The mission's error.
        #[source]
        source: Box<MissionError>,
    },
    /// A 2D job's planner could not be built.
    #[error("job {job} ({label}): planner: {source}")]
    Planner {
        /// Job index.
        job: usize,
        /// What the job was.
        label: String,
        /// The planner's error.
        #[source]
        source: PlannerError,
    },
    /// Results cannot be merged.
    #[error("cannot merge: {0}")]
    Merge(#[from] MergeError),
}

impl ExperimentError {
    /// Shorthand for [`ExperimentError::Spec`].
    pub fn spec(field: impl Into<String>, why: impl Into<String>) -> Self {
        ExperimentError::Spec { field: field.into(), why: why.into() }
    }
}

/// Every experiment an experiment folder can hold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ExperimentSpec {
    /// The paper's hyperparameter sweep (2D).
    Sweep(SweepSpec),
    /// The planner comparison on the 2D surrogate.
    Compare2d(Compare2dSpec),
    /// The closed-loop 3D comparison on COP metrics.
    Compare3d(Compare3dSpec),
    /// The latency frontier: 3D missions under a modelled planning-cost clock.
    Frontier(FrontierSpec),
}

/// An experiment's results: its exact spec, version and records.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// A sweep.
    Sweep(Results<SweepSpec, Run2dRecord>),
    /// A 2D comparison.
    Compare2d(Results<Compare2dSpec, Run2dRecord>),
    /// A 3D comparison.
    Compare3d(Results<Compare3dSpec, Run3dRecord>),
    /// A latency frontier.
    Frontier(Results<FrontierSpec, FrontierRecord>),
}

impl ExperimentSpec {
    /// `"sweep"`, `"compare2d"`, `"compare3d"` or `"frontier"`.
    pub fn kind(&self) -> &'static str {
        match self {
            ExperimentSpec::Sweep(_) => "sweep",
            ExperimentSpec::Compare2d(_) => "compare2d",
            ExperimentSpec::Compare3d(_) => "compare3d",
            ExperimentSpec::Frontier(_) => "frontier",
        }
    }
    /// The seeds, seed base and shard of the spec.
    pub fn seeds(&self) -> &Seeds {
        match self {
            ExperimentSpec::Sweep(s) => &s.seeds,
            ExperimentSpec::Compare2d(s) => &s.seeds,
            ExperimentSpec::Compare3d(s) => &s.seeds,
            ExperimentSpec::Frontier(s) => &s.seeds,
        }
    }
    /// The shard this spec runs.
    pub fn shard(&self) -> Option<Shard> {
        self.seeds().shard
    }
    /// The same spec with another shard.
    pub fn with_shard(&self, shard: Option<Shard>) -> Self {
        match self {
            ExperimentSpec::Sweep(s) => ExperimentSpec::Sweep(s.with_shard(shard)),
            ExperimentSpec::Compare2d(s) => ExperimentSpec::Compare2d(s.with_shard(shard)),
            ExperimentSpec::Compare3d(s) => ExperimentSpec::Compare3d(s.with_shard(shard)),
            ExperimentSpec::Frontier(s) => ExperimentSpec::Frontier(s.with_shard(shard)),
        }
    }
    /// Number of jobs of the whole, unsharded experiment.
    pub fn total_jobs(&self) -> usize {
        use grid2d::Grid2dSpec;
        match self {
            ExperimentSpec::Sweep(s) => s.job_list().len(),
            ExperimentSpec::Compare2d(s) => s.job_list().len(),
            ExperimentSpec::Compare3d(s) => s.job_list().len(),
            ExperimentSpec::Frontier(s) => s.job_list().len(),
        }
    }
    /// Number of jobs this spec runs (its shard only).
    pub fn job_count(&self) -> usize {
        let total = self.total_jobs();
        self.shard().map_or(total, |s| (0..total).filter(|&j| s.contains(j)).count())
    }
    /// Checks the spec, naming the bad field.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        use grid2d::Grid2dSpec;
        match self {
            ExperimentSpec::Sweep(s) => s.validate(),
            ExperimentSpec::Compare2d(s) => s.validate(),
            ExperimentSpec::Compare3d(s) => s.validate(),
            ExperimentSpec::Frontier(s) => s.validate(),
        }
    }
    /// Runs the experiment (its shard) on the current rayon pool.
    pub fn run(&self, progress: &(dyn Fn(&JobDone) + Sync)) -> Result<Outcome, ExperimentError> {
        self.run_stored(progress, &engine::NoStore)
    }
    /// [`ExperimentSpec::run`], taking the jobs `store` holds from an interrupted run of the
    /// same spec and keeping each new one there as it finishes.
    pub fn run_stored(&self, progress: &(dyn Fn(&JobDone) + Sync), store: &dyn engine::JobStore) -> Result<Outcome, ExperimentError> {
        Ok(match self {
            ExperimentSpec::Sweep(s) => Outcome::Sweep(Results::new(s.clone(), grid2d::run_stored(s, progress, store)?)),
            ExperimentSpec::Compare2d(s) => Outcome::Compare2d(Results::new(s.clone(), grid2d::run_stored(s, progress, store)?)),
            ExperimentSpec::Compare3d(s) => Outcome::Compare3d(Results::new(s.clone(), mission3d::run_stored(s, progress, store)?)),
            ExperimentSpec::Frontier(s) => Outcome::Frontier(Results::new(s.clone(), frontier::run_stored(s, progress, store)?)),
        })
    }
}

impl Outcome {
    /// The spec.
    pub fn spec(&self) -> ExperimentSpec {
        match self {
            Outcome::Sweep(r) => ExperimentSpec::Sweep(r.spec.clone()),
            Outcome::Compare2d(r) => ExperimentSpec::Compare2d(r.spec.clone()),
            Outcome::Compare3d(r) => ExperimentSpec::Compare3d(r.spec.clone()),
            Outcome::Frontier(r) => ExperimentSpec::Frontier(r.spec.clone()),
        }
    }
    /// The sarbox version of the records.
    pub fn version(&self) -> &str {
        match self {
            Outcome::Sweep(r) => &r.version,
            Outcome::Compare2d(r) => &r.version,
            Outcome::Compare3d(r) => &r.version,
            Outcome::Frontier(r) => &r.version,
        }
    }
    /// Number of records.
    pub fn len(&self) -> usize {
        match self {
            Outcome::Sweep(r) => r.records.len(),
            Outcome::Compare2d(r) => r.records.len(),
            Outcome::Compare3d(r) => r.records.len(),
            Outcome::Frontier(r) => r.records.len(),
        }
    }
    /// True without records.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The comparison table (the sweep's cells as arms, without pairing).
    pub fn table(&self) -> Comparison {
        match self {
            Outcome::Sweep(r) => r.spec.table(&r.records).table,
            Outcome::Compare2d(r) => r.spec.table(&r.records),
            Outcome::Compare3d(r) => r.spec.table(&r.records),
            Outcome::Frontier(r) => r.spec.table(&r.records),
        }
    }
    /// The outcome with every wall-clock measurement zeroed (what must be equal across thread counts).
    pub fn without_timing(&self) -> Self {
        fn strip<S: Clone, R: Record>(r: &Results<S, R>) -> Results<S, R> {
            Results { version: r.version.clone(), spec: r.spec.clone(), records: r.records.iter().map(Record::without_timing).collect() }
        }
        match self {
            Outcome::Sweep(r) => Outcome::Sweep(strip(r)),
            Outcome::Compare2d(r) => Outcome::Compare2d(strip(r)),
            Outcome::Compare3d(r) => Outcome::Compare3d(strip(r)),
            Outcome::Frontier(r) => Outcome::Frontier(strip(r)),
        }
    }
    /// Joins the outcomes of shards of one experiment (see [`engine::merge`]).
    pub fn merge(parts: Vec<Outcome>) -> Result<Outcome, ExperimentError> {
        let Some(first) = parts.first() else { return Err(MergeError::Nothing.into()) };
        macro_rules! join {
            ($variant:ident) => {{
                let mut v = Vec::new();
                for (index, p) in parts.into_iter().enumerate() {
                    match p {
                        Outcome::$variant(r) => v.push(r),
                        _ => return Err(MergeError::DifferentSpec { index }.into()),
                    }
                }
                Outcome::$variant(engine::merge(v)?)
            }};
        }
        Ok(match first {
            Outcome::Sweep(_) => join!(Sweep),
            Outcome::Compare2d(_) => join!(Compare2d),
            Outcome::Compare3d(_) => join!(Compare3d),
            Outcome::Frontier(_) => join!(Frontier),
        })
    }
}
