//! Shrinking POMCP (the paper's planner) and plain POMCP ("MCTS"), as [`Planner`]s.
//!
//! Both build the same POMCP tree over the [`SearchPomdp`]. MCTS then emits
//! the best root action only. Shrinking follows `argmax_a Q` down the tree
//! (through the "nothing captured" observation branch) and emits the whole
//! action sequence until it enters a non-sparse cell (normalised belief
//! `P > P_eps`) or holds `max_level` actions — the paper's GetActionSequence.
//! Two edge cases the paper leaves open: the sequence always holds at least
//! one action (the root cell's own sparsity is not tested), and it stops
//! early where the tree has no deeper node to follow.
//!
//! With `reuse_tree` (off by default) the tree outlives the epoch: the next search starts from
//! the node the executed moves and the observations that arrived lead to (see
//! [`crate::reuse`] for how that branch is found and which belief is the truth).

use crate::astar::RasterSearch;
use crate::baselines::{Greedy, Lawnmower};
use crate::belief::CellSampler;
use crate::config::{PlannerConfig, PlannerKind};
use crate::geom::Finite;
use crate::grid::Grid;
use crate::height::{CellAirspace, CellCache};
use crate::planner::{Observation, Plan, PlanStats, PlanStep, Planner, SimRng};
use crate::pomcp::Pomcp;
use crate::reuse::EmittedPlan;
use crate::rollout::DistanceCache;
use crate::search_pomdp::{FieldsNeeded, LeafMemo, SearchObs, SearchPomdp, SearchState};
use crate::{BeliefReading, Cell, Intent, PlannerError};
use std::cell::RefCell;
use std::sync::Arc;
use std::time::Instant;

/// Room reserved for the cells with mass one simulation enters (its tree path and rollout).
const ENTERED_RESERVE: usize = 32;

/// Builds the planner a config names, checking the config first.
pub fn build_planner(cfg: &PlannerConfig, grid: &Grid) -> Result<Box<dyn Planner + Send>, PlannerError> {
    build_planner_sharing(cfg, grid, &Arc::default())
}

/// [`build_planner`], with the POMCP planners' shortest-path fields kept in `cache`, so that
/// every planner flying the same world computes each field once (results are unchanged).
pub fn build_planner_sharing(
    cfg: &PlannerConfig,
    grid: &Grid,
    cache: &Arc<DistanceCache>,
) -> Result<Box<dyn Planner + Send>, PlannerError> {
    cfg.validate()?;
    grid.validate()?;
    Ok(match cfg.kind {
        PlannerKind::Shrinking | PlannerKind::Mcts => Box::new(ShrinkingPomcp::new(cfg.clone())?.with_distance_cache(Arc::clone(cache))),
        PlannerKind::Lawnmower => Box::new(Lawnmower::new(cfg.clone())),
        PlannerKind::Greedy => Box::new(Greedy::new(cfg.clone())),
    })
}

/// Checks an observation against the belief's grid; returns the drone's cell.
pub(crate) fn check_observation(obs: &Observation<'_>) -> Result<Cell, PlannerError> {
    let grid = obs.belief.grid();
    let p = obs.position;
    if !p.is_finite() {
        return Err(PlannerError::Start { x: p.x, y: p.y, why: "position is not finite".into() });
    }
    let Some(cell) = grid.cell_of(p.xy()) else {
        return Err(PlannerError::Start { x: p.x, y: p.y, why: format!("outside the {} m map", grid.size_m) });
    };
    if obs.visited.len() != grid.len() {
        return Err(PlannerError::param("visited", format!("has {} cells, grid has {}", obs.visited.len(), grid.len())));
    }
    Ok(cell)
}

/// The common start of a decision epoch: the drone's cell and this epoch's cell airspace
/// (unreachable cells forbidden), or None when no target remains (the plan is then empty).
pub(crate) fn begin_epoch(
    obs: &Observation<'_>,
    cache: &mut CellCache,
    height: &crate::HeightParams,
) -> Result<Option<(Cell, CellAirspace)>, PlannerError> {
    let here = check_observation(obs)?;
    if obs.targets_remaining == 0 {
        return Ok(None);
    }
    Ok(Some((here, cache.get(obs.airspace, obs.belief.grid(), height, obs.time_s, obs.unreachable))))
}

