//! The paper's 2D surrogate simulator: the planner flown on the grid alone.
//!
//! A [`Scenario2d`] is the L x L map cut into N x N cells, building rectangles
//! and no-fly cells, a start position, a prior belief and the number of hidden
//! targets. [`World2d::new`] validates it and builds everything a run needs
//! once: a [`RasterAirspace`] (buildings rasterised at `raster_m`, no-fly cells
//! blocked wholly, so the height adjustment marks them no-fly), the per-cell
//! valid positions ([`CellAirspace`]), the navigation raster and the initial
//! belief. [`World2d::run`] flies one mission:
//!
//! 1. The targets are placed by sampling the initial belief (seeded).
//! 2. The drone observes its start cell, then each decision epoch it builds an
//!    [`Observation`] (position = the last waypoint, belief, visited cells,
//!    targets remaining, unreachable cells), calls [`Planner::plan`] and flies
//!    the plan's steps in order.
//! 3. Each step must enter an adjacent, legal cell at a free waypoint inside it;
//!    anything else is recorded as a [`Violation`] and the rest of the plan is
//!    dropped (the drone does not move). A waypoint with no collision-free path
//!    on the raster is the paper's "unreachable" event: the cell joins the
//!    unreachable list and a new epoch starts.
//! 4. Flight distance grows by the A* path length on the raster between
//!    consecutive waypoints; entering a cell observes it: every target in it is
//!    detected with probability `p_detect`; without a detection the cell gets
//!    the Bayesian "searched, nothing found" update, with one its belief is set
//!    to 0 (the target is found and reported).
//! 5. A detection ends the plan early (new information: the planner should
//!    replan with the updated belief). The run ends when every target is found
//!    or after `epoch_limit` decision epochs (or when the planner fails or
//!    returns an empty plan).
//!
//! Determinism: a run is a function of (scenario, planner, seed); see
//! [`streams`] for how the seed is split into independent random streams.
//! Only `Run2d::planner_time_s` is a wall-clock measurement.

use rand::RngExt;
use sarbox_planner::astar::{RasterSearch, cost_to_m};
use sarbox_planner::geom::{AtHeight, Finite, distance};
use sarbox_planner::hash::Fnv;
use sarbox_planner::{
    Airspace, Belief, BeliefShape, Cell, CellAirspace, Grid, HeightParams, Observation, ObstacleRaster, Planner, PlannerError, Point2,
    Point3, RasterAirspace, SimRng,
};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Nominal flight speed used only to give the planner a mission time (`time_s` = distance / speed).
pub const NOMINAL_SPEED_MPS: f64 = 5.0;

/// Largest raster side (pixels) a scenario may ask for, to keep memory bounded.
pub const MAX_RASTER_SIDE: usize = 4096;

pub use sarbox_planner::grid::MAX_GRID_N;

/// An axis-aligned rectangle in map metres: a building footprint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RectM {
    /// West edge, metres.
    pub x0: f64,
    /// South edge, metres.
    pub y0: f64,
    /// East edge, metres.
    pub x1: f64,
    /// North edge, metres.
    pub y1: f64,
}

impl RectM {
    /// Builds a rectangle from its west, south, east and north edges.
    pub const fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self { x0, y0, x1, y1 }
    }
    /// True when the point lies in the closed rectangle.
    pub fn contains(&self, p: Point2) -> bool {
        p.x >= self.x0 && p.x <= self.x1 && p.y >= self.y0 && p.y <= self.y1
    }
}

/// The paper's three prior belief types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum BeliefKind {
    /// Equal mass everywhere.
    Uniform,
    /// One Gaussian peak (sparse belief with one peak).
    OnePeak,
    /// Three Gaussian peaks (sparse belief with three peaks).
    ThreePeaks,
}

