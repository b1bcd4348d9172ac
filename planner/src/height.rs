//! Valid positions per cell and the paper's height adjustment, asked of an [`Airspace`].
//!
//! A cell's valid positions at height h are the points of a k x k sample
//! lattice where a drone-sized ball is free. Starting at `h_init`, a cell
//! whose valid count is below `tau` is raised by `dh` up to `h_max`; a cell
//! still below `tau` at `h_max` is no-fly for the planner.

use crate::PlannerError;
use crate::airspace::Airspace;
use crate::geom::{AtHeight, distance_squared};
use crate::geom::{Point2, Point3};
use crate::grid::{Cell, Grid};
use serde::{Deserialize, Serialize};

/// Height-adjustment settings (paper: h_init 10 m, dh 3 m, h_max 30 m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeightParams {
    /// Mission altitude the search starts at, metres.
    pub h_init_m: f64,
    /// Climb step when a cell has too few valid positions, metres.
    pub dh_m: f64,
    /// Highest altitude allowed, metres.
    pub h_max_m: f64,
    /// The paper's obstacle tolerance threshold: fewest valid positions a usable cell needs.
    pub tau: usize,
    /// Sample lattice side k: a cell is sampled at k x k points.
    pub samples_per_side: usize,
}

impl Default for HeightParams {
    fn default() -> Self {
        Self { h_init_m: 10.0, dh_m: 3.0, h_max_m: 30.0, tau: 3, samples_per_side: 5 }
    }
}

impl HeightParams {
    /// Checks the ranges, naming the bad field.
    pub fn validate(&self) -> Result<(), PlannerError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.h_init_m) {
            return Err(PlannerError::param("h_init_m", "must be a positive height"));
        }
        if !pos(self.dh_m) {
            return Err(PlannerError::param("dh_m", "must be positive"));
        }
        if !(self.h_max_m.is_finite() && self.h_max_m >= self.h_init_m) {
            return Err(PlannerError::param("h_max_m", format!("is {}; must be >= h_init_m ({})", self.h_max_m, self.h_init_m)));
        }
        if self.samples_per_side == 0 || self.samples_per_side > 64 {
            return Err(PlannerError::param("samples_per_side", "must be in 1..=64"));
        }
        if self.tau > self.samples_per_side * self.samples_per_side {
            return Err(PlannerError::param(
                "tau",
                format!("is {}; a cell has only {} sample points", self.tau, self.samples_per_side * self.samples_per_side),
            ));
        }
        Ok(())
    }
}

/// A usable cell: the height it is flown at and its valid positions there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellSlot {
    /// Flight height chosen for the cell, metres.
    pub height_m: f64,
    /// Valid positions (lattice points where the drone ball is free), metres.
    pub valid: Vec<Point2>,
}

/// Valid positions of a cell's sample lattice at height `h` and time `t_s`.
pub fn valid_positions(air: &dyn Airspace, grid: &Grid, cell: Cell, h: f64, k: usize, t_s: f64) -> Vec<Point2> {
    let cs = grid.cell_size();
    let o = Point2::new(cell.i as f64 * cs, cell.j as f64 * cs);
    let mut out = Vec::with_capacity(k * k);
    for b in 0..k {
        for a in 0..k {
            let p = Point2::new(o.x + (a as f64 + 0.5) / k as f64 * cs, o.y + (b as f64 + 0.5) / k as f64 * cs);
            if air.is_free(p.at_height(h), t_s) {
                out.push(p);
            }
        }
    }
    out
}

/// The paper's height adjustment for one cell: lowest height from `h_init` (step `dh`, cap `h_max`)
/// with at least `tau` valid positions, or None when even `h_max` has too few (the cell is no-fly).
pub fn adjust_height(air: &dyn Airspace, grid: &Grid, cell: Cell, p: &HeightParams, t_s: f64) -> Option<CellSlot> {
    let mut h = p.h_init_m;
    loop {
        let valid = valid_positions(air, grid, cell, h, p.samples_per_side, t_s);
        if valid.len() >= p.tau.max(1) {
            return Some(CellSlot { height_m: h, valid });
        }
        if h >= p.h_max_m {
            return None;
        }
        h = (h + p.dh_m).min(p.h_max_m);
    }
}

/// Every cell's slot (or no-fly) for one decision epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellAirspace {
    /// The planning grid.
    pub grid: Grid,
    /// One entry per cell (row-major); None = no-fly for the planner.
    pub slots: Vec<Option<CellSlot>>,
}

impl CellAirspace {
    /// Runs the height adjustment on every cell of the grid.
    pub fn compute(air: &dyn Airspace, grid: &Grid, p: &HeightParams, t_s: f64) -> Self {
        let slots = grid.cells().map(|c| adjust_height(air, grid, c, p, t_s)).collect();
        Self { grid: *grid, slots }
    }
    /// The slot of a cell, None when no-fly.
    pub fn slot(&self, c: Cell) -> Option<&CellSlot> {
        self.slots[self.grid.index(c)].as_ref()
    }
    /// True when the planner must not enter the cell.
    pub fn is_no_fly(&self, c: Cell) -> bool {
        self.slot(c).is_none()
    }
    /// Marks a cell no-fly (for example after the navigator found it unreachable).
    pub fn forbid(&mut self, c: Cell) {
        let k = self.grid.index(c);
        self.slots[k] = None;
    }
    /// The paper's waypoint: the valid position in `c` closest to `from`, at the cell's height.
    pub fn waypoint(&self, c: Cell, from: Point2) -> Option<Point3> {
        let s = self.slot(c)?;
        let mut best: Option<(f64, Point2)> = None;
        for v in &s.valid {
            let d = distance_squared(v, &from);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, *v));
            }
        }
        best.map(|(_, v)| v.at_height(s.height_m))
    }
    /// Number of cells the planner may not enter.
    pub fn no_fly_count(&self) -> u32 {
        self.slots.iter().filter(|s| s.is_none()).count() as u32
    }
}

/// Per-planner cache of the [`CellAirspace`], recomputed only when the airspace's active set changes.
#[derive(Clone, Debug, Default)]
pub struct CellCache {
    cached: Option<(u64, HeightParams, Grid, CellAirspace)>,
}

impl CellCache {
    /// The cell airspace for this epoch, with the observation's unreachable cells forbidden.
    pub fn get(&mut self, air: &dyn Airspace, grid: &Grid, p: &HeightParams, t_s: f64, unreachable: &[Cell]) -> CellAirspace {
        let v = air.version_at(t_s) ^ air.fingerprint().rotate_left(29);
        let fresh = match &self.cached {
            Some((cv, cp, cg, _)) => *cv != v || cp != p || cg != grid,
            None => true,
        };
        if fresh {
            self.cached = Some((v, p.clone(), *grid, CellAirspace::compute(air, grid, p, t_s)));
        }
        let mut cells = self.cached.as_ref().map(|c| c.3.clone()).expect("filled above");
        for c in unreachable {
            if c.i < grid.n && c.j < grid.n {
                cells.forbid(*c);
            }
        }
        cells
    }
}