/// A one-step plan into `cell` (what the baselines emit each epoch).
pub(crate) fn single_step(cells: &CellAirspace, obs: &Observation<'_>, cell: Cell, t0: Instant) -> Plan {
    let steps = waypoints(cells, obs.position.xy(), &[cell]);
    Plan { steps, stats: PlanStats { time_s: t0.elapsed().as_secs_f64(), no_fly_cells: cells.no_fly_count(), ..Default::default() } }
}

/// Turns a cell sequence into waypoints: each the valid position closest to the previous one.
pub(crate) fn waypoints(cells: &CellAirspace, from: crate::Point2, seq: &[Cell]) -> Vec<PlanStep> {
    let mut pos = from;
    seq.iter()
        .filter_map(|c| {
            let w = cells.waypoint(*c, pos)?;
            pos = w.xy();
            Some(PlanStep { cell: *c, waypoint: w })
        })
        .collect()
}

/// The Shrinking POMCP planner; with `kind = Mcts` it is the plain POMCP baseline.
pub struct ShrinkingPomcp {
    cfg: PlannerConfig,
    cells: CellCache,
    distances: Arc<DistanceCache>,
    search: RefCell<RasterSearch>,
    /// The normalised belief of the first decision epoch (for [`BeliefReading::Initial`]).
    initial: Option<Vec<f64>>,
    /// The search tree, kept between epochs when `reuse_tree` is on.
    tree: Pomcp<SearchPomdp<'static>>,
    /// The last plan this planner emitted (where the kept tree's root was).
    last: Option<EmittedPlan>,
    /// Per distance table this planner has used: the fields it has needed so far (what a
    /// modelled clock has charged it for).
    fields_needed: Vec<((u64, u64, u64), FieldsNeeded)>,
    /// The targets' motion over one planning step, used when `target_motion_model` is on.
    target_motion: Option<Arc<crate::TargetKernel>>,
    /// The other drones' published intents (Dec-MCTS-style), once a team has told any: every
    /// simulation then claims one sampled sequence of each, and the planner publishes its own.
    team: Option<Vec<Intent>>,
    /// What this planner published after its last search (with `team` set).
    intent: Option<Intent>,
}

impl ShrinkingPomcp {
    /// A planner with this config (`kind` must be Shrinking or Mcts).
    pub fn new(cfg: PlannerConfig) -> Result<Self, PlannerError> {
        cfg.validate()?;
        if !matches!(cfg.kind, PlannerKind::Shrinking | PlannerKind::Mcts) {
            return Err(PlannerError::param("kind", "ShrinkingPomcp plays only Shrinking or Mcts"));
        }
        let tree = Pomcp::with_num_actions(4, cfg.pomcp.clone());
        Ok(Self {
            cfg,
            cells: CellCache::default(),
            distances: Arc::default(),
            search: RefCell::new(RasterSearch::new()),
            initial: None,
            tree,
            last: None,
            fields_needed: Vec::new(),
            target_motion: None,
            team: None,
            intent: None,
        })
    }
    /// Shares a shortest-path cache with other planners flying the same world (every seed of an
    /// experiment, or a mission's fallback); results are the same, only computed once.
    pub fn with_distance_cache(mut self, cache: Arc<DistanceCache>) -> Self {
        self.distances = cache;
        self
    }
    /// The configuration.
    pub fn config(&self) -> &PlannerConfig {
        &self.cfg
    }
    /// How many shortest-path fields the A* rollouts sharing this planner's cache have computed (cache misses).
    pub fn distance_fields_computed(&self) -> usize {
        self.distances.fields_computed()
    }
}

impl ShrinkingPomcp {
    /// The fields this planner has needed from the table with `key` so far (taken out; put back
    /// with [`ShrinkingPomcp::keep_needed`] after the search).
    fn take_needed(&mut self, key: (u64, u64, u64)) -> FieldsNeeded {
        self.fields_needed.iter_mut().find(|(k, _)| *k == key).map(|(_, n)| std::mem::take(n)).unwrap_or_default()
    }
    fn keep_needed(&mut self, key: (u64, u64, u64), needed: FieldsNeeded) {
        match self.fields_needed.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n = needed,
            None => self.fields_needed.push((key, needed)),
        }
    }
}