impl BeliefKind {
    /// All three, in the paper's table order.
    pub const ALL: [BeliefKind; 3] = [BeliefKind::Uniform, BeliefKind::OnePeak, BeliefKind::ThreePeaks];
    /// Lower-case identifier used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            BeliefKind::Uniform => "uniform",
            BeliefKind::OnePeak => "one_peak",
            BeliefKind::ThreePeaks => "three_peaks",
        }
    }
    /// Human-readable label used in table headers.
    pub fn label(self) -> &'static str {
        match self {
            BeliefKind::Uniform => "Uniform Belief",
            BeliefKind::OnePeak => "One Peak",
            BeliefKind::ThreePeaks => "Three Peaks",
        }
    }
    /// Parses [`BeliefKind::name`] (also accepts `one-peak`, `onepeak`, ...).
    pub fn from_name(s: &str) -> Option<Self> {
        let k: String = s.chars().filter(|c| c.is_ascii_alphanumeric()).collect::<String>().to_ascii_lowercase();
        match k.as_str() {
            "uniform" => Some(BeliefKind::Uniform),
            "onepeak" => Some(BeliefKind::OnePeak),
            "threepeaks" => Some(BeliefKind::ThreePeaks),
            _ => None,
        }
    }
    /// The belief shape of this kind on a grid (the planner crate's paper priors).
    pub fn shape(self, grid: &Grid) -> BeliefShape {
        match self {
            BeliefKind::Uniform => BeliefShape::Uniform,
            BeliefKind::OnePeak => BeliefShape::one_peak(grid),
            BeliefKind::ThreePeaks => BeliefShape::three_peaks(grid),
        }
    }
}

/// A 2D surrogate scenario: map, obstacles, no-fly cells, start, prior and targets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario2d {
    /// The planning grid (paper: N = 20 over L = 400 m).
    pub grid: Grid,
    /// Building footprints in metres; blocked at every height.
    pub obstacles: Vec<RectM>,
    /// Cells closed wholly to flight (no-fly zones).
    pub no_fly_cells: Vec<Cell>,
    /// Start position of the drone, metres.
    #[serde(with = "sarbox_planner::geom::serde_xy")]
    pub start: Point2,
    /// Prior belief shape.
    pub belief: BeliefShape,
    /// Number of hidden targets M (the paper's 2D runs: 1).
    pub targets: usize,
    /// Probability that entering a target's cell detects it, in (0, 1].
    pub p_detect: f64,
    /// Decision-epoch limit of a run (paper: 100).
    pub epoch_limit: u32,
    /// Pixel size of the obstacle raster, metres.
    pub raster_m: f64,
    /// Radius of the drone-sized ball used in free-space tests, metres.
    pub drone_radius_m: f64,
    /// Valid-position lattice and height adjustment used to decide which cells are legal
    /// (keep equal to the planners' `PlannerConfig::height`).
    pub height: HeightParams,
}

impl Default for Scenario2d {
    fn default() -> Self {
        Self::paper(BeliefKind::Uniform)
    }
}

