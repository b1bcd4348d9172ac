//! The paper's non-POMCP baselines.

pub mod greedy;
pub mod lawnmower;

pub use greedy::Greedy;
pub use lawnmower::Lawnmower;

use crate::grid::{Cell, Grid, Move};
use crate::height::CellAirspace;
use std::collections::VecDeque;

/// Shortest 4-connected cell path from `from` to `to` through cells that are not no-fly
/// (excluding `from`, including `to`), or None when `to` cannot be reached.
pub fn cell_path(grid: &Grid, cells: &CellAirspace, from: Cell, to: Cell) -> Option<Vec<Cell>> {
    if from == to {
        return Some(Vec::new());
    }
    if cells.is_no_fly(to) {
        return None;
    }
    let mut prev = vec![u32::MAX; grid.len()];
    let s = grid.index(from);
    prev[s] = s as u32;
    let mut q = VecDeque::from([from]);
    while let Some(c) = q.pop_front() {
        for m in Move::ALL {
            let Some(n) = grid.step(c, m) else { continue };
            let k = grid.index(n);
            if prev[k] != u32::MAX || cells.is_no_fly(n) {
                continue;
            }
            prev[k] = grid.index(c) as u32;
            if n == to {
                let mut path = vec![n];
                let mut k = grid.index(c);
                while k != s {
                    path.push(grid.cell(k));
                    k = prev[k] as usize;
                }
                path.reverse();
                return Some(path);
            }
            q.push_back(n);
        }
    }
    None
}
