//! The step-wise sessions behind `sarbox.gym`: one decision epoch per `step(action)`.
//!
//! The mission loops (`Mission::run` in 3D, `World2d::run` in 2D) call the planner; a
//! Gymnasium agent instead calls `step`. To turn one into the other without changing the
//! loops, each episode runs on its own worker thread with an [`Agent`] planner: at every
//! decision epoch the agent sends the observation to the Python side and blocks until the
//! action arrives, then returns the one-step plan into the chosen neighbour. Everything
//! between two decisions (flight, referee, camera, belief update, COP) is the unchanged Rust
//! loop, so an episode is exactly a mission flown by that sequence of actions, and the same
//! seed and actions give the same episode.
//!
//! Actions are the paper's: 0 = West, 1 = South, 2 = East, 3 = North, into the neighbouring
//! cell's valid position (height adjustment, then the free lattice point closest to the drone;
//! the navigator flies there). An action into no cell (off the map, no-fly up to h_max, or a
//! cell the navigator found unreachable) keeps the drone where it is for that epoch: in 3D the
//! drone holds its position (at least one simulation step and the planning-cost clock's
//! charge pass), in 2D the epoch is spent without moving. `info["action_mask"]` tells which
//! actions move.
//!
//! Reward (the paper's, `planner/src/search_pomdp.rs`): R = R_target + alpha * R_token.
//! R_target = 1 per target newly found during the step (3D: first correct COP report of a
//! target, scored against the ground truth; 2D: detected on entering its cell); R_token = the
//! normalised belief of the entered cell, read at the decision, when that cell is entered for
//! the first time during the step (0 when it was visited before or not reached).

use crate::pyplanner::valid_position;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use sarbox_planner::{Cell, Grid, HeightParams, Move, Observation, Plan, PlanStep, Planner, PlannerError, Point3, SimRng};
use sarbox_sim::grid2d::{BeliefKind, Scenario2d, World2d};
use sarbox_sim::metrics::cop::CopMetrics;
use sarbox_sim::mission::{EndReason, Mission, MissionOptions, MissionSetup, MissionSink};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;
use std::time::Instant;

/// From the Python side to the episode's thread.
enum ToWorker {
    Act(usize),
}

/// The state at a decision (or at the end).
#[derive(Clone, Debug, Default)]
struct Snap {
    t_s: f64,
    position: [f64; 3],
    yaw_rad: f64,
    belief: Vec<f64>,
    visited: Vec<bool>,
    mask: [bool; 4],
    targets_remaining: usize,
    found: usize,
    reported: usize,
    epochs: usize,
    cop: Option<CopMetrics>,
}

/// From the episode's thread to the Python side.
enum FromWorker {
    Decision { snap: Snap, reward: f64, rust_s: f64 },
    End { snap: Snap, reward: f64, terminated: bool, reason: String, cop_json: String, rust_s: f64 },
    Failed(String),
}

/// What the agent planner, the sink and the worker loop share on the episode's thread.
#[derive(Default)]
struct Shared {
    started: bool,
    abort: bool,
    yaw_rad: f64,
    found: usize,
    reported: usize,
    epochs: usize,
    cop: Option<CopMetrics>,
    cop_dirty: bool,
    /// Visited cells as the mission marks them (start cell, every cell the drone is over after a step).
    visited: Vec<bool>,
    chosen: Option<Cell>,
    entered: bool,
    token_pending: f64,
    found_at_decision: usize,
    position: [f64; 3],
    /// The waypoint of the last action (2D: where the drone is once the step is flown).
    chosen_wp: Option<[f64; 3]>,
    rust_t0: Option<Instant>,
}

impl Shared {
    /// Reward of the last action, now that its step is over.
    fn reward(&self, alpha: f64) -> f64 {
        if !self.started {
            return 0.0;
        }
        let target = self.found.saturating_sub(self.found_at_decision) as f64;
        target + if self.entered { alpha * self.token_pending } else { 0.0 }
    }
    fn rust_s(&self) -> f64 {
        self.rust_t0.map_or(0.0, |t| t.elapsed().as_secs_f64())
    }
}

/// The normalised belief the POMDP's token reads (Shrinking's rule: with no mass left, every
/// unvisited cell equally likely).
fn p_norm(belief: &[f64], visited: &[bool]) -> Vec<f64> {
    let mass: f64 = belief.iter().sum();
    if mass > 0.0 {
        return belief.iter().map(|b| b / mass).collect();
    }
    let free = visited.iter().filter(|v| !**v).count();
    if free == 0 {
        return vec![1.0 / belief.len().max(1) as f64; belief.len()];
    }
    visited.iter().map(|v| if *v { 0.0 } else { 1.0 / free as f64 }).collect()
}

