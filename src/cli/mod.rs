//! The `sarbox` command line: argument definitions (clap derive) and the dispatch to the
//! handlers in [`missions`] (run, check, worlds, plot, export, soak) and [`studies`] (sweep,
//! compare, merge). Handlers are thin: they parse, call the library and print.

mod import;
mod mavlink;
mod missions;
mod studies;
mod team;

use clap::{Args, Parser, Subcommand, ValueEnum};
use sarbox::runfolder::RunFolderError;
use sarbox_planner::{PlannerKind, TeamPlannerKind};
use sarbox_sim::clock::PlanningCost;
use sarbox_sim::experiments::Shard;
use sarbox_sim::experiments::frontier::FrontierArm;
use sarbox_sim::grid2d::BeliefKind;
use sarbox_sim::world::PerceptionProfile;
use std::path::PathBuf;
use std::process::ExitCode;

/// Why a command failed, which decides the exit code.
pub(crate) enum Fail {
    /// Bad input: a file or an argument (exit 2).
    Input(anyhow::Error),
    /// The run itself failed (exit 1).
    Run(anyhow::Error),
}

pub(crate) type Res<T = ()> = Result<T, Fail>;

pub(crate) trait FailExt<T> {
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
pub(crate) fn folder_fail(e: RunFolderError) -> Fail {
    match e {
        RunFolderError::NotARunFolder { .. }
        | RunFolderError::Unwritable { .. }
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
  sarbox frontier --jobs 2                   Shrinking vs MCTS as planning gets slower (docs/real-time.md)
";

/// Plan and evaluate UAV search missions: Shrinking POMCP and its baselines, flown in a 2D
/// surrogate simulator and in a 3D physics sandbox (parry3d collision queries).
#[derive(Parser, Debug)]
#[command(name = "sarbox", version, about, long_about = None, after_help = EXAMPLES)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) cmd: Cmd,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Cmd {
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
map.origin, and replay.html (open it in a browser to watch the mission; `sarbox view`). It is
written into a temporary folder and renamed at the end.")]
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
    #[command(
        after_help = "Examples:\n  sarbox worlds\n  sarbox run uniform                 then fly one of them by name\n  sarbox worlds --export my-worlds   write the files out to edit them\n  sarbox worlds --json               one JSON object per world (file, name, description, ok)\n\nThe worlds are compiled into the binary: a copied or installed sarbox needs no source tree."
    )]
    Worlds(WorldsArgs),
    /// Redraw every figure of a run folder (or an experiment folder) from its saved results.
    #[command(
        after_help = "Examples:\n  sarbox plot runs/small-shrinking-1-20261214T101500Z\n  sarbox plot /tmp/compare2d      an experiment folder: redraws compare.png/.svg\n  sarbox plot /tmp/c3d            a 3D comparison folder: redraws cop, cop_by_world, success (.png/.svg)"
    )]
    Plot(PlotArgs),
    /// Write a run folder's replay.html: one self-contained page to watch the mission.
    #[command(after_help = "\
