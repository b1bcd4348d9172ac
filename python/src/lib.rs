//! The native half of the `sarbox` Python package (`sarbox._sarbox`): worlds, whole missions,
//! the paired 3D comparison, Python planners and the step-wise sessions behind the Gymnasium
//! environments of `sarbox.gym`.
//!
//! Results cross the boundary as JSON text of the Rust types (`MissionReport`, `Run3dRecord`,
//! `Comparison`), so the Python side sees exactly the fields the CLI writes (`report.json`,
//! `cop.json`, `records.jsonl`); the Python layer (`python/sarbox/__init__.py`) turns them into
//! numpy arrays. Every Rust error becomes a Python exception; nothing here panics on input.

use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sarbox_planner::{PlannerError, PlannerKind};
use sarbox_sim::experiments::ExperimentError as SimExperimentError;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PlannerOverride, run_with};
use sarbox_sim::mission::{MissionError as SimMissionError, MissionOptions, PlanningCost};
use sarbox_sim::world::{World, WorldError as SimWorldError};

mod env;
mod pyplanner;
mod team;

pyo3::create_exception!(
    sarbox,
    WorldError,
    PyValueError,
    "A world sarbox refuses. str(e) is `sarbox check`'s message; `file`, `line`, `column`, `field` (first field path), `fields` and `issues` locate it."
);
pyo3::create_exception!(
    sarbox,
    MissionError,
    PyRuntimeError,
    "A mission or experiment that cannot be flown (bad options, planner config, ...)."
);

/// One issue of a world error: field path, message, (line, column).
type IssueRow = (String, String, Option<(usize, usize)>);

/// What a Python exception about a world carries (and the text `sarbox check` prints).
struct WorldErrInfo {
    text: String,
    file: Option<String>,
    location: Option<(usize, usize)>,
    fields: Vec<String>,
    issues: Vec<IssueRow>,
}

impl WorldErrInfo {
    fn of(e: &SimWorldError) -> Self {
        let file = match e {
            SimWorldError::Io { path, .. } => Some(path.clone()),
            SimWorldError::TooLarge { source_name, .. }
            | SimWorldError::Syntax { source_name, .. }
            | SimWorldError::Invalid { source_name, .. } => Some(source_name.clone()),
            SimWorldError::Serialize { .. } => None,
        };
        Self {
            text: e.to_string(),
            file,
            location: e.location().map(|l| (l.line, l.column)),
            fields: e.paths().iter().map(|p| p.to_string()).collect(),
            issues: e.issues().iter().map(|i| (i.path.clone(), i.message.clone(), i.location.map(|l| (l.line, l.column)))).collect(),
        }
    }

    fn into_err(self, py: Python<'_>) -> PyErr {
        let err = WorldError::new_err(self.text);
        let v = err.value(py);
        let (line, column) = self.location.unzip();
        let issues: Vec<Bound<'_, PyDict>> = self
            .issues
            .iter()
            .map(|(field, message, loc)| {
                let d = PyDict::new(py);
                let _ = d.set_item("field", field);
                let _ = d.set_item("message", message);
                let _ = d.set_item("line", loc.map(|l| l.0));
                let _ = d.set_item("column", loc.map(|l| l.1));
                d
            })
            .collect();
        // setattr on a fresh exception instance cannot fail in practice; ignore to keep the error.
        let _ = v.setattr("file", self.file);
        let _ = v.setattr("line", line);
        let _ = v.setattr("column", column);
        let _ = v.setattr("field", self.fields.first().cloned());
        let _ = v.setattr("fields", self.fields);
        let _ = v.setattr("issues", issues);
        err
    }
}

/// A request error: world problems (a bad file, a start the drone cannot leave) as
/// `sarbox.WorldError` (located; `field` names what to change), the rest as `MissionError`.
/// With `source` (the world's file or name), the message is `sarbox check`'s.
pub(crate) fn request_err(py: Python<'_>, e: &sarbox::request::RequestError, source: Option<&str>) -> PyErr {
    use sarbox::request::RequestError;
    match e {
        RequestError::World(w) => world_err(py, w),
        RequestError::BoxedIn { .. } if source.is_some() => {
            let fields = e.fields();
            WorldErrInfo {
                text: e.check_text(source.unwrap_or_default()),
                file: source.map(str::to_string),
                location: None,
                issues: fields.iter().map(|f| (f.clone(), String::new(), None)).collect(),
                fields,
            }
            .into_err(py)
        }
        other => MissionError::new_err(other.to_string()),
    }
}