/// The planner that asks the Python side: one decision epoch per action.
struct Agent {
    shared: Rc<RefCell<Shared>>,
    rx: Receiver<ToWorker>,
    tx: Sender<FromWorker>,
    grid: Grid,
    height: HeightParams,
    alpha: f64,
    /// 2D: the world whose cells and waypoints are legal (None = 3D: ask the airspace).
    world2d: Option<Arc<World2d>>,
}

impl Planner for Agent {
    fn name(&self) -> &str {
        "agent"
    }

    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let grid = self.grid;
        let here = grid.cell_of(obs.position.xy());
        // The four moves' cells and waypoints.
        let mut targets: [Option<(Cell, Point3)>; 4] = [None; 4];
        if let Some(here) = here {
            for (a, m) in Move::ALL.iter().enumerate() {
                let Some(c) = grid.step(here, *m) else { continue };
                if obs.unreachable.contains(&c) {
                    continue;
                }
                targets[a] = match &self.world2d {
                    Some(w) => (w.is_legal(c)).then(|| w.cell_airspace().waypoint(c, obs.position.xy())).flatten().map(|p| (c, p)),
                    None => valid_position(obs.airspace, &grid, &self.height, c, obs.position.xy(), obs.time_s).map(|p| (c, p)),
                };
            }
        }
        let norm = p_norm(obs.belief.values(), obs.visited);
        let (reward, rust_s, snap) = {
            let mut s = self.shared.borrow_mut();
            if self.world2d.is_some() {
                // 2D: only entered cells are visited.
                s.entered = s.chosen.is_some_and(|c| obs.visited[grid.index(c)]);
            }
            let reward = s.reward(self.alpha);
            s.started = true;
            s.epochs += 1;
            let snap = Snap {
                t_s: obs.time_s,
                position: [obs.position.x, obs.position.y, obs.position.z],
                yaw_rad: s.yaw_rad,
                belief: obs.belief.values().to_vec(),
                visited: obs.visited.to_vec(),
                mask: targets.map(|t| t.is_some()),
                targets_remaining: obs.targets_remaining,
                found: s.found,
                reported: s.reported,
                epochs: s.epochs - 1,
                cop: s.cop.clone(),
            };
            (reward, s.rust_s(), snap)
        };
        let closed = || PlannerError::Failed { planner: "agent".into(), message: "the environment was closed".into() };
        if self.tx.send(FromWorker::Decision { snap, reward, rust_s }).is_err() {
            self.shared.borrow_mut().abort = true;
            return Err(closed());
        }
        let Ok(ToWorker::Act(a)) = self.rx.recv() else {
            self.shared.borrow_mut().abort = true;
            return Err(closed());
        };
        let mut s = self.shared.borrow_mut();
        s.rust_t0 = Some(Instant::now());
        s.found_at_decision = s.found;
        s.entered = false;
        let step = match targets.get(a).copied().flatten() {
            Some((cell, waypoint)) => {
                s.chosen = Some(cell);
                s.chosen_wp = Some([waypoint.x, waypoint.y, waypoint.z]);
                s.token_pending = if obs.visited[grid.index(cell)] { 0.0 } else { norm[grid.index(cell)] };
                PlanStep { cell, waypoint }
            }
            None => {
                s.chosen = None;
                s.chosen_wp = None;
                s.token_pending = 0.0;
                match (&self.world2d, here) {
                    // 3D: hold the position (a zero-length leg).
                    (None, Some(c)) => PlanStep { cell: c, waypoint: obs.position },
                    // 2D: a step the run refuses (the drone does not move; the epoch is spent).
                    _ => PlanStep { cell: Cell::new(grid.n, grid.n), waypoint: obs.position },
                }
            }
        };
        Ok(Plan { steps: vec![step], stats: Default::default() })
    }
}

/// Tracks what the agent's reward and observation need as the 3D mission flies.
struct Sink3d {
    shared: Rc<RefCell<Shared>>,
    grid: Grid,
}

