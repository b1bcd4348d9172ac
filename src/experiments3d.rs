//! Experiment folders of the 3D closed-loop comparison (`sarbox compare --sim 3d`): the spec
//! file, writing the folder atomically, reading it back, and merging shard folders.
//!
//! Folder layout (`sarbox compare --sim 3d --out DIR`, `sarbox merge` of 3D shards):
//!
//! | file | content |
//! |---|---|
//! | `experiment.ron` | [`Manifest3d`]: sarbox version, `sim: "3d"` and the exact [`Compare3dSpec`] (worlds resolved, shard included) |
//! | `result.json` | the [`Compare3dResult`] (runs, summaries, paired rows) without the per-run curves |
//! | `curves.json` | the per-run curves (compact JSON, by job index), when the spec keeps them |
//! | `runs.csv`, `summary.csv`, `paired.csv` | [`Compare3dResult::runs_csv`], `summary_csv`, `paired_csv` |
//! | `curves.csv` | long-format curves ([`Compare3dResult::curves_csv`]), only when asked for (`--curves`) |
//! | `summary.md` | the Markdown tables printed on stdout |
//! | `cop.png/.svg` | the paper's COP figure: completeness, accuracy, latency box plots per planner, pooled over worlds |
//! | `cop_by_world.png/.svg` | the same per world (with more than one world) |
//! | `success.png/.svg` | mean probability of success over time per planner, one panel per world |
//!
//! The curves live in `curves.json` so `result.json` stays small on big runs (30 seeds x 4
//! worlds x 4 planners); [`load_folder`] joins them back, so `sarbox plot` and `sarbox merge`
//! see the whole result.