/// A world error as a `sarbox.WorldError`.
pub(crate) fn world_err(py: Python<'_>, e: &SimWorldError) -> PyErr {
    WorldErrInfo::of(e).into_err(py)
}

/// A mission error: world problems as `WorldError`, the rest as `MissionError`.
pub(crate) fn mission_err(py: Python<'_>, e: &SimMissionError) -> PyErr {
    match e {
        SimMissionError::World(w) => world_err(py, w),
        other => MissionError::new_err(other.to_string()),
    }
}

fn experiment_err(py: Python<'_>, e: &SimExperimentError) -> PyErr {
    match e {
        SimExperimentError::Mission { source, .. } if matches!(**source, SimMissionError::World(_)) => {
            let SimMissionError::World(w) = &**source else { unreachable!("matched above") };
            let mut info = WorldErrInfo::of(w);
            info.text = e.to_string();
            info.into_err(py)
        }
        other => MissionError::new_err(other.to_string()),
    }
}

fn arg_err(e: sarbox::bundled::WorldArgError, py: Python<'_>) -> PyErr {
    match e {
        sarbox::bundled::WorldArgError::World(w) => world_err(py, &w),
        other @ sarbox::bundled::WorldArgError::Unknown { .. } => {
            let name = match &other {
                sarbox::bundled::WorldArgError::Unknown { name, .. } => name.clone(),
                _ => String::new(),
            };
            WorldErrInfo { text: other.to_string(), file: Some(name), location: None, fields: vec![], issues: vec![] }.into_err(py)
        }
    }
}

/// A validated sarbox world (the RON scenario: map, buildings, no-fly zones, targets, sensors,
/// planner), loaded from a file, a bundled name or RON text.
#[pyclass(module = "sarbox", name = "World", frozen)]
#[derive(Clone)]
pub struct PyWorld {
    pub(crate) world: World,
    /// The argument it was loaded from (path, bundled name or source name), as in messages.
    pub(crate) source: String,
}