impl Sink3d {
    fn read(&self, m: &Mission<'_>) {
        let mut s = self.shared.borrow_mut();
        let p = m.position();
        s.position = [p.x, p.y, p.z];
        s.yaw_rad = m.yaw_rad();
        if let Some(c) = self.grid.cell_of(p.xy()) {
            let k = self.grid.index(c);
            if k < s.visited.len() {
                s.visited[k] = true;
            }
            if s.chosen == Some(c) {
                s.entered = true;
            }
        }
        if s.cop_dirty || s.cop.is_none() {
            // Only after a step with new reports: the metrics do not change otherwise.
            let cop = m.cop_metrics();
            s.found = cop.found;
            s.reported = m.reported();
            s.cop = Some(cop);
            s.cop_dirty = false;
        }
    }
}

impl MissionSink for Sink3d {
    fn reports(&mut self, _reports: &[sarbox_sim::worldmodel::ModelReport]) {
        self.shared.borrow_mut().cop_dirty = true;
    }
    fn step(&mut self, m: &Mission<'_>) {
        self.read(m);
    }
}

fn worker3d(setup: Arc<MissionSetup>, opts: MissionOptions, alpha: f64, rx: Receiver<ToWorker>, tx: Sender<FromWorker>) {
    let grid = *setup.grid();
    let shared = Rc::new(RefCell::new(Shared { visited: vec![false; grid.len()], rust_t0: Some(Instant::now()), ..Shared::default() }));
    let mut agent = Agent { shared: shared.clone(), rx, tx: tx.clone(), grid, height: setup.world().height_params(), alpha, world2d: None };
    let mut sink = Sink3d { shared: shared.clone(), grid };
    let mut mission = match setup.start(&mut agent, &opts) {
        Ok(m) => m,
        Err(e) => {
            let _ = tx.send(FromWorker::Failed(e.to_string()));
            return;
        }
    };
    sink.read(&mission);
    loop {
        if shared.borrow().abort {
            return;
        }
        if let Some(end) = mission.step(&mut sink) {
            sink.read(&mission);
            let s = shared.borrow();
            let cop = mission.cop_metrics();
            let p = mission.position();
            let snap = Snap {
                t_s: mission.time_s(),
                position: [p.x, p.y, p.z],
                yaw_rad: mission.yaw_rad(),
                belief: mission.belief().values().to_vec(),
                visited: s.visited.clone(),
                mask: [false; 4],
                targets_remaining: mission.expected_targets().saturating_sub(mission.reported()),
                found: cop.found,
                reported: mission.reported(),
                epochs: mission.epochs(),
                cop: Some(cop.clone()),
            };
            let _ = tx.send(FromWorker::End {
                reward: s.reward(alpha),
                terminated: end == EndReason::AllReported,
                reason: match end {
                    EndReason::AllReported => "all_reported".into(),
                    EndReason::TimeLimit => "time_limit".into(),
                },
                cop_json: serde_json::to_string(&cop).unwrap_or_default(),
                rust_s: s.rust_s(),
                snap,
            });
            return;
        }
    }
}

fn worker2d(world: Arc<World2d>, seed: u64, alpha: f64, rx: Receiver<ToWorker>, tx: Sender<FromWorker>) {
    let sc = world.scenario();
    let grid = sc.grid;
    let shared = Rc::new(RefCell::new(Shared { rust_t0: Some(Instant::now()), ..Shared::default() }));
    let mut agent =
        Agent { shared: shared.clone(), rx, tx: tx.clone(), grid, height: sc.height.clone(), alpha, world2d: Some(world.clone()) };
    // Found targets: the planner is told how many remain; track them through a wrapper.
    let mut counting = Counting2d { agent: &mut agent, targets: sc.targets };
    let run = world.run(&mut counting, seed);
    let mut s = shared.borrow_mut();
    if s.abort {
        return;
    }
    s.found = run.targets_found;
    s.entered = s.chosen.is_some_and(|c| run.trajectory.last() == Some(&c));
    let mut visited = vec![false; grid.len()];
    for c in &run.trajectory {
        visited[grid.index(*c)] = true;
    }
    let pos = match (s.entered, s.chosen_wp) {
        (true, Some(p)) => p,
        _ => s.position,
    };
    let snap = Snap {
        t_s: run.distance_m / sarbox_sim::grid2d::NOMINAL_SPEED_MPS,
        position: pos,
        yaw_rad: 0.0,
        belief: run.final_belief.values().to_vec(),
        visited,
        mask: [false; 4],
        targets_remaining: sc.targets - run.targets_found,
        found: run.targets_found,
        reported: run.targets_found,
        epochs: run.epochs as usize,
        cop: None,
    };
    let reason = match &run.end {
        sarbox_sim::grid2d::EndReason::AllFound => "all_found".to_string(),
        sarbox_sim::grid2d::EndReason::EpochLimit => "epoch_limit".to_string(),
        other => format!("{other:?}"),
    };
    let _ = tx.send(FromWorker::End {
        reward: s.reward(alpha),
        terminated: run.found_all,
        reason,
        cop_json: String::new(),
        rust_s: s.rust_s(),
        snap,
    });
}

