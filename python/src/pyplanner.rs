//! Python planners: any object with `plan(observation) -> list of (i, j) cells` flies a
//! mission through the same loop as the built-in planners ([`PyPlanner`] implements
//! [`Planner`]), and enters the paired comparison as a [`UserPlanner`].
//!
//! Waypoints: each returned cell is flown to the paper's valid position, exactly as the
//! built-in planners pick it: the cell's height from the height adjustment
//! ([`adjust_height`]: the lowest height from `h_init` in steps of `dh` up to `h_max` with at
//! least `tau` free lattice points, asked of the observation's airspace at the epoch's time),
//! and there the free lattice point closest to the previous waypoint (the drone's position for
//! the first step). Cells need not be adjacent: the navigator flies a collision-free path.
//!
//! Failures are fallback epochs, never crashes: an exception raised by `plan` becomes
//! [`PlannerError::Failed`] with the traceback's last line; a cell outside the grid becomes
//! the mission's `InvalidStep`; a cell with no valid position is a planner error naming it.
//!
//! Planning cost: the mission loop measures each planner call's wall time around the whole
//! call (acquiring the GIL, building the observation, the Python code, reading the cells), so
//! a `Measured` planning-cost clock charges a Python planner its real time like any planner;
//! the same wall time is reported as `PlanStats::time_s`. A `Modelled` clock charges
//! `per_call_s` (a Python planner reports 0 iterations).

use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyByteArray, PyList};
use sarbox_planner::geom::distance_squared;
use sarbox_planner::height::adjust_height;
use sarbox_planner::{
    Airspace, AtHeight, Cell, Grid, HeightParams, Observation, Plan, PlanStats, PlanStep, Planner, PlannerError, Point2, Point3, SimRng,
};
use sarbox_sim::experiments::mission3d::UserPlanner;
use sarbox_sim::mission::MissionSetup;
use sarbox_sim::world::World;
use std::cell::Cell as StdCell;
use std::rc::Rc;
use std::time::Instant;

static FROMBUFFER: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `numpy.frombuffer(buf, dtype=dtype)` reshaped to `(n, n)`.
pub(crate) fn numpy_grid<'py>(py: Python<'py>, bytes: &[u8], dtype: &str, n: usize) -> PyResult<Bound<'py, PyAny>> {
    let f = FROMBUFFER.get_or_try_init(py, || -> PyResult<Py<PyAny>> { Ok(py.import("numpy")?.getattr("frombuffer")?.unbind()) })?;
    // A bytearray, so the array is writable and owned by Python.
    let buf = PyByteArray::new(py, bytes);
    f.bind(py).call1((buf, dtype))?.call_method1("reshape", (n, n))
}

/// The planner's name for tables: its `name` attribute, else its class name.
pub(crate) fn planner_name(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(n) = obj.getattr("name")
        && let Ok(s) = n.extract::<String>()
    {
        return Ok(s);
    }
    Ok(obj.get_type().name()?.to_string())
}

fn check_planner(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    match obj.getattr("plan") {
        Ok(m) if m.is_callable() => Ok(()),
        _ => Err(PyTypeError::new_err(format!(
            "a planner is a built-in name ({}) or an object with a plan(observation) method; got {}",
            sarbox_planner::PlannerKind::ALL.iter().map(|k| k.name()).collect::<Vec<_>>().join(", "),
            obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into())
        ))),
    }
}

/// The last line of the Python traceback of `e` (what a user reads first), e.g.
/// `ZeroDivisionError: division by zero`.
pub(crate) fn traceback_last_line(py: Python<'_>, e: &PyErr) -> String {
    let lines = (|| -> PyResult<Vec<String>> { py.import("traceback")?.call_method1("format_exception", (e.value(py),))?.extract() })();
    lines
        .ok()
        .and_then(|l| l.join("").lines().rev().find(|s| !s.trim().is_empty()).map(|s| s.trim().to_string()))
        .unwrap_or_else(|| e.to_string())
}

/// A Python object flying as a [`Planner`].
pub struct PyPlanner {
    obj: Py<PyAny>,
    name: String,
    grid: Grid,
    height: HeightParams,
}

impl PyPlanner {
    /// Wraps `obj` (must have a callable `plan`) for missions of `world`.
    pub fn new(obj: &Bound<'_, PyAny>, world: &World) -> PyResult<Self> {
        check_planner(obj)?;
        Ok(Self { obj: obj.clone().unbind(), name: planner_name(obj)?, grid: world.grid(), height: world.height_params() })
    }

