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
use std::collections::HashMap;
use std::rc::Rc;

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
    /// Cells with belief mass entered since the root, in order (row-major indices, repeats
    /// kept): the simulation's own misses, which the expected leaf value conditions on. Kept
    /// only under [`RolloutKind::ExpectedAStar`] (empty otherwise: no cost in the other leaves).
    pub entered: Vec<u32>,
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
    /// Normalised belief `P_i` per cell: where the targets may be (the particles' prior and the
    /// expected A* value).
    pub p_norm: &'a [f64],
    /// Token weight alpha.
    pub alpha: f64,
    /// Probability that entering a target's cell captures it.
    pub p_detect: f64,
    /// Leaf evaluation.
    pub rollout: RolloutKind,
    /// Per-cell first-visit token R_token and sparsity value (the normalised current belief, or
    /// the initial one under [`crate::BeliefReading::Initial`]).
    pub token: &'a [f64],
    /// Shortest-path table for the A* leaf values (fields filled lazily, possibly shared).
    pub distances: &'a DistanceTable,
    /// Scratch for computing a missing field of `distances`.
    pub search: &'a RefCell<RasterSearch>,
    /// This search's memo of [`RolloutKind::ExpectedAStar`] (a fresh one per search).
    pub leaf_memo: &'a LeafMemo,
    /// How the targets move each simulated step (None = they stand still).
    pub motion: Option<&'a crate::TargetKernel>,
}

/// The belief's cells with mass as seen from one lattice point, nearest first.
#[derive(Debug)]
struct Reach {
    /// Moves (shortest-path length / cell size) to each cell.
    moves: Vec<f64>,
    /// Normalised belief of each cell.
    p: Vec<f64>,
    /// gamma^moves of each cell.
    w: Vec<f64>,
    /// prefix[j] = sum of p w over the first j cells (for the one-target case).
    prefix: Vec<f64>,
    /// Position of each grid cell (row-major index) in the lists above; `u32::MAX` if absent.
    rank_of: Vec<u32>,
}

/// Memo of the expected A* leaf value: for each lattice point a leaf was evaluated at, every cell
/// with belief mass sorted by its shortest-path length (filled once per epoch: the belief, the
/// airspace and the discount are fixed within one search).
#[derive(Debug, Default)]
pub struct LeafMemo {
    reach: RefCell<HashMap<usize, Rc<Reach>>>,
    /// The fields the planner needed before and during this search (what its clock pays for).
    needed: RefCell<FieldsNeeded>,
    /// Fields this search needed that the planner had not needed before.
    new_fields: std::cell::Cell<u32>,
    /// How many distinct lattice points this search is expected to evaluate leaves at.
    expected_points: usize,
}

/// Distinct lattice points a search of `iterations` is expected to evaluate leaves at: 4% of the
/// iterations (3000 iterations evaluated 97 / 140 / 112 points on the 1 km town at N = 20 / 40 / 80
/// and 111 on the neighbourhood), unbounded for a search without an iteration budget. Only
/// which fields are computed follows from it, never a length.
pub fn expected_leaf_points(iterations: u32) -> usize {
    if iterations == 0 { usize::MAX } else { (iterations as usize).div_ceil(25) }
}

/// The shortest-path fields a planner has needed from one distance table: what a modelled clock
/// has charged it, whatever a shared cache already held (so the charge is the same on any
/// thread count and in any order of the missions sharing the cache).
#[derive(Clone, Debug, Default)]
pub struct FieldsNeeded {
    /// Per target cell (row-major): its field (lengths from every lattice point) was needed.
    targets: Vec<bool>,
    /// Lattice points whose field (lengths to every cell) was needed.
    points: std::collections::HashSet<usize>,
}

impl FieldsNeeded {
    /// Number of fields needed: target cells plus lattice points.
    pub fn len(&self) -> usize {
        self.targets.iter().filter(|t| **t).count() + self.points.len()
    }
    /// True when no field was needed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    fn has_target(&self, k: usize) -> bool {
        self.targets.get(k).copied().unwrap_or(false)
    }
}