#[pymethods]
impl PyWorld {
    /// Reads, parses and validates a world file; raises `sarbox.WorldError` with file, line, column and field.
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let source = path.display().to_string();
        let world = World::load(&path).map_err(|e| world_err(py, &e))?;
        Ok(Self { world, source })
    }

    /// A bundled world by name (`small`, `neighborhood`, ...; `World.bundled_names()` lists them).
    #[staticmethod]
    fn bundled(py: Python<'_>, name: &str) -> PyResult<Self> {
        match sarbox::bundled::bundled_text(name) {
            Some((stem, text)) => {
                let world = World::from_str(text, &format!("worlds/{stem}.ron (bundled)")).map_err(|e| world_err(py, &e))?;
                Ok(Self { world, source: stem.to_string() })
            }
            None => Err(WorldErrInfo {
                text: format!("no bundled world named `{name}` (bundled: {})", sarbox::bundled::bundled_names()),
                file: Some(name.to_string()),
                location: None,
                fields: vec![],
                issues: vec![],
            }
            .into_err(py)),
        }
    }

    /// A world from RON text; `source_name` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, source_name = "<string>"))]
    fn from_str(py: Python<'_>, text: &str, source_name: &str) -> PyResult<Self> {
        let world = World::from_str(text, source_name).map_err(|e| world_err(py, &e))?;
        Ok(Self { world, source: source_name.to_string() })
    }

    /// Names of the bundled worlds, sorted.
    #[staticmethod]
    fn bundled_names() -> Vec<&'static str> {
        sarbox::bundled::BUNDLED.iter().map(|(n, _)| *n).collect()
    }

    /// What `sarbox check` checks beyond loading (the mission can be set up, the drone can
    /// leave its start and reach the map); returns its one-line summary or raises
    /// `sarbox.WorldError` with its message.
    fn check(&self, py: Python<'_>) -> PyResult<String> {
        match py.detach(|| sarbox::request::check_world(&self.world)) {
            Ok(summary) => Ok(summary),
            Err(e) => Err(request_err(py, &e, Some(&self.source))),
        }
    }

    /// The world's name.
    #[getter]
    fn name(&self) -> &str {
        &self.world.name
    }
    /// What it was loaded from (path, bundled name or source name).
    #[getter]
    fn source(&self) -> &str {
        &self.source
    }
    /// One-line description.
    #[getter]
    fn description(&self) -> &str {
        &self.world.description
    }
    /// Cells per side of the planning grid (N).
    #[getter]
    fn grid_n(&self) -> u16 {
        self.world.grid().n
    }
    /// Map side, metres (L).
    #[getter]
    fn size_m(&self) -> f64 {
        self.world.grid().size_m
    }
    /// Cell side, metres.
    #[getter]
    fn cell_size_m(&self) -> f64 {
        self.world.grid().cell_size()
    }
    /// Mission time limit, seconds.
    #[getter]
    fn time_limit_s(&self) -> f64 {
        self.world.mission.time_limit_s
    }
    /// Number of targets of interest the mission looks for.
    #[getter]
    fn expected_targets(&self) -> usize {
        self.world.targets().count()
    }
    /// The planner the world file names (`shrinking`, `mcts`, `lawnmower`, `greedy`).
    #[getter]
    fn planner(&self) -> &'static str {
        self.world.planner.kind.name()
    }
    /// Height adjustment: `h_init_m`, `dh_m`, `h_max_m`, `tau`, `samples_per_side`.
    #[getter]
    fn height<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let h = self.world.height_params();
        let d = PyDict::new(py);
        d.set_item("h_init_m", h.h_init_m)?;
        d.set_item("dh_m", h.dh_m)?;
        d.set_item("h_max_m", h.h_max_m)?;
        d.set_item("tau", h.tau)?;
        d.set_item("samples_per_side", h.samples_per_side)?;
        Ok(d)
    }
    /// The prior belief (occupancy probability per cell), row-major: index j * N + i.
    fn prior(&self, py: Python<'_>) -> PyResult<Vec<f64>> {
        let b = self.world.belief_prior().map_err(|e| world_err(py, &e))?;
        Ok(b.values().to_vec())
    }
    /// The world as pretty RON (readable back with `World.from_str`).
    fn to_ron(&self, py: Python<'_>) -> PyResult<String> {
        self.world.to_ron().map_err(|e| world_err(py, &e))
    }
    fn __repr__(&self) -> String {
        let g = self.world.grid();
        format!("World({:?}, {} x {} cells over {} m, {} target(s))", self.world.name, g.n, g.n, g.size_m, self.world.targets().count())
    }
}

/// A world argument: a `World`, or a str / path (an existing file, else a bundled name).
pub(crate) fn world_arg(obj: &Bound<'_, PyAny>) -> PyResult<(World, String)> {
    let py = obj.py();
    if let Ok(w) = obj.cast::<PyWorld>() {
        let w = w.get();
        return Ok((w.world.clone(), w.source.clone()));
    }
    let arg: std::path::PathBuf = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("expected a sarbox.World, a bundled world name or a path, got {}", type_name(obj))))?;
    let arg = arg.display().to_string();
    let world = sarbox::bundled::load_world(&arg).map_err(|e| arg_err(e, py))?;
    Ok((world, arg))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// A built-in planner by name, or a ValueError listing them.
fn planner_kind(name: &str) -> PyResult<PlannerKind> {
    PlannerKind::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = PlannerKind::ALL.iter().map(|k| k.name()).collect();
        PyValueError::new_err(format!("unknown planner {name:?}; built-in planners: {}", names.join(", ")))
    })
}

/// A `planning_cost=` option's value, or a ValueError naming the option.
pub(crate) fn parse_planning_cost(s: &str) -> PyResult<PlanningCost> {
    PlanningCost::parse(s).map_err(|e| PyValueError::new_err(format!("planning_cost: {e}")))
}

