//! The search POMDP's reward bookkeeping, the Shrinking sequence rule, and the belief.

use proptest::prelude::*;
use rand::SeedableRng;
use sarbox_planner::astar::RasterSearch;
use sarbox_planner::pomcp::Pomdp;
use sarbox_planner::rollout::DistanceCache;
use sarbox_planner::search_pomdp::{LeafMemo, SearchObs, SearchPomdp, SearchState};
use sarbox_planner::shrinking::action_sequence;
use sarbox_planner::*;
use std::cell::RefCell;

fn open_air(size: f64) -> RasterAirspace {
    RasterAirspace { raster: ObstacleRaster::free(size, 1.0), radius_m: 0.5 }
}

fn state(grid: &Grid, cell: Cell, targets: Vec<u32>) -> SearchState {
    let mut visited = vec![0u64; grid.len().div_ceil(64)];
    let k = grid.index(cell);
    visited[k / 64] |= 1 << (k % 64);
    SearchState { cell, pos: grid.center(cell), visited, targets, captured: 0, entered: vec![] }
}

/// What a `SearchPomdp` borrows, built once per test from an airspace: the cells' valid
/// positions, the shortest-path table, the A* scratch space and the leaf memo.
struct Parts {
    grid: Grid,
    cells: CellAirspace,
    table: std::sync::Arc<sarbox_planner::rollout::DistanceTable>,
    search: RefCell<RasterSearch>,
    memo: LeafMemo,
}

impl Parts {
    fn new(air: &RasterAirspace, grid: Grid) -> Self {
        let cells = CellAirspace::compute(air, &grid, &HeightParams::default(), 0.0);
        let table = DistanceCache::new().table(air, &grid, 5, 1.0, 10.0, 0.0);
        Self { grid, cells, table, search: RefCell::new(RasterSearch::new()), memo: LeafMemo::default() }
    }
    /// The model over these parts: `p_norm` the target distribution, `token` the belief the
    /// first-visit token reads, detection certain.
    fn model<'a>(&'a self, p_norm: &'a [f64], token: &'a [f64], alpha: f64, rollout: RolloutKind) -> SearchPomdp<'a> {
        SearchPomdp {
            grid: self.grid,
            cells: &self.cells,
            p_norm,
            token,
            alpha,
            p_detect: 1.0,
            rollout,
            distances: &self.table,
            search: &self.search,
            leaf_memo: &self.memo,
            motion: None,
        }
    }
}

#[test]
fn reward_is_capture_plus_alpha_times_first_visit_token() {
    let grid = Grid::new(4, 40.0);
    let air = open_air(40.0);
    let parts = Parts::new(&air, grid);
    let mut p = [1.0; 16];
    p[grid.index(Cell::new(1, 0))] = 5.0;
    let total: f64 = p.iter().sum();
    let p_norm: Vec<f64> = p.iter().map(|x| x / total).collect();
    let model = parts.model(&p_norm, &p_norm, 10.0, RolloutKind::AStar);
    let target = grid.index(Cell::new(2, 0)) as u32;
    let mut s = state(&grid, Cell::new(0, 0), vec![target]);
    let mut rng = SimRng::seed_from_u64(1);
    let east = Move::East.index();
    // First visit of (1,0): token only, alpha * P = 10 * 5/20.
    let st = model.step(&mut s, east, &mut rng);
    assert_eq!(st.obs, SearchObs { cell: grid.index(Cell::new(1, 0)) as u32, captured: false });
    assert!((st.reward - 10.0 * 5.0 / 20.0).abs() < 1e-12);
    assert!(!st.terminal);
    // Back west to the (already visited) start: no token.
    let st = model.step(&mut s, Move::West.index(), &mut rng);
    assert_eq!(st.reward, 0.0);
    // East again: (1,0) was visited, no token the second time.
    let st = model.step(&mut s, east, &mut rng);
    assert_eq!(st.reward, 0.0);
    // Into the target's cell: capture (1) plus its first-visit token, and terminal.
    let st = model.step(&mut s, east, &mut rng);
    assert!((st.reward - (1.0 + 10.0 * 1.0 / 20.0)).abs() < 1e-12);
    assert!(st.obs.captured && st.terminal);
    // Moves off the map are illegal.
    let s0 = state(&grid, Cell::new(0, 0), vec![target]);
    assert!(!model.legal(&s0, Move::West.index()) && !model.legal(&s0, Move::South.index()));
    assert!(model.legal(&s0, Move::North.index()));
}