impl LeafMemo {
    /// A memo for a planner that needed `needed` in its earlier searches on the same table and
    /// expects this search to evaluate leaves at about `expected_points` distinct lattice points
    /// (see [`expected_leaf_points`]).
    pub fn after(needed: FieldsNeeded, expected_points: usize) -> Self {
        Self { needed: RefCell::new(needed), expected_points, ..Self::default() }
    }
    /// Everything needed so far (the earlier searches' and this one's), for the next search.
    pub fn into_needed(self) -> FieldsNeeded {
        self.needed.into_inner()
    }
    /// Fields this search needed that the planner had not needed before (each one Dijkstra over
    /// the raster): what a modelled clock charges the search for its shortest paths.
    pub fn new_fields(&self) -> u32 {
        self.new_fields.get()
    }
    /// Row-major indices of the target cells whose field the planner has needed, ascending.
    pub fn fields_asked(&self) -> Vec<usize> {
        self.needed.borrow().targets.iter().enumerate().filter(|(_, a)| **a).map(|(k, _)| k).collect()
    }
    fn ask_field(&self, k: usize, cells: usize) {
        let mut n = self.needed.borrow_mut();
        if n.targets.len() < cells {
            n.targets.resize(cells, false);
        }
        if !n.targets[k] {
            n.targets[k] = true;
            self.new_fields.set(self.new_fields.get() + 1);
        }
    }
    fn ask_point(&self, li: usize) {
        if self.needed.borrow_mut().points.insert(li) {
            self.new_fields.set(self.new_fields.get() + 1);
        }
    }
    /// How the lengths from lattice point `li` to the cells `mass` are best had: true = one
    /// field from the point, false = the cells' own fields (each field is one Dijkstra). Free
    /// routes first (fields already needed). Otherwise points while more cell fields are missing
    /// than the points needed so far and than this search is expected to need: a search that
    /// needs fewer points than there are cells with mass (the 1 km town at N = 40: ~140 points,
    /// 182 cells) pays for points only, one whose cells are few pays for the cells at once, and
    /// whatever the searches ask later the planner's field work stays within twice the cheaper
    /// of the two ways (once the points reach the missing cells, it pays for the cells). Decided
    /// on what this planner needed, never on the shared cache, so the charge does not depend
    /// on other missions.
    fn route_from_point(&self, li: usize, mass: &[usize], allowed: bool) -> bool {
        if !allowed {
            return false;
        }
        let n = self.needed.borrow();
        let missing = mass.iter().filter(|&&k| !n.has_target(k)).count();
        if missing == 0 {
            return false;
        }
        n.points.contains(&li) || missing > n.points.len().max(self.expected_points)
    }
}