Examples:
  sarbox view runs/small-shrinking-1-20261214T101500Z   writes <run folder>/replay.html
  then open it in any browser (file:// works; no network); add #t=120 to the URL to open at 120 s

The page shows the world (buildings with heights on hover, trees, no-fly zones in their time
windows, regions of interest), the drone along its path with its camera footprint, the belief
as a heat map over time, each decision epoch's planned cells, detections, COP reports, the
ground truth (toggle) and probability of success / COP completeness over time. `sarbox run`
writes it too. To draw the belief densely the run is flown again from config.ron (checked
against report.json's fingerprint); a run that does not repeat (a measured planning clock)
shows report.json's snapshots instead.")]
    View(ViewArgs),
    /// Export a run's path as a QGroundControl .plan mission or as GeoJSON (needs map.origin).
    #[command(after_help = "\
Examples:
  sarbox export /tmp/run1 --format plan                  writes /tmp/run1/path.plan
  sarbox export /tmp/run1 --format plan --source planned --output mission.plan
  sarbox export /tmp/run1 --format geojson --output -    to stdout
  sarbox export worlds/courtyard.ron --format geojson    the world itself: buildings, trees, zones...

Map metres become latitude/longitude from the world's map.origin (its south-west corner) by a
transverse Mercator on the WGS-84 ellipsoid centred on it (+proj=tmerc +lat_0=<lat> +lon_0=<lon>
+k_0=1 +ellps=WGS84; the .plan's sarbox.projection gives the exact string).")]
    Export(ExportArgs),
    /// The paper's hyperparameter sweep (discount x alpha x belief) on the 2D simulator (2D only).
    #[command(after_help = "\
Examples:
  sarbox sweep --jobs 2                                  the paper's table: 27 cells x 30 seeds, 3000 iterations
  sarbox sweep --seeds 5 --iterations 500 --out /tmp/sweep
  sarbox sweep --shard 0/3 --out /tmp/sweep-0            one of 3 shards; then `sarbox merge`
  sarbox sweep --spec my_sweep.ron                       a full SweepSpec in RON

Writes DIR/experiment.ron, records.jsonl/.csv, summary.md/.csv, paired.csv and
sweep.png/.svg; prints the Markdown table on stdout.")]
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
differences planner − baseline (default lawnmower, --baseline to change); writes
DIR/experiment.ron, records.jsonl/.csv, summary.md/.csv, paired.csv and compare.png/.svg.

--sim 3d flies whole missions in the 3D sandbox on the worlds of --worlds (default the
bundled one_peak, three_peaks, uniform, neighborhood) with --seeds seeds each (default 10;
the README's figure uses 30). It reports COP completeness, accuracy and latency (mean
[95% CI]) and paired differences against the baseline (default lawnmower) on the same
seeds, and writes DIR/experiment.ron (the resolved spec + version; `--spec` it to repeat),
records.jsonl/.csv, summary.md/.csv, paired.csv, curves.csv (with
--curves) and the figures cop.png/.svg (the paper's COP box plots, pooled over worlds),
cop_by_world.png/.svg and success.png/.svg (mean probability of success over time), and
index.html with the replays (runs/<world>-<planner>-seed<k>/replay.html) of --replays seeds.")]
    Compare(CompareArgs),
    /// The latency frontier: 3D missions with the planning cost swept from free to seconds per search.
    #[command(after_help = "\
Examples:
  sarbox frontier --jobs 2                               the README's frontier: 4 worlds x 20 seeds x 7 costs
  sarbox frontier --worlds one_peak --seeds 5 --costs 0,1,4 --arms shrinking,mcts,mcts+pwf
  sarbox frontier --shard 0/4 --out /tmp/f-0             one of 4 shards; then `sarbox merge`
  sarbox frontier --budgets 0.05,0.2,0.6,2 --platforms python-paper --arms shrinking,mcts,mcts+pwf,lawnmower
                                                         the anytime axis: a search time per decision

Every planner call is charged per_call + (COST / reference-iterations) x its search iterations
of mission time, during which the drone hovers with its camera on. Shrinking plans a whole
action sequence per call, MCTS one move; `+pwf` arms search the next plan while flying the
last leg, timed to end as it ends (`+pwf@leg`: from the leg's start). The first decision also
pays for the shortest-path fields it computes. Lawnmower and Greedy do no search and fly once per seed.
With --budgets the axis is a search time per decision on each of --platforms instead: every
searching planner runs the iterations that fit in it there and each decision is charged them.
Writes DIR/experiment.ron,
records.jsonl/.csv, summary.md (latency and completeness per cost point, paired Shrinking −
MCTS differences and the break-even), summary.csv, paired.csv and frontier.png/.svg.")]
    Frontier(FrontierArgs),
    /// Join shard folders of one sweep or comparison (2D or 3D) into the same tables and figures.
    #[command(
        after_help = "Example:\n  for k in 0 1 2; do sarbox compare --shard $k/3 --out /tmp/cmp-$k; done\n  sarbox merge /tmp/cmp-0 /tmp/cmp-1 /tmp/cmp-2 --out /tmp/cmp"
    )]
    Merge(MergeArgs),
    /// Bring a real place in: an OpenStreetMap extract as a world, airspace zones into a world.
    #[command(subcommand)]
    Import(import::ImportCmd),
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
    /// Talk MAVLink 2 to a vehicle: upload a .plan (mission, fence, rally) or download its lists.
    #[command(after_help = "\
Examples:
  sarbox mavlink upload /tmp/run1 --to udpout:127.0.0.1:14540       a run folder's path.plan
  sarbox mavlink upload mission.plan --to tcp:127.0.0.1:5760 --lists mission
  sarbox mavlink download --from udpin:0.0.0.0:14550 --out vehicle.plan

After an upload each list is read back and compared item by item (exit 1 if it differs).")]
    Mavlink(mavlink::MavlinkArgs),
    /// Run a world's quadrotor, navigator and referee as a MAVLink vehicle (PX4 conventions).
    #[command(after_help = "\
Examples:
  sarbox vehicle neighborhood --mavlink udpout:127.0.0.1:14550    QGroundControl connects by itself
  sarbox vehicle neighborhood --mavlink udpin:0.0.0.0:14540 --speed 10
  sarbox vehicle small --mavlink tcpin:0.0.0.0:5760 --max-time 600

Sends HEARTBEAT, SYS_STATUS, GLOBAL_POSITION_INT, ATTITUDE, HOME_POSITION, EXTENDED_SYS_STATE,
MISSION_CURRENT; accepts mission/fence/rally uploads, arm, takeoff, MISSION_START, RTL, land and
OFFBOARD position setpoints (SET_POSITION_TARGET_GLOBAL_INT). README: \"Fly it with MAVLink\".")]
    Vehicle(mavlink::VehicleArgs),
    /// Fly a search as a companion computer: the planner in the loop over MAVLink (OFFBOARD setpoints).
    #[command(after_help = "\
Examples:
  sarbox vehicle neighborhood --mavlink udpout:127.0.0.1:14540 --speed 10 &
  sarbox companion neighborhood --mavlink udpin:127.0.0.1:14540 --planner shrinking --seed 3 --out /tmp/c3

Arms, takes off to mission.h_init_m, switches to OFFBOARD, senses at every GLOBAL_POSITION_INT
(the camera, perception and belief update of the companion's own copy of the world), sends the
planner's waypoints as SET_POSITION_TARGET_GLOBAL_INT until every target is reported or the time
limit (vehicle time), then RTL. Writes the COP report as `sarbox run` does. README: \"Fly it with MAVLink\".")]
    Companion(mavlink::CompanionArgs),
}

