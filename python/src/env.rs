//! The step-wise sessions behind `sarbox.gym`: one decision epoch per `step(action)`.
//!
//! Each session owns its mission between calls and drives it directly: `reset` starts the
//! mission and advances it to its first decision epoch; `step(action)` submits the one-step
//! plan into the chosen neighbour and advances to the next decision (or the end). Everything
//! between two decisions (flight, referee, camera, belief update, COP) is the mission loop the
//! CLI flies, so an episode is exactly a mission flown by that sequence of actions, and the
//! same seed and actions give the same episode.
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
use sarbox_planner::{Cell, Grid, HeightParams, Move, Observation, Plan, PlanStep, Point3};
use sarbox_sim::grid2d::{Advance2d, BeliefKind, EndReason as EndReason2d, Mission2d, Scenario2d, World2d};
use sarbox_sim::metrics::cop::CopMetrics;
use sarbox_sim::mission::{Advance, EndReason, Mission, MissionOptions, MissionSetup, MissionSink};
use std::sync::Arc;
use std::time::Instant;

/// The state at a decision (or at the end), as the Python side receives it.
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

/// What a step (or a reset) comes to.
enum Outcome {
    /// The next decision epoch.
    Decision { snap: Snap, reward: f64 },
    /// The episode is over; `reason` is one of the documented end strings.
    End { snap: Snap, reward: f64, terminated: bool, reason: &'static str, cop_json: String },
}

/// The agent's reward bookkeeping between two decisions.
#[derive(Clone, Debug, Default)]
struct Reward {
    /// False before the first decision (whose reward is 0).
    started: bool,
    /// Targets found by the time of the last decision.
    found_at_decision: usize,
    /// The cell the last action chose, if it moves.
    chosen: Option<Cell>,
    /// The chosen cell was entered during the step.
    entered: bool,
    /// Its normalised belief at the decision when it had not been visited (else 0).
    token: f64,
    /// Decisions so far.
    decisions: usize,
}

impl Reward {
    /// Reward of the last action, now that its step is over, with `found` targets found.
    fn value(&self, alpha: f64, found: usize) -> f64 {
        if !self.started {
            return 0.0;
        }
        let target = found.saturating_sub(self.found_at_decision) as f64;
        target + if self.entered { alpha * self.token } else { 0.0 }
    }
    /// Records an action into `chosen` (None: it moves nowhere) taken with `found` targets found.
    fn act(&mut self, chosen: Option<Cell>, token: f64, found: usize) {
        self.found_at_decision = found;
        self.entered = false;
        self.chosen = chosen;
        self.token = if chosen.is_some() { token } else { 0.0 };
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

/// The four moves' cells and waypoints at a decision (None: the move goes into no cell).
fn move_targets(grid: &Grid, obs: &Observation<'_>, legal: impl Fn(Cell) -> Option<Point3>) -> [Option<(Cell, Point3)>; 4] {
    let mut targets = [None; 4];
    if let Some(here) = grid.cell_of(obs.position.xy()) {
        for (a, m) in Move::ALL.iter().enumerate() {
            let Some(c) = grid.step(here, *m) else { continue };
            if obs.unreachable.contains(&c) {
                continue;
            }
            targets[a] = legal(c).map(|p| (c, p));
        }
    }
    targets
}

/// Checks an action id: 0 (W), 1 (S), 2 (E) or 3 (N).
fn action_index(action: i64) -> PyResult<usize> {
    if (0..4).contains(&action) {
        Ok(action as usize)
    } else {
        Err(PyValueError::new_err(format!("action must be 0 (W), 1 (S), 2 (E) or 3 (N); got {action}")))
    }
}

/// Follows the 3D mission for the reward: the cell under the drone after each step (was the
/// chosen cell entered?) and, after steps with new reports, the COP.
struct Tracker3d {
    grid: Grid,
    yaw_rad: f64,
    reward: Reward,
    found: usize,
    reported: usize,
    cop: Option<CopMetrics>,
    cop_dirty: bool,
}

impl Tracker3d {
    fn read(&mut self, m: &Mission<'_>) {
        self.yaw_rad = m.yaw_rad();
        if let Some(c) = self.grid.cell_of(m.position().xy())
            && self.reward.chosen == Some(c)
        {
            self.reward.entered = true;
        }
        if self.cop_dirty || self.cop.is_none() {
            // Only after a step with new reports: the metrics do not change otherwise.
            let cop = m.cop_metrics();
            self.found = cop.found;
            self.reported = m.reported();
            self.cop = Some(cop);
            self.cop_dirty = false;
        }
    }
}

impl MissionSink for Tracker3d {
    fn reports(&mut self, _reports: &[sarbox_sim::worldmodel::ModelReport]) {
        self.cop_dirty = true;
    }
    fn step(&mut self, m: &Mission<'_>) {
        self.read(m);
    }
}

/// A running 3D episode: the mission and the agent's bookkeeping.
struct Episode3d {
    mission: Mission<'static>,
    tracker: Tracker3d,
    height: HeightParams,
    alpha: f64,
}

impl Episode3d {
    /// Flies until the next decision epoch or the end.
    fn drive(&mut self) -> Outcome {
        loop {
            let alpha = self.alpha;
            match self.mission.advance(&mut self.tracker) {
                Advance::Flying => continue,
                Advance::Decide(d) => {
                    let t = &mut self.tracker;
                    let obs = &d.observation;
                    let grid = t.grid;
                    let targets =
                        move_targets(&grid, obs, |c| valid_position(obs.airspace, &grid, &self.height, c, obs.position.xy(), obs.time_s));
                    let reward = t.reward.value(alpha, t.found);
                    t.reward.started = true;
                    t.reward.decisions += 1;
                    let snap = Snap {
                        t_s: obs.time_s,
                        position: [obs.position.x, obs.position.y, obs.position.z],
                        yaw_rad: t.yaw_rad,
                        belief: obs.belief.values().to_vec(),
                        visited: obs.visited.to_vec(),
                        mask: targets.map(|t| t.is_some()),
                        targets_remaining: obs.targets_remaining,
                        found: t.found,
                        reported: t.reported,
                        epochs: t.reward.decisions - 1,
                        cop: t.cop.clone(),
                    };
                    return Outcome::Decision { snap, reward };
                }
                Advance::Ended(end) => {
                    let m = &self.mission;
                    self.tracker.read(m);
                    let cop = m.cop_metrics();
                    let p = m.position();
                    let snap = Snap {
                        t_s: m.time_s(),
                        position: [p.x, p.y, p.z],
                        yaw_rad: m.yaw_rad(),
                        belief: m.belief().values().to_vec(),
                        visited: m.visited().to_vec(),
                        mask: [false; 4],
                        targets_remaining: m.expected_targets().saturating_sub(m.reported()),
                        found: cop.found,
                        reported: m.reported(),
                        epochs: m.epochs(),
                        cop: Some(cop.clone()),
                    };
                    return Outcome::End {
                        reward: self.tracker.reward.value(alpha, self.tracker.found),
                        terminated: end == EndReason::AllReported,
                        reason: end.name(),
                        cop_json: serde_json::to_string(&cop).unwrap_or_default(),
                        snap,
                    };
                }
            }
        }
    }

    /// Submits the move `action` of the pending decision: the one-step plan into that
    /// neighbour's valid position, or a zero-length leg (hold) when it moves into no cell.
    fn act(&mut self, action: usize) -> PyResult<()> {
        let Advance::Decide(d) = self.mission.advance(&mut self.tracker) else {
            return Err(PyRuntimeError::new_err("the episode is over: call reset()"));
        };
        let obs = &d.observation;
        let grid = self.tracker.grid;
        let height = &self.height;
        let targets = move_targets(&grid, obs, |c| valid_position(obs.airspace, &grid, height, c, obs.position.xy(), obs.time_s));
        let norm = p_norm(obs.belief.values(), obs.visited);
        let step = match targets[action] {
            Some((cell, waypoint)) => {
                let token = if obs.visited[grid.index(cell)] { 0.0 } else { norm[grid.index(cell)] };
                self.tracker.reward.act(Some(cell), token, self.tracker.found);
                Some(PlanStep { cell, waypoint })
            }
            None => {
                self.tracker.reward.act(None, 0.0, self.tracker.found);
                // Hold the position: a zero-length leg in the drone's cell.
                grid.cell_of(obs.position.xy()).map(|cell| PlanStep { cell, waypoint: obs.position })
            }
        };
        let plan = Plan { steps: step.into_iter().collect(), stats: Default::default() };
        self.mission.submit(Ok(plan)).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}

/// A running 2D episode: the run and the agent's bookkeeping.
struct Episode2d {
    mission: Mission2d<'static>,
    reward: Reward,
    alpha: f64,
}

impl Episode2d {
    /// The four moves' cells and waypoints of the 2D world at a decision.
    fn targets(world: &World2d, obs: &Observation<'_>) -> [Option<(Cell, Point3)>; 4] {
        let grid = world.scenario().grid;
        move_targets(&grid, obs, |c| world.is_legal(c).then(|| world.cell_airspace().waypoint(c, obs.position.xy())).flatten())
    }

    /// Runs to the next decision epoch or the end.
    fn drive(&mut self, world: &World2d) -> Outcome {
        let grid = world.scenario().grid;
        let total = self.mission.target_count();
        let found = self.mission.targets_found();
        match self.mission.advance() {
            Advance2d::Decide(d) => {
                let obs = &d.observation;
                let r = &mut self.reward;
                // 2D: only entered cells are visited.
                r.entered = r.chosen.is_some_and(|c| obs.visited[grid.index(c)]);
                let reward = r.value(self.alpha, found);
                r.started = true;
                r.decisions += 1;
                let snap = Snap {
                    t_s: obs.time_s,
                    position: [obs.position.x, obs.position.y, obs.position.z],
                    yaw_rad: 0.0,
                    belief: obs.belief.values().to_vec(),
                    visited: obs.visited.to_vec(),
                    mask: Self::targets(world, obs).map(|t| t.is_some()),
                    targets_remaining: obs.targets_remaining,
                    found,
                    reported: found,
                    epochs: r.decisions - 1,
                    cop: None,
                };
                Outcome::Decision { snap, reward }
            }
            Advance2d::Ended(end) => {
                let reason = match end {
                    EndReason2d::AllFound => "all_found",
                    EndReason2d::EpochLimit => "epoch_limit",
                    EndReason2d::PlannerFailed(_) => "planner_failed",
                    EndReason2d::EmptyPlan => "empty_plan",
                };
                let m = &self.mission;
                let r = &mut self.reward;
                r.entered = r.chosen.is_some_and(|c| m.cell() == c);
                let p = m.position();
                let snap = Snap {
                    t_s: m.distance_m() / sarbox_sim::grid2d::NOMINAL_SPEED_MPS,
                    position: [p.x, p.y, p.z],
                    yaw_rad: 0.0,
                    belief: m.belief().values().to_vec(),
                    visited: m.visited().to_vec(),
                    mask: [false; 4],
                    targets_remaining: total - found,
                    found,
                    reported: found,
                    epochs: m.epochs() as usize,
                    cop: None,
                };
                Outcome::End { reward: r.value(self.alpha, found), terminated: found == total, reason, cop_json: String::new(), snap }
            }
        }
    }

    /// Submits the move `action` of the pending decision (a move into no cell spends the epoch).
    fn act(&mut self, world: &World2d, action: usize) -> PyResult<()> {
        let grid = world.scenario().grid;
        let found = self.mission.targets_found();
        let Advance2d::Decide(d) = self.mission.advance() else {
            return Err(PyRuntimeError::new_err("the episode is over: call reset()"));
        };
        let obs = &d.observation;
        let norm = p_norm(obs.belief.values(), obs.visited);
        let step = Self::targets(world, obs)[action].map(|(cell, waypoint)| {
            let token = if obs.visited[grid.index(cell)] { 0.0 } else { norm[grid.index(cell)] };
            (PlanStep { cell, waypoint }, token)
        });
        let res = match step {
            Some((step, token)) => {
                self.reward.act(Some(step.cell), token, found);
                self.mission.submit(Ok(Plan { steps: vec![step], stats: Default::default() }))
            }
            None => {
                self.reward.act(None, 0.0, found);
                self.mission.hold()
            }
        };
        res.map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}

/// The Python-facing tuple of an outcome: (belief f32 bytes, visited u8 bytes, pose, reward,
/// terminated, truncated, info).
fn convert<'py>(py: Python<'py>, outcome: Outcome, grid_n: u16, size_m: f64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    let (snap, reward, terminated, truncated, info) = match outcome {
        Outcome::Decision { snap, reward } => (snap, reward, false, false, PyDict::new(py)),
        Outcome::End { snap, reward, terminated, reason, cop_json } => {
            let info = PyDict::new(py);
            info.set_item("end", reason)?;
            if !cop_json.is_empty() {
                info.set_item("cop_json", cop_json)?;
            }
            (snap, reward, terminated, !terminated, info)
        }
    };
    let n = grid_n as usize;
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
    let cs = size_m / f64::from(grid_n);
    let cell = |v: f64| ((v / cs).floor().max(0.0) as u16).min(grid_n.saturating_sub(1));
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

/// An episode's place in its session: none yet, running, or over (its last outcome returned).
enum Slot<E> {
    Idle,
    Running(E),
    Over,
}

impl<E> Slot<E> {
    /// Takes the running episode out (the slot is `Over` until it is put back), or says why
    /// there is none.
    fn take(&mut self) -> PyResult<E> {
        match std::mem::replace(self, Slot::Over) {
            Slot::Running(e) => Ok(e),
            Slot::Over => Err(PyRuntimeError::new_err("the episode is over: call reset()")),
            Slot::Idle => {
                *self = Slot::Idle;
                Err(PyRuntimeError::new_err("call reset() first"))
            }
        }
    }
}

/// The 3D session behind `sarbox/Search-v0`: a world set up once, one mission per episode.
#[pyclass(module = "sarbox", name = "Session3d", unsendable)]
pub struct Session3d {
    setup: Arc<MissionSetup>,
    alpha: f64,
    episode: Slot<Episode3d>,
    last_rust_s: f64,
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
            sarbox::request::set_planning_cost(&mut w, &crate::parse_planning_cost(&c)?);
        }
        let alpha = alpha.unwrap_or(w.planner_config().alpha);
        if !alpha.is_finite() {
            return Err(PyValueError::new_err("alpha must be finite"));
        }
        let setup = py.detach(|| sarbox::request::prepare(&w)).map_err(|e| crate::request_err(py, &e, None))?.setup;
        Ok(Self { setup: Arc::new(setup), alpha, episode: Slot::Idle, last_rust_s: 0.0 })
    }

    /// Starts an episode with `seed`; returns (belief f32 bytes, visited u8 bytes, pose, reward, terminated, truncated, info).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let t0 = Instant::now();
        let opts = MissionOptions { seed, ..MissionOptions::default() };
        let mission = self.setup.clone().start_shared(&opts).map_err(|e| crate::mission_err(py, &e))?;
        let tracker = Tracker3d {
            grid: *self.setup.grid(),
            yaw_rad: 0.0,
            reward: Reward::default(),
            found: 0,
            reported: 0,
            cop: None,
            cop_dirty: false,
        };
        let mut ep = Episode3d { mission, tracker, height: self.setup.world().height_params(), alpha: self.alpha };
        ep.tracker.read(&ep.mission);
        // Without the GIL: other Python threads run while the mission flies.
        let (ep, outcome) = py.detach(move || {
            let o = ep.drive();
            (ep, o)
        });
        self.finish(py, ep, outcome, t0)
    }

    /// Takes action 0..4 (W, S, E, N); returns what `reset` returns, after the step.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let t0 = Instant::now();
        let action = action_index(action)?;
        let mut ep = self.episode.take()?;
        let (ep, outcome) = py.detach(move || {
            let o = ep.act(action).map(|()| ep.drive());
            (ep, o)
        });
        self.finish(py, ep, outcome?, t0)
    }