impl Scenario2d {
    /// The paper-style 2D scenario: 400 m map, N = 20, six buildings, three no-fly cells,
    /// start in the south-west corner cell, one target, p_detect 1, 100 epochs.
    pub fn paper(kind: BeliefKind) -> Self {
        let grid = Grid::new(20, 400.0);
        Self {
            grid,
            obstacles: vec![
                RectM::new(60.0, 140.0, 110.0, 180.0),
                RectM::new(160.0, 40.0, 200.0, 100.0),
                RectM::new(140.0, 220.0, 200.0, 260.0),
                RectM::new(240.0, 140.0, 300.0, 175.0),
                RectM::new(330.0, 200.0, 370.0, 240.0),
                RectM::new(220.0, 330.0, 255.0, 380.0),
            ],
            no_fly_cells: vec![Cell::new(9, 9), Cell::new(10, 9), Cell::new(5, 13)],
            start: Point2::new(10.0, 10.0),
            belief: kind.shape(&grid),
            targets: 1,
            p_detect: 1.0,
            epoch_limit: 100,
            raster_m: 1.0,
            drone_radius_m: 1.0,
            height: HeightParams::default(),
        }
    }
    /// An obstacle-free scenario on `grid` (start at the south-west cell centre), for tests.
    pub fn open(grid: Grid, belief: BeliefShape) -> Self {
        let cs = grid.cell_size();
        Self {
            grid,
            obstacles: Vec::new(),
            no_fly_cells: Vec::new(),
            start: Point2::new(0.5 * cs, 0.5 * cs),
            belief,
            ..Self::paper(BeliefKind::Uniform)
        }
    }
    /// The same scenario with the prior replaced by a paper belief type.
    pub fn with_belief(mut self, kind: BeliefKind) -> Self {
        self.belief = kind.shape(&self.grid);
        self
    }
    /// Checks every field, naming the bad one; never panics.
    pub fn validate(&self) -> Result<(), PlannerError> {
        World2d::new(self).map(|_| ())
    }
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum EndReason {
    /// Every target was found.
    AllFound,
    /// The decision-epoch limit was reached first.
    EpochLimit,
    /// The planner returned an error (its message).
    PlannerFailed(String),
    /// The planner returned a plan with no steps.
    EmptyPlan,
}

/// What was wrong with a plan step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ViolationKind {
    /// The step's cell is outside the grid.
    OutsideMap,
    /// The step's cell is not a W/S/E/N neighbour of the drone's cell.
    NotAdjacent,
    /// The step enters an obstacle or no-fly cell.
    NoFlyCell,
    /// The waypoint is not inside the step's cell (or not finite).
    WaypointOutsideCell,
    /// The waypoint is not free for a drone-sized ball.
    WaypointBlocked,
}

/// A rejected plan step (the drone did not fly it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// Decision epoch (1-based) whose plan held the step.
    pub epoch: u32,
    /// Index of the step in that plan.
    pub step: u32,
    /// The drone's cell.
    pub from: Cell,
    /// The cell the step asked for.
    pub to: Cell,
    /// What was wrong.
    pub kind: ViolationKind,
}

/// The record of one 2D run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run2d {
    /// The run's seed.
    pub seed: u64,
    /// The scenario's epoch limit (runs that hit it count as this many epochs).
    pub epoch_limit: u32,
    /// Decision epochs used (planner calls).
    pub epochs: u32,
    /// Cell-to-cell moves flown.
    pub steps: u32,
    /// Flight distance, metres (A* path lengths on the raster between waypoints).
    pub distance_m: f64,
    /// Planner CPU time, seconds (sum of `PlanStats::time_s`; a measurement, not deterministic).
    pub planner_time_s: f64,
    /// Search iterations over all epochs (sum of `PlanStats::iterations`).
    pub iterations: u64,
    /// The true target cells (hidden from the planner).
    pub targets: Vec<Cell>,
    /// For each target, the epoch in which it was found (None = not found).
    pub found_at_epoch: Vec<Option<u32>>,
    /// Number of targets found.
    pub targets_found: usize,
    /// True when every target was found.
    pub found_all: bool,
    /// Why the run stopped.
    pub end: EndReason,
    /// Cells visited in order, starting with the start cell.
    pub trajectory: Vec<Cell>,
    /// Number of steps of each epoch's plan (as planned, not as flown).
    pub plan_lengths: Vec<u32>,
    /// Rejected plan steps; a correct planner has none.
    pub violations: Vec<Violation>,
    /// Cells found unreachable by the navigator during the run.
    pub unreachable: Vec<Cell>,
    /// The belief at the end of the run.
    pub final_belief: Belief,
}