#[derive(Args, Debug)]
pub(crate) struct RunArgs {
    /// World file or bundled world name (default: the bundled neighborhood world).
    #[arg(conflicts_with = "config")]
    pub(crate) world: Option<String>,
    /// Planner: shrinking, mcts, lawnmower or greedy (default: the world's own).
    #[arg(long, short, value_parser = parse_planner)]
    pub(crate) planner: Option<PlannerKind>,
    /// Master seed of the run (default 0, or the config's seed with --config).
    #[arg(long, short, allow_hyphen_values = true, value_parser = parse_seed)]
    pub(crate) seed: Option<u64>,
    /// Search iterations per decision epoch for shrinking/mcts (default: the world's).
    #[arg(long, conflicts_with = "planning_budget")]
    pub(crate) iterations: Option<u32>,
    #[command(flatten)]
    pub(crate) clock: ClockArgs,
    /// Perception model: world (the world's own), strong or open-vocabulary (docs/world-format.md).
    #[arg(long, value_parser = parse_perception)]
    pub(crate) perception: Option<PerceptionProfile>,
    /// The detector the world model believes it has (a mis-specified world model when it is not
    /// the one flying): world, strong or open-vocabulary (default: the true one).
    #[arg(long, value_parser = parse_perception)]
    pub(crate) assumed_perception: Option<PerceptionProfile>,
    /// Run folder to write (default runs/<world>-<planner>-<seed>-<UTC time>/).
    #[arg(long, short)]
    pub(crate) out: Option<PathBuf>,
    /// Replace an earlier run folder at --out (without it, an existing run is never overwritten).
    #[arg(long)]
    pub(crate) force: bool,
    /// Repeat a run from its config.ron (world, planner, seed and options).
    #[arg(long, short)]
    pub(crate) config: Option<PathBuf>,
    /// Do not draw the figures.
    #[arg(long)]
    pub(crate) no_figures: bool,
    /// Fly a team of K drones (1 to 8) searching one shared belief; without a `mission.drones`
    /// list in the world the starts spread along the launch edge (README, "Several drones").
    #[arg(long, value_name = "K", conflicts_with = "config")]
    pub(crate) drones: Option<usize>,
    /// With --drones: how the team plans: coordinated (default), independent, strips, greedy or dec-mcts.
    #[arg(long, value_parser = parse_team_planner, requires = "drones")]
    pub(crate) team_planner: Option<TeamPlannerKind>,
}

