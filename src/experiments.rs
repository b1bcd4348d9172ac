//! Experiment folders of the 2D sweep and comparison: run with progress counting, write
//! the tables, records and figures atomically, and merge shard folders into one result.
//!
//! Folder layout (`sarbox sweep --out DIR`, `sarbox compare --out DIR`, `sarbox merge`):
//!
//! | file | content |
//! |---|---|
//! | `experiment.ron` | [`Manifest`]: sarbox version and the exact spec (shard included) |
//! | `records.json`, `records.csv` | every run of this folder ([`RunRecord`]), in job order |
//! | `table.md`, `table.csv` | the summary table (`paired.csv` too for a comparison) |
//! | `sweep.png/.svg` or `compare.png/.svg` | the sweep heatmap / comparison box plots |
//!
//! A shard folder holds only its shard's records and the table of those; `merge` checks that
//! every folder has the same spec apart from the shard, joins the records and rebuilds the
//! tables with the library's `from_records`, exactly as one unsharded run would.

use crate::runfolder::{RunFolderError, RunFolderWriter};
use sarbox_planner::{Grid, Plan, Planner, PlannerConfig, PlannerError, SimRng};
use sarbox_sim::experiments::grid2d::{self, CompareSpec, CompareTable, RunRecord, SweepSpec, SweepTable};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use thiserror::Error;

/// Errors of running, reading or merging experiments.
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// The spec or the harness rejected a parameter.
    #[error(transparent)]
    Planner(#[from] PlannerError),
    /// Reading or writing the folder failed.
    #[error(transparent)]
    Folder(#[from] RunFolderError),
    /// A folder's file does not parse.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What the parser said.
        message: String,
    },
    /// Folders given to merge do not belong together.
    #[error("cannot merge: {0}")]
    Mismatch(String),
}

/// Which experiment a folder holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ExperimentSpec {
    /// The hyperparameter sweep.
    Sweep(SweepSpec),
    /// The planner comparison.
    Compare(CompareSpec),
}

impl ExperimentSpec {
    /// The shard of this spec.
    pub fn shard(&self) -> Option<(usize, usize)> {
        match self {
            ExperimentSpec::Sweep(s) => s.shard,
            ExperimentSpec::Compare(s) => s.shard,
        }
    }
    /// The same spec with a different shard.
    pub fn with_shard(&self, shard: Option<(usize, usize)>) -> Self {
        match self {
            ExperimentSpec::Sweep(s) => ExperimentSpec::Sweep(SweepSpec { shard, ..s.clone() }),
            ExperimentSpec::Compare(s) => ExperimentSpec::Compare(CompareSpec { shard, ..s.clone() }),
        }
    }
    /// Number of jobs this spec runs (its shard only).
    pub fn job_count(&self) -> usize {
        match self {
            ExperimentSpec::Sweep(s) => s.jobs().len(),
            ExperimentSpec::Compare(s) => s.jobs().len(),
        }
    }
    /// Number of jobs of the whole, unsharded experiment.
    pub fn total_jobs(&self) -> usize {
        match self {
            ExperimentSpec::Sweep(s) => s.all_jobs().len(),
            ExperimentSpec::Compare(s) => s.all_jobs().len(),
        }
    }
    /// `"sweep"` or `"compare"`.
    pub fn kind(&self) -> &'static str {
        match self {
            ExperimentSpec::Sweep(_) => "sweep",
            ExperimentSpec::Compare(_) => "compare",
        }
    }
}

/// `experiment.ron`: what was run, by which sarbox.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// sarbox version that ran it.
    pub sarbox_version: String,
    /// The spec, shard included.
    pub spec: ExperimentSpec,
}

/// The result of an experiment.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// A sweep table.
    Sweep(SweepTable),
    /// A comparison table.
    Compare(CompareTable),
}

