//! Command definitions (clap derive) and their handlers.

use anyhow::{Context as _, anyhow};
use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use sarbox::bundled;
use sarbox::experiments::{self, ExperimentSpec, Outcome};
use sarbox::experiments3d;
use sarbox::export::{self, Format, PathSource};
use sarbox::runfolder::{self, RunConfig, RunFolderError, RunFolderWriter, SavedRun};
use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::grid2d::{CompareSpec, SweepSpec};
use sarbox_sim::experiments::mission3d::{self, Compare3dResult, Compare3dSpec, PlannerOverride};
use sarbox_sim::grid2d::BeliefKind;
use sarbox_sim::mission::{self, MissionError};
use sarbox_sim::world::World;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Why a command failed, which decides the exit code.
enum Fail {
    /// Bad input: a file or an argument (exit 2).
    Input(anyhow::Error),
    /// The run itself failed (exit 1).
    Run(anyhow::Error),
}

type Res<T = ()> = Result<T, Fail>;

trait FailExt<T> {
    fn input(self) -> Res<T>;
    fn failed(self) -> Res<T>;
}

impl<T, E: Into<anyhow::Error>> FailExt<T> for Result<T, E> {
    fn input(self) -> Res<T> {
        self.map_err(|e| Fail::Input(e.into()))
    }
    fn failed(self) -> Res<T> {
        self.map_err(|e| Fail::Run(e.into()))
    }
}

/// A folder error is bad input when the user pointed at the wrong place, else a failure.
fn folder_fail(e: RunFolderError) -> Fail {
    match e {
        RunFolderError::NotARunFolder { .. }
        | RunFolderError::ConfigSyntax { .. }
        | RunFolderError::World(_)
        | RunFolderError::Report { .. } => Fail::Input(e.into()),
        RunFolderError::Io { ref source, .. } if source.kind() == std::io::ErrorKind::NotFound => Fail::Input(e.into()),
        other => Fail::Run(other.into()),
    }
}

const EXAMPLES: &str = "\
Examples:
  sarbox run                                 fly the bundled neighborhood world with its planner
  sarbox run worlds/small.ron --planner lawnmower --seed 3 --out /tmp/run1
  sarbox run --config /tmp/run1/config.ron   repeat a run exactly
  sarbox check worlds/dense.ron              validate a world file
  sarbox plot /tmp/run1                      redraw the figures of a run folder
  sarbox compare --sim 2d --seeds 30 --jobs 2
  sarbox compare --sim 3d --seeds 4 --jobs 2 --out /tmp/c3d
";

/// Plan and evaluate UAV search missions: Shrinking POMCP and its baselines, flown in a 2D
/// surrogate simulator and in a 3D physics sandbox (parry3d collision queries).
#[derive(Parser, Debug)]
#[command(name = "sarbox", version, about, long_about = None, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Fly one 3D mission and write a run folder (config, report, CSVs, figures, exports).
    #[command(after_help = "\
Examples:
  sarbox run                                    the bundled neighborhood world, its own planner, seed 0
  sarbox run small --seed 1 --out /tmp/small    a bundled world by name
  sarbox run worlds/one_peak.ron --planner lawnmower
  sarbox run --config runs/small-shrinking-1-20261214T101500Z/config.ron

The run folder (default runs/<world>-<planner>-<seed>-<UTC time>/) holds config.ron (the
resolved world + planner + seed + sarbox version: `--config` repeats the run bit for bit),
report.json, summary.txt, trajectory.csv, epochs.csv, reports.csv, success.csv, the figures
path/belief/success as PNG and SVG, and path.plan / path.geojson when the world has
map.origin. It is written into a temporary folder and renamed at the end.")]
    Run(RunArgs),
    /// Validate world files (syntax with line:column, then every semantic rule).
    #[command(after_help = "\