/// The paper's GetActionSequence: from the root follow `argmax_a Q` while the entered cell is
/// sparse (`P <= p_eps`), stopping after `max_level` actions or where the tree ends.
/// Returns the actions and the cells they enter.
pub fn action_sequence<T: crate::Pomdp<State = SearchState, Obs = SearchObs>>(
    tree: &Pomcp<T>,
    model: &SearchPomdp<'_>,
    root_cell: Cell,
    p_eps: f64,
    max_level: usize,
) -> (Vec<usize>, Vec<Cell>) {
    sequence_from(tree, model, root_cell, None, p_eps, max_level)
}

/// The sequence GetActionSequence would emit had the root's best action been `first` (the
/// root's `argmax_a Q` when None): `first`, then the rule of [`action_sequence`].
pub fn sequence_from<T: crate::Pomdp<State = SearchState, Obs = SearchObs>>(
    tree: &Pomcp<T>,
    model: &SearchPomdp<'_>,
    root_cell: Cell,
    first: Option<usize>,
    p_eps: f64,
    max_level: usize,
) -> (Vec<usize>, Vec<Cell>) {
    let mut node = Pomcp::<T>::ROOT;
    let mut cell = root_cell;
    let (mut actions, mut cells) = (Vec::new(), Vec::new());
    while actions.len() < max_level {
        let chosen = if actions.is_empty() { first.or_else(|| tree.best_action(node)) } else { tree.best_action(node) };
        let Some(a) = chosen else { break };
        let Some(next) = model.target_cell(cell, a) else { break };
        actions.push(a);
        cells.push(next);
        cell = next;
        let k = model.grid.index(next);
        if model.token[k] > p_eps {
            break;
        }
        // Continue along the branch where nothing was captured (the search goes on there).
        let obs = SearchObs { cell: k as u32, captured: false };
        match tree.child(node, a, &obs).or_else(|| tree.likeliest_child(node, a).map(|c| c.1)) {
            Some(c) => node = c,
            None => break,
        }
    }
    (actions, cells)
}

impl Planner for ShrinkingPomcp {
    fn name(&self) -> &str {
        self.cfg.kind.name()
    }

    fn set_target_motion(&mut self, kernel: Option<Arc<crate::TargetKernel>>) {
        self.target_motion = kernel;
    }

    fn set_team_intents(&mut self, others: &[Intent]) {
        self.team = Some(others.to_vec());
    }

    fn intent(&self) -> Option<&Intent> {
        self.intent.as_ref()
    }