impl Outcome {
    /// The Markdown summary table.
    pub fn markdown(&self) -> String {
        match self {
            Outcome::Sweep(t) => t.to_markdown(),
            Outcome::Compare(t) => t.to_markdown(),
        }
    }
    /// Every run record.
    pub fn records(&self) -> &[RunRecord] {
        match self {
            Outcome::Sweep(t) => &t.records,
            Outcome::Compare(t) => &t.records,
        }
    }
    /// The outcome with every planner-time measurement zeroed (deterministic part).
    pub fn without_timing(&self) -> Self {
        match self {
            Outcome::Sweep(t) => Outcome::Sweep(t.without_timing()),
            Outcome::Compare(t) => Outcome::Compare(t.without_timing()),
        }
    }
}

/// A planner that counts itself finished when dropped (the harness drops a job's planner
/// when the job's run ends), so progress can be shown without a harness callback.
struct Counted {
    inner: Box<dyn Planner + Send>,
    done: Arc<AtomicUsize>,
}

impl Planner for Counted {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn plan(&mut self, obs: &sarbox_planner::Observation<'_>, rng: &mut SimRng) -> Result<Plan, PlannerError> {
        self.inner.plan(obs, rng)
    }
}

impl Drop for Counted {
    fn drop(&mut self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }
}

/// Runs the experiment on the current rayon pool; `done` counts finished jobs as they end.
pub fn run(spec: &ExperimentSpec, done: Arc<AtomicUsize>) -> Result<Outcome, ExperimentError> {
    let scenario = match spec {
        ExperimentSpec::Sweep(s) => {
            s.validate()?;
            &s.scenario
        }
        ExperimentSpec::Compare(s) => {
            s.validate()?;
            &s.scenario
        }
    };
    let inner = grid2d::shared_factory(scenario)?;
    let factory = move |cfg: &PlannerConfig, grid: &Grid| -> Result<Box<dyn Planner + Send>, PlannerError> {
        Ok(Box::new(Counted { inner: inner(cfg, grid)?, done: Arc::clone(&done) }))
    };
    Ok(match spec {
        ExperimentSpec::Sweep(s) => Outcome::Sweep(grid2d::sweep_with(s, &factory)?),
        ExperimentSpec::Compare(s) => Outcome::Compare(grid2d::compare_with(s, &factory)?),
    })
}

/// Rebuilds the outcome of `spec` from records (one folder's or several shards').
pub fn from_records(spec: &ExperimentSpec, records: Vec<RunRecord>) -> Outcome {
    match spec {
        ExperimentSpec::Sweep(s) => Outcome::Sweep(SweepTable::from_records(s, records)),
        ExperimentSpec::Compare(s) => Outcome::Compare(CompareTable::from_records(s, records)),
    }
}

fn ser<T: Serialize>(what: &'static str, v: &T) -> Result<String, ExperimentError> {
    serde_json::to_string_pretty(v).map_err(|e| RunFolderError::Serialize { what, message: e.to_string() }.into())
}