#[derive(Args, Debug)]
pub(crate) struct CheckArgs {
    /// World files (or bundled world names).
    #[arg(required = true)]
    pub(crate) worlds: Vec<String>,
    /// One JSON object per world on stdout: `world`, `ok`, and `summary` or `error` (the same
    /// text `check` prints), with `paths` (the field paths of the problems).
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Args, Debug)]
pub(crate) struct WorldsArgs {
    /// Write every bundled world file into this folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub(crate) export: Option<PathBuf>,
    /// With --export: overwrite files that exist.
    #[arg(long, requires = "export")]
    pub(crate) force: bool,
    /// Print one JSON object per world instead of the table.
    #[arg(long, conflicts_with = "export")]
    pub(crate) json: bool,
}

#[derive(Args, Debug)]
pub(crate) struct PlotArgs {
    /// A run folder written by `sarbox run` (or an experiment folder).
    pub(crate) dir: PathBuf,
}

#[derive(Args, Debug)]
pub(crate) struct ViewArgs {
    /// A run folder written by `sarbox run`.
    pub(crate) dir: PathBuf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum FormatArg {
    /// QGroundControl .plan (JSON mission).
    Plan,
    /// GeoJSON FeatureCollection.
    Geojson,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum SourceArg {
    /// The flown trajectory, thinned to every 2 s and heading changes over 20 degrees.
    Flown,
    /// The planner's waypoints.
    Planned,
}

#[derive(Args, Debug)]
pub(crate) struct ExportArgs {
    /// A run folder written by `sarbox run`, or a world (a .ron file or a bundled name) to
    /// write the world itself as GeoJSON.
    pub(crate) dir: PathBuf,
    /// Output format.
    #[arg(long, short, value_enum)]
    pub(crate) format: FormatArg,
    /// Which path goes into a .plan mission (GeoJSON holds both). Either way every leg is one
    /// the navigator flew or would fly, checked against the scene; a path that fails is refused.
    #[arg(long, value_enum, default_value = "flown")]
    pub(crate) source: SourceArg,
    /// How a .plan mission ends after its last waypoint.
    #[arg(long, value_enum, default_value = "rtl")]
    pub(crate) end: EndArg,
    /// Output file, `-` for stdout (default DIR/path.plan or DIR/path.geojson; WORLD.geojson
    /// beside a world file).
    #[arg(long, short, visible_alias = "out")]
    pub(crate) output: Option<PathBuf>,
    /// Safety clearance every leg must keep beyond the drone radius from buildings and trees,
    /// metres (default: the world's mission.clearance_m, the one the mission flew with). A flown
    /// path that does not keep it is refused with the step that breaks it.
    #[arg(long, value_name = "M")]
    pub(crate) clearance: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum EndArg {
    /// Return to launch (set the autopilot's return altitude above the tallest obstacle).
    Rtl,
    /// Land at the last waypoint.
    Land,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum SimArg {
    /// The paper's 2D surrogate simulator (decision epochs).
    #[value(name = "2d")]
    TwoD,
    /// The 3D sandbox (parry3d) with COP metrics (`compare` only).
    #[value(name = "3d")]
    ThreeD,
}

#[derive(Args, Debug)]
pub(crate) struct ExpCommon {
    /// A full spec in RON (SweepSpec / CompareSpec of sarbox-sim; with --sim 3d worlds by name
    /// `(worlds: ["one_peak"], planners: [Shrinking, Lawnmower], seeds: 10, overrides: [...])`,
    /// a Compare3dSpec, or a 3D folder's experiment.ron); flags below override it.
    #[arg(long)]
    pub(crate) spec: Option<PathBuf>,
    /// Seeds per cell (default 30 with --sim 2d, 10 with --sim 3d).
    #[arg(long)]
    pub(crate) seeds: Option<u32>,
    /// Seed of seed number 0 (default 0).
    #[arg(long)]
    pub(crate) seed_base: Option<u64>,
    /// Search iterations per decision epoch (default 3000, the paper's; with --sim 3d the world's own).
    #[arg(long)]
    pub(crate) iterations: Option<u32>,
    /// Belief types, comma-separated: uniform, one_peak, three_peaks (default all; 2D only).
    #[arg(long, value_delimiter = ',', value_parser = parse_belief)]
    pub(crate) beliefs: Vec<BeliefKind>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, short)]
    pub(crate) jobs: Option<usize>,
    /// Run only shard K of N (0-based) of the deterministic job list, e.g. 0/3.
    #[arg(long, value_parser = parse_shard)]
    pub(crate) shard: Option<Shard>,
    /// Output folder (default runs/<sweep|compare|compare3d>-<UTC time>[-shardKofN]/).
    #[arg(long, short)]
    pub(crate) out: Option<PathBuf>,
    /// Replace an earlier experiment folder at --out.
    #[arg(long)]
    pub(crate) force: bool,
}

#[derive(Args, Debug)]
pub(crate) struct SweepArgs {
    #[command(flatten)]
    pub(crate) common: ExpCommon,
    /// The sweep is 2D only: `--sim 2d` is accepted, `--sim 3d` refused with a pointer to
    /// `compare --sim 3d` (hidden from the help, which offers only what works).
    #[arg(long, value_enum, default_value = "2d", hide = true)]
    pub(crate) sim: SimArg,
    /// Discount factors, comma-separated (default 0.8,0.9,0.995).
    #[arg(long, value_delimiter = ',')]
    pub(crate) discounts: Vec<f64>,
    /// Token weights alpha, comma-separated (default 0,1,10).
    #[arg(long, value_delimiter = ',')]
    pub(crate) alphas: Vec<f64>,
}

#[derive(Args, Debug)]
pub(crate) struct CompareArgs {
    /// Simulator.
    #[arg(long, value_enum, default_value = "2d")]
    pub(crate) sim: SimArg,
    #[command(flatten)]
    pub(crate) common: ExpCommon,
    /// Planners, comma-separated (default shrinking,mcts,lawnmower,greedy).
    #[arg(long, value_delimiter = ',', value_parser = parse_planner)]
    pub(crate) planners: Vec<PlannerKind>,
    /// 3D only: worlds, comma-separated bundled names or files (default one_peak,three_peaks,uniform,neighborhood).
    #[arg(long, value_delimiter = ',')]
    pub(crate) worlds: Vec<String>,
    /// Baseline of the paired differences, planner − baseline (default lawnmower).
    #[arg(long, value_parser = parse_planner)]
    pub(crate) baseline: Option<PlannerKind>,
    /// 3D only: also write curves.csv (every run's probability of success and completeness over time).
    #[arg(long)]
    pub(crate) curves: bool,
    /// 3D only: do not draw the figures.
    #[arg(long)]
    pub(crate) no_figures: bool,
    /// 3D only: fly the first N seeds of every (world, planner) again (checked against their
    /// records) and write runs/<world>-<planner>-seed<k>/replay.html and index.html, the
    /// planners of one world and seed side by side (default 1; 0 = none; none for a --shard,
    /// whose folder `merge` reads records from).
    #[arg(long, value_name = "N")]
    pub(crate) replays: Option<u32>,
    #[command(flatten)]
    pub(crate) clock: ClockArgs,
    /// 3D only: perception models, comma-separated: world (each world's own), strong,
    /// open-vocabulary; with two or more every (planner, perception) pair is an arm and the
    /// summary splits the differences into planner and perception parts (default world).
    #[arg(long, value_delimiter = ',', value_parser = parse_perception)]
    pub(crate) perceptions: Vec<PerceptionProfile>,
    /// 3D only: the detector every world model believes it has, whatever flies (world, strong,
    /// open-vocabulary): a mis-specified world model (default: each knows its true detector).
    #[arg(long, value_parser = parse_perception)]
    pub(crate) assumed_perception: Option<PerceptionProfile>,
    /// 3D only: compare teams of these sizes K, comma-separated (e.g. 1,2,4), paired on the seeds
    /// across K and team planners (README, "Several drones").
    #[arg(long, value_delimiter = ',', value_name = "K,...")]
    pub(crate) drones: Vec<usize>,
    /// With --drones: team planners, comma-separated: coordinated, independent, strips, greedy, dec-mcts
    /// (default coordinated,independent; the first at the smallest K is the baseline).
    #[arg(long, value_delimiter = ',', value_parser = parse_team_planner, requires = "drones")]
    pub(crate) team_planners: Vec<TeamPlannerKind>,
}

/// The planning-cost clock flags of `run` and `compare --sim 3d` (written into every world).
#[derive(Args, Debug, Default)]
pub(crate) struct ClockArgs {
    /// What a planner call costs in mission time (the drone hovers while it thinks): free,
    /// flat:S, modelled:PER_ITERATION_S[,PER_CALL_S], measured:SCALE (real CPU time x SCALE; not
    /// deterministic) or a platform: this-machine, companion, python-paper (default: the world's
    /// mission.planning_cost, usually free). See docs/real-time.md.
    #[arg(long, value_parser = parse_planning_cost)]
    pub(crate) planning_cost: Option<PlanningCost>,
    /// Start the next search while the drone flies the last leg of the current plan, from the
    /// predicted pose (default: the world's mission.plan_while_flying).
    #[arg(long)]
    pub(crate) plan_while_flying: bool,
    /// When the search planned while flying starts: just-in-time (to end as the leg ends, the
    /// default) or leg-start (default: the world's mission.plan_ahead_start).
    #[arg(long, value_name = "WHEN", value_parser = parse_plan_ahead_start)]
    pub(crate) plan_ahead_start: Option<sarbox_sim::clock::PlanAheadStart>,
    /// Anytime budget: search seconds per planner call under the planning-cost clock, instead of
    /// an iteration count (a modelled clock turns it into iterations; a measured one into wall time).
    #[arg(long, value_name = "SECONDS")]
    pub(crate) planning_budget: Option<f64>,
}

impl ClockArgs {
    /// True when any clock flag is given.
    pub(crate) fn any(&self) -> bool {
        self.planning_cost.is_some() || self.plan_while_flying || self.plan_ahead_start.is_some() || self.planning_budget.is_some()
    }
    /// Writes the set flags into a world's mission section.
    pub(crate) fn apply(&self, w: &mut sarbox_sim::world::World) {
        if let Some(c) = &self.planning_cost {
            w.mission.planning_cost = c.clone();
            w.mission.planning_latency_s = None;
        }
        if self.plan_while_flying {
            w.mission.plan_while_flying = true;
        }
        if let Some(p) = self.plan_ahead_start {
            w.mission.plan_ahead_start = p;
        }
        if let Some(b) = self.planning_budget {
            w.mission.planning_budget_s = Some(b);
        }
    }
}

pub(crate) fn parse_perception(s: &str) -> Result<PerceptionProfile, String> {
    PerceptionProfile::from_name(s).ok_or_else(|| format!("unknown perception `{s}`; expected world, strong or open-vocabulary"))
}

pub(crate) fn parse_plan_ahead_start(s: &str) -> Result<sarbox_sim::clock::PlanAheadStart, String> {
    sarbox_sim::clock::PlanAheadStart::from_name(s)
        .ok_or_else(|| format!("unknown plan-ahead start `{s}`; expected just-in-time or leg-start"))
}

pub(crate) fn parse_planning_cost(s: &str) -> Result<PlanningCost, String> {
    PlanningCost::parse(s).map_err(|e| e.to_string())
}

#[derive(Args, Debug)]
pub(crate) struct SoakArgs {
    /// Number of random missions.
    #[arg(long, short = 'n', default_value_t = 1000)]
    pub(crate) missions: usize,
    /// Master seed (mission i flies random world child_seed(seed, i); see docs/determinism.md).
    #[arg(long, short, default_value_t = 1)]
    pub(crate) seed: u64,
    /// World size class: small (100-200 m, 40-80 s) or full (100-400 m, 40-120 s).
    #[arg(long, default_value = "small")]
    pub(crate) size: String,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, short)]
    pub(crate) jobs: Option<usize>,
    /// Examples kept per kind of problem.
    #[arg(long, default_value_t = 5)]
    pub(crate) examples: usize,
    /// Print the counts as one JSON object (sarbox_sim::experiments::soak::SoakReport) instead of the text.
    #[arg(long)]
    pub(crate) json: bool,
    /// Also write the report into this folder (soak.json, summary.txt); finished missions are
    /// kept beside it as they finish, so the same command run again after Ctrl-C or a kill resumes.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Replace an earlier soak folder at --out.
    #[arg(long)]
    pub(crate) force: bool,
}