impl Run2d {
    /// Decision epochs to find every target, counting a run that did not find them all as `epoch_limit`.
    pub fn epochs_to_find_all(&self) -> u32 {
        if self.found_all { self.epochs } else { self.epoch_limit }
    }
    /// The record with the wall-clock measurement zeroed: equal for equal inputs.
    pub fn without_timing(&self) -> Run2d {
        Run2d { planner_time_s: 0.0, ..self.clone() }
    }
    /// A 64-bit FNV-1a hash of everything deterministic in the run (not the planner time).
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv::new();
        h.u64(self.seed);
        h.u64(self.epoch_limit as u64);
        h.u64(self.epochs as u64);
        h.u64(self.steps as u64);
        h.u64(self.distance_m.to_bits());
        h.u64(self.iterations);
        for c in &self.targets {
            h.cell(*c);
        }
        for f in &self.found_at_epoch {
            h.u64(f.map_or(u64::MAX, |e| e as u64));
        }
        h.u64(self.found_all as u64);
        h.bytes(format!("{:?}", self.end).as_bytes());
        for c in &self.trajectory {
            h.cell(*c);
        }
        for l in &self.plan_lengths {
            h.u64(*l as u64);
        }
        for v in &self.violations {
            h.bytes(format!("{v:?}").as_bytes());
        }
        for c in &self.unreachable {
            h.cell(*c);
        }
        for p in self.final_belief.values() {
            h.u64(p.to_bits());
        }
        h.finish()
    }
}

/// The independent random streams of one run: (targets, perception, planner) of
/// [`crate::seed`]. Changing the planner never moves the targets: runs of different planners
/// on the same seed face the same hidden targets, which makes paired comparisons valid.
pub fn streams(seed: u64) -> (SimRng, SimRng, SimRng) {
    use crate::seed::{Stream, rng};
    (rng(seed, Stream::Targets), rng(seed, Stream::Perception), rng(seed, Stream::Planner))
}

/// A validated scenario with everything a run needs precomputed (shareable across threads).
#[derive(Clone, Debug)]
pub struct World2d {
    scenario: Scenario2d,
    airspace: RasterAirspace,
    cells: CellAirspace,
    nav: ObstacleRaster,
    belief0: Belief,
    start_cell: Cell,
    start_pos: Point3,
}

fn finite(v: f64) -> bool {
    v.is_finite()
}

