//! Experiment folders (`sarbox sweep`, `sarbox compare [--sim 3d]`, `sarbox merge`): one
//! layout for every experiment, written atomically, read back and merged.
//!
//! | file | content |
//! |---|---|
//! | `experiment.ron` | [`Manifest`]: sarbox version and the exact spec (worlds resolved, shard included); `--spec` of it repeats the experiment |
//! | `records.jsonl` | every run of this folder, one JSON record per line, in job order (3D records carry their curves) |
//! | `records.csv` | the same records flat |
//! | `summary.md` | the tables printed on stdout |
//! | `summary.csv`, `paired.csv` | per (group, arm) summaries; paired differences against the baseline |
//! | `curves.csv` | 3D only, with `--curves`: every run's probability of success and completeness over time |
//! | figures | `sweep` (2D sweep heatmap), `compare` (2D box plots), `cop`, `cop_by_world`, `success` (3D), `frontier` (latency frontier) |
//!
//! A shard folder holds only its shard's records and the tables of those; `merge` checks
//! that every folder has the same spec apart from the shard and the same sarbox version,
//! joins the records (a job present twice must match) and rebuilds the tables, exactly as
//! one unsharded run would.

use crate::report;
use crate::runfolder::{RunFolderError, RunFolderWriter};
use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PlannerOverride};
use sarbox_sim::experiments::{ExperimentError, ExperimentSpec, Outcome, Record, Results};
use sarbox_sim::sensing::camera::CoverageSampling;
use sarbox_sim::world::{World, WorldError, ron_options, ron_pretty};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of running, reading, writing or merging experiment folders.
#[derive(Debug, Error)]
pub enum FolderError {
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
    /// The engine refused the spec, a job, or the merge.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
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
    World(#[from] WorldError),
    /// The replays of a 3D comparison could not be written.
    #[error("replays")]
    Replay(#[source] Box<crate::replay::ReplayError>),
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
    /// Run only this shard.
    #[serde(default)]
    pub shard: Option<sarbox_sim::experiments::Shard>,
    /// Planner hyperparameter overrides.
    #[serde(default)]
    pub overrides: Vec<PlannerOverride>,
    /// Camera coverage sampling.
    #[serde(default)]
    pub coverage: CoverageSampling,
    /// Perception models (default the worlds' own).
    #[serde(default)]
    pub perceptions: Vec<sarbox_sim::world::PerceptionProfile>,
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
pub fn load_worlds(args: &[String]) -> Result<Vec<(String, World)>, FolderError> {
    let mut out = Vec::with_capacity(args.len());
    for a in args {
        let w = match crate::bundled::load_world(a) {
            Ok(w) => w,
            Err(crate::bundled::WorldArgError::Unknown { name, bundled }) => return Err(FolderError::UnknownWorld { name, bundled }),
            Err(crate::bundled::WorldArgError::World(e)) => return Err(e.into()),
        };
        out.push((a.clone(), w));
    }
    Ok(crate::request::label_worlds(out))
}

impl SpecFile3d {
    /// The full spec (worlds loaded).
    pub fn resolve(&self) -> Result<Compare3dSpec, FolderError> {
        let mut s = Compare3dSpec::new(load_worlds(&self.worlds)?, self.seeds);
        s.planners = self.planners.clone();
        s.baseline = self.baseline;
        s.seeds.base = self.seed_base;
        s.seeds.shard = self.shard;
        s.overrides = self.overrides.clone();
        s.coverage = self.coverage;
        if !self.perceptions.is_empty() {
            s.perceptions = self.perceptions.clone();
        }
        Ok(s)
    }
}

fn ron_err(path: &Path, e: &ron::error::SpannedError) -> FolderError {
    FolderError::Parse { path: format!("{}:{}:{}", path.display(), e.span.start.line, e.span.start.col), message: e.code.to_string() }
}

/// [`ron_err`] of a spec or `experiment.ron`, with a hint when `text` has the flat seed fields
/// of earlier versions (`seeds: 3, seed_base: 0, shard: None`), which are one part now.
fn spec_err(path: &Path, text: &str, e: &ron::error::SpannedError) -> FolderError {
    let flat = text.contains("seed_base:")
        || text.match_indices("seeds:").any(|(i, m)| text[i + m.len()..].trim_start().starts_with(|c: char| c.is_ascii_digit()));
    match ron_err(path, e) {
        FolderError::Parse { path, message } if flat => FolderError::Parse {
            path,
            message: format!(
                "{message}; this looks like a spec of an earlier sarbox: the seeds, seed base and shard are one part now, \
                 `seeds: (count: 3, base: 0, shard: None)` (write it so, or run the experiment again)"
            ),
        },
        other => other,
    }
}

fn read(path: &Path) -> Result<String, FolderError> {
    std::fs::read_to_string(path).map_err(|source| RunFolderError::Io { path: path.display().to_string(), source }.into())
}

/// Reads a spec file for an experiment of type `T` (a `SweepSpec`, `Compare2dSpec`, ...), or
/// the `experiment.ron` of an earlier folder (repeats it; `pick` takes the spec out of it).
pub fn read_spec<T: DeserializeOwned>(path: &Path, pick: fn(ExperimentSpec) -> Option<T>) -> Result<T, FolderError> {
    let text = read(path)?;
    let first = match ron_options().from_str::<T>(&text) {
        Ok(s) => return Ok(s),
        Err(e) => e,
    };
    match ron_options().from_str::<Manifest>(&text) {
        Ok(m) => {
            let kind = m.spec.kind();
            pick(m.spec).ok_or_else(|| FolderError::Parse {
                path: path.display().to_string(),
                message: format!("this experiment folder holds a {kind} experiment"),
            })
        }
        // An experiment.ron that does not parse: its own error says what is wrong.
        Err(e) if text.contains("sarbox_version:") => Err(spec_err(path, &text, &e)),
        Err(_) => Err(spec_err(path, &text, &first)),
    }
}

/// Reads a 3D spec file: a [`SpecFile3d`] (worlds by name), a full [`Compare3dSpec`], or the
/// `experiment.ron` of an earlier 3D folder.
pub fn read_spec_3d(path: &Path) -> Result<Compare3dSpec, FolderError> {
    let text = read(path)?;
    match ron_options().from_str::<SpecFile3d>(&text) {
        Ok(s) => s.resolve().map_err(|e| FolderError::Parse { path: path.display().to_string(), message: e.to_string() }),
        Err(e) => read_spec(path, |s| match s {
            ExperimentSpec::Compare3d(c) => Some(c),
            _ => None,
        })
        .map_err(|other| match other {
            // A hand-written spec (worlds by name) keeps its own error, unless it is an experiment.ron.
            FolderError::Parse { .. } if !text.contains("sarbox_version:") => ron_err(path, &e),
            other => other,
        }),
    }
}

/// Options of [`write_folder`].
#[derive(Clone, Copy, Debug, Default)]
pub struct WriteOptions {
    /// Also write `curves.csv` (3D).
    pub curves_csv: bool,
    /// Skip the figures.
    pub no_figures: bool,
    /// 3D comparisons: fly the first this many seeds of every (world, arm) again and write their
    /// replay pages under `runs/` with an `index.html` ([`crate::replay::write_compare_replays`]).
    pub replays: u32,
}

fn jsonl<R: Serialize>(records: &[R]) -> Result<String, FolderError> {
    let mut s = String::new();
    for r in records {
        s.push_str(&serde_json::to_string(r).map_err(|e| RunFolderError::Serialize { what: "records", message: e.to_string() })?);
        s.push('\n');
    }
    Ok(s)
}

fn from_jsonl<R: DeserializeOwned>(path: &Path, text: &str) -> Result<Vec<R>, FolderError> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            serde_json::from_str(l)
                .map_err(|e| FolderError::Parse { path: format!("{}:{}", path.display(), k + 1), message: e.to_string() })
        })
        .collect()
}