Examples:
  sarbox check worlds/neighborhood.ron
  sarbox check worlds/*.ron
  sarbox check small                 a bundled world by name

Prints `ok: <summary>` per good file on stdout, the errors on stderr; exit 2 if any is bad.")]
    Check(CheckArgs),
    /// List the bundled worlds with their one-line description.
    #[command(after_help = "Example:\n  sarbox worlds\n  sarbox run uniform      then fly one of them by name")]
    Worlds,
    /// Redraw every figure of a run folder (or an experiment folder) from its saved results.
    #[command(
        after_help = "Examples:\n  sarbox plot runs/small-shrinking-1-20261214T101500Z\n  sarbox plot /tmp/compare2d      an experiment folder: redraws compare.png/.svg\n  sarbox plot /tmp/c3d            a 3D comparison folder: redraws cop, cop_by_world, success (.png/.svg)"
    )]
    Plot(PlotArgs),
    /// Export a run's path as a QGroundControl .plan mission or as GeoJSON (needs map.origin).
    #[command(after_help = "\
Examples:
  sarbox export /tmp/run1 --format plan                  writes /tmp/run1/path.plan
  sarbox export /tmp/run1 --format plan --source planned --output mission.plan
  sarbox export /tmp/run1 --format geojson --output -    to stdout

Map metres become latitude/longitude from the world's map.origin (its south-west corner) by
the equirectangular approximation: lat = lat0 + y/R, lon = lon0 + x/(R cos lat0), R = 6371000 m.")]
    Export(ExportArgs),
    /// The paper's hyperparameter sweep (discount x alpha x belief) on the 2D simulator (2D only).
    #[command(after_help = "\
Examples:
  sarbox sweep --jobs 2                                  the paper's table: 27 cells x 30 seeds, 3000 iterations
  sarbox sweep --seeds 5 --iterations 500 --out /tmp/sweep
  sarbox sweep --shard 0/3 --out /tmp/sweep-0            one of 3 shards; then `sarbox merge`
  sarbox sweep --spec my_sweep.ron                       a full SweepSpec in RON

Writes DIR/experiment.ron, records.json/.csv, table.md/.csv/.json and sweep.png/.svg; prints
the Markdown table on stdout.")]
    Sweep(SweepArgs),
    /// The planner comparison (Shrinking, MCTS, Lawnmower, Greedy): 2D simulator or 3D sandbox (COP metrics).
    #[command(after_help = "\
Examples:
  sarbox compare --sim 2d --jobs 2                       4 planners x 3 beliefs x 30 seeds
  sarbox compare --planners shrinking,lawnmower --beliefs one_peak --seeds 10
  sarbox compare --shard 1/4 --out /tmp/cmp-1            one of 4 shards; then `sarbox merge`
  sarbox compare --sim 3d --jobs 2                       4 planners x 4 worlds x 10 seeds, whole 3D missions
  sarbox compare --sim 3d --seeds 30 --planners shrinking,lawnmower   the README's COP figure
  sarbox compare --sim 3d --worlds small,worlds/dense.ron --seeds 2 --out /tmp/c3d
  sarbox compare --sim 3d --spec my3d.ron                worlds by name, planners, seeds, overrides in RON

--sim 2d reports epochs, steps, distance and planning time (mean, SE, 95% CI) and paired
differences against the first planner; writes DIR/experiment.ron, records.json/.csv,
table.md/.csv/.json, paired.csv and compare.png/.svg.

--sim 3d flies whole missions in the 3D sandbox on the worlds of --worlds (default the
bundled one_peak, three_peaks, uniform, neighborhood) with --seeds seeds each (default 10;
the README's figure uses 30). It reports COP completeness, accuracy and latency (mean
[95% CI]) and paired differences against the baseline (default lawnmower) on the same
seeds, and writes DIR/experiment.ron (the resolved spec + version; `--spec` it to repeat),
result.json, curves.json, runs.csv, summary.csv, paired.csv, summary.md, curves.csv (with
--curves) and the figures cop.png/.svg (the paper's COP box plots, pooled over worlds),
cop_by_world.png/.svg and success.png/.svg (mean probability of success over time).")]
    Compare(CompareArgs),
    /// Join shard folders of one sweep or comparison (2D or 3D) into the same tables and figures.
    #[command(
        after_help = "Example:\n  for k in 0 1 2; do sarbox compare --shard $k/3 --out /tmp/cmp-$k; done\n  sarbox merge /tmp/cmp-0 /tmp/cmp-1 /tmp/cmp-2 --out /tmp/cmp"
    )]
    Merge(MergeArgs),
    /// Fly many short random worlds with every planner and count invariant violations.
    #[command(after_help = "\
Examples:
  sarbox soak                                  1000 small random missions, every planner
  sarbox soak --missions 10000 --seed 7 --jobs 2
  sarbox soak --size full --missions 500

Counts collisions, no-fly incursions, panics, stuck drones (moved < 1 m in 30 s before the
end), non-finite values, planner fallbacks and errors; lists examples with the seed to replay
(`cargo run --release -p sarbox-sim --example soak_one -- SEED PLANNER`). Exit 1 when any
collision, incursion, panic, NaN or error was found.")]
    Soak(SoakArgs),
}

#[derive(Args, Debug)]
struct RunArgs {
    /// World file or bundled world name (default: the bundled neighborhood world).
    #[arg(conflicts_with = "config")]
    world: Option<String>,
    /// Planner: shrinking, mcts, lawnmower or greedy (default: the world's own).
    #[arg(long, short, value_parser = parse_planner)]
    planner: Option<PlannerKind>,
    /// Master seed of the run (default 0, or the config's seed with --config).
    #[arg(long, short)]
    seed: Option<u64>,
    /// Search iterations per decision epoch for shrinking/mcts (default: the world's).
    #[arg(long)]
    iterations: Option<u32>,
    /// Run folder to write (default runs/<world>-<planner>-<seed>-<UTC time>/).
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Repeat a run from its config.ron (world, planner, seed and options).
    #[arg(long, short)]
    config: Option<PathBuf>,
    /// Do not draw the figures.
    #[arg(long)]
    no_figures: bool,
}

#[derive(Args, Debug)]
struct CheckArgs {
    /// World files (or bundled world names).
    #[arg(required = true)]
    worlds: Vec<String>,
}

#[derive(Args, Debug)]
struct PlotArgs {
    /// A run folder written by `sarbox run` (or an experiment folder).
    dir: PathBuf,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum FormatArg {
    /// QGroundControl .plan (JSON mission).
    Plan,
    /// GeoJSON FeatureCollection.
    Geojson,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SourceArg {
    /// The flown trajectory, thinned to every 2 s and heading changes over 20 degrees.
    Flown,
    /// The planner's waypoints.
    Planned,
}

#[derive(Args, Debug)]
struct ExportArgs {
    /// A run folder written by `sarbox run`.
    dir: PathBuf,
    /// Output format.
    #[arg(long, short, value_enum)]
    format: FormatArg,
    /// Which path goes into a .plan mission (GeoJSON holds both).
    #[arg(long, value_enum, default_value = "flown")]
    source: SourceArg,
    /// Output file, `-` for stdout (default DIR/path.plan or DIR/path.geojson).
    #[arg(long, short)]
    output: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum SimArg {
    /// The paper's 2D surrogate simulator (decision epochs).
    #[value(name = "2d")]
    TwoD,
    /// The 3D sandbox (parry3d) with COP metrics (`compare` only).
    #[value(name = "3d")]
    ThreeD,
}

#[derive(Args, Debug)]
struct ExpCommon {
    /// Simulator.
    #[arg(long, value_enum, default_value = "2d")]
    sim: SimArg,
    /// A full spec in RON (SweepSpec / CompareSpec of sarbox-sim; with --sim 3d worlds by name
    /// `(worlds: ["one_peak"], planners: [Shrinking, Lawnmower], seeds: 10, overrides: [...])`,
    /// a Compare3dSpec, or a 3D folder's experiment.ron); flags below override it.
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Seeds per cell (default 30 with --sim 2d, 10 with --sim 3d).
    #[arg(long)]
    seeds: Option<u32>,
    /// Seed of seed number 0 (default 0).
    #[arg(long)]
    seed_base: Option<u64>,
    /// Search iterations per decision epoch (default 3000, the paper's; with --sim 3d the world's own).
    #[arg(long)]
    iterations: Option<u32>,
    /// Belief types, comma-separated: uniform, one_peak, three_peaks (default all; 2D only).
    #[arg(long, value_delimiter = ',', value_parser = parse_belief)]
    beliefs: Vec<BeliefKind>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Run only shard K of N (0-based) of the deterministic job list, e.g. 0/3.
    #[arg(long, value_parser = experiments::parse_shard)]
    shard: Option<(usize, usize)>,
    /// Output folder (default runs/<sweep|compare|compare3d>-<UTC time>[-shardKofN]/).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct SweepArgs {
    #[command(flatten)]
    common: ExpCommon,
    /// Discount factors, comma-separated (default 0.8,0.9,0.995).
    #[arg(long, value_delimiter = ',')]
    discounts: Vec<f64>,
    /// Token weights alpha, comma-separated (default 0,1,10).
    #[arg(long, value_delimiter = ',')]
    alphas: Vec<f64>,
}

#[derive(Args, Debug)]
struct CompareArgs {
    #[command(flatten)]
    common: ExpCommon,
    /// Planners, comma-separated (default shrinking,mcts,lawnmower,greedy); in 2D the first is the paired reference.
    #[arg(long, value_delimiter = ',', value_parser = parse_planner)]
    planners: Vec<PlannerKind>,
    /// 3D only: worlds, comma-separated bundled names or files (default one_peak,three_peaks,uniform,neighborhood).
    #[arg(long, value_delimiter = ',')]
    worlds: Vec<String>,
    /// 3D only: reference planner of the paired comparisons (default lawnmower).
    #[arg(long, value_parser = parse_planner)]
    baseline: Option<PlannerKind>,
    /// 3D only: also write curves.csv (every run's probability of success and completeness over time).
    #[arg(long)]
    curves: bool,
    /// 3D only: do not draw the figures.
    #[arg(long)]
    no_figures: bool,
}

#[derive(Args, Debug)]
struct SoakArgs {
    /// Number of random missions.
    #[arg(long, short = 'n', default_value_t = 1000)]
    missions: usize,
    /// Master seed (mission i flies random world stream_seed(seed, i)).
    #[arg(long, short, default_value_t = 1)]
    seed: u64,
    /// World size class: small (100-200 m, 40-80 s) or full (100-400 m, 40-120 s).
    #[arg(long, default_value = "small")]
    size: String,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Examples kept per kind of problem.
    #[arg(long, default_value_t = 5)]
    examples: usize,
}

#[derive(Args, Debug)]
struct MergeArgs {
    /// Shard folders of the same experiment.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output folder (default runs/merged-<kind>-<UTC time>/).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

fn parse_planner(s: &str) -> Result<PlannerKind, String> {
    PlannerKind::from_name(s).ok_or_else(|| format!("unknown planner `{s}`; expected one of shrinking, mcts, lawnmower, greedy"))
}

fn parse_belief(s: &str) -> Result<BeliefKind, String> {
    BeliefKind::from_name(s).ok_or_else(|| format!("unknown belief `{s}`; expected one of uniform, one_peak, three_peaks"))
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let res = match cli.cmd {
        Cmd::Run(a) => cmd_run(a),
        Cmd::Check(a) => cmd_check(a),
        Cmd::Worlds => cmd_worlds(),
        Cmd::Plot(a) => cmd_plot(a),
        Cmd::Export(a) => cmd_export(a),
        Cmd::Sweep(a) => cmd_sweep(a),
        Cmd::Compare(a) => cmd_compare(a),
        Cmd::Merge(a) => cmd_merge(a),
        Cmd::Soak(a) => cmd_soak(a),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(Fail::Input(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Fail::Run(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

// ------------------------------------------------------------------------------------------
// run
// ------------------------------------------------------------------------------------------

fn cmd_run(a: RunArgs) -> Res {
    let mut cfg = match &a.config {
        Some(p) => RunConfig::load(p).map_err(folder_fail)?,
        None => {
            let arg = a.world.clone().unwrap_or_else(|| bundled::DEFAULT_WORLD.to_string());
            let path = bundled::resolve_world(&arg);
            let world = World::load(&path).input()?;
            RunConfig::new(world, 0)
        }
    };
    if let Some(s) = a.seed {
        cfg.seed = s;
    }
    if let Some(p) = a.planner {
        cfg.world.planner.kind = p;
    }
    if let Some(n) = a.iterations {
        cfg.world.planner.pomcp.iterations = n;
    }
    cfg.sarbox_version = sarbox::VERSION.to_string();
    cfg.world.validate().input()?;
    cfg.world.planner_config().validate().map_err(|e| anyhow!("planner: {e}")).input()?;

    let planner = cfg.world.planner.kind.name();
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(runfolder::default_name(&cfg.world.name, planner, cfg.seed)));
    let writer = RunFolderWriter::create(&out).map_err(folder_fail)?;

    // Fly in a worker thread; a spinner on stderr shows that it is alive.
    let spinner = ProgressBar::new_spinner();
    spinner.set_style(ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").expect("valid template"));
    spinner.set_message(format!(
        "flying `{}` with {planner}, seed {} (mission limit {:.0} s sim time)",
        cfg.world.name, cfg.seed, cfg.world.mission.time_limit_s
    ));
    spinner.enable_steady_tick(Duration::from_millis(120));
    let wall = Instant::now();
    let (world, opts) = (cfg.world.clone(), cfg.options());
    let live = spinner.clone();
    let name = cfg.world.name.clone();
    let result = std::thread::spawn(move || {
        mission::run_world_with(&world, None, &opts, &mut |p| {
            live.set_message(format!(
                "flying `{name}` with {planner}: t = {:.0} s, epoch {}, {}/{} targets reported",
                p.t_s, p.epochs, p.reported, p.expected
            ));
        })
    })
    .join();
    spinner.finish_and_clear();
    let report = match result {
        Ok(Ok(r)) => r,
        Ok(Err(MissionError::World(e))) => return Err(Fail::Input(e.into())),
        Ok(Err(e)) => return Err(Fail::Run(anyhow!(e).context("the mission could not be flown"))),
        Err(_) => return Err(Fail::Run(anyhow!("the mission panicked (a bug: please report it with the world and seed)"))),
    };
    let tracks: std::collections::BTreeSet<usize> = report.reports.iter().map(|r| r.track).collect();
    eprintln!(
        "flown: {:.1} s sim time in {:.2} s wall ({:.0}x real time), {} epochs, {}/{} targets reported",
        report.duration_s,
        wall.elapsed().as_secs_f64(),
        report.duration_s / wall.elapsed().as_secs_f64().max(1e-9),
        report.epochs.len(),
        tracks.len(),
        report.expected_targets
    );

    runfolder::write_results(&writer, &cfg, &report).map_err(folder_fail)?;
    if !a.no_figures
        && let Err(e) = sarbox::plot::run_figures(writer.dir(), &cfg.world, &report)
    {
        eprintln!("warning: figures not drawn: {e}");
    }
    if cfg.world.map.origin.is_some() {
        for f in [Format::Plan, Format::GeoJson] {
            match export::export_text(&cfg.world, &report, f, PathSource::Flown) {
                Ok(t) => writer.write(&format!("path.{}", f.extension()), t.as_bytes()).map_err(folder_fail)?,
                Err(e) => eprintln!("warning: {} export skipped: {e}", f.extension()),
            }
        }
    }
    let dir = writer.commit().map_err(folder_fail)?;
    if !report.violations.is_empty() {
        eprintln!("warning: {} invariant violation(s) recorded (see report.json `violations`)", report.violations.len());
    }
    print!("{}", std::fs::read_to_string(dir.join("summary.txt")).unwrap_or_else(|_| runfolder::summary_text(&report)));
    println!("run folder:  {}", dir.display());
    Ok(())
}

// ------------------------------------------------------------------------------------------
// check, worlds
// ------------------------------------------------------------------------------------------

fn cmd_check(a: CheckArgs) -> Res {
    let mut bad = 0;
    for w in &a.worlds {
        let path = bundled::resolve_world(w);
        match World::load(&path) {
            Ok(world) => println!("ok: {}", bundled::summary(&world)),
            Err(e) => {
                eprintln!("{e}");
                bad += 1;
            }
        }
    }
    if bad > 0 {
        return Err(Fail::Input(anyhow!("{bad} of {} world file(s) invalid", a.worlds.len())));
    }
    Ok(())
}

fn cmd_soak(a: SoakArgs) -> Res {
    use sarbox_sim::experiments::soak::{SoakSpec, soak};
    use sarbox_sim::world::random::RandSize;
    let size = match a.size.as_str() {
        "small" => RandSize::Small,
        "full" => RandSize::Full,
        other => return Err(Fail::Input(anyhow!("unknown --size `{other}`; expected small or full"))),
    };
    let spec = SoakSpec { missions: a.missions, seed: a.seed, size, examples_per_kind: a.examples, ..SoakSpec::default() };
    let threads = a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the worker threads").failed()?;
    eprintln!("soak: {} random missions ({:?}) on {threads} thread(s)", a.missions, size);
    let r = pool.install(|| soak(&spec));
    println!("missions:          {}", r.missions);
    println!("collisions:        {}", r.collisions);
    println!("no-fly incursions: {}", r.no_fly_incursions);
    println!("panics:            {}", r.panics);
    println!("stuck:             {}  (boxed in by no-fly cells: {})", r.stuck, r.boxed_in);
    println!("non-finite values: {}", r.nan);
    println!("planner fallbacks: {}", r.planner_fallbacks);
    println!("errors:            {}", r.errors);
    println!("unexplained:       {}", r.unexplained);
    println!("simulated:         {:.0} s in {:.1} s wall, {} epochs", r.sim_seconds, r.wall_s, r.epochs);
    for e in &r.examples {
        println!("  example {:?}: mission #{} seed {} ({}, {:?}): {}", e.issue, e.index, e.seed, e.world, e.planner, e.detail);
    }
    if r.collisions + r.no_fly_incursions + r.panics + r.nan + r.errors > 0 {
        return Err(Fail::Run(anyhow!("the soak found invariant violations (see the examples above)")));
    }
    Ok(())
}

fn cmd_worlds() -> Res {
    let dir = bundled::worlds_dir()
        .ok_or_else(|| anyhow!("no bundled worlds folder found (looked in ./worlds and {}/worlds)", env!("CARGO_MANIFEST_DIR")))
        .failed()?;
    let list = bundled::list().failed()?;
    let width = list.iter().map(|w| w.name.len()).max().unwrap_or(0);
    println!("bundled worlds in {}:", dir.display());
    for w in &list {
        let file = w.path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
        println!("  {:width$}  {:<20} {}", w.name, file, w.description);
    }
    if list.iter().any(|w| !w.ok) {
        return Err(Fail::Run(anyhow!("some bundled worlds do not load")));
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------
// plot, export
// ------------------------------------------------------------------------------------------

/// Draws figures into a temporary folder inside `dir`, then renames each into `dir`.
fn redraw_into(dir: &Path, draw: impl FnOnce(&Path) -> Result<Vec<PathBuf>, sarbox::plot::PlotError>) -> Res<Vec<PathBuf>> {
    let tmp = dir.join(format!(".plot-tmp-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).with_context(|| format!("cannot write into {}", dir.display())).failed()?;
    let res = draw(&tmp);
    let out = match res {
        Ok(files) => {
            let mut out = Vec::new();
            for f in files {
                let name = f.file_name().map(PathBuf::from).unwrap_or_default();
                let dst = dir.join(&name);
                if let Err(e) = std::fs::rename(&f, &dst) {
                    let _ = std::fs::remove_dir_all(&tmp);
                    return Err(Fail::Run(anyhow!("cannot move {} into place: {e}", dst.display())));
                }
                out.push(dst);
            }
            Ok(out)
        }
        Err(e) => Err(Fail::Run(e.into())),
    };
    let _ = std::fs::remove_dir_all(&tmp);
    out
}

fn cmd_plot(a: PlotArgs) -> Res {
    if !a.dir.is_dir() {
        return Err(Fail::Input(anyhow!("{} is not a folder", a.dir.display())));
    }
    let files = if experiments3d::is_3d_folder(&a.dir) {
        let result = experiments3d::load_folder(&a.dir).map_err(|e| Fail::Input(e.into()))?;
        redraw_into(&a.dir, |tmp| sarbox::plot::compare3d_figures(tmp, &result))?
    } else if a.dir.join("experiment.ron").is_file() {
        let (m, records) = experiments::load_folder(&a.dir).input()?;
        let outcome = experiments::from_records(&m.spec, records);
        redraw_into(&a.dir, |tmp| match &outcome {
            Outcome::Sweep(t) => sarbox::plot::sweep_figure(&tmp.join("sweep"), t),
            Outcome::Compare(t) => sarbox::plot::compare_figure(&tmp.join("compare"), t),
        })?
    } else {
        let run = SavedRun::load(&a.dir).map_err(folder_fail)?;
        redraw_into(&a.dir, |tmp| sarbox::plot::run_figures(tmp, &run.config.world, &run.report))?
    };
    for f in files {
        println!("{}", f.display());
    }
    Ok(())
}

fn cmd_export(a: ExportArgs) -> Res {
    let run = SavedRun::load(&a.dir).map_err(folder_fail)?;
    let format = match a.format {
        FormatArg::Plan => Format::Plan,
        FormatArg::Geojson => Format::GeoJson,
    };
    let source = match a.source {
        SourceArg::Flown => PathSource::Flown,
        SourceArg::Planned => PathSource::Planned,
    };
    let text = export::export_text(&run.config.world, &run.report, format, source).input()?;
    let out = a.output.unwrap_or_else(|| a.dir.join(format!("path.{}", format.extension())));
    if out.as_os_str() == "-" {
        print!("{text}");
        return Ok(());
    }
    sarbox::write_atomic(&out, text.as_bytes()).with_context(|| format!("cannot write {}", out.display())).failed()?;
    println!("{}", out.display());
    Ok(())
}

// ------------------------------------------------------------------------------------------
// sweep, compare, merge
// ------------------------------------------------------------------------------------------

fn read_spec<T: serde::de::DeserializeOwned>(path: &Path) -> Res<T> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display())).input()?;
    sarbox_sim::world::ron_options()
        .from_str(&text)
        .map_err(|e| anyhow!("{}:{}:{}: error: {}", path.display(), e.span.start.line, e.span.start.col, e.code))
        .input()
}

fn check_sweep_sim(c: &ExpCommon) -> Res {
    if c.sim == SimArg::ThreeD {
        return Err(Fail::Input(anyhow!(
            "not available: the paper's sweep is a 2D experiment; use `sarbox compare --sim 3d` (or `sarbox sweep --sim 2d`)"
        )));
    }
    Ok(())
}

fn default_out(kind: &str, shard: Option<(usize, usize)>) -> PathBuf {
    let mut name = format!("{kind}-{}", runfolder::utc_timestamp());
    if let Some((k, n)) = shard {
        name.push_str(&format!("-shard{k}of{n}"));
    }
    PathBuf::from("runs").join(name)
}

fn cmd_sweep(a: SweepArgs) -> Res {
    check_sweep_sim(&a.common)?;
    let c = &a.common;
    let mut spec: SweepSpec = match &c.spec {
        Some(p) => read_spec(p)?,
        None => SweepSpec::default(),
    };
    if let Some(s) = c.seeds {
        spec.seeds = s;
    }
    if let Some(s) = c.seed_base {
        spec.seed_base = s;
    }
    if let Some(n) = c.iterations {
        spec.base.pomcp.iterations = n;
    }
    if !c.beliefs.is_empty() {
        spec.beliefs = c.beliefs.clone();
    }
    if !a.discounts.is_empty() {
        spec.discounts = a.discounts.clone();
    }
    if !a.alphas.is_empty() {
        spec.alphas = a.alphas.clone();
    }
    if c.shard.is_some() {
        spec.shard = c.shard;
    }
    run_experiment(ExperimentSpec::Sweep(spec), c)
}

fn cmd_compare(a: CompareArgs) -> Res {
    if a.common.sim == SimArg::ThreeD {
        return cmd_compare3d(a);
    }
    let only3d: Vec<&str> =
        [(!a.worlds.is_empty(), "--worlds"), (a.baseline.is_some(), "--baseline"), (a.curves, "--curves"), (a.no_figures, "--no-figures")]
            .into_iter()
            .filter_map(|(set, f)| set.then_some(f))
            .collect();
    if !only3d.is_empty() {
        return Err(Fail::Input(anyhow!("{} only apply to `--sim 3d` (the 2D comparison uses --beliefs)", only3d.join(", "))));
    }
    let c = &a.common;
    let mut spec: CompareSpec = match &c.spec {
        Some(p) => read_spec(p)?,
        None => CompareSpec::default(),
    };
    if let Some(s) = c.seeds {
        spec.seeds = s;
    }
    if let Some(s) = c.seed_base {
        spec.seed_base = s;
    }
    if let Some(n) = c.iterations {
        spec.base.pomcp.iterations = n;
    }
    if !c.beliefs.is_empty() {
        spec.beliefs = c.beliefs.clone();
    }
    if !a.planners.is_empty() {
        spec.planners = a.planners.clone();
    }
    if c.shard.is_some() {
        spec.shard = c.shard;
    }
    run_experiment(ExperimentSpec::Compare(spec), c)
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

fn cmd_compare3d(a: CompareArgs) -> Res {
    let c = &a.common;
    if !c.beliefs.is_empty() {
        return Err(Fail::Input(anyhow!(
            "--beliefs is a 2D option; with --sim 3d the prior belief comes from each world: choose worlds with --worlds (e.g. one_peak,three_peaks,uniform)"
        )));
    }
    let mut spec: Compare3dSpec = match &c.spec {
        Some(p) => experiments3d::read_spec_file(p).map_err(|e| Fail::Input(e.into()))?,
        None => {
            let names: Vec<String> = experiments3d::DEFAULT_WORLDS.iter().map(|s| s.to_string()).collect();
            Compare3dSpec::new(experiments3d::load_worlds(&names).input()?, experiments3d::DEFAULT_SEEDS)
        }
    };
    if !a.worlds.is_empty() {
        spec.worlds = experiments3d::load_worlds(&a.worlds).input()?;
    }
    if !a.planners.is_empty() {
        spec.planners = a.planners.clone();
    }
    if let Some(b) = a.baseline {
        spec.baseline = b;
    }
    if let Some(s) = c.seeds {
        spec.seeds = s;
    }
    if let Some(s) = c.seed_base {
        spec.seed_base = s;
    }
    if let Some(n) = c.iterations {
        spec.overrides.push(PlannerOverride { iterations: Some(n), ..PlannerOverride::default() });
    }
    if c.shard.is_some() {
        spec.shard = c.shard;
    }
    // The success-over-time figure needs every run's curves (kept in curves.json).
    spec.keep_curves = true;
    spec.validate().input()?;
    let (pool, threads) = pool_of(c.jobs)?;
    let out = c.out.clone().unwrap_or_else(|| default_out("compare3d", spec.shard));
    // Fail on a bad --out before spending the compute.
    drop(RunFolderWriter::create_with_marker(&out, "experiment.ron").map_err(folder_fail)?);

    let jobs = spec.jobs().len();
    let shard = spec.shard.map_or(String::new(), |(k, n)| format!(" (shard {k}/{n} of {} jobs)", spec.all_jobs().len()));
    eprintln!(
        "compare --sim 3d: {jobs} missions ({} world(s) x {} planner(s) x {} seed(s)) on {threads} thread(s){shard}",
        spec.worlds.len(),
        spec.planners.len(),
        spec.seeds
    );
    let bar = ProgressBar::new(jobs as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} missions  ETA {eta}  {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    let result = std::thread::scope(|s| {
        let (spec, pool, bar) = (&spec, &pool, &bar);
        s.spawn(move || {
            pool.install(|| {
                mission3d::compare3d_with_progress(spec, &|r| {
                    bar.inc(1);
                    bar.set_message(format!("last: {} on {}, seed {}", r.planner.name(), r.world, r.seed));
                })
            })
        })
        .join()
    });
    bar.finish_and_clear();
    let result = match result {
        Ok(Ok(r)) => r,
        Ok(Err(e @ mission3d::Compare3dError::Spec { .. })) => return Err(Fail::Input(e.into())),
        Ok(Err(e)) => return Err(Fail::Run(anyhow!(e).context("the 3D comparison failed"))),
        Err(_) => return Err(Fail::Run(anyhow!("the 3D comparison panicked (a bug: please report it with the spec)"))),
    };
    eprintln!("compare --sim 3d: {} missions in {:.1} s", result.runs.len(), bar.elapsed().as_secs_f64());
    finish_compare3d(&out, &result, a.curves, a.no_figures)
}

fn finish_compare3d(out: &Path, result: &Compare3dResult, curves: bool, no_figures: bool) -> Res {
    let opts = experiments3d::WriteOptions { curves_csv: curves, no_figures };
    let (dir, figs) = experiments3d::write_folder(out, result, opts).map_err(|e| match e {
        experiments3d::Experiment3dError::Folder(f) => folder_fail(f),
        other => Fail::Run(other.into()),
    })?;
    let violations: usize = result.runs.iter().map(|r| r.violations).sum();
    if violations > 0 {
        eprintln!("warning: {violations} invariant violation(s) recorded (see runs.csv `violations`)");
    }
    print!("{}", result.to_markdown());
    println!("results folder: {}", dir.display());
    for f in figs {
        println!("figure: {}", f.display());
    }
    Ok(())
}

fn run_experiment(spec: ExperimentSpec, c: &ExpCommon) -> Res {
    match &spec {
        ExperimentSpec::Sweep(s) => s.validate(),
        ExperimentSpec::Compare(s) => s.validate(),
    }
    .input()?;
    let (pool, threads) = pool_of(c.jobs)?;
    let out = c.out.clone().unwrap_or_else(|| default_out(spec.kind(), spec.shard()));
    // Fail on a bad --out before spending the compute.
    drop(RunFolderWriter::create_with_marker(&out, "experiment.ron").map_err(folder_fail)?);

    let jobs = spec.job_count();
    let shard = spec.shard().map_or(String::new(), |(k, n)| format!(" (shard {k}/{n} of {} jobs)", spec.total_jobs()));
    eprintln!("{}: {jobs} runs on {threads} thread(s){shard}", spec.kind());
    let bar = ProgressBar::new(jobs as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs  ETA {eta}  {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let done = Arc::new(AtomicUsize::new(0));
    let outcome = std::thread::scope(|s| {
        let d = Arc::clone(&done);
        let spec = &spec;
        let pool = &pool;
        let h = s.spawn(move || pool.install(|| experiments::run(spec, d)));
        while !h.is_finished() {
            bar.set_position(done.load(Ordering::Relaxed) as u64);
            std::thread::sleep(Duration::from_millis(100));
        }
        h.join()
    });
    bar.set_position(done.load(Ordering::Relaxed) as u64);
    bar.finish_and_clear();
    let outcome = match outcome {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => return Err(Fail::Run(anyhow!(e).context("the experiment failed"))),
        Err(_) => return Err(Fail::Run(anyhow!("the experiment panicked (a bug: please report it with the spec)"))),
    };
    eprintln!("{}: {} runs in {:.1} s", spec.kind(), outcome.records().len(), bar.elapsed().as_secs_f64());
    finish_experiment(&out, &spec, &outcome)
}

fn finish_experiment(out: &Path, spec: &ExperimentSpec, outcome: &Outcome) -> Res {
    let (dir, figs) = experiments::write_folder(out, spec, outcome).map_err(|e| match e {
        experiments::ExperimentError::Folder(f) => folder_fail(f),
        other => Fail::Run(other.into()),
    })?;
    print!("{}", outcome.markdown());
    println!();
    println!("results folder: {}", dir.display());
    for f in figs {
        println!("figure: {}", f.display());
    }
    Ok(())
}

fn cmd_merge(a: MergeArgs) -> Res {
    let three_d: Vec<bool> = a.dirs.iter().map(|d| experiments3d::is_3d_folder(d)).collect();
    if three_d.iter().any(|x| *x) {
        if let Some(k) = three_d.iter().position(|x| !*x) {
            return Err(Fail::Input(anyhow!(
                "cannot merge: {} is not a 3D comparison folder but {} is (merge shards of one experiment)",
                a.dirs[k].display(),
                a.dirs[three_d.iter().position(|x| *x).unwrap_or(0)].display()
            )));
        }
        let merged = experiments3d::merge(&a.dirs).map_err(|e| Fail::Input(e.into()))?;
        if merged.missing_jobs > 0 {
            eprintln!(
                "warning: {} of {} jobs are in none of the folders (a shard is missing?); the tables cover the rest",
                merged.missing_jobs,
                merged.result.spec.all_jobs().len()
            );
        }
        let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(format!("merged-compare3d-{}", runfolder::utc_timestamp())));
        return finish_compare3d(&out, &merged.result, false, false);
    }
    let merged = experiments::merge(&a.dirs).input()?;
    if merged.missing_jobs > 0 {
        eprintln!(
            "warning: {} of {} jobs are in none of the folders (a shard is missing?); the tables cover the rest",
            merged.missing_jobs,
            merged.spec.total_jobs()
        );
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("merged-{}-{}", merged.spec.kind(), runfolder::utc_timestamp())));
    finish_experiment(&out, &merged.spec, &merged.outcome)
}