#[derive(Args, Debug)]
pub(crate) struct FrontierArgs {
    /// A FrontierSpec in RON, or a frontier folder's experiment.ron; flags below override it.
    #[arg(long)]
    pub(crate) spec: Option<PathBuf>,
    /// Worlds, comma-separated bundled names or files (default one_peak,three_peaks,uniform,neighborhood).
    #[arg(long, value_delimiter = ',')]
    pub(crate) worlds: Vec<String>,
    /// Arms, comma-separated: a planner, `+pwf` to plan while flying just in time, `+pwf@leg`
    /// from the leg's start (default shrinking,shrinking+pwf,shrinking+pwf@leg,mcts,mcts+pwf,
    /// mcts+pwf@leg,lawnmower,greedy).
    #[arg(long, value_delimiter = ',', value_parser = parse_arm)]
    pub(crate) arms: Vec<FrontierArm>,
    /// Cost points: mission seconds one search of --reference-iterations costs, ascending
    /// (default 0,0.25,0.5,1,2,4,8).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub(crate) costs: Vec<f64>,
    /// The anytime axis instead of the cost axis: search seconds per decision, ascending; each
    /// searching planner runs what fits in the budget on each of --platforms.
    #[arg(long, value_delimiter = ',')]
    pub(crate) budgets: Vec<f64>,
    /// Platforms of the anytime axis, comma-separated (this-machine, companion, python-paper;
    /// default companion). Needs --budgets.
    #[arg(long, alias = "platform", value_delimiter = ',')]
    pub(crate) platforms: Vec<String>,
    /// Iterations of the search a cost point prices (default 3000, the paper's; on the anytime
    /// axis, the search marked on each platform).
    #[arg(long)]
    pub(crate) reference_iterations: Option<u32>,
    /// Seconds every planner call costs on top of its iterations (default 0).
    #[arg(long, value_name = "SECONDS")]
    pub(crate) per_call: Option<f64>,
    /// Seeds per (world, arm, cost point) (default 20).
    #[arg(long)]
    pub(crate) seeds: Option<u32>,
    /// Seed of seed number 0 (default 0).
    #[arg(long)]
    pub(crate) seed_base: Option<u64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, short)]
    pub(crate) jobs: Option<usize>,
    /// Run only shard K of N (0-based) of the deterministic job list, e.g. 0/3.
    #[arg(long, value_parser = parse_shard)]
    pub(crate) shard: Option<Shard>,
    /// Output folder (default runs/frontier-<UTC time>[-shardKofN]/).
    #[arg(long, short)]
    pub(crate) out: Option<PathBuf>,
    /// Replace an earlier experiment folder at --out.
    #[arg(long)]
    pub(crate) force: bool,
    /// Do not draw the figure.
    #[arg(long)]
    pub(crate) no_figures: bool,
}