/// Applies the mission options a Python caller may give (`**options`) to a world and the
/// mission options; an unknown name is a TypeError.
fn apply_options(world: &mut World, opts: &mut MissionOptions, options: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    let Some(options) = options else { return Ok(()) };
    for (k, v) in options.iter() {
        let key: String = k.extract()?;
        match key.as_str() {
            "trajectory_every_s" => opts.trajectory_every_s = v.extract()?,
            "belief_snapshots" => opts.belief_snapshots = v.extract()?,
            "time_limit_s" => world.mission.time_limit_s = v.extract()?,
            "iterations" => world.planner.pomcp.iterations = v.extract()?,
            "planning_cost" => {
                let s: String = v.extract()?;
                sarbox::request::set_planning_cost(world, &parse_planning_cost(&s)?);
            }
            "plan_while_flying" => world.mission.plan_while_flying = v.extract()?,
            "plan_ahead_start" => {
                let s: String = v.extract()?;
                world.mission.plan_ahead_start = sarbox_sim::clock::PlanAheadStart::from_name(&s)
                    .ok_or_else(|| PyValueError::new_err(format!("plan_ahead_start {s:?}: expected \"just-in-time\" or \"leg-start\"")))?;
            }
            other => {
                return Err(PyTypeError::new_err(format!(
                    "unknown mission option {other:?}; known: trajectory_every_s, belief_snapshots, time_limit_s, iterations, planning_cost, plan_while_flying, plan_ahead_start"
                )));
            }
        }
    }
    Ok(())
}

