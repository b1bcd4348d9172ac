//! Handlers of the experiment commands: sweep, compare (2D and 3D) and merge, all through
//! one path: build the spec, run it on the engine with a progress bar, write the folder.

use super::*;
use anyhow::{Context as _, anyhow};
use indicatif::{ProgressBar, ProgressStyle};
use sarbox::experiments::{self, WriteOptions};
use sarbox::runfolder::{self, RunFolderWriter};
use sarbox_sim::experiments::anytime::AnytimeAxis;
use sarbox_sim::experiments::frontier::FrontierSpec;
use sarbox_sim::experiments::grid2d::{Compare2dSpec, SweepSpec};
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PlannerOverride};
use sarbox_sim::experiments::{ExperimentError, ExperimentSpec, JobDone, Outcome, Seeds};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn default_out(kind: &str, shard: Option<Shard>) -> PathBuf {
    let mut name = format!("{kind}-{}", runfolder::utc_timestamp());
    if let Some(s) = shard {
        name.push_str(&format!("-shard{}of{}", s.index, s.count));
    }
    PathBuf::from("runs").join(name)
}

fn pool_of(jobs: Option<usize>) -> Res<(rayon::ThreadPool, usize)> {
    let threads = match jobs {
        Some(0) => return Err(Fail::Input(anyhow!("--jobs must be at least 1"))),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the worker threads").failed()?;
    Ok((pool, threads))
}

fn spec_fail(e: experiments::FolderError) -> Fail {
    match e {
        experiments::FolderError::Folder(f) => folder_fail(f),
        other => Fail::Input(other.into()),
    }
}

/// `--seeds`, `--seed-base` and `--shard`, which every experiment takes, over a spec's seeds.
fn apply_seed_flags(seeds: &mut Seeds, count: Option<u32>, base: Option<u64>, shard: Option<Shard>) {
    if let Some(n) = count {
        seeds.count = n;
    }
    if let Some(b) = base {
        seeds.base = b;
    }
    if shard.is_some() {
        seeds.shard = shard;
    }
}

/// The flags both 2D specs (sweep and comparison) take: seeds, seed base, iterations, beliefs, shard.
macro_rules! apply_2d_flags {
    ($spec:ident, $c:ident) => {
        apply_seed_flags(&mut $spec.seeds, $c.seeds, $c.seed_base, $c.shard);
        if let Some(n) = $c.iterations {
            $spec.base.pomcp.iterations = n;
        }
        if !$c.beliefs.is_empty() {
            $spec.beliefs = $c.beliefs.clone();
        }
    };
}

pub(super) fn sweep(a: SweepArgs) -> Res {
    let c = &a.common;
    if a.sim == SimArg::ThreeD {
        return Err(Fail::Input(anyhow!(
            "not available: the paper's sweep is a 2D experiment; use `sarbox compare --sim 3d` (or `sarbox sweep --sim 2d`)"
        )));
    }
    let mut spec: SweepSpec = match &c.spec {
        Some(p) => experiments::read_spec(p, |s| match s {
            ExperimentSpec::Sweep(s) => Some(s),
            _ => None,
        })
        .map_err(spec_fail)?,
        None => SweepSpec::default(),
    };
    apply_2d_flags!(spec, c);
    if !a.discounts.is_empty() {
        spec.discounts = a.discounts.clone();
    }
    if !a.alphas.is_empty() {
        spec.alphas = a.alphas.clone();
    }
    run_experiment(ExperimentSpec::Sweep(spec), c, WriteOptions::default())
}

pub(super) fn compare(a: CompareArgs) -> Res {
    let c = &a.common;
    let replays = match (a.sim, a.replays) {
        (SimArg::ThreeD, r) => r.unwrap_or(1),
        (SimArg::TwoD, None | Some(0)) => 0,
        (SimArg::TwoD, Some(_)) => return Err(Fail::Input(anyhow!("--replays only applies to `--sim 3d` (2D runs have no replay page)"))),
    };
    let opts = WriteOptions { curves_csv: a.curves, no_figures: a.no_figures, replays };
    if !a.drones.is_empty() {
        if a.sim != SimArg::ThreeD {
            return Err(Fail::Input(anyhow!("--drones only applies to `--sim 3d`")));
        }
        return super::team::compare(&a);
    }
    if a.sim == SimArg::ThreeD {
        return compare3d(&a, opts);
    }
    let only3d: Vec<&str> = [
        (!a.worlds.is_empty(), "--worlds"),
        (a.curves, "--curves"),
        (a.clock.any(), "the planning-clock flags"),
        (!a.perceptions.is_empty(), "--perceptions"),
        (a.assumed_perception.is_some(), "--assumed-perception"),
    ]
    .into_iter()
    .filter_map(|(set, f)| set.then_some(f))
    .collect();
    if !only3d.is_empty() {
        return Err(Fail::Input(anyhow!("{} only apply to `--sim 3d` (the 2D comparison uses --beliefs)", only3d.join(", "))));
    }
    let mut spec: Compare2dSpec = match &c.spec {
        Some(p) => experiments::read_spec(p, |s| match s {
            ExperimentSpec::Compare2d(s) => Some(s),
            _ => None,
        })
        .map_err(spec_fail)?,
        None => Compare2dSpec::default(),
    };
    apply_2d_flags!(spec, c);
    if !a.planners.is_empty() {
        spec.planners = a.planners.clone();
    }
    if let Some(b) = a.baseline {
        spec.baseline = b;
    }
    run_experiment(ExperimentSpec::Compare2d(spec), c, opts)
}

fn compare3d(a: &CompareArgs, opts: WriteOptions) -> Res {
    let c = &a.common;
    if !c.beliefs.is_empty() {
        return Err(Fail::Input(anyhow!(
            "--beliefs is a 2D option; with --sim 3d the prior belief comes from each world: choose worlds with --worlds (e.g. one_peak,three_peaks,uniform)"
        )));
    }
    let mut spec: Compare3dSpec = match &c.spec {
        Some(p) => experiments::read_spec_3d(p).map_err(spec_fail)?,
        None => {
            let names: Vec<String> = experiments::DEFAULT_WORLDS.iter().map(|s| s.to_string()).collect();
            Compare3dSpec::new(experiments::load_worlds(&names).input()?, experiments::DEFAULT_SEEDS)
        }
    };
    if !a.worlds.is_empty() {
        spec.worlds = experiments::load_worlds(&a.worlds).input()?;
    }
    if !a.planners.is_empty() {
        spec.planners = a.planners.clone();
    }
    if let Some(b) = a.baseline {
        spec.baseline = b;
    }
    apply_seed_flags(&mut spec.seeds, c.seeds, c.seed_base, c.shard);
    if let Some(n) = c.iterations {
        if a.clock.planning_budget.is_some() {
            return Err(Fail::Input(anyhow!("--iterations and --planning-budget both set the search budget; give one")));
        }
        spec.overrides.push(PlannerOverride { iterations: Some(n), ..PlannerOverride::default() });
    }
    for (_, w) in &mut spec.worlds {
        a.clock.apply(w);
    }
    if !a.perceptions.is_empty() {
        spec.perceptions = a.perceptions.clone();
    }
    if a.assumed_perception.is_some() {
        spec.assumed_perception = a.assumed_perception;
    }
    // The success-over-time figure needs every run's curves.
    spec.keep_curves = true;
    run_experiment(ExperimentSpec::Compare3d(spec), c, opts)
}

/// Validates, runs on a pool of `--jobs` threads with a progress bar, and writes the folder.
fn run_experiment(spec: ExperimentSpec, c: &ExpCommon, opts: WriteOptions) -> Res {
    run_spec(spec, c.jobs, c.out.clone(), c.force, opts)
}

fn run_spec(spec: ExperimentSpec, jobs: Option<usize>, out: Option<PathBuf>, force: bool, opts: WriteOptions) -> Res {
    spec.validate().input()?;
    // The worlds `run` and `check` would refuse are refused here too, before any compute.
    let worlds = match &spec {
        ExperimentSpec::Compare3d(s) => Some(&s.worlds),
        ExperimentSpec::Frontier(s) => Some(&s.worlds),
        ExperimentSpec::Sweep(_) | ExperimentSpec::Compare2d(_) => None,
    };
    if let Some(worlds) = worlds {
        sarbox::request::check_worlds(worlds).map_err(|(label, e)| match e {
            e @ sarbox::request::RequestError::BoxedIn { .. } => Fail::Input(e.into()),
            e => Fail::Input(anyhow!(e).context(format!("world `{label}` cannot be flown"))),
        })?;
    }
    let (pool, threads) = pool_of(jobs)?;
    let out = out.unwrap_or_else(|| default_out(spec.kind(), spec.shard()));
    refuse_existing(&out, "experiment.ron", force)?;
    // Fail on a bad --out before spending the compute.
    drop(RunFolderWriter::create_with_marker(&out, "experiment.ron").map_err(folder_fail)?);

    let jobs = spec.job_count();
    let shard = spec.shard().map_or(String::new(), |s| format!(" (shard {}/{} of {} jobs)", s.index, s.count, spec.total_jobs()));
    eprintln!("{}: {jobs} runs on {threads} thread(s){shard}", spec.kind());
    let bar = ProgressBar::new(jobs as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs  ETA {eta}  {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    // Off a terminal the bar draws nothing: print a plain line every few seconds instead, so a
    // long job in a pipe or a batch log is visibly alive.
    let plain = PlainProgress::new(spec.kind().to_string(), jobs);
    let progress = |d: &JobDone| {
        bar.inc(1);
        bar.set_message(format!("last: {}", d.label));
        plain.tick(&d.label);
    };
    let journal = experiments::JobJournal::open(&out, &spec).context("cannot keep the finished jobs beside the output folder").input()?;
    if journal.resumed() > 0 {
        eprintln!("{}: resuming: {} of {jobs} runs already finished ({})", spec.kind(), journal.resumed(), journal.path().display());
    }
    let outcome = std::thread::scope(|s| s.spawn(|| pool.install(|| spec.run_stored(&progress, &journal))).join());
    bar.finish_and_clear();
    let outcome = match outcome {
        Ok(Ok(o)) => o,
        Ok(Err(e @ ExperimentError::Spec { .. })) => return Err(Fail::Input(e.into())),
        Ok(Err(e)) => return Err(Fail::Run(anyhow!(e).context("the experiment failed"))),
        Err(_) => return Err(Fail::Run(anyhow!("the experiment panicked (a bug: please report it with the spec)"))),
    };
    eprintln!("{}: {} runs in {:.1} s", spec.kind(), outcome.len(), bar.elapsed().as_secs_f64());
    // On the pool too: a 3D comparison's replays fly again in parallel while writing.
    pool.install(|| finish(&out, &outcome, opts))?;
    journal.remove();
    Ok(())
}

/// Plain progress lines on stderr every [`PlainProgress::EVERY`] when stderr is not a
/// terminal (where indicatif's bar stays hidden).
pub(super) struct PlainProgress {
    what: String,
    total: usize,
    start: Instant,
    state: std::sync::Mutex<(usize, Instant)>,
    on: bool,
}

impl PlainProgress {
    /// Seconds between two lines.
    const EVERY: Duration = Duration::from_secs(5);
    pub(super) fn new(what: String, total: usize) -> Self {
        use std::io::IsTerminal as _;
        let now = Instant::now();
        Self { what, total, start: now, state: std::sync::Mutex::new((0, now)), on: !std::io::stderr().is_terminal() }
    }
    /// Counts one finished job; prints a line when the last one is old enough.
    pub(super) fn tick(&self, label: &str) {
        let Ok(mut st) = self.state.lock() else { return };
        st.0 += 1;
        if self.on && (st.1.elapsed() >= Self::EVERY || st.0 == self.total) {
            st.1 = Instant::now();
            let el = self.start.elapsed().as_secs_f64();
            let eta = if st.0 > 0 { el / st.0 as f64 * (self.total - st.0.min(self.total)) as f64 } else { 0.0 };
            eprintln!("{}: {}/{} runs, {:.0} s elapsed, about {:.0} s left (last: {label})", self.what, st.0, self.total, el, eta);
        }
    }
}

fn finish(out: &Path, outcome: &Outcome, opts: WriteOptions) -> Res {
    let (dir, figs) = experiments::write_folder(out, outcome, opts).map_err(|e| match e {
        experiments::FolderError::Folder(f) => folder_fail(f),
        other => Fail::Run(other.into()),
    })?;
    let violations: usize =
        outcome.table().rows.iter().filter(|r| r.group != sarbox_sim::experiments::table::ALL_GROUPS).map(|r| r.violations).sum();
    if violations > 0 {
        eprintln!("warning: {violations} invariant violation(s) recorded (see records.csv `violations`)");
    }
    print!("{}", sarbox::report::summary_markdown(outcome));
    println!();
    println!("results folder: {}", dir.display());
    for f in figs {
        println!("figure: {}", f.display());
    }
    Ok(())
}

pub(super) fn frontier(a: FrontierArgs) -> Res {
    let mut spec: FrontierSpec = match &a.spec {
        Some(p) => experiments::read_spec(p, |s| match s {
            ExperimentSpec::Frontier(s) => Some(s),
            _ => None,
        })
        .map_err(spec_fail)?,
        None => {
            let names: Vec<String> = experiments::DEFAULT_WORLDS.iter().map(|s| s.to_string()).collect();
            FrontierSpec::new(experiments::load_worlds(&names).input()?, 20)
        }
    };
    if !a.worlds.is_empty() {
        spec.worlds = experiments::load_worlds(&a.worlds).input()?;
    }
    if !a.arms.is_empty() {
        spec.arms = a.arms.clone();
    }
    if !a.costs.is_empty() {
        spec.costs_s = a.costs.clone();
    }
    if let Some(n) = a.reference_iterations {
        spec.reference_iterations = n;
    }
    if !a.budgets.is_empty() {
        let platforms = if a.platforms.is_empty() { vec!["companion".to_string()] } else { a.platforms.clone() };
        spec.anytime = Some(AnytimeAxis { platforms, budgets_s: a.budgets.clone() });
    } else if !a.platforms.is_empty() {
        match &mut spec.anytime {
            Some(axis) => axis.platforms = a.platforms.clone(),
            None => return Err(Fail::Input(anyhow!("--platforms sets the anytime axis's platforms; give its budgets with --budgets"))),
        }
    }
    if let Some(s) = a.per_call {
        spec.per_call_s = s;
    }
    apply_seed_flags(&mut spec.seeds, a.seeds, a.seed_base, a.shard);
    run_spec(
        ExperimentSpec::Frontier(spec),
        a.jobs,
        a.out.clone(),
        a.force,
        WriteOptions { curves_csv: false, no_figures: a.no_figures, replays: 0 },
    )
}

pub(super) fn merge(a: MergeArgs) -> Res {
    // The same folder twice is a typing slip, not a shard.
    let mut seen = std::collections::HashSet::new();
    for d in &a.dirs {
        let key = std::fs::canonicalize(d).unwrap_or_else(|_| d.clone());
        if !seen.insert(key) {
            return Err(Fail::Input(anyhow!("{} is given twice; each shard folder once", d.display())));
        }
    }
    let merged = experiments::merge(&a.dirs).input()?;
    let spec = merged.outcome.spec();
    if merged.missing_jobs > 0 {
        let what = format!(
            "{} of {} jobs are in none of the folders (a shard is missing, or one shard was given twice)",
            merged.missing_jobs,
            spec.total_jobs()
        );
        if !a.partial {
            return Err(Fail::Input(anyhow!("{what}; pass --partial to write the tables of the jobs that are there")));
        }
        eprintln!("warning: {what}; the tables cover the rest (--partial)");
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(format!("merged-{}-{}", spec.kind(), runfolder::utc_timestamp())));
    refuse_existing(&out, "experiment.ron", a.force)?;
    finish(&out, &merged.outcome, WriteOptions::default())
}