    fn failed(&self, message: String) -> PlannerError {
        PlannerError::Failed { planner: self.name.clone(), message }
    }

    /// The same Python object planning for one drone of a team, whose height adjustment keeps
    /// to `height` (the drone's altitude band).
    pub fn for_drone(&self, py: Python<'_>, height: HeightParams) -> Self {
        Self { obj: self.obj.clone_ref(py), name: self.name.clone(), grid: self.grid, height }
    }

    /// Calls `plan` and reads the cells it returns.
    fn call(&self, py: Python<'_>, obs: &Observation<'_>, team: &TeamView) -> Result<Vec<(i64, i64)>, PlannerError> {
        let alive = Rc::new(StdCell::new(true));
        let o = PyObservation::new(obs, &self.height, alive.clone(), team.clone());
        let o = Py::new(py, o).map_err(|e| self.failed(traceback_last_line(py, &e)))?;
        let res = self.obj.bind(py).call_method1("plan", (o,));
        // The airspace borrowed by the observation ends with this call.
        alive.set(false);
        let v = res.map_err(|e| self.failed(traceback_last_line(py, &e)))?;
        let bad = |why: String| self.failed(format!("plan() must return a list of (i, j) cells: {why}"));
        let mut cells = Vec::new();
        for (k, item) in
            v.try_iter().map_err(|_| bad(format!("got {}", v.get_type().name().map(|n| n.to_string()).unwrap_or_default())))?.enumerate()
        {
            let item = item.map_err(|e| self.failed(traceback_last_line(py, &e)))?;
            let (i, j): (i64, i64) =
                item.extract().map_err(|_| bad(format!("item {k} is {}", item.repr().map(|r| r.to_string()).unwrap_or_default())))?;
            cells.push((i, j));
        }
        Ok(cells)
    }
}

impl Planner for PyPlanner {
    fn name(&self) -> &str {
        &self.name
    }

    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        self.plan_in_team(obs, &TeamView::alone())
    }
}

/// What a drone of a team is told of the others when it plans: which drone it is, how many fly,
/// and each other drone's last plan. A single mission is a team of one that is told nothing.
#[derive(Clone, Debug, Default)]
pub struct TeamView {
    /// This drone, counted from 0.
    pub drone: usize,
    /// Drones in the team.
    pub drones: usize,
    /// The other drones' last plans.
    pub others: Vec<OtherPlan>,
}

impl TeamView {
    /// A drone flying alone.
    pub fn alone() -> Self {
        Self { drone: 0, drones: 1, others: Vec::new() }
    }
}

/// Another drone's last plan: the cells it chose at its last decision epoch.
#[derive(Clone, Debug)]
pub struct OtherPlan {
    /// The drone, counted from 0.
    pub drone: usize,
    /// Mission time it planned at, seconds.
    pub time_s: f64,
    /// Where it was then.
    pub position: Point3,
    /// The cells of that plan, in flight order.
    pub cells: Vec<Cell>,
}

impl PyPlanner {
    /// Plans with `plan(observation)` where the observation also carries `team`.
    pub fn plan_in_team(&mut self, obs: &Observation<'_>, team: &TeamView) -> Result<Plan, PlannerError> {
        let t0 = Instant::now();
        let cells = Python::attach(|py| self.call(py, obs, team))?;
        let n = self.grid.n;
        let mut from = obs.position;
        let mut steps = Vec::with_capacity(cells.len());
        for (k, (i, j)) in cells.into_iter().enumerate() {
            if !(0..i64::from(u16::MAX)).contains(&i) || !(0..i64::from(u16::MAX)).contains(&j) {
                return Err(self.failed(format!("step {k}: cell ({i}, {j}) is outside the {n} x {n} grid")));
            }
            let cell = Cell::new(i as u16, j as u16);
            if cell.i >= n || cell.j >= n {
                // The mission loop refuses it as an InvalidStep (fallback epoch, reason named).
                steps.push(PlanStep { cell, waypoint: Point3::new(f64::NAN, f64::NAN, f64::NAN) });
                continue;
            }
            let wp = valid_position(obs.airspace, &self.grid, &self.height, cell, from.xy(), obs.time_s).ok_or_else(|| {
                self.failed(format!("step {k}: cell ({i}, {j}) has no valid position up to h_max (no-fly for the planner)"))
            })?;
            steps.push(PlanStep { cell, waypoint: wp });
            from = wp;
        }
        Ok(Plan { steps, stats: PlanStats { time_s: t0.elapsed().as_secs_f64(), ..PlanStats::default() } })
    }
}

