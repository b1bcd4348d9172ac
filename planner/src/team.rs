//! Planning for a team of drones searching one shared belief: the team planners' kinds, the
//! claimed cells of sequential allocation, and the lawnmower split into strips.
//!
//! Every drone plans alone, from the shared belief. What differs is what it is told about the
//! others:
//! - **Independent** / **Greedy**: nothing beyond the shared belief and the cells any drone has
//!   visited (they may chase the same peak).
//! - **Coordinated** (sequential allocation): the drones plan in turn, and each treats the cells
//!   of the earlier drones' current plans as *claimed* ([`claim`]): a claimed cell pays no
//!   belief token, exactly as a visited cell does in the planner's simulations.
//! - **Strips**: the map split into one strip per drone ([`strips`]), a boustrophedon in each
//!   ([`StripLawnmower`]).

use crate::PlannerError;
use crate::baselines::cell_path;
use crate::baselines::lawnmower::boustrophedon;
use crate::config::PlannerConfig;
use crate::grid::{Cell, Grid};
use crate::height::CellCache;
use crate::planner::{Observation, Plan, Planner, SimRng};
use crate::shrinking::{begin_epoch, single_step};
use std::time::Instant;

/// How a team of drones plans.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TeamPlannerKind {
    /// Each drone runs Shrinking POMCP on the shared belief, unaware of the others' plans.
    Independent,
    /// Shrinking POMCP with sequential allocation: the others' current plans are claimed.
    Coordinated,
    /// The lawnmower split into one strip per drone.
    Strips,
    /// Each drone moves to its adjacent cell of highest shared belief.
    Greedy,
}

impl TeamPlannerKind {
    /// Every team planner, the coordinated one first.
    pub const ALL: [TeamPlannerKind; 4] =
        [TeamPlannerKind::Coordinated, TeamPlannerKind::Independent, TeamPlannerKind::Strips, TeamPlannerKind::Greedy];

    /// Lower-case name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            TeamPlannerKind::Independent => "independent",
            TeamPlannerKind::Coordinated => "coordinated",
            TeamPlannerKind::Strips => "strips",
            TeamPlannerKind::Greedy => "greedy",
        }
    }

    /// The team planner called `name` (as [`name`](Self::name) spells it).
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name.trim().to_ascii_lowercase())
    }

    /// True when a drone is told the cells of the others' current plans.
    pub fn claims(self) -> bool {
        self == TeamPlannerKind::Coordinated
    }
}

/// Marks the `claimed` cells visited in `visited` (row-major, `grid`'s cells): what a drone
/// planning after others takes as already searched. Cells off the grid are ignored.
pub fn claim(visited: &mut [bool], grid: &Grid, claimed: impl IntoIterator<Item = Cell>) {
    for c in claimed {
        if c.i < grid.n && c.j < grid.n {
            let k = grid.index(c);
            if let Some(v) = visited.get_mut(k) {
                *v = true;
            }
        }
    }
}

/// Which way a map is cut into strips.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StripAxis {
    /// Strips of whole columns (cell index `i`), west to east.
    Columns,
    /// Strips of whole rows (cell index `j`), south to north.
    Rows,
}

/// The `k`-th of `count` strips of `grid` along `axis`, as row-major region flags: the cells
/// split as evenly as whole rows or columns allow (strip sizes differ by at most one).
pub fn strips(grid: &Grid, axis: StripAxis, k: usize, count: usize) -> Vec<bool> {
    let n = usize::from(grid.n);
    let count = count.clamp(1, n.max(1));
    let k = k.min(count - 1);
    let (lo, hi) = (k * n / count, (k + 1) * n / count);
    (0..grid.len())
        .map(|idx| {
            let c = grid.cell(idx);
            let x = usize::from(if axis == StripAxis::Columns { c.i } else { c.j });
            (lo..hi).contains(&x)
        })
        .collect()
}

/// A lawnmower that sweeps only its strip: the strip's non-zero-belief cells in boustrophedon
/// order (the whole strip when its belief is all zero), one cell per epoch, as the lawnmower.
pub struct StripLawnmower {
    cfg: PlannerConfig,
    strip: Vec<bool>,
    cells: CellCache,
    pattern: Vec<Cell>,
    done: Vec<bool>,
}

impl StripLawnmower {
    /// A lawnmower over the cells flagged in `strip` (row-major, the planning grid's).
    pub fn new(cfg: PlannerConfig, strip: Vec<bool>) -> Self {
        Self { cfg, strip, cells: CellCache::default(), pattern: Vec::new(), done: Vec::new() }
    }
    /// The sweep order (empty before the first plan).
    pub fn pattern(&self) -> &[Cell] {
        &self.pattern
    }
}

impl Planner for StripLawnmower {
    fn name(&self) -> &str {
        "strips"
    }

    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let t0 = Instant::now();
        let Some((here, cells)) = begin_epoch(obs, &mut self.cells, &self.cfg.height)? else { return Ok(Plan::default()) };
        let grid = *obs.belief.grid();
        if self.strip.len() != grid.len() {
            return Err(PlannerError::param("strip", format!("has {} cells, grid has {}", self.strip.len(), grid.len())));
        }
        if self.pattern.is_empty() {
            let region: Vec<bool> = obs.belief.values().iter().zip(&self.strip).map(|(p, s)| *s && *p > 1e-12).collect();
            self.pattern = boustrophedon(&grid, &region, here);
            if self.pattern.is_empty() {
                self.pattern = boustrophedon(&grid, &self.strip, here);
            }
            self.done = vec![false; self.pattern.len()];
        }
        for (k, c) in self.pattern.iter().enumerate() {
            if *c == here {
                self.done[k] = true;
            }
        }
        // The next pattern cell not yet swept and reachable; a finished sweep starts a new pass.
        for _pass in 0..2 {
            for k in 0..self.pattern.len() {
                if self.done[k] {
                    continue;
                }
                if let Some(path) = cell_path(&grid, &cells, here, self.pattern[k])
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_partition_the_grid_evenly() {
        let grid = Grid::new(10, 100.0);
        for count in 1..=8 {
            for axis in [StripAxis::Columns, StripAxis::Rows] {
                let all: Vec<Vec<bool>> = (0..count).map(|k| strips(&grid, axis, k, count)).collect();
                let sizes: Vec<usize> = all.iter().map(|s| s.iter().filter(|x| **x).count()).collect();
                // Every cell in exactly one strip, strips of whole lines within one line of each other.
                for idx in 0..grid.len() {
                    assert_eq!(all.iter().filter(|s| s[idx]).count(), 1, "cell {idx}, {count} strips");
                }
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 10, "{sizes:?}");
            }
        }
        let west = strips(&grid, StripAxis::Columns, 0, 2);
        assert!(west[grid.index(Cell::new(4, 9))] && !west[grid.index(Cell::new(5, 0))]);
    }

    #[test]
    fn claimed_cells_become_visited_and_off_grid_ones_are_ignored() {
        let grid = Grid::new(4, 40.0);
        let mut v = vec![false; grid.len()];
        claim(&mut v, &grid, [Cell::new(1, 2), Cell::new(9, 9)]);
        assert_eq!(v.iter().filter(|x| **x).count(), 1);
        assert!(v[grid.index(Cell::new(1, 2))]);
    }

    #[test]
    fn names_round_trip() {
        for k in TeamPlannerKind::ALL {
            assert_eq!(TeamPlannerKind::parse(k.name()), Some(k));
        }
        assert_eq!(TeamPlannerKind::parse("dec-mcts"), None);
    }
}