pub(crate) fn parse_arm(s: &str) -> Result<FrontierArm, String> {
    FrontierArm::parse(s).ok_or_else(|| {
        format!("unknown arm `{s}`; expected a planner (shrinking, mcts, lawnmower, greedy), optionally with +pwf or +pwf@leg")
    })
}

#[derive(Args, Debug)]
pub(crate) struct MergeArgs {
    /// Shard folders of the same experiment.
    #[arg(required = true)]
    pub(crate) dirs: Vec<PathBuf>,
    /// Output folder (default runs/merged-<kind>-<UTC time>/).
    #[arg(long, short)]
    pub(crate) out: Option<PathBuf>,
    /// Replace an earlier experiment folder at --out.
    #[arg(long)]
    pub(crate) force: bool,
    /// Write the tables even when some jobs are in none of the folders (a shard still missing).
    #[arg(long)]
    pub(crate) partial: bool,
}

pub(crate) fn parse_planner(s: &str) -> Result<PlannerKind, String> {
    PlannerKind::from_name(s).ok_or_else(|| format!("unknown planner `{s}`; expected one of shrinking, mcts, lawnmower, greedy"))
}

pub(crate) fn parse_team_planner(s: &str) -> Result<TeamPlannerKind, String> {
    TeamPlannerKind::parse(s).ok_or_else(|| format!("unknown team planner `{s}`; expected one of {}", TeamPlannerKind::names()))
}