impl World2d {
    /// Validates a scenario (naming the bad field) and precomputes its airspace, legal cells and prior.
    pub fn new(sc: &Scenario2d) -> Result<Self, PlannerError> {
        let grid = sc.grid;
        grid.validate()?;
        if grid.n > MAX_GRID_N {
            return Err(PlannerError::param("grid.n", format!("is {}; at most {MAX_GRID_N} cells per side", grid.n)));
        }
        sc.height.validate()?;
        if sc.targets == 0 {
            return Err(PlannerError::param("targets", "must be at least 1"));
        }
        if !(sc.p_detect > 0.0 && sc.p_detect <= 1.0) {
            return Err(PlannerError::param("p_detect", format!("is {}; must be in (0, 1]", sc.p_detect)));
        }
        if sc.epoch_limit == 0 {
            return Err(PlannerError::param("epoch_limit", "must be at least 1"));
        }
        let cs = grid.cell_size();
        if !(finite(sc.raster_m) && sc.raster_m > 0.0 && sc.raster_m <= cs) {
            return Err(PlannerError::param(
                "raster_m",
                format!("is {}; must be positive and at most the cell size ({cs} m)", sc.raster_m),
            ));
        }
        let side = (grid.size_m / sc.raster_m).ceil();
        if side > MAX_RASTER_SIDE as f64 {
            return Err(PlannerError::param(
                "raster_m",
                format!("is {} m: the raster would be {side} pixels wide (at most {MAX_RASTER_SIDE})", sc.raster_m),
            ));
        }
        if !(finite(sc.drone_radius_m) && sc.drone_radius_m >= 0.0 && sc.drone_radius_m < 0.5 * cs) {
            return Err(PlannerError::param(
                "drone_radius_m",
                format!("is {}; must be >= 0 and below half the cell size ({} m)", sc.drone_radius_m, 0.5 * cs),
            ));
        }
        for (k, r) in sc.obstacles.iter().enumerate() {
            if !(finite(r.x0) && finite(r.y0) && finite(r.x1) && finite(r.y1)) {
                return Err(PlannerError::param(format!("obstacles[{k}]"), "has a non-finite edge"));
            }
            if r.x1 < r.x0 || r.y1 < r.y0 {
                return Err(PlannerError::param(format!("obstacles[{k}]"), "needs x0 <= x1 and y0 <= y1"));
            }
        }
        for (k, c) in sc.no_fly_cells.iter().enumerate() {
            if c.i >= grid.n || c.j >= grid.n {
                return Err(PlannerError::param(
                    format!("no_fly_cells[{k}]"),
                    format!("cell ({}, {}) is outside the {}x{} grid", c.i, c.j, grid.n, grid.n),
                ));
            }
        }
        let start_err = |why: &str| PlannerError::Start { x: sc.start.x, y: sc.start.y, why: why.to_string() };
        if !sc.start.is_finite() {
            return Err(start_err("is not finite"));
        }
        let Some(start_cell) = grid.cell_of(sc.start) else {
            return Err(start_err(&format!("is outside the map [0, {}] x [0, {}]", grid.size_m, grid.size_m)));
        };
        if sc.no_fly_cells.contains(&start_cell) {
            return Err(start_err(&format!("lies in no-fly cell ({}, {})", start_cell.i, start_cell.j)));
        }
        if sc.obstacles.iter().any(|r| r.contains(sc.start)) {
            return Err(start_err("is inside an obstacle"));
        }
        // Belief shape errors (negative or all-zero weights) come back named `belief...`.
        let prior = Belief::from_shape(&grid, &sc.belief, sc.targets as f64)?;

        let mut raster = ObstacleRaster::free(grid.size_m, sc.raster_m);
        for r in &sc.obstacles {
            raster.block_rect(r.x0, r.y0, r.x1, r.y1);
        }
        for c in &sc.no_fly_cells {
            let (x0, y0) = (c.i as f64 * cs, c.j as f64 * cs);
            raster.block_rect(x0, y0, x0 + cs, y0 + cs);
        }
        let airspace = RasterAirspace { raster, radius_m: sc.drone_radius_m };
        if !airspace.is_free(sc.start.at_height(sc.height.h_init_m), 0.0) {
            return Err(start_err("is too close to an obstacle or no-fly cell for the drone radius"));
        }
        let mut cells = CellAirspace::compute(&airspace, &grid, &sc.height, 0.0);
        for c in &sc.no_fly_cells {
            cells.forbid(*c);
        }
        let Some(slot) = cells.slot(start_cell) else {
            return Err(start_err(&format!(
                "lies in cell ({}, {}), which has fewer than tau = {} valid positions (obstacle cell)",
                start_cell.i, start_cell.j, sc.height.tau
            )));
        };
        let start_pos = sc.start.at_height(slot.height_m);
        let nav = ObstacleRaster::from_airspace(&airspace, sc.raster_m, sc.height.h_init_m, 0.0);

        // Targets can only be where the drone can look: zero the prior in no-fly cells and in
        // cells not connected to the start through legal cells (the world model knows both).
        let reach = reachable_cells(&grid, &cells, start_cell);
        let mut belief0 = prior;
        for c in grid.cells() {
            if !reach[grid.index(c)] {
                belief0.set(c, 0.0);
            }
        }
        let with_mass = belief0.values().iter().filter(|p| **p > 0.0).count();
        if with_mass < sc.targets {
            return Err(PlannerError::param(
                "belief",
                format!(
                    "has mass in only {with_mass} cell(s) the drone can reach (outside no-fly cells), fewer than the {} target(s)",
                    sc.targets
                ),
            ));
        }
        Ok(Self { scenario: sc.clone(), airspace, cells, nav, belief0, start_cell, start_pos })
    }