    /// Ends the running episode (if any).
    fn close(&mut self) {
        self.episode = Slot::Idle;
    }

    /// Wall seconds the Rust mission loop spent on the last step (for the overhead benchmark).
    #[getter]
    fn last_rust_s(&self) -> f64 {
        self.last_rust_s
    }
    /// Cells per side.
    #[getter]
    fn grid_n(&self) -> u16 {
        self.setup.grid().n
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

impl Session3d {
    /// Keeps the episode if it goes on, and converts its outcome for Python.
    fn finish<'py>(&mut self, py: Python<'py>, ep: Episode3d, outcome: Outcome, t0: Instant) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        self.episode = match outcome {
            Outcome::Decision { .. } => Slot::Running(ep),
            Outcome::End { .. } => Slot::Over,
        };
        self.last_rust_s = t0.elapsed().as_secs_f64();
        let g = self.setup.grid();
        convert(py, outcome, g.n, g.size_m)
    }
}

/// The 2D session behind `sarbox/Search2D-v0`: the paper's surrogate scenario.
#[pyclass(module = "sarbox", name = "Session2d", unsendable)]
pub struct Session2d {
    world: Arc<World2d>,
    alpha: f64,
    episode: Slot<Episode2d>,
    last_rust_s: f64,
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
        Ok(Self { world: Arc::new(world), alpha, episode: Slot::Idle, last_rust_s: 0.0 })
    }