impl SearchPomdp<'_> {
    /// Shortest-path length from `from` to `target` (see [`DistanceTable::length_m`]), noting
    /// that this search needed `target`'s field.
    fn length_m(&self, from: Point2, target: Cell, search: &mut RasterSearch) -> f64 {
        self.leaf_memo.ask_field(self.grid.index(target), self.grid.len());
        self.distances.length_m(from, target, search)
    }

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
            let l = self.length_m(s.pos, cell, &mut search);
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

    /// The belief's cells with mass as seen from `pos`'s lattice point, nearest first (memoised).
    fn reach(&self, pos: Point2, discount: f64) -> Option<Rc<Reach>> {
        let li = self.distances.lattice_index(pos)?;
        if let Some(r) = self.leaf_memo.reach.borrow().get(&li) {
            return Some(Rc::clone(r));
        }
        let cs = self.grid.cell_size();
        let mass: Vec<usize> = self.p_norm.iter().enumerate().filter(|(_, p)| **p > 0.0).map(|(k, _)| k).collect();
        let mut search = self.search.borrow_mut();
        // The route decides what this search is charged; the table computes only what it lacks
        // (a shared cache may hold either kind already, with the same lengths).
        let from_point = self.leaf_memo.route_from_point(li, &mass, self.distances.point_fields());
        if from_point {
            self.leaf_memo.ask_point(li);
        } else {
            mass.iter().for_each(|&k| self.leaf_memo.ask_field(k, self.grid.len()));
        }
        if !self.distances.has_from(li) && mass.iter().any(|&k| !self.distances.has_field(k)) {
            if from_point {
                self.distances.fill_from(li, &mut search);
            } else {
                // Every cell with mass is needed at once: compute the missing fields in parallel.
                self.distances.fill(&mass);
            }
        }
        // The same lengths by either route (`length_at` reads the point's field where it has one).
        let mut v: Vec<(f64, u32, f64)> = mass
            .iter()
            .map(|&k| (self.distances.length_at(li, pos, k, &mut search) / cs, k as u32, self.p_norm[k]))
            .filter(|r| r.0.is_finite())
            .collect();
        // Lengths are >= 0, so their bits sort as the numbers do; (moves, cell) keys are unique,
        // so the unstable sort gives the one order.
        v.sort_unstable_by_key(|r| (r.0.to_bits(), r.1));
        let w: Vec<f64> = v.iter().map(|r| discount.powf(r.0)).collect();
        let mut prefix = Vec::with_capacity(v.len() + 1);
        prefix.push(0.0);
        for (r, w) in v.iter().zip(&w) {
            prefix.push(prefix.last().copied().unwrap_or(0.0) + r.2 * w);
        }
        let mut rank_of = vec![u32::MAX; self.grid.len()];
        for (j, r) in v.iter().enumerate() {
            rank_of[r.1 as usize] = j as u32;
        }
        let reach = Rc::new(Reach { rank_of, moves: v.iter().map(|r| r.0).collect(), p: v.iter().map(|r| r.2).collect(), w, prefix });
        self.leaf_memo.reach.borrow_mut().insert(li, Rc::clone(&reach));
        Some(reach)
    }

    /// The paper's f(L) = gamma^(L / cell size) for the nearest uncaptured target, in
    /// expectation over where the targets may be rather than at the cells this particle drew:
    /// `E[gamma^(moves to the nearest of r targets)]`, each of the `r` uncaptured targets
    /// independently distributed as the normalised belief, updated by the simulation's own
    /// misses (a cell entered `n` times since the root keeps `(1 - p_detect)^n` of its mass: with
    /// the default p_detect = 1, a target there would have been captured). Targets beyond the
    /// search horizon count zero, as in [`RolloutKind::AStar`].
    ///
    /// Why: the particle's own draw is the leaf's main noise. With one target left between two
    /// distant peaks, the drawn target sits in one peak or the other and the leaf value jumps
    /// with it, while the difference between two moves is one step of discount, (1 - gamma) V,
    /// about 0.5% of V at gamma = 0.995. Deep tree nodes hold a handful of particles, so
    /// Shrinking's argmax sequence through them wandered (measured on `worlds/two_peaks.ron`).
    /// The expectation is the same value without that noise (Rao-Blackwellised).
    fn expected_astar_value(&self, s: &SearchState, depth: usize, cfg: &PomcpConfig) -> f64 {
        let r = s.targets.len() as i32 - s.captured.count_ones() as i32;
        if r <= 0 {
            return 0.0;
        }
        let Some(reach) = self.reach(s.pos, cfg.discount) else { return 0.0 };
        let horizon = cfg.max_depth as f64 - depth as f64;
        let cut = reach.moves.partition_point(|m| *m <= horizon);
        // The entered cells that carry mass: (rank in `reach`, share of their mass kept).
        let miss = (1.0 - self.p_detect).clamp(0.0, 1.0);
        let mut missed: Vec<(usize, f64)> = Vec::new();
        let mut lost = 0.0;
        for (i, k) in s.entered.iter().enumerate() {
            if s.entered[..i].contains(k) {
                continue; // counted at its first entry
            }
            let p = self.p_norm[*k as usize];
            let kept = miss.powi(s.entered.iter().filter(|e| *e == k).count() as i32);
            lost += p * (1.0 - kept);
            if let Some(j) = reach.rank(*k) {
                missed.push((j, kept));
            }
        }
        let mass = 1.0 - lost;
        if mass <= 1e-12 {
            return 0.0;
        }
        missed.sort_unstable_by_key(|m| m.0);
        if r == 1 {
            // One target: a sum, read from the prefix sums less what the misses removed.
            let gone: f64 = missed.iter().filter(|m| m.0 < cut).map(|&(j, kept)| reach.p[j] * (1.0 - kept) * reach.w[j]).sum();
            return ((reach.prefix[cut] - gone) / mass).max(0.0);
        }
        // Several: the nearest is cell j with probability (1 - F_(j-1))^r - (1 - F_j)^r, F the
        // cumulative renormalised mass in order of distance.
        let (mut value, mut cum, mut surv) = (0.0, 0.0, 1.0f64);
        let mut next = missed.iter().peekable();
        for j in 0..cut {
            let kept = match next.peek() {
                Some(&&(m, kept)) if m == j => {
                    next.next();
                    kept
                }
                _ => 1.0,
            };
            cum += reach.p[j] * kept / mass;
            let after = (1.0 - cum).max(0.0).powi(r);
            value += reach.w[j] * (surv - after);
            surv = after;
            if surv <= 0.0 {
                break;
            }
        }
        value
    }

    /// [`RolloutKind::NextCell`]: f(L) of the A* path into a random neighbouring cell, then its
    /// reward and a random rollout to terminal, discounted one move.
    fn next_cell_value<R: Rng + ?Sized>(&self, s: &SearchState, depth: usize, cfg: &PomcpConfig, rng: &mut R) -> f64 {
        if depth >= cfg.max_depth || s.all_captured() {
            return 0.0;
        }
        let legal = |a: &usize| self.target_cell(s.cell, *a).is_some();
        let n = (0..4).filter(legal).count();
        if n == 0 {
            return 0.0;
        }
        let Some(a) = (0..4).filter(legal).nth(rng.random_range(0..n)) else { return 0.0 };
        let from = s.pos;
        let mut next = s.clone();
        let st = self.step(&mut next, a, rng);
        let l = self.length_m(from, next.cell, &mut self.search.borrow_mut());
        let f = if l.is_finite() { cfg.discount.powf(l / self.grid.cell_size()) } else { 0.0 };
        let rest = if st.terminal { 0.0 } else { cfg.discount * random_rollout(self, &next, depth + 1, cfg, rng) };
        f + st.reward + rest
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
                if best.is_none_or(|(bp, _)| self.token[ni] > bp) {
                    best = Some((self.token[ni], a));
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

impl Reach {
    /// Position of cell `k` in the lists, None when it carries no mass (or no path length).
    fn rank(&self, k: u32) -> Option<usize> {
        self.rank_of.get(k as usize).filter(|j| **j != u32::MAX).map(|j| *j as usize)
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
        if self.rollout == RolloutKind::ExpectedAStar && self.p_norm[k] > 0.0 {
            s.entered.push(k as u32);
        }
        let mut reward = 0.0;
        if s.visit(k) {
            reward += self.alpha * self.token[k];
        }
        // The targets drive on while the drone crosses the cell.
        if let Some(kernel) = self.motion {
            for t in 0..s.targets.len() {
                if s.captured >> t & 1 == 0 {
                    s.targets[t] = kernel.step(s.targets[t], rng);
                }
            }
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
            RolloutKind::ExpectedAStar => self.expected_astar_value(s, depth, cfg),
            RolloutKind::Greedy { depth: len } => self.greedy_value(s, depth, len, cfg, rng),
            RolloutKind::Random => random_rollout(self, s, depth, cfg, rng),
            RolloutKind::NextCell => self.next_cell_value(s, depth, cfg, rng),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cell is found at its own position in the memo whatever float its distance was sorted
    /// on (ties and rounding cannot hide it, so its miss always removes its mass); a cell
    /// without mass is not found.
    #[test]
    fn rank_is_the_cells_position_in_the_memo() {
        let mut rank_of = vec![u32::MAX; 10];
        for (j, c) in [7u32, 3, 9, 4].into_iter().enumerate() {
            rank_of[c as usize] = j as u32;
        }
        let reach = Reach { moves: vec![1.0, 2.0, 2.0, 3.5], p: vec![0.25; 4], w: vec![1.0; 4], prefix: vec![0.0; 5], rank_of };
        assert_eq!(reach.rank(9), Some(2));
        assert_eq!(reach.rank(4), Some(3));
        assert_eq!(reach.rank(5), None, "not a cell with mass");
        assert_eq!(reach.rank(99), None, "not a cell of the grid");
    }
}