pub(crate) fn parse_seed(s: &str) -> Result<u64, String> {
    s.trim().parse::<u64>().map_err(|_| format!("`{s}` is not a seed: a seed is a whole number from 0 to {}", u64::MAX))
}

pub(crate) fn parse_shard(s: &str) -> Result<Shard, String> {
    Shard::parse(s).map_err(|e| e.to_string())
}

pub(crate) fn parse_belief(s: &str) -> Result<BeliefKind, String> {
    BeliefKind::from_name(s).ok_or_else(|| format!("unknown belief `{s}`; expected one of uniform, one_peak, three_peaks"))
}

/// Restores the default action of SIGPIPE (Rust ignores it, so a `println!` into a closed pipe
/// panics): the process then ends quietly, as other command-line tools do, when the reader of
/// its output goes away (`sarbox worlds | head -1`).
fn quiet_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called once at start-up before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Refuses to replace an earlier run or experiment folder (one holding `marker`) at `out`
/// unless the user passed `--force`.
pub(crate) fn refuse_existing(out: &std::path::Path, marker: &str, force: bool) -> Res {
    if !force && out.join(marker).is_file() {
        return Err(Fail::Input(anyhow::anyhow!(
            "{} holds an earlier result ({marker}); pass --force to replace it, or choose another --out",
            out.display()
        )));
    }
    Ok(())
}