/// The paper's waypoint in `cell`: the height adjustment's height, the valid lattice point
/// closest to `from` there (None when the cell is no-fly up to h_max).
pub(crate) fn valid_position(air: &dyn Airspace, grid: &Grid, hp: &HeightParams, cell: Cell, from: Point2, t_s: f64) -> Option<Point3> {
    let slot = adjust_height(air, grid, cell, hp, t_s)?;
    let best = slot.valid.iter().min_by(|a, b| distance_squared(a, &from).total_cmp(&distance_squared(b, &from)))?;
    Some(best.at_height(slot.height_m))
}

/// A user planner of the comparison: each mission flies its own `copy.deepcopy` of `obj`, so
/// no state leaks between missions and results do not depend on job order or `jobs`.
pub(crate) fn user_planner(obj: &Bound<'_, PyAny>, name: String) -> PyResult<UserPlanner> {
    check_planner(obj)?;
    let obj: Py<PyAny> = obj.clone().unbind();
    let label = name.clone();
    Ok(UserPlanner::new(label, move |setup: &MissionSetup| {
        Python::attach(|py| {
            let fail = |e: PyErr| PlannerError::Failed {
                planner: name.clone(),
                message: format!("copy.deepcopy: {}", traceback_last_line(py, &e)),
            };
            let copy = py.import("copy").map_err(fail)?.call_method1("deepcopy", (obj.bind(py),)).map_err(fail)?;
            let p = PyPlanner { obj: copy.unbind(), name: name.clone(), grid: *setup.grid(), height: setup.world().height_params() };
            Ok(Box::new(p) as Box<dyn Planner + Send>)
        })
    }))
}

