//! The Lawnmower baseline: go to the nearest non-zero-belief cell, then sweep the non-zero
//! region row by row (boustrophedon) until every target is found, one cell per epoch.

use super::cell_path;
use crate::PlannerError;
use crate::config::PlannerConfig;
use crate::grid::Cell;
use crate::height::CellCache;
use crate::planner::{Observation, Plan, Planner, SimRng};
use crate::shrinking::{begin_epoch, single_step};
use std::time::Instant;

/// Cells with a belief at or below this are "zero" for the sweep.
const ZERO: f64 = 1e-12;

/// The Lawnmower planner (state: its sweep pattern and progress through it).
pub struct Lawnmower {
    cfg: PlannerConfig,
    /// The cells it may sweep (row-major flags; None = the whole map), e.g. one drone's strip.
    region: Option<Vec<bool>>,
    cells: CellCache,
    pattern: Vec<Cell>,
    done: Vec<bool>,
}

impl Lawnmower {
    /// A lawnmower that builds its pattern from the first belief it sees.
    pub fn new(cfg: PlannerConfig) -> Self {
        Self { cfg, region: None, cells: CellCache::default(), pattern: Vec::new(), done: Vec::new() }
    }
    /// A lawnmower that sweeps only the cells flagged in `region` (row-major, the planning
    /// grid's): its non-zero-belief cells, or the whole region when its belief is all zero.
    pub fn in_region(cfg: PlannerConfig, region: Vec<bool>) -> Self {
        Self { region: Some(region), ..Self::new(cfg) }
    }
    /// The sweep order (empty before the first plan).
    pub fn pattern(&self) -> &[Cell] {
        &self.pattern
    }
}

/// The boustrophedon order over the cells of `region` (row-major flags), starting at the row
/// end nearest to `start` and sweeping rows alternately east and west.
pub fn boustrophedon(grid: &crate::Grid, region: &[bool], start: Cell) -> Vec<Cell> {
    let rows: Vec<u16> = (0..grid.n).filter(|j| (0..grid.n).any(|i| region[grid.index(Cell::new(i, *j))])).collect();
    if rows.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = (rows[0], *rows.last().expect("non-empty"));
    let rows: Vec<u16> = if start.j.abs_diff(lo) <= start.j.abs_diff(hi) { rows } else { rows.into_iter().rev().collect() };
    let first: Vec<u16> = (0..grid.n).filter(|i| region[grid.index(Cell::new(*i, rows[0]))]).collect();
    let mut east = start.i.abs_diff(first[0]) <= start.i.abs_diff(*first.last().expect("non-empty"));
    let mut out = Vec::new();
    for j in rows {
        let mut row: Vec<Cell> = (0..grid.n).map(|i| Cell::new(i, j)).filter(|c| region[grid.index(*c)]).collect();
        if !east {
            row.reverse();
        }
        out.extend(row);
        east = !east;
    }
    out
}

impl Planner for Lawnmower {
    fn name(&self) -> &str {
        if self.region.is_some() { "strips" } else { "lawnmower" }
    }

    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let t0 = Instant::now();
        let Some((here, cells)) = begin_epoch(obs, &mut self.cells, &self.cfg.height)? else { return Ok(Plan::default()) };
        let grid = *obs.belief.grid();
        if let Some(r) = &self.region
            && r.len() != grid.len()
        {
            return Err(PlannerError::param("region", format!("has {} cells, grid has {}", r.len(), grid.len())));
        }
        if self.pattern.is_empty() {
            let allowed = |k: usize| self.region.as_ref().is_none_or(|r| r[k]);
            let nonzero: Vec<bool> = obs.belief.values().iter().enumerate().map(|(k, p)| allowed(k) && *p > ZERO).collect();
            self.pattern = boustrophedon(&grid, &nonzero, here);
            if self.pattern.is_empty() {
                let whole: Vec<bool> = (0..grid.len()).map(allowed).collect();
                self.pattern = boustrophedon(&grid, &whole, here);
            }
            self.done = vec![false; self.pattern.len()];
        }
        for (k, c) in self.pattern.iter().enumerate() {
            if *c == here {
                self.done[k] = true;
            }
        }
        // Next pattern cell not yet swept and reachable; a finished sweep starts a new pass.
        for _pass in 0..2 {
            for k in 0..self.pattern.len() {
                if self.done[k] {
                    continue;
                }
                let goal = self.pattern[k];
                if let Some(path) = cell_path(&grid, &cells, here, goal)
                    && let Some(first) = path.first()
                {
                    return Ok(single_step(&cells, obs, *first, t0));
                }
                self.done[k] = true;
            }
            self.done.iter_mut().for_each(|d| *d = false);
        }
        Err(PlannerError::Boxed { i: here.i, j: here.j })
    }
}