/// The error and its causes on one line, each cause once: a cause whose text the line already
/// holds (an I/O error a wrapper has already quoted) is not repeated.
pub(crate) fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if s.is_empty() || out.contains(&s) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&s);
    }
    out
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    quiet_on_closed_pipe();
    // Ctrl-C / SIGTERM: remove the hidden temporary outputs, say so, exit 130. Finished work
    // of an experiment is kept in its folder's `.jobs.jsonl` and resumed by the same command.
    let _ = ctrlc::set_handler(|| {
        let n = sarbox::remove_pending();
        eprintln!("\ninterrupted: removed {n} unfinished output(s); rerun the same command to resume an experiment");
        std::process::exit(130);
    });
    let cli = Cli::parse();
    let res = match cli.cmd {
        Cmd::Run(a) => missions::run(a),
        Cmd::Check(a) => missions::check(a),
        Cmd::Worlds(a) => missions::worlds(a),
        Cmd::Plot(a) => missions::plot(a),
        Cmd::Export(a) => missions::export(a),
        Cmd::View(a) => missions::view(a),
        Cmd::Soak(a) => missions::soak(a),
        Cmd::Sweep(a) => studies::sweep(a),
        Cmd::Compare(a) => studies::compare(a),
        Cmd::Frontier(a) => studies::frontier(a),
        Cmd::Merge(a) => studies::merge(a),
        Cmd::Import(c) => import::import(c),
        Cmd::Mavlink(a) => match a.cmd {
            mavlink::MavlinkCmd::Upload(u) => mavlink::upload(u),
            mavlink::MavlinkCmd::Download(d) => mavlink::download(d),
        },
        Cmd::Vehicle(a) => mavlink::vehicle(a),
        Cmd::Companion(a) => mavlink::companion(a),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(Fail::Input(e)) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(2)
        }
        Err(Fail::Run(e)) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(1)
        }
    }
}