#[test]
fn no_fly_cells_are_illegal_moves() {
    let grid = Grid::new(4, 40.0);
    let mut raster = ObstacleRaster::free(40.0, 1.0);
    raster.block_rect(10.0, 0.0, 20.0, 10.0); // cell (1,0) is solid
    let air = RasterAirspace { raster, radius_m: 0.5 };
    let parts = Parts::new(&air, grid);
    let cells = &parts.cells;
    assert!(cells.is_no_fly(Cell::new(1, 0)));
    let p_norm = vec![1.0 / 16.0; 16];
    let model = parts.model(&p_norm, &p_norm, 1.0, RolloutKind::AStar);
    let s = state(&grid, Cell::new(0, 0), vec![5]);
    assert!(!model.legal(&s, Move::East.index()));
}

fn peaked_setup(n: u16, peak: Cell) -> (Grid, RasterAirspace, Belief) {
    let grid = Grid::new(n, n as f64 * 20.0);
    let air = open_air(grid.size_m);
    let shape = BeliefShape::Peaks(vec![Peak { center: grid.center(peak), sigma_m: 15.0, weight: 1.0 }]);
    let belief = Belief::from_shape(&grid, &shape, 1.0).unwrap();
    (grid, air, belief)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// GetActionSequence: every cell before the last is sparse, and the sequence stops at the
    /// first non-sparse cell or at max_level (or where the tree has nothing deeper).
    #[test]
    fn shrinking_sequence_stops_at_first_non_sparse_cell_or_max_level(
        seed in 0u64..1000, pi in 0u16..10, pj in 0u16..10, max_level in 1usize..12, p_eps in 0.0f64..0.05) {
        let (grid, air, belief) = peaked_setup(10, Cell::new(pi, pj));
        let parts = Parts::new(&air, grid);
        let p_norm = belief.normalized();
        let model = parts.model(&p_norm, &p_norm, 1.0, RolloutKind::AStar);
        let root = state(&grid, Cell::new(0, 0), vec![]);
        let sampler = sarbox_planner::belief::CellSampler::new(&belief);
        let mut rng = SimRng::seed_from_u64(seed);
        let mut tree = Pomcp::new(&model, PomcpConfig { iterations: 1500, ..Default::default() });
        let mut buf = vec![];
        tree.search(&model, |r: &mut SimRng| { let mut s = root.clone(); sampler.sample_distinct(1, r, &mut buf); s.targets = buf.clone(); s }, &mut rng);
        let (actions, seq) = action_sequence(&tree, &model, Cell::new(0, 0), p_eps, max_level);
        prop_assert!(!seq.is_empty());
        prop_assert_eq!(actions.len(), seq.len());
        prop_assert!(seq.len() <= max_level);
        let sparse = |c: &Cell| p_norm[grid.index(*c)] <= p_eps;
        for c in &seq[..seq.len() - 1] {
            prop_assert!(sparse(c), "sequence continued past non-sparse cell {:?}", c);
        }
        let last = seq.last().unwrap();
        // Either it ended on the first non-sparse cell, or it is max_level long, or the tree
        // has no node below the last step to follow.
        let tree_ended = {
            let mut node = Pomcp::<SearchPomdp<'_>>::ROOT;
            let mut ok = true;
            for (a, c) in actions.iter().zip(&seq) {
                match tree.child(node, *a, &SearchObs { cell: grid.index(*c) as u32, captured: false }).or_else(|| tree.likeliest_child(node, *a).map(|x| x.1)) {
                    Some(n) => node = n,
                    None => { ok = false; break; }
                }
            }
            !ok || tree.best_action(node).is_none()
        };
        prop_assert!(!sparse(last) || seq.len() == max_level || tree_ended);
        // Each step is a real move to a 4-neighbour.
        let mut prev = Cell::new(0, 0);
        for c in &seq { prop_assert_eq!(prev.manhattan(*c), 1); prev = *c; }
    }

    /// The belief stays a probability grid under any sequence of Bayesian updates.
    #[test]
    fn belief_stays_a_probability_grid(updates in proptest::collection::vec((0usize..100, 0.0f64..=1.0, 0.0f64..0.3, any::<bool>()), 0..200)) {
        let grid = Grid::new(10, 200.0);
        let mut b = Belief::from_shape(&grid, &BeliefShape::three_peaks(&grid), 2.0).unwrap();
        for (k, pd, pfa, det) in updates {
            let c = grid.cell(k);
            if det { b.observe_detection(c, pd, pfa) } else { b.observe_empty(c, pd) }
            prop_assert!(b.values().iter().all(|p| p.is_finite() && (0.0..=1.0).contains(p)));
            if b.mass() > 0.0 {
                let s: f64 = b.normalized().iter().sum();
                prop_assert!((s - 1.0).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn searched_cell_loses_mass_and_detection_raises_it() {
    let grid = Grid::new(5, 100.0);
    let mut b = Belief::from_shape(&grid, &BeliefShape::Uniform, 1.0).unwrap();
    let c = Cell::new(2, 2);
    let before = b.get(c);
    b.observe_empty(c, 0.8);
    // Bayes: b' = b (1 - pd) / (1 - pd b).
    assert!((b.get(c) - before * 0.2 / (1.0 - 0.8 * before)).abs() < 1e-12);
    let other = Cell::new(0, 0);
    b.observe_detection(other, 0.9, 0.01);
    assert!(b.get(other) > before);
    b.observe_empty(c, 1.0);
    assert_eq!(b.get(c), 0.0);
}

#[test]
fn bad_parameters_are_named() {
    let grid = Grid::new(10, 200.0);
    let err = |cfg: PlannerConfig| build_planner(&cfg, &grid).err().map(|e| e.to_string()).unwrap_or_default();
    let mut c = PlannerConfig::default();
    c.pomcp.discount = 0.0;
    assert!(err(c.clone()).contains("`discount`"));
    c.pomcp.discount = 1.5;
    assert!(err(c).contains("`discount`"));
    let mut c = PlannerConfig { p_eps: -0.1, ..Default::default() };
    assert!(err(c.clone()).contains("`p_eps`"));
    c.p_eps = 1.1;
    assert!(err(c).contains("`p_eps`"));
    assert!(build_planner(&PlannerConfig::default(), &Grid::new(0, 100.0)).err().unwrap().to_string().contains("`grid.n`"));
    let e = Belief::from_shape(&grid, &BeliefShape::Raster(vec![0.0; 100]), 1.0).unwrap_err().to_string();
    assert!(e.contains("no mass"), "{e}");
    let mut neg = vec![1.0; 100];
    neg[3] = -1.0;
    assert!(Belief::from_shape(&grid, &BeliefShape::Raster(neg), 1.0).unwrap_err().to_string().contains("cell 3"));
    // Start outside the map is refused by every planner, not a panic.
    let air = open_air(200.0);
    let belief = Belief::from_shape(&grid, &BeliefShape::Uniform, 1.0).unwrap();
    let visited = vec![false; 100];
    for kind in PlannerKind::ALL {
        let mut p = build_planner(&PlannerConfig::of(kind), &grid).unwrap();
        let obs = Observation {
            time_s: 0.0,
            position: Point3::new(-5.0, 10.0, 10.0),
            belief: &belief,
            visited: &visited,
            targets_remaining: 1,
            unreachable: &[],
            airspace: &air,
        };
        let e = p.plan(&obs, &mut SimRng::seed_from_u64(0)).unwrap_err();
        assert!(matches!(e, PlannerError::Start { .. }), "{kind:?}: {e}");
    }
}

#[test]
fn mcts_emits_one_action_and_shrinking_a_sequence_towards_the_peak() {
    let (grid, air, belief) = peaked_setup(10, Cell::new(8, 8));
    let visited = vec![false; grid.len()];
    let obs = Observation {
        time_s: 0.0,
        position: Point3::new(10.0, 10.0, 10.0),
        belief: &belief,
        visited: &visited,
        targets_remaining: 1,
        unreachable: &[],
        airspace: &air,
    };
    let mut mcts = build_planner(&PlannerConfig::of(PlannerKind::Mcts), &grid).unwrap();
    assert_eq!(mcts.plan(&obs, &mut SimRng::seed_from_u64(3)).unwrap().steps.len(), 1);
    let mut sh = build_planner(&PlannerConfig::of(PlannerKind::Shrinking), &grid).unwrap();
    let plan = sh.plan(&obs, &mut SimRng::seed_from_u64(3)).unwrap();
    assert!(plan.steps.len() > 1, "{plan:?}");
    // The sequence makes progress towards the peak (Manhattan distance shrinks).
    let last = plan.steps.last().unwrap().cell;
    assert!(last.manhattan(Cell::new(8, 8)) < Cell::new(0, 0).manhattan(Cell::new(8, 8)));
    // Waypoints are inside their cells, at the mission altitude.
    for s in &plan.steps {
        assert_eq!(grid.cell_of(s.waypoint.xy()), Some(s.cell));
        assert_eq!(s.waypoint.z, 10.0);
    }
}

#[test]
fn height_adjustment_climbs_over_low_obstacles_and_forbids_tall_ones() {
    // A 3D airspace: a 14 m tall block fills cell (1,1); a 100 m tower fills cell (2,2).
    struct Blocks;
    impl Airspace for Blocks {
        fn drone_radius(&self) -> f64 {
            0.5
        }
        fn map_size_m(&self) -> f64 {
            100.0
        }
        fn is_free(&self, p: Point3, _t: f64) -> bool {
            let inside = |x0: f64, y0: f64, x1: f64, y1: f64, h: f64| {
                p.x >= x0 - 0.5 && p.x <= x1 + 0.5 && p.y >= y0 - 0.5 && p.y <= y1 + 0.5 && p.z <= h + 0.5
            };
            !(inside(20.0, 20.0, 40.0, 40.0, 14.0) || inside(40.0, 40.0, 60.0, 60.0, 100.0))
        }
    }
    let grid = Grid::new(5, 100.0);
    let hp = HeightParams::default(); // 10 m, +3 m, max 30 m
    let low = sarbox_planner::height::adjust_height(&Blocks, &grid, Cell::new(1, 1), &hp, 0.0).unwrap();
    assert_eq!(low.height_m, 16.0, "10 -> 13 (still hits the 14 m block with a 0.5 m ball) -> 16");
    assert!(low.valid.len() >= hp.tau);
    assert!(sarbox_planner::height::adjust_height(&Blocks, &grid, Cell::new(2, 2), &hp, 0.0).is_none());
    let free = sarbox_planner::height::adjust_height(&Blocks, &grid, Cell::new(4, 0), &hp, 0.0).unwrap();
    assert_eq!((free.height_m, free.valid.len()), (10.0, 25));
}

#[test]
fn caches_never_mix_two_airspaces_with_the_same_version() {
    // Both raster airspaces report version 0; only their fingerprints differ.
    let (grid, open, belief) = peaked_setup(10, Cell::new(8, 8));
    let mut walled = open.clone();
    walled.raster.block_rect(100.0, 0.0, 104.0, 180.0);
    assert_eq!(open.version_at(0.0), walled.version_at(0.0));
    assert_ne!(open.fingerprint(), walled.fingerprint());
    let visited = vec![false; grid.len()];
    let mut p = ShrinkingPomcp::new(PlannerConfig::of(PlannerKind::Shrinking)).unwrap();
    let mut plan_on = |air: &RasterAirspace| {
        let o = Observation {
            time_s: 0.0,
            position: Point3::new(10.0, 10.0, 10.0),
            belief: &belief,
            visited: &visited,
            targets_remaining: 1,
            unreachable: &[],
            airspace: air,
        };
        p.plan(&o, &mut SimRng::seed_from_u64(9)).unwrap();
        p.distance_fields_computed()
    };
    let after_open = plan_on(&open);
    assert_eq!(plan_on(&open), after_open, "same airspace: fields reused");
    let after_walled = plan_on(&walled);
    assert!(after_walled > after_open, "a different airspace must get its own fields");
}

/// A 10 x 10 map (20 m cells) with a wall, two belief peaks, and a leaf state at `at` that has
/// entered `entered` since the root.
fn two_peak_leaf() -> (Grid, RasterAirspace, Vec<f64>) {
    let grid = Grid::new(10, 200.0);
    let mut raster = ObstacleRaster::free(200.0, 1.0);
    raster.block_rect(90.0, 30.0, 96.0, 170.0);
    let air = RasterAirspace { raster, radius_m: 0.5 };
    let shape = BeliefShape::Peaks(vec![
        Peak { center: Point2::new(30.0, 170.0), sigma_m: 20.0, weight: 1.0 },
        Peak { center: Point2::new(170.0, 30.0), sigma_m: 25.0, weight: 0.7 },
    ]);
    let p_norm = Belief::from_shape(&grid, &shape, 1.0).unwrap().normalized();
    (grid, air, p_norm)
}

/// The expected A* leaf value is the sampled-target A* value averaged over every placement of
/// the targets (exactly, by enumeration), given the cells the simulation entered and missed.
#[test]
fn expected_astar_leaf_is_the_astar_leaf_averaged_over_target_placements() {
    let (grid, air, p_norm) = two_peak_leaf();
    let parts = Parts::new(&air, grid);
    let cfg = PomcpConfig { discount: 0.95, ..Default::default() };
    let mut rng = SimRng::seed_from_u64(5);
    for p_detect in [1.0, 0.6] {
        // Each leaf kind keeps its own memo (a memo is per search).
        let (memo_a, memo_e) = (LeafMemo::default(), LeafMemo::default());
        let astar = SearchPomdp { p_detect, leaf_memo: &memo_a, ..parts.model(&p_norm, &p_norm, 1.0, RolloutKind::AStar) };
        let expected = SearchPomdp { rollout: RolloutKind::ExpectedAStar, leaf_memo: &memo_e, ..astar };
        // A leaf at (2, 6) whose simulation entered (1, 7), (2, 7) twice and (2, 6): all in the
        // north-west peak.
        let entered: Vec<u32> = [(1, 7), (2, 7), (2, 7), (2, 6)].iter().map(|&(i, j)| grid.index(Cell::new(i, j)) as u32).collect();
        let leaf = |targets: Vec<u32>| {
            let mut s = state(&grid, Cell::new(2, 6), targets);
            s.pos = Point2::new(47.0, 133.0);
            s.entered = entered.clone();
            s
        };
        // Posterior weight of each cell: the prior, times (1 - p_detect) per time it was entered.
        let kept = |k: usize| (1.0 - p_detect).powi(entered.iter().filter(|e| **e as usize == k).count() as i32);
        let w: Vec<f64> = (0..grid.len()).map(|k| p_norm[k] * kept(k)).collect();
        let z: f64 = w.iter().sum();
        let with_mass: Vec<usize> = (0..grid.len()).filter(|k| w[*k] > 0.0).collect();
        // One target left.
        let by_enumeration: f64 = with_mass.iter().map(|&k| w[k] / z * astar.rollout(&leaf(vec![k as u32]), 2, &cfg, &mut rng)).sum();
        let exact = expected.rollout(&leaf(vec![with_mass[0] as u32]), 2, &cfg, &mut rng);
        assert!((exact - by_enumeration).abs() < 1e-9, "p_detect {p_detect}: {exact} vs {by_enumeration}");
        // It does not depend on which cell the particle drew.
        let other = expected.rollout(&leaf(vec![*with_mass.last().unwrap() as u32]), 2, &cfg, &mut rng);
        assert_eq!(exact, other);
        // Two targets left: E[gamma^(moves to the nearer)] over independent placements.
        let mut pairs = 0.0;
        for &a in &with_mass {
            for &b in &with_mass {
                let v = if a == b {
                    astar.rollout(&leaf(vec![a as u32]), 2, &cfg, &mut rng)
                } else {
                    astar.rollout(&leaf(vec![a as u32, b as u32]), 2, &cfg, &mut rng)
                };
                pairs += w[a] / z * w[b] / z * v;
            }
        }
        let two = expected.rollout(&leaf(vec![with_mass[0] as u32, with_mass[1] as u32]), 2, &cfg, &mut rng);
        assert!((two - pairs).abs() < 1e-9, "p_detect {p_detect}: {two} vs {pairs}");
        assert!(two > exact, "two targets: the nearer one is nearer");
        // A captured target no longer counts; none left is worth nothing.
        let mut s = leaf(vec![with_mass[0] as u32, with_mass[1] as u32]);
        s.captured = 0b01;
        assert_eq!(expected.rollout(&s, 2, &cfg, &mut rng), exact);
        s.captured = 0b11;
        assert_eq!(expected.rollout(&s, 2, &cfg, &mut rng), 0.0);
    }
}

/// Beyond the search horizon a target counts zero in both leaf values.
#[test]
fn expected_astar_leaf_counts_nothing_beyond_the_search_horizon() {
    let (grid, air, p_norm) = two_peak_leaf();
    let parts = Parts::new(&air, grid);
    let model = parts.model(&p_norm, &p_norm, 1.0, RolloutKind::ExpectedAStar);
    let mut rng = SimRng::seed_from_u64(5);
    let s = state(&grid, Cell::new(0, 0), vec![0]);
    // From the south-west corner the nearest mass (the south-east peak) is ~6 moves away.
    let near = model.rollout(&s, 0, &PomcpConfig { max_depth: 60, ..Default::default() }, &mut rng);
    assert!(near > 0.9 && near < 1.0, "{near}");
    assert_eq!(model.rollout(&s, 0, &PomcpConfig { max_depth: 3, ..Default::default() }, &mut rng), 0.0);
    assert_eq!(model.rollout(&s, 58, &PomcpConfig { max_depth: 60, ..Default::default() }, &mut rng), 0.0);
}

/// The token and the sparsity value come from `token`, the target distribution from `p_norm`:
/// under `BeliefReading::Initial` the two differ.
#[test]
fn the_token_reads_its_own_belief_not_the_target_distribution() {
    let grid = Grid::new(4, 40.0);
    let air = open_air(40.0);
    let parts = Parts::new(&air, grid);
    let p_norm = vec![1.0 / 16.0; 16];
    let mut token = vec![0.0; 16];
    token[grid.index(Cell::new(1, 0))] = 0.5;
    let model = parts.model(&p_norm, &token, 2.0, RolloutKind::AStar);
    let mut s = state(&grid, Cell::new(0, 0), vec![15]);
    let mut rng = SimRng::seed_from_u64(1);
    assert!((model.step(&mut s, Move::East.index(), &mut rng).reward - 2.0 * 0.5).abs() < 1e-12);
    assert_eq!(model.step(&mut s, Move::North.index(), &mut rng).reward, 0.0, "token 0 there, whatever p_norm says");
}

/// `RolloutKind::NextCell`: with one legal move into the last target's cell the value is exactly
/// f(L) of the A* path there plus the capture; with no target left it is 0.
#[test]
fn next_cell_rollout_is_f_of_the_path_into_the_next_cell_plus_what_the_walk_collects() {
    let grid = Grid::new(4, 40.0);
    let mut raster = ObstacleRaster::free(40.0, 1.0);
    raster.block_rect(0.0, 10.0, 10.0, 20.0); // cell (0,1) is solid: from (0,0) only east is legal
    let air = RasterAirspace { raster, radius_m: 0.5 };
    let parts = Parts::new(&air, grid);
    let cells = &parts.cells;
    assert!(cells.is_no_fly(Cell::new(0, 1)));
    let p_norm = vec![1.0 / 15.0; 16];
    let model = parts.model(&p_norm, &p_norm, 0.0, RolloutKind::NextCell);
    let cfg = PomcpConfig { discount: 0.9, ..Default::default() };
    let mut rng = SimRng::seed_from_u64(3);
    let target = grid.index(Cell::new(1, 0)) as u32;
    let s = state(&grid, Cell::new(0, 0), vec![target]);
    let l = parts.table.length_m(s.pos, Cell::new(1, 0), &mut parts.search.borrow_mut());
    assert!(l.is_finite() && l > 0.0);
    let v = model.rollout(&s, 0, &cfg, &mut rng);
    assert!((v - (0.9f64.powf(l / grid.cell_size()) + 1.0)).abs() < 1e-12, "{v} vs f({l}) + 1");
    let mut done = s.clone();
    done.captured = 1;
    assert_eq!(model.rollout(&done, 0, &cfg, &mut rng), 0.0);
    // Elsewhere the walk may or may not capture within the horizon, but never more than once.
    let far = state(&grid, Cell::new(0, 0), vec![grid.index(Cell::new(3, 3)) as u32]);
    for _ in 0..50 {
        let v = model.rollout(&far, 0, &cfg, &mut rng);
        assert!(v > 0.0 && v <= 1.0 + 1.0, "{v}");
    }
}

/// `token_belief: Initial`: the first epoch plans exactly as `Current` (the two beliefs are the
/// same then); later epochs read the first epoch's belief for the token and the sparsity test.
/// Two peaks either side of the drone, the western one three times heavier; later the western
/// one has been searched and is empty. Current: the tokens and the targets are all east.
/// Initial: the tokens still pay for the western cells (alpha = 10), so the search goes west.
#[test]
fn initial_belief_reading_matches_current_at_the_first_epoch_and_differs_later() {
    let grid = Grid::new(10, 200.0);
    let air = open_air(200.0);
    let shape = BeliefShape::Peaks(vec![
        Peak { center: grid.center(Cell::new(1, 5)), sigma_m: 20.0, weight: 3.0 },
        Peak { center: grid.center(Cell::new(8, 5)), sigma_m: 20.0, weight: 1.0 },
    ]);
    let belief = Belief::from_shape(&grid, &shape, 1.0).unwrap();
    let mut later = belief.clone();
    for c in grid.cells().filter(|c| c.i <= 3) {
        later.set(c, 0.0);
    }
    let plan = |reading: BeliefReading, beliefs: &[&Belief]| -> Vec<Vec<Cell>> {
        let mut cfg = PlannerConfig { token_belief: reading, alpha: 10.0, ..PlannerConfig::default() };
        cfg.pomcp.iterations = 1000;
        let mut p = ShrinkingPomcp::new(cfg).unwrap();
        let visited = vec![false; grid.len()];
        let mut rng = SimRng::seed_from_u64(9);
        beliefs
            .iter()
            .map(|b| {
                let obs = Observation {
                    time_s: 0.0,
                    position: grid.center(Cell::new(5, 5)).at_height(10.0),
                    belief: b,
                    visited: &visited,
                    targets_remaining: 1,
                    unreachable: &[],
                    airspace: &air,
                };
                p.plan(&obs, &mut rng).unwrap().steps.iter().map(|s| s.cell).collect()
            })
            .collect()
    };
    let current = plan(BeliefReading::Current, &[&belief, &later]);
    let initial = plan(BeliefReading::Initial, &[&belief, &later]);
    assert_eq!(current[0], initial[0], "the first epoch reads the same belief either way");
    assert!(current[0][0].i < 5, "first epoch: towards the heavier western peak, {:?}", current[0]);
    assert!(current[1][0].i > 5, "current reading, later: east, where all the mass is: {:?}", current[1]);
    assert!(initial[1][0].i < 5, "initial reading, later: still west, for the tokens: {:?}", initial[1]);
}

/// A sequential cache (for a clock that reads the planning thread's CPU time) computes the same
/// lengths as the parallel one, but only where they are asked for.
#[test]
fn a_sequential_cache_fills_nothing_ahead_and_gives_the_same_lengths() {
    let air = open_air(60.0);
    let grid = Grid::new(6, 60.0);
    let (par, seq) = (DistanceCache::new(), DistanceCache::sequential());
    let (tp, ts) = (par.table(&air, &grid, 3, 1.0, 10.0, 0.0), seq.table(&air, &grid, 3, 1.0, 10.0, 0.0));
    let all: Vec<usize> = (0..grid.len()).collect();
    tp.fill(&all);
    ts.fill(&all);
    assert_eq!(tp.fields_ready(), grid.len());
    assert_eq!(ts.fields_ready(), 0, "a sequential table computes no field ahead of use");
    let mut search = RasterSearch::new();
    for t in 0..grid.len() {
        let from = Point2::new(5.0, 7.0);
        let (a, b) = (tp.length_m(from, grid.cell(t), &mut search), ts.length_m(from, grid.cell(t), &mut search));
        assert_eq!(a.to_bits(), b.to_bits(), "cell {t}");
    }
    assert_eq!(ts.fields_ready(), grid.len());
}

/// The lengths read from one lattice point's field (one Dijkstra from the point) are the target
/// cells' own fields read at that point, bit for bit, on a raster with walls, a cell walled in
/// (no path: the straight-line fallback) and lattice points inside obstacles.
#[test]
fn a_points_field_gives_the_target_fields_lengths_bit_for_bit() {
    let mut raster = ObstacleRaster::free(60.0, 1.0);
    let w = raster.w;
    let mut block = |x: usize, y: usize| raster.blocked[y * w + x] = true;
    for y in 0..45 {
        block(20, y); // a wall with a gap at the top
    }
    for x in 38..52 {
        block(x, 38); // a closed box around (40..50, 40..50) at x, y = 38 and 51
        block(x, 51);
    }
    for y in 38..52 {
        block(38, y);
        block(51, y);
    }
    for (x, y) in [(3, 3), (4, 3), (3, 4), (4, 4), (30, 12), (31, 12), (30, 13), (31, 13)] {
        block(x, y); // obstacles under some lattice points
    }
    let air = RasterAirspace { raster, radius_m: 0.5 };
    let grid = Grid::new(6, 60.0);
    let (by_target, by_point) = (DistanceCache::new(), DistanceCache::new());
    let (tt, tp) = (by_target.table(&air, &grid, 3, 1.0, 10.0, 0.0), by_point.table(&air, &grid, 3, 1.0, 10.0, 0.0));
    tt.fill(&(0..grid.len()).collect::<Vec<_>>());
    let mut search = RasterSearch::new();
    let (mut mismatched, mut blocked_start) = (0, 0);
    for ci in 0..grid.len() {
        let c = grid.cell(ci);
        for (a, b) in [(0.5, 0.5), (1.5, 0.5), (2.5, 2.5), (0.5, 2.5)] {
            let from = Point2::new((c.i as f64 + a / 3.0) * 10.0, (c.j as f64 + b / 3.0) * 10.0);
            let li = tp.lattice_index(from).expect("on the map");
            tp.fill_from(li, &mut search);
            blocked_start += usize::from(air.raster.is_blocked(from.x as usize, from.y as usize));
            for t in 0..grid.len() {
                let (x, y) = (tt.length_at(li, from, t, &mut search), tp.length_at(li, from, t, &mut search));
                assert_eq!(x.to_bits(), y.to_bits(), "from {from:?} to cell {t}: {x} vs {y}");
                mismatched += usize::from(tt.lookup(from, grid.cell(t)) != Some(x));
            }
        }
    }
    assert_eq!(tp.fields_ready(), 0, "the point route computed no target field");
    assert!(blocked_start > 0, "some starts lie inside obstacles");
    assert_eq!(mismatched, 0, "lookup reads the same lengths");
    // The walled-in cell (4, 4) is reached by no raster path: both give the straight line.
    let from = Point2::new(5.0, 5.0);
    let d = tp.length_m(from, Cell::new(4, 4), &mut search);
    assert!((d - (from - grid.center(Cell::new(4, 4))).norm()).abs() < 1e-9, "{d}");
}

/// With point fields allowed, a cold first decision whose leaves stand on fewer lattice points
/// than there are cells with mass computes fewer fields, and plans exactly what the default
/// cache (one field per cell) plans, on every later epoch too.
#[test]
fn point_fields_plan_the_same_with_fewer_fields_at_the_cold_start() {
    let air = open_air(100.0);
    let grid = Grid::new(20, 100.0);
    let belief = Belief::from_probabilities(&grid, vec![1.0; grid.len()]).unwrap();
    let visited = vec![false; grid.len()];
    let obs = Observation {
        time_s: 0.0,
        position: Point3::new(2.0, 3.0, 10.0),
        belief: &belief,
        visited: &visited,
        targets_remaining: 2,
        unreachable: &[],
        airspace: &air,
    };
    let cfg = PlannerConfig::of(PlannerKind::Shrinking);
    let (cells, points) = (std::sync::Arc::new(DistanceCache::new()), std::sync::Arc::new(DistanceCache::new().with_point_fields()));
    let (mut a, mut b) = (build_planner_sharing(&cfg, &grid, &cells).unwrap(), build_planner_sharing(&cfg, &grid, &points).unwrap());
    let (pa, pb) = (a.plan(&obs, &mut SimRng::seed_from_u64(3)).unwrap(), b.plan(&obs, &mut SimRng::seed_from_u64(3)).unwrap());
    assert_eq!(pa.steps, pb.steps);
    assert_eq!(cells.fields_computed(), grid.len(), "one field per cell with mass");
    assert!(points.fields_computed() < grid.len() / 2, "{} point fields", points.fields_computed());
    assert_eq!(pb.stats.fields_computed as usize, points.fields_computed(), "charged what it needed");
    for seed in 4..7 {
        let (pa, pb) = (a.plan(&obs, &mut SimRng::seed_from_u64(seed)).unwrap(), b.plan(&obs, &mut SimRng::seed_from_u64(seed)).unwrap());
        assert_eq!(pa.steps, pb.steps, "seed {seed}");
    }
}