/// What a Python planner sees at a decision epoch: time, pose, belief, visited cells, targets
/// remaining, unreachable cells, and the airspace (`is_free`) at this epoch's time. Valid
/// only during the `plan` call that received it (the airspace queries raise afterwards).
#[pyclass(module = "sarbox", name = "Observation", unsendable)]
pub struct PyObservation {
    /// Mission time, seconds.
    #[pyo3(get)]
    time_s: f64,
    position: Point3,
    grid: Grid,
    belief: Vec<f64>,
    visited: Vec<bool>,
    /// Targets of interest still to be found (at least 1 while the mission runs).
    #[pyo3(get)]
    targets_remaining: usize,
    unreachable: Vec<(u16, u16)>,
    height: HeightParams,
    /// The observation's airspace; only dereferenced while `alive` (during the plan call).
    airspace: *const (dyn Airspace + 'static),
    alive: Rc<StdCell<bool>>,
    team: TeamView,
}

impl PyObservation {
    fn new(obs: &Observation<'_>, height: &HeightParams, alive: Rc<StdCell<bool>>, team: TeamView) -> Self {
        // SAFETY (of later dereferences): the pointer is used only while `alive` is true, and
        // `PyPlanner::call` sets it false before `obs` (and the airspace it borrows) goes away.
        // The class is `unsendable`, so no other thread can reach it.
        let airspace: *const (dyn Airspace + '_) = obs.airspace;
        let airspace = unsafe { std::mem::transmute::<*const (dyn Airspace + '_), *const (dyn Airspace + 'static)>(airspace) };
        Self {
            time_s: obs.time_s,
            position: obs.position,
            grid: *obs.belief.grid(),
            belief: obs.belief.values().to_vec(),
            visited: obs.visited.to_vec(),
            targets_remaining: obs.targets_remaining,
            unreachable: obs.unreachable.iter().map(|c| (c.i, c.j)).collect(),
            height: height.clone(),
            airspace,
            alive,
            team,
        }
    }

    fn air(&self) -> PyResult<&dyn Airspace> {
        if !self.alive.get() {
            return Err(PyRuntimeError::new_err(
                "this observation's airspace is gone: is_free / valid_position only work during the plan() call",
            ));
        }
        // SAFETY: see `new`: alive means the borrowed airspace is still there.
        Ok(unsafe { &*self.airspace })
    }
}

#[pymethods]
impl PyObservation {
    /// The drone this observation is for, counted from 0 (0 in a single mission).
    #[getter]
    fn drone(&self) -> usize {
        self.team.drone
    }
    /// Drones in the team (1 in a single mission).
    #[getter]
    fn drones(&self) -> usize {
        self.team.drones
    }
    /// The other drones' last plans, one dict per drone that has planned: `drone` (from 0),
    /// `time_s` (when it planned), `position` (where it was then) and `cells` (the plan's
    /// cells, (i, j) in flight order; `visited` says which are flown). Empty when alone.
    #[getter]
    fn others<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items: Vec<Bound<'py, pyo3::types::PyDict>> = self
            .team
            .others
            .iter()
            .map(|o| {
                let d = pyo3::types::PyDict::new(py);
                d.set_item("drone", o.drone)?;
                d.set_item("time_s", o.time_s)?;
                d.set_item("position", (o.position.x, o.position.y, o.position.z))?;
                d.set_item("cells", o.cells.iter().map(|c| (c.i, c.j)).collect::<Vec<_>>())?;
                Ok(d)
            })
            .collect::<PyResult<_>>()?;
        PyList::new(py, items)
    }
    /// The drone's position (x east, y north, z up), metres.
    #[getter]
    fn position(&self) -> (f64, f64, f64) {
        (self.position.x, self.position.y, self.position.z)
    }
    /// The drone's cell (i, j): i = column (east), j = row (north).
    #[getter]
    fn cell(&self) -> Option<(u16, u16)> {
        self.grid.cell_of(self.position.xy()).map(|c| (c.i, c.j))
    }
    /// Cells per side (N).
    #[getter]
    fn grid_n(&self) -> u16 {
        self.grid.n
    }
    /// Map side, metres.
    #[getter]
    fn size_m(&self) -> f64 {
        self.grid.size_m
    }
    /// Cell side, metres.
    #[getter]
    fn cell_size_m(&self) -> f64 {
        self.grid.cell_size()
    }
    /// The belief (occupancy probability per cell) as an (N, N) float64 array: `belief[j, i]` is cell (i, j).
    #[getter]
    fn belief<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let bytes: Vec<u8> = self.belief.iter().flat_map(|v| v.to_ne_bytes()).collect();
        numpy_grid(py, &bytes, "float64", self.grid.n as usize)
    }
    /// Cells visited so far as an (N, N) bool array, indexed like `belief`.
    #[getter]
    fn visited<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let bytes: Vec<u8> = self.visited.iter().map(|v| u8::from(*v)).collect();
        numpy_grid(py, &bytes, "bool", self.grid.n as usize)
    }
    /// Cells the navigator found unreachable, as (i, j); plan around them.
    #[getter]
    fn unreachable<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, &self.unreachable)
    }
    /// True when a drone-sized ball at (x, y, z) touches no obstacle and no no-fly volume active now.
    fn is_free(&self, x: f64, y: f64, z: f64) -> PyResult<bool> {
        Ok(self.air()?.is_free(Point3::new(x, y, z), self.time_s))
    }
    /// The waypoint a plan step into cell (i, j) flies to (valid position closest to the drone), or None when no-fly.
    fn valid_position(&self, i: i64, j: i64) -> PyResult<Option<(f64, f64, f64)>> {
        let n = i64::from(self.grid.n);
        if !(0..n).contains(&i) || !(0..n).contains(&j) {
            return Ok(None);
        }
        let c = Cell::new(i as u16, j as u16);
        Ok(valid_position(self.air()?, &self.grid, &self.height, c, self.position.xy(), self.time_s).map(|p| (p.x, p.y, p.z)))
    }
    /// The cell holding (x, y), or None outside the map.
    fn cell_of(&self, x: f64, y: f64) -> Option<(u16, u16)> {
        self.grid.cell_of(Point2::new(x, y)).map(|c| (c.i, c.j))
    }
    /// The centre (x, y) of cell (i, j), metres.
    fn center(&self, i: u16, j: u16) -> (f64, f64) {
        let p = self.grid.center(Cell::new(i, j));
        (p.x, p.y)
    }
    fn __repr__(&self) -> String {
        format!(
            "Observation(t={:.1} s, position=({:.1}, {:.1}, {:.1}), {} target(s) remaining)",
            self.time_s, self.position.x, self.position.y, self.position.z, self.targets_remaining
        )
    }
}