    /// The scenario this world was built from.
    pub fn scenario(&self) -> &Scenario2d {
        &self.scenario
    }
    /// The airspace handed to planners (buildings + no-fly cells on a raster).
    pub fn airspace(&self) -> &RasterAirspace {
        &self.airspace
    }
    /// Valid positions per cell; a cell without a slot is illegal (obstacle or no-fly).
    pub fn cell_airspace(&self) -> &CellAirspace {
        &self.cells
    }
    /// True when a drone may enter the cell (inside the grid, not an obstacle or no-fly cell).
    pub fn is_legal(&self, c: Cell) -> bool {
        c.i < self.scenario.grid.n && c.j < self.scenario.grid.n && !self.cells.is_no_fly(c)
    }
    /// The initial belief (prior scaled to M targets, zero where the drone cannot look).
    pub fn initial_belief(&self) -> &Belief {
        &self.belief0
    }
    /// The start cell.
    pub fn start_cell(&self) -> Cell {
        self.start_cell
    }
    /// The start position at the start cell's flight height.
    pub fn start_position(&self) -> Point3 {
        self.start_pos
    }
    /// The hidden targets a run with this seed faces (the first draws of its target stream).
    pub fn sample_targets(&self, seed: u64) -> Vec<Cell> {
        let (mut trng, _, _) = streams(seed);
        let mut out = Vec::with_capacity(self.scenario.targets);
        self.belief0.sample_cells(self.scenario.targets, &mut trng, &mut out);
        out
    }

    /// Collision-free path length in metres between two free points on the navigation raster.
    ///
    /// Each end is joined by a straight line to the nearest free pixel centre among its own pixel
    /// and the 8 around it (the raster is sampled at pixel centres, the waypoints are not).
    pub fn path_length_m(&self, search: &mut RasterSearch, from: Point2, to: Point2) -> Option<f64> {
        let a = self.free_pixel_near(from)?;
        let b = self.free_pixel_near(to)?;
        let c = search.astar_cost(&self.nav, a, b)?;
        let r = &self.nav;
        Some(cost_to_m(c, r.res_m) + distance(&from, &r.center(a.0, a.1)) + distance(&to, &r.center(b.0, b.1)))
    }