/// Writes an experiment folder atomically; returns the folder and the figure files.
/// A figure that cannot be drawn is reported as a warning on stderr, not an error.
pub fn write_folder(dir: &Path, outcome: &Outcome, opts: WriteOptions) -> Result<(PathBuf, Vec<PathBuf>), FolderError> {
    let w = RunFolderWriter::create_with_marker(dir, "experiment.ron")?;
    let spec = outcome.spec();
    let manifest = Manifest { sarbox_version: outcome.version().to_string(), spec };
    let ron = ron::ser::to_string_pretty(&manifest, ron_pretty(6))
        .map_err(|e| RunFolderError::Serialize { what: "experiment spec", message: e.to_string() })?;
    w.write(
        "experiment.ron",
        format!(
            "// sarbox {} experiment; `--spec <this file>` repeats it, `sarbox merge` joins shard folders of the same spec.\n{ron}\n",
            manifest.spec.kind()
        )
        .as_bytes(),
    )?;
    let records = match outcome {
        Outcome::Sweep(r) => jsonl(&r.records)?,
        Outcome::Compare2d(r) => jsonl(&r.records)?,
        Outcome::Compare3d(r) => jsonl(&r.records)?,
        Outcome::Frontier(r) => jsonl(&r.records)?,
    };
    w.write("records.jsonl", records.as_bytes())?;
    w.write("records.csv", report::records_csv(outcome).as_bytes())?;
    w.write("summary.md", report::summary_markdown(outcome).as_bytes())?;
    let table = outcome.table();
    w.write("summary.csv", report::summary_csv(&table).as_bytes())?;
    w.write("paired.csv", report::paired_csv(&table).as_bytes())?;
    if let (Outcome::Compare3d(r), true) = (outcome, opts.curves_csv) {
        w.write("curves.csv", report::curves_csv(&r.records).as_bytes())?;
    }
    let mut figs = Vec::new();
    if !opts.no_figures && !outcome.is_empty() {
        match crate::plot::experiment_figures(w.dir(), outcome) {
            Ok(f) => figs = f,
            Err(e) => eprintln!("warning: figures not drawn: {e}"),
        }
    }
    // A shard's folder is input to `merge`, which keeps records only: no replays flown for it.
    if opts.replays > 0 && outcome.spec().shard().is_none() {
        crate::replay::write_compare_replays(&w, outcome, opts.replays).map_err(|e| FolderError::Replay(Box::new(e)))?;
    }
    let tmp = w.dir().to_path_buf();
    let out = w.commit()?;
    let figs = figs.into_iter().map(|f| f.strip_prefix(&tmp).map(|r| out.join(r)).unwrap_or(f)).collect();
    Ok((out, figs))
}

