//! The Greedy baseline: move to the adjacent cell of highest belief (ties at random).

use crate::PlannerError;
use crate::config::PlannerConfig;
use crate::grid::Move;
use crate::height::CellCache;
use crate::planner::{Observation, Plan, Planner, SimRng};
use crate::shrinking::{begin_epoch, single_step};
use rand::RngExt;
use std::time::Instant;

/// The Greedy planner.
pub struct Greedy {
    cfg: PlannerConfig,
    cells: CellCache,
}

impl Greedy {
    /// A greedy planner using the config's height parameters.
    pub fn new(cfg: PlannerConfig) -> Self {
        Self { cfg, cells: CellCache::default() }
    }
}

impl Planner for Greedy {
    fn name(&self) -> &str {
        "greedy"
    }

    fn plan(&mut self, obs: &Observation<'_>, rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let t0 = Instant::now();
        let Some((here, cells)) = begin_epoch(obs, &mut self.cells, &self.cfg.height)? else { return Ok(Plan::default()) };
        let grid = *obs.belief.grid();
        let mut best = Vec::new();
        let mut best_p = f64::NEG_INFINITY;
        for m in Move::ALL {
            let Some(n) = grid.step(here, m).filter(|n| !cells.is_no_fly(*n)) else { continue };
            let p = obs.belief.get(n);
            if p > best_p {
                best_p = p;
                best.clear();
            }
            if p == best_p {
                best.push(n);
            }
        }
        if best.is_empty() {
            return Err(PlannerError::Boxed { i: here.i, j: here.j });
        }
        let pick = best[rng.random_range(0..best.len())];
        Ok(single_step(&cells, obs, pick, t0))
    }
}