use crate::runfolder::{RunFolderError, RunFolderWriter};
use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::mission3d::{self, Compare3dResult, Compare3dSpec, PlannerOverride, RunCurves};
use sarbox_sim::sensing::camera::CoverageSampling;
use sarbox_sim::world::World;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of reading, writing or merging 3D experiment folders.
#[derive(Debug, Error)]
pub enum Experiment3dError {
    /// Reading or writing the folder failed.
    #[error(transparent)]
    Folder(#[from] RunFolderError),
    /// A file does not parse.
    #[error("{path}: {message}")]
    Parse {
        /// The file (with line:column when known).
        path: String,
        /// What the parser said.
        message: String,
    },
    /// The harness refused the spec or the merge.
    #[error(transparent)]
    Harness(#[from] mission3d::Compare3dError),
    /// A world argument is neither a file nor a bundled world.
    #[error("no world file or bundled world named `{name}` (bundled: {bundled}; `sarbox worlds` lists them)")]
    UnknownWorld {
        /// The argument.
        name: String,
        /// The bundled world names.
        bundled: String,
    },
    /// A world file does not load.
    #[error(transparent)]
    World(#[from] sarbox_sim::world::WorldError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

/// `experiment.ron` of a 3D comparison folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest3d {
    /// sarbox version that ran it.
    pub sarbox_version: String,
    /// Always `"3d"` (tells the folder apart from a 2D experiment folder).
    pub sim: String,
    /// The exact spec, worlds resolved, shard included.
    pub spec: Compare3dSpec,
}

/// The hand-written form of a 3D comparison spec (`sarbox compare --sim 3d --spec FILE.ron`):
/// like [`Compare3dSpec`] but with worlds given by bundled name or file path.
///
/// ```ron
/// (
///     worlds: ["one_peak", "worlds/three_peaks.ron"],
///     planners: [Shrinking, Lawnmower],
///     seeds: 10,
///     overrides: [(planner: Some(Shrinking), iterations: Some(500))],
/// )
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecFile3d {
    /// Bundled world names or world files; the label of each is the world's `name`.
    pub worlds: Vec<String>,
    /// Planners (default all four).
    #[serde(default = "all_planners")]
    pub planners: Vec<PlannerKind>,
    /// Reference of the paired comparisons (default Lawnmower).
    #[serde(default = "lawnmower")]
    pub baseline: PlannerKind,
    /// Seeds per (world, planner) (default 10).
    #[serde(default = "default_seeds")]
    pub seeds: u32,
    /// Seed of seed number 0.
    #[serde(default)]
    pub seed_base: u64,
    /// Shard K of N.
    #[serde(default)]
    pub shard: Option<(usize, usize)>,
    /// Planner hyperparameter overrides.
    #[serde(default)]
    pub overrides: Vec<PlannerOverride>,
    /// Camera coverage sampling.
    #[serde(default)]
    pub coverage: CoverageSampling,
}

fn all_planners() -> Vec<PlannerKind> {
    PlannerKind::ALL.to_vec()
}
fn lawnmower() -> PlannerKind {
    PlannerKind::Lawnmower
}
fn default_seeds() -> u32 {
    DEFAULT_SEEDS
}

/// Seeds per (world, planner) of `sarbox compare --sim 3d` without `--seeds`.
pub const DEFAULT_SEEDS: u32 = 10;

/// The bundled worlds `sarbox compare --sim 3d` flies without `--worlds`.
pub const DEFAULT_WORLDS: [&str; 4] = ["one_peak", "three_peaks", "uniform", "neighborhood"];

/// Loads worlds by bundled name or path; each labelled with its `name` (made unique with `#2`, `#3`...).
pub fn load_worlds(args: &[String]) -> Result<Vec<(String, World)>, Experiment3dError> {
    let mut out: Vec<(String, World)> = Vec::new();
    for a in args {
        let path = crate::bundled::resolve_world(a);
        if !path.exists() {
            let names: Vec<String> = crate::bundled::list().unwrap_or_default().into_iter().map(|w| w.name).collect();
            return Err(Experiment3dError::UnknownWorld { name: a.clone(), bundled: names.join(", ") });
        }
        let w = World::load(&path)?;
        let mut label = if w.name.is_empty() { a.clone() } else { w.name.clone() };
        let base = label.clone();
        let mut k = 2;
        while out.iter().any(|(l, _)| *l == label) {
            label = format!("{base}#{k}");
            k += 1;
        }
        out.push((label, w));
    }
    Ok(out)
}

impl SpecFile3d {
    /// The full spec (worlds loaded).
    pub fn resolve(&self) -> Result<Compare3dSpec, Experiment3dError> {
        let mut s = Compare3dSpec::new(load_worlds(&self.worlds)?, self.seeds);
        s.planners = self.planners.clone();
        s.baseline = self.baseline;
        s.seed_base = self.seed_base;
        s.shard = self.shard;
        s.overrides = self.overrides.clone();
        s.coverage = self.coverage;
        Ok(s)
    }
}

fn ron_opts() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

fn ron_err(path: &Path, e: &ron::error::SpannedError) -> Experiment3dError {
    Experiment3dError::Parse { path: format!("{}:{}:{}", path.display(), e.span.start.line, e.span.start.col), message: e.code.to_string() }
}

/// Reads a spec file: a [`SpecFile3d`] (worlds by name), a full [`Compare3dSpec`], or the
/// `experiment.ron` of an earlier 3D folder (repeats it).
pub fn read_spec_file(path: &Path) -> Result<Compare3dSpec, Experiment3dError> {
    let text = std::fs::read_to_string(path).map_err(|source| RunFolderError::Io { path: path.display().to_string(), source })?;
    let first = match ron_opts().from_str::<SpecFile3d>(&text) {
        Ok(s) => {
            return s.resolve().map_err(|e| Experiment3dError::Parse { path: path.display().to_string(), message: e.to_string() });
        }
        Err(e) => e,
    };
    if let Ok(s) = ron_opts().from_str::<Compare3dSpec>(&text) {
        return Ok(s);
    }
    if let Ok(m) = ron_opts().from_str::<Manifest3d>(&text) {
        return Ok(m.spec);
    }
    Err(ron_err(path, &first))
}

/// True when `dir` holds a 3D comparison folder (its `experiment.ron` says `sim: "3d"`).
pub fn is_3d_folder(dir: &Path) -> bool {
    dir.join("result.json").is_file() && std::fs::read_to_string(dir.join("experiment.ron")).is_ok_and(|t| t.contains("sim: \"3d\""))
}

fn ser_err(what: &'static str) -> impl FnOnce(serde_json::Error) -> Experiment3dError {
    move |e| RunFolderError::Serialize { what, message: e.to_string() }.into()
}

/// Options of [`write_folder`].
#[derive(Clone, Copy, Debug, Default)]
pub struct WriteOptions {
    /// Also write `curves.csv`.
    pub curves_csv: bool,
    /// Skip the figures.
    pub no_figures: bool,
}

/// Writes a 3D comparison folder atomically; returns the folder and the figure files.
/// A figure that cannot be drawn is reported as a warning on stderr, not an error.
pub fn write_folder(dir: &Path, result: &Compare3dResult, opts: WriteOptions) -> Result<(PathBuf, Vec<PathBuf>), Experiment3dError> {
    let w = RunFolderWriter::create_with_marker(dir, "experiment.ron")?;
    let manifest = Manifest3d { sarbox_version: crate::VERSION.to_string(), sim: "3d".into(), spec: result.spec.clone() };
    let ron = ron::ser::to_string_pretty(&manifest, ron::ser::PrettyConfig::new().struct_names(false).depth_limit(6))
        .map_err(|e| RunFolderError::Serialize { what: "3D experiment spec", message: e.to_string() })?;
    w.write(
        "experiment.ron",
        format!(
            "// sarbox 3D comparison (`sarbox compare --sim 3d`); `sarbox compare --sim 3d --spec <this file>` repeats it,\n// `sarbox merge` joins shard folders of the same spec.\n{ron}\n"
        )
        .as_bytes(),
    )?;
    let (stripped, curves) = split_curves(result);
    w.write("result.json", serde_json::to_string_pretty(&stripped).map_err(ser_err("3D result"))?.as_bytes())?;
    if !curves.is_empty() {
        w.write("curves.json", serde_json::to_string(&curves).map_err(ser_err("3D curves"))?.as_bytes())?;
    }
    w.write("runs.csv", result.runs_csv().as_bytes())?;
    w.write("summary.csv", result.summary_csv().as_bytes())?;
    w.write("paired.csv", result.paired_csv().as_bytes())?;
    w.write("summary.md", result.to_markdown().as_bytes())?;
    if opts.curves_csv {
        w.write("curves.csv", result.curves_csv().as_bytes())?;
    }
    let mut figs = Vec::new();
    if !opts.no_figures && !result.runs.is_empty() {
        match crate::plot::compare3d_figures(w.dir(), result) {
            Ok(f) => figs = f,
            Err(e) => eprintln!("warning: figures not drawn: {e}"),
        }
    }
    let tmp = w.dir().to_path_buf();
    let out = w.commit()?;
    let figs = figs.into_iter().map(|f| f.strip_prefix(&tmp).map(|r| out.join(r)).unwrap_or(f)).collect();
    Ok((out, figs))
}

/// The result without per-run curves, and the curves by job index.
pub fn split_curves(result: &Compare3dResult) -> (Compare3dResult, Vec<(usize, RunCurves)>) {
    let mut r = result.clone();
    let curves = r.runs.iter_mut().filter_map(|run| run.curves.take().map(|c| (run.job, c))).collect();
    (r, curves)
}

/// Reads a 3D folder: `experiment.ron` (checked), `result.json` and, when present, `curves.json`
/// (joined back into the runs).
pub fn load_folder(dir: &Path) -> Result<Compare3dResult, Experiment3dError> {
    let read = |name: &str| {
        let p = dir.join(name);
        std::fs::read_to_string(&p).map_err(|source| RunFolderError::Io { path: p.display().to_string(), source }).map(|t| (p, t))
    };
    let (mp, mt) = read("experiment.ron")?;
    let manifest: Manifest3d = ron_opts().from_str(&mt).map_err(|e| ron_err(&mp, &e))?;
    let (rp, rt) = read("result.json")?;
    let mut result: Compare3dResult =
        serde_json::from_str(&rt).map_err(|e| Experiment3dError::Parse { path: rp.display().to_string(), message: e.to_string() })?;
    if result.spec != manifest.spec {
        return Err(Experiment3dError::Parse {
            path: rp.display().to_string(),
            message: format!("its spec differs from {} (a folder edited by hand?)", mp.display()),
        });
    }
    let cp = dir.join("curves.json");
    if cp.is_file() {
        let (_, ct) = read("curves.json")?;
        let curves: Vec<(usize, RunCurves)> =
            serde_json::from_str(&ct).map_err(|e| Experiment3dError::Parse { path: cp.display().to_string(), message: e.to_string() })?;
        let mut by_job: std::collections::HashMap<usize, RunCurves> = curves.into_iter().collect();
        for r in &mut result.runs {
            if let Some(c) = by_job.remove(&r.job) {
                r.curves = Some(c);
            }
        }
    }
    Ok(result)
}

/// Report of a merge of 3D shard folders.
#[derive(Clone, Debug)]
pub struct Merged3d {
    /// The merged result (spec without shard).
    pub result: Compare3dResult,
    /// Jobs of the whole comparison that no folder had.
    pub missing_jobs: usize,
}

/// Joins 3D shard folders of one comparison ([`mission3d::merge`]).
pub fn merge(dirs: &[PathBuf]) -> Result<Merged3d, Experiment3dError> {
    let mut results = Vec::new();
    for d in dirs {
        results.push(load_folder(d)?);
    }
    let result = mission3d::merge(results)?;
    let missing_jobs = result.spec.all_jobs().len().saturating_sub(result.runs.len());
    Ok(Merged3d { result, missing_jobs })
}