/// Flies one mission; returns (report as JSON text, `summary.txt` text, each epoch's fallback reason). `planner` is a
/// built-in name, None (the world's own) or a Python object with `plan(observation)`.
#[pyfunction]
#[pyo3(signature = (world, planner = None, seed = 0, **options))]
fn run_mission_json(
    py: Python<'_>,
    world: &Bound<'_, PyAny>,
    planner: Option<&Bound<'_, PyAny>>,
    seed: u64,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<(String, String, Vec<Option<String>>)> {
    let (mut world, _) = world_arg(world)?;
    // The CLI's run config: same options, so a seed flies as `sarbox run WORLD --seed S` does.
    let mut opts = sarbox::runfolder::RunConfig::new(world.clone(), seed).options();
    apply_options(&mut world, &mut opts, options)?;
    let mut user: Option<pyplanner::PyPlanner> = None;
    match planner {
        None => {}
        Some(p) if p.is_none() => {}
        Some(p) => match p.extract::<String>() {
            Ok(name) => world.planner.kind = planner_kind(&name)?,
            Err(_) => user = Some(pyplanner::PyPlanner::new(p, &world)?),
        },
    }
    // As `sarbox run` does: an invalid world or planner, or a start the drone cannot leave,
    // is refused, not hovered through.
    let setup = py.detach(|| sarbox::request::prepare(&world)).map_err(|e| request_err(py, &e, None))?.setup;
    let report = py
        .detach(|| match user.as_mut() {
            Some(u) => setup.fly(u, &opts, &mut ()),
            None => {
                let mut p = setup.planner(None)?;
                setup.fly(p.as_mut(), &opts, &mut ())
            }
        })
        .map_err(|e| mission_err(py, &e))?;
    let json = serde_json::to_string(&report).map_err(|e| PyRuntimeError::new_err(format!("report serialisation: {e}")))?;
    // The fallback reasons as the CLI prints them (epochs.csv), not as serde's enum tags.
    let fallbacks = report.epochs.iter().map(|e| e.fallback.as_ref().map(|f| f.to_string())).collect();
    let summary = sarbox::runfolder::summary_text(&report) + &sarbox::runfolder::cop_text(&report.cop);
    Ok((json, summary, fallbacks))
}

/// The paired 3D comparison (`sarbox compare --sim 3d`): returns (records as JSON lines,
/// `summary.md` text, the comparison table as JSON, summary.csv, paired.csv).
#[pyfunction]
#[pyo3(signature = (worlds, planners, seeds, jobs = None, baseline = "lawnmower", seed_base = 0, iterations = None, planning_cost = None))]
#[allow(clippy::too_many_arguments)]
fn compare_json(
    py: Python<'_>,
    worlds: &Bound<'_, PyAny>,
    planners: &Bound<'_, PyAny>,
    seeds: u32,
    jobs: Option<usize>,
    baseline: &str,
    seed_base: u64,
    iterations: Option<u32>,
    planning_cost: Option<String>,
) -> PyResult<(String, String, String, String, String)> {
    let mut args: Vec<(String, World)> = Vec::new();
    for w in worlds.try_iter()? {
        let (world, arg) = world_arg(&w?)?;
        args.push((arg, world));
    }
    // Labels as the CLI's --worlds gives them: the world's name, made unique.
    let mut spec_worlds = sarbox::request::label_worlds(args);
    if let Some(s) = &planning_cost {
        let cost = parse_planning_cost(s)?;
        for (_, w) in &mut spec_worlds {
            sarbox::request::set_planning_cost(w, &cost);
        }
    }
    // The worlds `run_mission` and `World.check()` refuse are refused here too.
    if let Err((label, e)) = py.detach(|| sarbox::request::check_worlds(&spec_worlds)) {
        return Err(match e {
            sarbox::request::RequestError::World(w) => world_err(py, &w),
            e @ sarbox::request::RequestError::BoxedIn { .. } => MissionError::new_err(e.to_string()),
            e => MissionError::new_err(format!("world `{label}`: {e}")),
        });
    }
    let mut spec = Compare3dSpec::new(spec_worlds, seeds);
    spec.planners.clear();
    let mut users = Vec::new();
    for p in planners.try_iter()? {
        let p = p?;
        match p.extract::<String>() {
            Ok(name) => spec.planners.push(planner_kind(&name)?),
            Err(_) => {
                let name = pyplanner::planner_name(&p)?;
                spec.user_planners.push(name.clone());
                users.push(pyplanner::user_planner(&p, name)?);
            }
        }
    }
    spec.baseline = planner_kind(baseline)?;
    spec.seeds.base = seed_base;
    if let Some(n) = iterations {
        spec.overrides.push(PlannerOverride { iterations: Some(n), ..PlannerOverride::default() });
    }
    spec.keep_curves = false;
    let jobs = jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(jobs).build().map_err(|e| PyRuntimeError::new_err(format!("thread pool: {e}")))?;
    // Release the GIL for the whole run: the jobs' Python planners take it on the pool's threads.
    let records = py.detach(|| pool.install(|| run_with(&spec, &users, &|_| {}, &sarbox_sim::experiments::engine::NoStore)));
    let records = records.map_err(|e| experiment_err(py, &e))?;
    let ser = |e: serde_json::Error| PyRuntimeError::new_err(format!("serialisation: {e}"));
    let mut lines = String::new();
    for r in &records {
        lines.push_str(&serde_json::to_string(r).map_err(ser)?);
        lines.push('\n');
    }
    let table = spec.table(&records);
    let outcome = sarbox_sim::experiments::Outcome::Compare3d(sarbox_sim::experiments::Results::new(spec.clone(), records));
    Ok((
        lines,
        sarbox::report::summary_markdown(&outcome),
        serde_json::to_string(&table).map_err(ser)?,
        sarbox::report::summary_csv(&table),
        sarbox::report::paired_csv(&table),
    ))
}

/// Names of the built-in planners.
#[pyfunction]
fn planner_names() -> Vec<&'static str> {
    PlannerKind::ALL.iter().map(|k| k.name()).collect()
}

/// Turns a planner error into a Python exception (used by the sessions).
pub(crate) fn planner_err(e: &PlannerError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The `sarbox._sarbox` module.
#[pymodule]
fn _sarbox(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("WorldError", py.get_type::<WorldError>())?;
    m.add("MissionError", py.get_type::<MissionError>())?;
    m.add("VERSION", sarbox::VERSION)?;
    m.add_class::<PyWorld>()?;
    m.add_class::<pyplanner::PyObservation>()?;
    m.add_class::<env::Session3d>()?;
    m.add_class::<env::Session2d>()?;
    m.add_function(wrap_pyfunction!(run_mission_json, m)?)?;
    m.add_function(wrap_pyfunction!(compare_json, m)?)?;
    m.add_function(wrap_pyfunction!(team::run_team_json, m)?)?;
    m.add_function(wrap_pyfunction!(planner_names, m)?)?;
    Ok(())
}