/// Wraps the agent in 2D to keep `found` (targets - remaining) and the position up to date.
struct Counting2d<'a> {
    agent: &'a mut Agent,
    targets: usize,
}

impl Planner for Counting2d<'_> {
    fn name(&self) -> &str {
        "agent"
    }
    fn plan(&mut self, obs: &Observation<'_>, rng: &mut SimRng) -> Result<Plan, PlannerError> {
        {
            let mut s = self.agent.shared.borrow_mut();
            s.found = self.targets.saturating_sub(obs.targets_remaining);
            s.reported = s.found;
            s.position = [obs.position.x, obs.position.y, obs.position.z];
        }
        self.agent.plan(obs, rng)
    }
}

/// One running episode: its thread and channels.
struct Episode {
    tx: Sender<ToWorker>,
    rx: Receiver<FromWorker>,
    handle: Option<JoinHandle<()>>,
}

impl Drop for Episode {
    fn drop(&mut self) {
        // Dropping the sender makes the waiting agent fail; the worker then stops at its next step.
        let (dead, _) = channel();
        self.tx = dead;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// The common driver of both sessions.
struct Driver {
    episode: Option<Episode>,
    done: bool,
    last_rust_s: f64,
    grid_n: u16,
    size_m: f64,
}

impl Driver {
    fn start(
        &mut self,
        py: Python<'_>,
        spawn: impl FnOnce(Receiver<ToWorker>, Sender<FromWorker>) + Send + 'static,
    ) -> PyResult<FromWorker> {
        self.episode = None;
        let (to_tx, to_rx) = channel();
        let (from_tx, from_rx) = channel();
        let handle = std::thread::Builder::new()
            .name("sarbox-episode".into())
            .spawn(move || spawn(to_rx, from_tx))
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the episode thread: {e}")))?;
        self.episode = Some(Episode { tx: to_tx, rx: from_rx, handle: Some(handle) });
        self.done = false;
        self.receive(py)
    }

    fn receive(&mut self, py: Python<'_>) -> PyResult<FromWorker> {
        let ep = self.episode.take().ok_or_else(|| PyRuntimeError::new_err("call reset() first"))?;
        // Wait without the GIL (other Python threads run meanwhile).
        let (ep, msg) = py.detach(move || {
            let msg = ep.rx.recv();
            (ep, msg)
        });
        self.episode = Some(ep);
        match msg {
            Ok(FromWorker::Failed(e)) => {
                self.done = true;
                Err(PyRuntimeError::new_err(e))
            }
            Ok(m) => Ok(m),
            Err(_) => {
                self.done = true;
                Err(PyRuntimeError::new_err("the episode's mission thread stopped unexpectedly (a bug: please report the world and seed)"))
            }
        }
    }

    fn act(&mut self, py: Python<'_>, action: i64) -> PyResult<FromWorker> {
        if self.done {
            return Err(PyRuntimeError::new_err("the episode is over: call reset()"));
        }
        if !(0..4).contains(&action) {
            return Err(PyValueError::new_err(format!("action must be 0 (W), 1 (S), 2 (E) or 3 (N); got {action}")));
        }
        let ep = self.episode.as_ref().ok_or_else(|| PyRuntimeError::new_err("call reset() first"))?;
        if ep.tx.send(ToWorker::Act(action as usize)).is_err() {
            self.done = true;
            return Err(PyRuntimeError::new_err("the episode's mission thread stopped unexpectedly"));
        }
        self.receive(py)
    }

    /// (obs parts, reward, terminated, truncated, info) for Python.
    fn convert<'py>(&mut self, py: Python<'py>, msg: FromWorker) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let (snap, reward, terminated, truncated, info, rust_s) = match msg {
            FromWorker::Decision { snap, reward, rust_s } => {
                let info = PyDict::new(py);
                (snap, reward, false, false, info, rust_s)
            }
            FromWorker::End { snap, reward, terminated, reason, cop_json, rust_s } => {
                self.done = true;
                self.episode = None;
                let info = PyDict::new(py);
                info.set_item("end", reason)?;
                if !cop_json.is_empty() {
                    info.set_item("cop_json", cop_json)?;
                }
                (snap, reward, terminated, !terminated, info, rust_s)
            }
            FromWorker::Failed(e) => return Err(PyRuntimeError::new_err(e)),
        };
        self.last_rust_s = rust_s;
        let n = self.grid_n as usize;
        debug_assert_eq!(snap.belief.len(), n * n);
        let belief: Vec<u8> = snap.belief.iter().flat_map(|v| (*v as f32).to_ne_bytes()).collect();
        let visited: Vec<u8> = snap.visited.iter().map(|v| u8::from(*v)).collect();
        info.set_item("time_s", snap.t_s)?;
        info.set_item("epochs", snap.epochs)?;
        info.set_item("found", snap.found)?;
        info.set_item("reported", snap.reported)?;
        info.set_item("targets_remaining", snap.targets_remaining)?;
        info.set_item("action_mask", snap.mask.to_vec())?;
        // The drone's cell from the exact position (the float32 pose can round across a cell edge).
        let cs = self.size_m / f64::from(self.grid_n);
        let cell = |v: f64| ((v / cs).floor().max(0.0) as u16).min(self.grid_n.saturating_sub(1));
        info.set_item("cell", (cell(snap.position[0]), cell(snap.position[1])))?;
        if let Some(c) = &snap.cop {
            info.set_item("completeness", c.completeness)?;
            info.set_item("accuracy", c.accuracy)?;
            info.set_item("latency_mean_s", c.latency_mean_s)?;
            info.set_item("found_share", c.found_share)?;
            info.set_item("reports", c.reports)?;
        }
        let pose = (snap.position[0], snap.position[1], snap.position[2], snap.yaw_rad);
        (PyBytes::new(py, &belief), PyBytes::new(py, &visited), pose, reward, terminated, truncated, info).into_pyobject(py)
    }
}