    /// Starts an episode with `seed` (it places the hidden targets); returns as `Session3d.reset`.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let t0 = Instant::now();
        let mut ep = Episode2d { mission: self.world.clone().start_shared(seed), reward: Reward::default(), alpha: self.alpha };
        let outcome = ep.drive(&self.world);
        self.finish(py, ep, outcome, t0)
    }

    /// Takes action 0..4 (W, S, E, N).
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let t0 = Instant::now();
        let action = action_index(action)?;
        let mut ep = self.episode.take()?;
        ep.act(&self.world, action)?;
        let outcome = ep.drive(&self.world);
        self.finish(py, ep, outcome, t0)
    }

    /// Ends the running episode (if any).
    fn close(&mut self) {
        self.episode = Slot::Idle;
    }

    /// Wall seconds the Rust loop spent on the last step.
    #[getter]
    fn last_rust_s(&self) -> f64 {
        self.last_rust_s
    }
    /// Cells per side.
    #[getter]
    fn grid_n(&self) -> u16 {
        self.world.scenario().grid.n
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

impl Session2d {
    /// Keeps the episode if it goes on, and converts its outcome for Python.
    fn finish<'py>(&mut self, py: Python<'py>, ep: Episode2d, outcome: Outcome, t0: Instant) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        self.episode = match outcome {
            Outcome::Decision { .. } => Slot::Running(ep),
            Outcome::End { .. } => Slot::Over,
        };
        self.last_rust_s = t0.elapsed().as_secs_f64();
        let g = self.world.scenario().grid;
        convert(py, outcome, g.n, g.size_m)
    }
}
