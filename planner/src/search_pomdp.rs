//! The paper's search POMDP on the N x N grid.
//!
//! State: the drone's cell and exact position, the cells visited so far, the
//! target cells (sampled from the belief at the root, `s0 ~ b0`) and which are
//! captured. Actions: W, S, E, N to the adjacent cell; the new exact position
//! is the valid position of that cell closest to the drone. Reward:
//! `R = R_target + alpha * R_token` with R_target = 1 per target captured and
//! R_token = the normalised belief of a cell on its first visit. Observation:
//! `(new cell, captured something)` — discrete, so tree nodes are shared.

use crate::astar::RasterSearch;
use crate::config::RolloutKind;
use crate::geom::Point2;
use crate::grid::{Cell, Grid, Move};
use crate::height::CellAirspace;
use crate::pomcp::{PomcpConfig, Pomdp, Step, random_rollout};
use crate::rollout::DistanceTable;
use rand::{Rng, RngExt};
use std::cell::RefCell;

/// Hidden state of the search POMDP.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchState {
    /// The drone's cell.
    pub cell: Cell,
    /// The drone's exact horizontal position.
    pub pos: Point2,
    /// Visited cells as a bitset over row-major cell indices.
    pub visited: Vec<u64>,
    /// Row-major cell index of each target (at most 64 targets).
    pub targets: Vec<u32>,
    /// Bit t set when target t is captured.
    pub captured: u64,
}

impl SearchState {
    /// True when cell index `k` has been visited.
    pub fn is_visited(&self, k: usize) -> bool {
        self.visited[k / 64] >> (k % 64) & 1 == 1
    }
    /// Marks cell index `k` visited; returns true if it was new.
    pub fn visit(&mut self, k: usize) -> bool {
        let was = self.is_visited(k);
        self.visited[k / 64] |= 1 << (k % 64);
        !was
    }
    /// True when every target is captured.
    pub fn all_captured(&self) -> bool {
        let n = self.targets.len();
        n == 0 || self.captured.count_ones() as usize == n
    }
}

/// Observation in the tree: the cell entered and whether a target was captured there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SearchObs {
    /// Row-major index of the cell entered.
    pub cell: u32,
    /// True when the move captured a target.
    pub captured: bool,
}

/// The generative search model of one decision epoch.
pub struct SearchPomdp<'a> {
    /// Planning grid.
    pub grid: Grid,
    /// Valid positions and no-fly cells for this epoch.
    pub cells: &'a CellAirspace,
    /// Normalised belief `P_i` per cell.
    pub p_norm: &'a [f64],
    /// Token weight alpha.
    pub alpha: f64,
    /// Probability that entering a target's cell captures it.
    pub p_detect: f64,
    /// Leaf evaluation.
    pub rollout: RolloutKind,
    /// Shortest-path table for [`RolloutKind::AStar`] (fields filled lazily, possibly shared).
    pub distances: &'a DistanceTable,
    /// Scratch for computing a missing field of `distances`.
    pub search: &'a RefCell<RasterSearch>,
}

impl SearchPomdp<'_> {
    /// Cell reached by action `a` from `c` if it is inside the map and not no-fly.
    pub fn target_cell(&self, c: Cell, a: usize) -> Option<Cell> {
        self.grid.step(c, Move::ALL[a]).filter(|n| !self.cells.is_no_fly(*n))
    }

    fn astar_value(&self, s: &SearchState, depth: usize, cfg: &PomcpConfig) -> f64 {
        let mut search = self.search.borrow_mut();
        let cs = self.grid.cell_size();
        let mut best = f64::INFINITY;
        for (t, &tc) in s.targets.iter().enumerate() {
            if s.captured >> t & 1 == 1 {
                continue;
            }
            let cell = self.grid.cell(tc as usize);
            let l = self.distances.length_m(s.pos, cell, &mut search);
            best = best.min(l);
        }
        if !best.is_finite() {
            return 0.0;
        }
        // f(L) = gamma^(L / cell size): a target L metres away is worth its capture reward
        // discounted by the moves needed to get there; zero beyond the search horizon.
        let moves = best / cs;
        if depth as f64 + moves > cfg.max_depth as f64 {
            return 0.0;
        }
        cfg.discount.powf(moves)
    }

    fn greedy_value<R: Rng + ?Sized>(&self, s: &SearchState, depth: usize, len: usize, cfg: &PomcpConfig, rng: &mut R) -> f64 {
        let mut s = s.clone();
        let mut total = 0.0;
        let mut disc = 1.0;
        for d in 0..len {
            if depth + d >= cfg.max_depth || s.all_captured() {
                break;
            }
            // Highest-belief unvisited neighbour; ties and dead ends resolved at random.
            let off = rng.random_range(0..4usize);
            let mut best: Option<(f64, usize)> = None;
            let mut any_legal = None;
            for k in 0..4 {
                let a = (k + off) % 4;
                let Some(n) = self.target_cell(s.cell, a) else { continue };
                any_legal.get_or_insert(a);
                let ni = self.grid.index(n);
                if s.is_visited(ni) {
                    continue;
                }
                if best.is_none_or(|(bp, _)| self.p_norm[ni] > bp) {
                    best = Some((self.p_norm[ni], a));
                }
            }
            let Some(a) = best.map(|b| b.1).or(any_legal) else { break };
            let st = self.step(&mut s, a, rng);
            total += disc * st.reward;
            disc *= cfg.discount;
            if st.terminal {
                break;
            }
        }
        total
    }
}

impl Pomdp for SearchPomdp<'_> {
    type State = SearchState;
    type Obs = SearchObs;

    fn num_actions(&self) -> usize {
        4
    }

    fn legal(&self, s: &SearchState, a: usize) -> bool {
        self.target_cell(s.cell, a).is_some()
    }

    fn is_terminal(&self, s: &SearchState) -> bool {
        s.all_captured()
    }

    fn step<R: Rng + ?Sized>(&self, s: &mut SearchState, a: usize, rng: &mut R) -> Step<SearchObs> {
        let Some(next) = self.target_cell(s.cell, a) else {
            // Illegal moves are never selected by the solver; stay put defensively.
            let k = self.grid.index(s.cell) as u32;
            return Step { obs: SearchObs { cell: k, captured: false }, reward: 0.0, terminal: s.all_captured() };
        };
        let k = self.grid.index(next);
        s.pos = self.cells.waypoint(next, s.pos).map(|w| w.xy()).unwrap_or_else(|| self.grid.center(next));
        s.cell = next;
        let mut reward = 0.0;
        if s.visit(k) {
            reward += self.alpha * self.p_norm[k];
        }
        let mut captured = false;
        for t in 0..s.targets.len() {
            if s.targets[t] as usize == k && s.captured >> t & 1 == 0 && (self.p_detect >= 1.0 || rng.random::<f64>() < self.p_detect) {
                s.captured |= 1 << t;
                reward += 1.0;
                captured = true;
            }
        }
        Step { obs: SearchObs { cell: k as u32, captured }, reward, terminal: s.all_captured() }
    }

    fn rollout<R: Rng + ?Sized>(&self, s: &SearchState, depth: usize, cfg: &PomcpConfig, rng: &mut R) -> f64 {
        match self.rollout {
            RolloutKind::AStar => self.astar_value(s, depth, cfg),
            RolloutKind::Greedy { depth: len } => self.greedy_value(s, depth, len, cfg, rng),
            RolloutKind::Random => random_rollout(self, s, depth, cfg, rng),
        }
    }
}