/// The 3D session behind `sarbox/Search-v0`: a world set up once, one mission per episode.
#[pyclass(module = "sarbox", name = "Session3d", unsendable)]
pub struct Session3d {
    setup: Arc<MissionSetup>,
    alpha: f64,
    driver: Driver,
}

#[pymethods]
impl Session3d {
    /// Sets `world` up (validated, the start checked); `time_limit_s` and `planning_cost`
    /// override the world's; `alpha` defaults to the world planner's token weight.
    #[new]
    #[pyo3(signature = (world, time_limit_s = None, alpha = None, planning_cost = None))]
    fn new(world: &Bound<'_, PyAny>, time_limit_s: Option<f64>, alpha: Option<f64>, planning_cost: Option<String>) -> PyResult<Self> {
        let py = world.py();
        let (mut w, _) = crate::world_arg(world)?;
        if let Some(t) = time_limit_s {
            w.mission.time_limit_s = t;
        }
        if let Some(c) = planning_cost {
            w.mission.planning_cost =
                sarbox_sim::mission::PlanningCost::parse(&c).map_err(|e| PyValueError::new_err(format!("planning_cost: {e}")))?;
            w.mission.planning_latency_s = None;
        }
        let alpha = alpha.unwrap_or(w.planner_config().alpha);
        if !alpha.is_finite() {
            return Err(PyValueError::new_err("alpha must be finite"));
        }
        w.validate().map_err(|e| crate::world_err(py, &e))?;
        let setup = py.detach(|| MissionSetup::new(&w)).map_err(|e| crate::mission_err(py, &e))?;
        if let Some(why) = setup.start_is_boxed_in() {
            return Err(crate::MissionError::new_err(format!("world `{}`: the drone cannot leave its start: {why}", w.name)));
        }
        let (grid_n, size_m) = (setup.grid().n, setup.grid().size_m);
        Ok(Self { setup: Arc::new(setup), alpha, driver: Driver { episode: None, done: true, last_rust_s: 0.0, grid_n, size_m } })
    }

