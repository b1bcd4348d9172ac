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
//! - **Dec-MCTS** (after Best et al., IJRR 2019; see [`crate::dec_mcts`]): each drone publishes
//!   a distribution over its Shrinking sequences, and every simulation of another drone's
//!   search samples one of them and claims its cells.
//! - **Strips**: the map split into one strip per drone ([`strips`]), a boustrophedon in each
//!   ([`StripLawnmower`], the lawnmower restricted to its strip).

use crate::grid::{Cell, Grid};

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
    /// Shrinking POMCP, Dec-MCTS-style: each simulation claims a sequence sampled from each
    /// other drone's published distribution ([`crate::dec_mcts`]).
    DecMcts,
}

impl TeamPlannerKind {
    /// Every team planner, the coordinated one first.
    pub const ALL: [TeamPlannerKind; 5] = [
        TeamPlannerKind::Coordinated,
        TeamPlannerKind::Independent,
        TeamPlannerKind::Strips,
        TeamPlannerKind::Greedy,
        TeamPlannerKind::DecMcts,
    ];

    /// Lower-case name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            TeamPlannerKind::Independent => "independent",
            TeamPlannerKind::Coordinated => "coordinated",
            TeamPlannerKind::Strips => "strips",
            TeamPlannerKind::Greedy => "greedy",
            TeamPlannerKind::DecMcts => "dec-mcts",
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

    /// True when the drones publish their intents and sample the others' (Dec-MCTS-style).
    pub fn shares_intents(self) -> bool {
        self == TeamPlannerKind::DecMcts
    }

    /// Every name, comma-separated (for messages).
    pub fn names() -> String {
        Self::ALL.map(Self::name).join(", ")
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

/// A lawnmower that sweeps only its strip (see [`strips`]): the lawnmower restricted to a region.
pub type StripLawnmower = crate::baselines::lawnmower::Lawnmower;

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
        assert_eq!(TeamPlannerKind::parse("Dec-MCTS"), Some(TeamPlannerKind::DecMcts));
        assert_eq!(TeamPlannerKind::parse("decmcts"), None);
    }
}