/// Writes an experiment folder atomically; returns the folder and the figure files.
pub fn write_folder(dir: &Path, spec: &ExperimentSpec, outcome: &Outcome) -> Result<(PathBuf, Vec<PathBuf>), ExperimentError> {
    let w = RunFolderWriter::create_with_marker(dir, "experiment.ron")?;
    let manifest = Manifest { sarbox_version: crate::VERSION.to_string(), spec: spec.clone() };
    let ron = ron::ser::to_string_pretty(&manifest, ron::ser::PrettyConfig::new().struct_names(false).depth_limit(4))
        .map_err(|e| RunFolderError::Serialize { what: "experiment spec", message: e.to_string() })?;
    w.write(
        "experiment.ron",
        format!("// sarbox {} experiment; `sarbox merge` joins shard folders of the same spec.\n{ron}\n", spec.kind()).as_bytes(),
    )?;
    w.write("records.json", ser("records", &outcome.records())?.as_bytes())?;
    w.write("records.csv", grid2d::records_csv(outcome.records()).as_bytes())?;
    w.write("table.md", outcome.markdown().as_bytes())?;
    let mut figs = Vec::new();
    match outcome {
        Outcome::Sweep(t) => {
            w.write("table.csv", t.to_csv().as_bytes())?;
            w.write("table.json", ser("sweep table", t)?.as_bytes())?;
            if !t.rows.is_empty() {
                figs.extend(crate::plot::sweep_figure(&w.dir().join("sweep"), t).map_err(|e| ExperimentError::Mismatch(e.to_string()))?);
            }
        }
        Outcome::Compare(t) => {
            w.write("table.csv", t.to_csv().as_bytes())?;
            w.write("paired.csv", t.paired_csv().as_bytes())?;
            w.write("table.json", ser("comparison table", t)?.as_bytes())?;
            if !t.records.is_empty() {
                figs.extend(
                    crate::plot::compare_figure(&w.dir().join("compare"), t).map_err(|e| ExperimentError::Mismatch(e.to_string()))?,
                );
            }
        }
    }
    let tmp = w.dir().to_path_buf();
    let out = w.commit()?;
    let figs = figs.into_iter().map(|f| f.strip_prefix(&tmp).map(|r| out.join(r)).unwrap_or(f)).collect();
    Ok((out, figs))
}

/// Reads `experiment.ron` and `records.json` of a folder.
pub fn load_folder(dir: &Path) -> Result<(Manifest, Vec<RunRecord>), ExperimentError> {
    let read = |name: &str| {
        let p = dir.join(name);
        std::fs::read_to_string(&p).map_err(|source| RunFolderError::Io { path: p.display().to_string(), source }).map(|t| (p, t))
    };
    let (mp, mt) = read("experiment.ron")?;
    let manifest: Manifest = ron::from_str(&mt).map_err(|e| ExperimentError::Parse {
        path: format!("{}:{}:{}", mp.display(), e.span.start.line, e.span.start.col),
        message: e.code.to_string(),
    })?;
    let (rp, rt) = read("records.json")?;
    let records: Vec<RunRecord> =
        serde_json::from_str(&rt).map_err(|e| ExperimentError::Parse { path: rp.display().to_string(), message: e.to_string() })?;
    Ok((manifest, records))
}

/// Report of a merge.
#[derive(Clone, Debug)]
pub struct Merged {
    /// The joined spec (no shard).
    pub spec: ExperimentSpec,
    /// The rebuilt tables.
    pub outcome: Outcome,
    /// Jobs of the whole experiment that no folder had.
    pub missing_jobs: usize,
}

/// Joins the records of several folders of the same spec (shards) into one outcome.
pub fn merge(dirs: &[PathBuf]) -> Result<Merged, ExperimentError> {
    let mut spec: Option<ExperimentSpec> = None;
    let mut records = Vec::new();
    for d in dirs {
        let (m, r) = load_folder(d)?;
        let s = m.spec.with_shard(None);
        match &spec {
            None => spec = Some(s),
            Some(prev) if *prev != s => {
                return Err(ExperimentError::Mismatch(format!("{} has a different spec than {}", d.display(), dirs[0].display())));
            }
            _ => {}
        }
        records.extend(r);
    }
    let spec = spec.ok_or_else(|| ExperimentError::Mismatch("no folders given".into()))?;
    let outcome = from_records(&spec, records);
    let missing_jobs = spec.total_jobs().saturating_sub(outcome.records().len());
    Ok(Merged { spec, outcome, missing_jobs })
}

/// Parses `K/N` (0-based shard K of N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: expected K/N, e.g. 0/3"))?;
    let k: usize = k.trim().parse().map_err(|_| format!("`{s}`: K is not a number"))?;
    let n: usize = n.trim().parse().map_err(|_| format!("`{s}`: N is not a number"))?;
    if n == 0 || k >= n {
        return Err(format!("`{s}`: needs N >= 1 and 0 <= K < N (shards are numbered from 0)"));
    }
    Ok((k, n))
}