    /// Starts an episode with `seed`; returns (belief f32 bytes, visited u8 bytes, pose, reward, terminated, truncated, info).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let (setup, alpha) = (self.setup.clone(), self.alpha);
        let opts = MissionOptions { seed, ..MissionOptions::default() };
        let msg = self.driver.start(py, move |rx, tx| worker3d(setup, opts, alpha, rx, tx))?;
        self.driver.convert(py, msg)
    }

    /// Takes action 0..4 (W, S, E, N); returns what `reset` returns, after the step.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let msg = self.driver.act(py, action)?;
        self.driver.convert(py, msg)
    }

    /// Ends the running episode (if any).
    fn close(&mut self) {
        self.driver.episode = None;
        self.driver.done = true;
    }

    /// Wall seconds the Rust mission loop spent on the last step (for the overhead benchmark).
    #[getter]
    fn last_rust_s(&self) -> f64 {
        self.driver.last_rust_s
    }
    /// Cells per side.
    #[getter]
    fn grid_n(&self) -> u16 {
        self.driver.grid_n
    }
    /// Map side, metres.
    #[getter]
    fn size_m(&self) -> f64 {
        self.setup.grid().size_m
    }
    /// Highest flight height of the height adjustment, metres.
    #[getter]
    fn h_max_m(&self) -> f64 {
        self.setup.world().height_params().h_max_m
    }
    /// Mission time limit, seconds.
    #[getter]
    fn time_limit_s(&self) -> f64 {
        self.setup.world().mission.time_limit_s
    }
    /// Token weight alpha of the reward.
    #[getter]
    fn alpha(&self) -> f64 {
        self.alpha
    }
    /// Targets the mission looks for.
    #[getter]
    fn expected_targets(&self) -> usize {
        self.setup.world().targets().count()
    }
    /// The world's name.
    #[getter]
    fn world_name(&self) -> String {
        self.setup.world().name.clone()
    }
}

/// The 2D session behind `sarbox/Search2D-v0`: the paper's surrogate scenario.
#[pyclass(module = "sarbox", name = "Session2d", unsendable)]
pub struct Session2d {
    world: Arc<World2d>,
    alpha: f64,
    driver: Driver,
}

#[pymethods]
impl Session2d {
    /// The paper's 2D scenario with prior `belief` (uniform, one_peak, three_peaks), `targets`
    /// hidden targets and an `epoch_limit`; `alpha` defaults to the planner's default token weight.
    #[new]
    #[pyo3(signature = (belief = "one_peak", targets = 1, epoch_limit = 100, alpha = None, p_detect = 1.0))]
    fn new(belief: &str, targets: usize, epoch_limit: u32, alpha: Option<f64>, p_detect: f64) -> PyResult<Self> {
        let kind = BeliefKind::from_name(belief)
            .ok_or_else(|| PyValueError::new_err(format!("unknown belief {belief:?}; expected uniform, one_peak or three_peaks")))?;
        let mut sc = Scenario2d::paper(kind);
        sc.targets = targets;
        sc.epoch_limit = epoch_limit;
        sc.p_detect = p_detect;
        let world = World2d::new(&sc).map_err(|e| crate::planner_err(&e))?;
        let alpha = alpha.unwrap_or(sarbox_planner::PlannerConfig::default().alpha);
        if !alpha.is_finite() {
            return Err(PyValueError::new_err("alpha must be finite"));
        }
        let (grid_n, size_m) = (sc.grid.n, sc.grid.size_m);
        Ok(Self { world: Arc::new(world), alpha, driver: Driver { episode: None, done: true, last_rust_s: 0.0, grid_n, size_m } })
    }

    /// Starts an episode with `seed` (it places the hidden targets); returns as `Session3d.reset`.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let (world, alpha) = (self.world.clone(), self.alpha);
        let msg = self.driver.start(py, move |rx, tx| worker2d(world, seed, alpha, rx, tx))?;
        self.driver.convert(py, msg)
    }

    /// Takes action 0..4 (W, S, E, N).
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let msg = self.driver.act(py, action)?;
        self.driver.convert(py, msg)
    }

    /// Ends the running episode (if any).
    fn close(&mut self) {
        self.driver.episode = None;
        self.driver.done = true;
    }

    /// Wall seconds the Rust loop spent on the last step.
    #[getter]
    fn last_rust_s(&self) -> f64 {
        self.driver.last_rust_s
    }
    /// Cells per side.
    #[getter]
    fn grid_n(&self) -> u16 {
        self.driver.grid_n
    }
    /// Map side, metres.
    #[getter]
    fn size_m(&self) -> f64 {
        self.world.scenario().grid.size_m
    }
    /// Highest flight height, metres.
    #[getter]
    fn h_max_m(&self) -> f64 {
        self.world.scenario().height.h_max_m
    }
    /// The decision-epoch limit.
    #[getter]
    fn epoch_limit(&self) -> u32 {
        self.world.scenario().epoch_limit
    }
    /// Token weight alpha of the reward.
    #[getter]
    fn alpha(&self) -> f64 {
        self.alpha
    }
    /// Hidden targets per episode.
    #[getter]
    fn expected_targets(&self) -> usize {
        self.world.scenario().targets
    }
}