    fn free_pixel_near(&self, p: Point2) -> Option<(usize, usize)> {
        let r = &self.nav;
        let (x, y) = r.pixel_of(p)?;
        let mut best: Option<(f64, (usize, usize))> = None;
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx >= r.w as i64 || ny >= r.w as i64 {
                    continue;
                }
                let (nx, ny) = (nx as usize, ny as usize);
                if r.is_blocked(nx, ny) {
                    continue;
                }
                let d = distance(&p, &r.center(nx, ny));
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, (nx, ny)));
                }
            }
        }
        best.map(|b| b.1)
    }

    /// Flies one mission with `planner`; a function of (scenario, planner, seed) except the CPU time.
    pub fn run(&self, planner: &mut dyn Planner, seed: u64) -> Run2d {
        let sc = &self.scenario;
        let grid = sc.grid;
        let (_, mut perception, mut prng) = streams(seed);
        let targets = self.sample_targets(seed);
        let m = targets.len();
        let mut found_at: Vec<Option<u32>> = vec![None; m];
        let mut belief = self.belief0.clone();
        let mut visited = vec![false; grid.len()];
        let mut unreachable: Vec<Cell> = Vec::new();
        let mut violations = Vec::new();
        let mut plan_lengths = Vec::new();
        let mut search = RasterSearch::new();

        let mut cell = self.start_cell;
        let mut pos = self.start_pos;
        let mut trajectory = vec![cell];
        let (mut epochs, mut steps, mut distance_m, mut time_s, mut iterations) = (0u32, 0u32, 0.0f64, 0.0f64, 0u64);
        let pd = sc.p_detect;

        // Entering (or starting in) a cell observes it; returns true when a target was found.
        let mut observe = |c: Cell, epoch: u32, belief: &mut Belief, found_at: &mut [Option<u32>]| -> bool {
            let mut hit = false;
            for (k, t) in targets.iter().enumerate() {
                if *t == c && found_at[k].is_none() && perception.random::<f64>() < pd {
                    found_at[k] = Some(epoch);
                    hit = true;
                }
            }
            if hit {
                belief.set(c, 0.0);
            } else {
                belief.observe_empty(c, pd);
            }
            hit
        };
        visited[grid.index(cell)] = true;
        observe(cell, 0, &mut belief, &mut found_at);

        let end = loop {
            let found = found_at.iter().filter(|f| f.is_some()).count();
            if found == m {
                break EndReason::AllFound;
            }
            if epochs >= sc.epoch_limit {
                break EndReason::EpochLimit;
            }
            let obs = Observation {
                time_s: distance_m / NOMINAL_SPEED_MPS,
                position: pos,
                belief: &belief,
                visited: &visited,
                targets_remaining: m - found,
                unreachable: &unreachable,
                airspace: &self.airspace,
            };
            epochs += 1;
            let plan = match planner.plan(&obs, &mut prng) {
                Ok(p) => p,
                Err(e) => break EndReason::PlannerFailed(e.to_string()),
            };
            plan_lengths.push(plan.steps.len() as u32);
            time_s += plan.stats.time_s;
            iterations += plan.stats.iterations as u64;
            if plan.steps.is_empty() {
                break EndReason::EmptyPlan;
            }
            for (k, st) in plan.steps.iter().enumerate() {
                let to = st.cell;
                let bad = |kind| Violation { epoch: epochs, step: k as u32, from: cell, to, kind };
                let kind = if to.i >= grid.n || to.j >= grid.n {
                    Some(ViolationKind::OutsideMap)
                } else if cell.manhattan(to) != 1 {
                    Some(ViolationKind::NotAdjacent)
                } else if !self.is_legal(to) {
                    Some(ViolationKind::NoFlyCell)
                } else if !st.waypoint.is_finite() || grid.cell_of(st.waypoint.xy()) != Some(to) {
                    Some(ViolationKind::WaypointOutsideCell)
                } else if !self.airspace.is_free(st.waypoint, obs_time(distance_m)) {
                    Some(ViolationKind::WaypointBlocked)
                } else {
                    None
                };
                if let Some(kind) = kind {
                    violations.push(bad(kind));
                    break;
                }
                let Some(len) = self.path_length_m(&mut search, pos.xy(), st.waypoint.xy()) else {
                    // The navigator's "unreachable" event: a new decision epoch starts.
                    if !unreachable.contains(&to) {
                        unreachable.push(to);
                    }
                    break;
                };
                distance_m += len;
                steps += 1;
                pos = st.waypoint;
                cell = to;
                trajectory.push(cell);
                visited[grid.index(cell)] = true;
                if observe(cell, epochs, &mut belief, &mut found_at) {
                    // New information: drop the rest of the plan and replan.
                    break;
                }
            }
        };
        let targets_found = found_at.iter().filter(|f| f.is_some()).count();
        Run2d {
            seed,
            epoch_limit: sc.epoch_limit,
            epochs,
            steps,
            distance_m,
            planner_time_s: time_s,
            iterations,
            targets,
            found_at_epoch: found_at,
            targets_found,
            found_all: targets_found == m,
            end,
            trajectory,
            plan_lengths,
            violations,
            unreachable,
            final_belief: belief,
        }
    }
}

fn obs_time(distance_m: f64) -> f64 {
    distance_m / NOMINAL_SPEED_MPS
}

/// Cells reachable from `start` by W/S/E/N moves through legal cells (row-major flags).
fn reachable_cells(grid: &Grid, cells: &CellAirspace, start: Cell) -> Vec<bool> {
    let mut seen = vec![false; grid.len()];
    let mut q = VecDeque::new();
    seen[grid.index(start)] = true;
    q.push_back(start);
    while let Some(c) = q.pop_front() {
        for mv in sarbox_planner::Move::ALL {
            if let Some(nc) = grid.step(c, mv) {
                let k = grid.index(nc);
                if !seen[k] && !cells.is_no_fly(nc) {
                    seen[k] = true;
                    q.push_back(nc);
                }
            }
        }
    }
    seen
}

/// Validates the scenario and flies one mission (see [`World2d::run`]); errors name the bad field.
pub fn run_2d(sc: &Scenario2d, planner: &mut dyn Planner, seed: u64) -> Result<Run2d, PlannerError> {
    Ok(World2d::new(sc)?.run(planner, seed))
}