/// True when `dir` holds an experiment folder.
pub fn is_experiment_folder(dir: &Path) -> bool {
    dir.join("experiment.ron").is_file() && dir.join("records.jsonl").is_file()
}

/// Reads an experiment folder: `experiment.ron` and `records.jsonl`.
pub fn load_folder(dir: &Path) -> Result<Outcome, FolderError> {
    if !dir.join("records.jsonl").is_file() && (dir.join("records.json").is_file() || dir.join("result.json").is_file()) {
        return Err(FolderError::Parse {
            path: dir.display().to_string(),
            message: "an experiment folder of an earlier sarbox version (records.json / result.json); run the experiment again".into(),
        });
    }
    let mp = dir.join("experiment.ron");
    let manifest_text = read(&mp)?;
    let manifest: Manifest = ron_options().from_str(&manifest_text).map_err(|e| spec_err(&mp, &manifest_text, &e))?;
    let rp = dir.join("records.jsonl");
    let text = read(&rp)?;
    fn results<S, R: Record>(m: &Manifest, spec: S, records: Vec<R>) -> Results<S, R> {
        let mut r = Results::new(spec, records);
        r.version = m.sarbox_version.clone();
        r
    }
    Ok(match manifest.spec.clone() {
        ExperimentSpec::Sweep(s) => Outcome::Sweep(results(&manifest, s, from_jsonl(&rp, &text)?)),
        ExperimentSpec::Compare2d(s) => Outcome::Compare2d(results(&manifest, s, from_jsonl(&rp, &text)?)),
        ExperimentSpec::Compare3d(s) => Outcome::Compare3d(results(&manifest, s, from_jsonl(&rp, &text)?)),
        ExperimentSpec::Frontier(s) => Outcome::Frontier(results(&manifest, s, from_jsonl(&rp, &text)?)),
    })
}

/// Report of a merge.
#[derive(Clone, Debug)]
pub struct Merged {
    /// The joined outcome (spec without shard).
    pub outcome: Outcome,
    /// Jobs of the whole experiment that no folder had.
    pub missing_jobs: usize,
}

/// Joins the folders of shards of one experiment.
pub fn merge(dirs: &[PathBuf]) -> Result<Merged, FolderError> {
    let parts = dirs.iter().map(|d| load_folder(d)).collect::<Result<Vec<_>, _>>()?;
    let outcome = Outcome::merge(parts)?;
    let missing_jobs = outcome.spec().total_jobs().saturating_sub(outcome.len());
    Ok(Merged { outcome, missing_jobs })
}

