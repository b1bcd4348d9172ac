//! The paper's 2D surrogate simulator: the planner flown on the grid alone.
//!
//! A [`Scenario2d`] is the L x L map cut into N x N cells, building rectangles
//! and no-fly cells, a start position, a prior belief and the number of hidden
//! targets. [`World2d::new`] validates it and builds everything a run needs
//! once: a [`RasterAirspace`] (buildings rasterised at `raster_m`, no-fly cells
//! blocked wholly, so the height adjustment marks them no-fly), the per-cell
//! valid positions ([`CellAirspace`]), the navigation raster and the initial
//! belief. [`World2d::start`] begins one mission, driven by its caller
//! ([`Mission2d::advance`] stops at each decision epoch, [`Mission2d::submit`] flies the plan;
//! [`World2d::run`] is the driver that asks a planner):
//!
//! 1. The targets are placed by sampling the initial belief (seeded).
//! 2. The drone observes its start cell, then each decision epoch it builds an
//!    [`Observation`](sarbox_planner::Observation) (position = the last waypoint, belief, visited cells,
//!    targets remaining, unreachable cells), the caller's planner plans and the
//!    plan's steps are flown in order.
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

mod mission;
mod run;
mod scenario;

pub use mission::{Advance2d, Mission2d};
pub use run::{EndReason, Run2d, Violation, ViolationKind};
pub use scenario::{BeliefKind, RectM, Scenario2d};

use sarbox_planner::astar::{RasterSearch, cost_to_m};
use sarbox_planner::geom::{AtHeight, Finite, distance};
use sarbox_planner::{
    Airspace, Belief, Cell, CellAirspace, Grid, ObstacleRaster, Planner, PlannerError, Point2, Point3, RasterAirspace, SimRng,
};
use std::collections::VecDeque;

/// Nominal flight speed used only to give the planner a mission time (`time_s` = distance / speed).
pub const NOMINAL_SPEED_MPS: f64 = 5.0;

/// Largest raster side (pixels) a scenario may ask for, to keep memory bounded.
pub const MAX_RASTER_SIDE: usize = 4096;

pub use sarbox_planner::grid::MAX_GRID_N;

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