    fn plan(&mut self, obs: &Observation<'_>, rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let start = Instant::now();
        // Whatever happens below, the last plan is only good for this one epoch.
        let last = self.last.take();
        self.intent = None;
        let Some((root_cell, cells)) = begin_epoch(obs, &mut self.cells, &self.cfg.height)? else { return Ok(Plan::default()) };
        let grid = *obs.belief.grid();
        let no_fly = cells.no_fly_count();
        let table = self.distances.table(
            obs.airspace,
            &grid,
            self.cfg.height.samples_per_side,
            self.cfg.raster_m,
            self.cfg.height.h_init_m,
            obs.time_s,
        );
        let needed = self.take_needed(table.key());
        // With no belief mass left, search as if every unvisited cell were equally likely.
        let mut weights_belief = obs.belief.clone();
        if obs.belief.mass() <= 0.0 {
            let p: Vec<f64> = obs.visited.iter().map(|v| if *v { 0.0 } else { 1.0 }).collect();
            let p = if p.iter().all(|x| *x == 0.0) { vec![1.0; grid.len()] } else { p };
            weights_belief = crate::Belief::from_probabilities(&grid, p)?;
        }
        let p_norm = weights_belief.normalized();
        if self.initial.is_none() {
            self.initial = Some(p_norm.clone());
        }
        let initial = self.initial.as_deref().unwrap_or(&p_norm);
        let token: &[f64] = match self.cfg.token_belief {
            BeliefReading::Current => &p_norm,
            // The initial belief holds the prior mass of cells found empty since; a visited
            // cell pays no token anyway, and the sparsity test reads the start's picture.
            BeliefReading::Initial if initial.len() == p_norm.len() => initial,
            BeliefReading::Initial => &p_norm,
        };
        let memo = LeafMemo::after(needed, crate::search_pomdp::expected_leaf_points(self.cfg.pomcp.iterations));
        let model = SearchPomdp {
            grid,
            cells: &cells,
            p_norm: &p_norm,
            token,
            alpha: self.cfg.alpha,
            p_detect: self.cfg.p_detect,
            rollout: self.cfg.rollout,
            distances: &table,
            search: &self.search,
            leaf_memo: &memo,
            motion: if self.cfg.target_motion_model { self.target_motion.as_deref() } else { None },
        };
        let m = obs.targets_remaining.min(64);
        let sampler = CellSampler::new(&weights_belief);
        let words = grid.len().div_ceil(64);
        let mut visited = vec![0u64; words];
        for (k, v) in obs.visited.iter().enumerate() {
            if *v {
                visited[k / 64] |= 1 << (k % 64);
            }
        }
        let rk = grid.index(root_cell);
        visited[rk / 64] |= 1 << (rk % 64);
        let root = SearchState {
            cell: root_cell,
            pos: obs.position.xy(),
            visited,
            targets: Vec::with_capacity(m),
            captured: 0,
            entered: Vec::new(),
        };
        if !(0..4).any(|a| model.target_cell(root_cell, a).is_some()) {
            drop(model);
            self.keep_needed(table.key(), memo.into_needed());
            return Err(PlannerError::Boxed { i: root_cell.i, j: root_cell.j });
        }
        let history = if self.cfg.reuse_tree { last.and_then(|l| l.history(&grid, root_cell, obs.targets_remaining)) } else { None };
        let tree_reused = match history {
            Some(h) => self.tree.reroot(&h).is_some(),
            None => {
                self.tree.clear();
                false
            }
        };
        let tree = &mut self.tree;
        let mut scratch = Vec::with_capacity(m);
        let stats = tree.grow(
            &model,
            |r: &mut SimRng| {
                let mut s = root.clone();
                // One allocation for the cells a simulation enters, not one per doubling.
                if self.cfg.rollout == crate::RolloutKind::ExpectedAStar {
                    s.entered.reserve(ENTERED_RESERVE);
                }
                sampler.sample_distinct(m, r, &mut scratch);
                s.targets.extend_from_slice(&scratch);
                // Dec-MCTS-style: this simulation's draw of the others' plans, claimed.
                for other in self.team.iter().flatten() {
                    for c in other.sample(r) {
                        if c.i < grid.n && c.j < grid.n {
                            s.visit(grid.index(*c));
                        }
                    }
                }
                s
            },
            rng,
        );
        if self.team.is_some() {
            let max_level = self.cfg.max_sequence_len();
            let published = (0..4).filter_map(|a| {
                let (n, _) = tree.action_stats(Pomcp::<SearchPomdp<'static>>::ROOT, a)?;
                let cells = sequence_from(tree, &model, root_cell, Some(a), self.cfg.p_eps, max_level).1;
                Some((cells, f64::from(n)))
            });
            self.intent = Some(Intent::from_weighted(published));
        }
        let (actions, mut seq) = action_sequence(tree, &model, root_cell, self.cfg.p_eps, self.cfg.max_sequence_len());
        if seq.is_empty() {
            // The search never tried an action (a zero-iteration budget): take the first legal move.
            if let Some(c) = (0..4).find_map(|a| model.target_cell(root_cell, a)) {
                seq.push(c);
            }
        }
        let steps = waypoints(&cells, obs.position.xy(), &seq);
        let fields_computed = memo.new_fields();
        self.keep_needed(table.key(), memo.into_needed());
        if self.cfg.reuse_tree && !actions.is_empty() && steps.len() == actions.len() {
            self.last = Some(EmittedPlan { root: root_cell, actions, cells: seq, targets_remaining: obs.targets_remaining });
        }
        Ok(Plan {
            steps,
            stats: PlanStats {
                iterations: stats.iterations,
                tree_nodes: stats.tree_nodes,
                max_depth: stats.max_depth,
                time_s: start.elapsed().as_secs_f64(),
                no_fly_cells: no_fly,
                tree_reused,
                reused_simulations: stats.reused_visits,
                fields_computed,
                field_pixels: u64::from(fields_computed) * table.field_pixels(),
            },
        })
    }
}