/// The finished jobs of an experiment being run, kept as they finish in a hidden file beside
/// its output folder (`.NAME.jobs.jsonl`), so an interrupted run (Ctrl-C, a killed cluster task)
/// resumes where it stopped when the same command is run again. The first line names the spec;
/// a journal of another spec is started afresh. Removed once the folder is written.
#[derive(Debug)]
pub struct JobJournal {
    path: PathBuf,
    file: std::sync::Mutex<std::fs::File>,
    kept: std::collections::HashMap<usize, String>,
}

impl JobJournal {
    /// The journal of `spec` for output folder `out`: the jobs an earlier, interrupted run of the
    /// same spec finished, and a file that keeps the new ones.
    pub fn open<S: serde::Serialize + ?Sized>(out: &Path, spec: &S) -> std::io::Result<Self> {
        use std::io::{BufRead as _, Write as _};
        let header = format!("sarbox-jobs 1 {}", serde_json::to_string(spec).map_err(std::io::Error::other)?);
        let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)?;
        let name = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "experiment".into());
        let path = parent.join(format!(".{name}.jobs.jsonl"));
        let mut kept = std::collections::HashMap::new();
        let mut same = false;
        if let Ok(f) = std::fs::File::open(&path) {
            let mut lines = std::io::BufReader::new(f).lines();
            same = lines.next().and_then(Result::ok).is_some_and(|h| h == header);
            if same {
                // `index<TAB>record`; a line cut short by the interruption simply does not parse.
                for l in lines.map_while(Result::ok) {
                    if let Some((i, json)) = l.split_once('\t')
                        && let Ok(i) = i.parse::<usize>()
                        && serde_json::from_str::<serde_json::Value>(json).is_ok()
                    {
                        kept.insert(i, json.to_string());
                    }
                }
            }
        }
        let file = if same {
            let mut f = std::fs::OpenOptions::new().read(true).append(true).open(&path)?;
            // A kill in the middle of a line leaves it without its newline: end it, or the next
            // record would be glued to the fragment and lost on the next resume.
            let ends_cut = {
                use std::io::{Read as _, Seek as _, SeekFrom};
                let mut last = [0u8; 1];
                f.seek(SeekFrom::End(-1)).is_ok() && f.read_exact(&mut last).is_ok() && last[0] != b'\n'
            };
            if ends_cut {
                writeln!(f)?;
            }
            f
        } else {
            let mut f = std::fs::File::create(&path)?;
            writeln!(f, "{header}")?;
            f
        };
        Ok(Self { path, file: std::sync::Mutex::new(file), kept })
    }
    /// How many finished jobs the journal brought back.
    pub fn resumed(&self) -> usize {
        self.kept.len()
    }
    /// The journal file.
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// Removes the journal (the experiment's folder is written).
    pub fn remove(self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

impl sarbox_sim::experiments::engine::JobStore for JobJournal {
    fn get(&self, index: usize) -> Option<String> {
        self.kept.get(&index).cloned()
    }
    fn put(&self, index: usize, json: &str) {
        use std::io::Write as _;
        if let Ok(mut f) = self.file.lock() {
            // One write per line keeps concurrent jobs from interleaving.
            let _ = f.write_all(format!("{index}\t{json}\n").as_bytes());
            let _ = f.flush();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sarbox_sim::experiments::engine::JobStore as _;

    /// A journal cut in the middle of a line (a kill while writing) loses only that line: the
    /// records written after the resume survive the next resume too.
    #[test]
    fn a_journal_cut_mid_line_keeps_every_later_record() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("study");
        let spec = serde_json::json!({ "test": 1 });
        let j = JobJournal::open(&out, &spec).unwrap();
        j.put(0, "{\"a\":0}");
        j.put(1, "{\"a\":1}");
        let path = j.path().to_path_buf();
        drop(j);
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("2\t{\"a\":");
        std::fs::write(&path, text).unwrap();
        let j = JobJournal::open(&out, &spec).unwrap();
        assert_eq!(j.resumed(), 2, "the cut line is dropped");
        j.put(2, "{\"a\":2}");
        drop(j);
        let j = JobJournal::open(&out, &spec).unwrap();
        assert_eq!(j.resumed(), 3, "the record written after the resume is kept");
        assert_eq!(j.get(2).as_deref(), Some("{\"a\":2}"));
    }
}
