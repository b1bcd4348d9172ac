//! The world model's target motion models: the spread follows v t (not the cell size), mass
//! stays on the streets / off the buildings and is conserved, still people stay.

use sarbox_planner::{Belief, Cell, Grid};
use sarbox_sim::world::World;
use sarbox_sim::worldmodel::motion::{CellGraph, TargetMotion};
use sarbox_sim::worldmodel::{WorldModel, WorldModelConfig};

const V: f64 = 2.5;
const FRAME_S: f64 = 0.5;

/// A 400 m world with one east-west car street along y = 205 (a cell centre row at both cell
/// sizes), a footway north-south, and `extra` RON fields.
fn street_world(grid_n: u16, extra: &str) -> World {
    let text = format!(
        r#"World(
    name: "m",
    map: (size_m: 400, grid_n: {grid_n}),
    start: (position: (x: 5, y: 5)),
    mission: (target_speed_mps: {V}, target_motion: Streets),
    vehicles: [(class: Sedan, colour: Red, position: (x: 100, y: 205))],
    interest: [(class: Sedan, colour: Red)],
    streets: (nodes: [(x: 0, y: 205), (x: 200, y: 205), (x: 400, y: 205), (x: 205, y: 0), (x: 205, y: 400)],
        edges: [(a: 0, b: 1, kind: "residential"), (a: 1, b: 2, kind: "residential"),
                (a: 3, b: 4, kind: "footway")]),
    {extra}
)"#
    );
    World::from_str(&text, "m.ron").unwrap()
}

/// A world model whose belief is `mass` in the cell of `at` and 0 elsewhere.
fn point_model(grid: &Grid, at: (f64, f64), mass: f64) -> WorldModel {
    let c = grid.cell_of(sarbox_planner::Point2::new(at.0, at.1)).unwrap();
    let mut p = vec![0.0; grid.len()];
    p[grid.index(c)] = mass;
    let prior = Belief::from_probabilities(grid, p).unwrap();
    WorldModel::new(prior, vec![], WorldModelConfig { target_speed_mps: V, ..WorldModelConfig::default() })
}

/// Runs the prediction step frame by frame for `t_s` seconds.
fn run(wm: &mut WorldModel, t_s: f64) {
    let frames = (t_s / FRAME_S).round() as usize;
    for _ in 0..frames {
        wm.predict(FRAME_S);
    }
}

/// Mass-weighted mean distance of the belief from `from` (metres).
fn mean_distance(b: &Belief, from: (f64, f64)) -> f64 {
    let g = *b.grid();
    let (mut s, mut m) = (0.0, 0.0);
    for c in g.cells() {
        let p = b.get(c);
        let q = g.center(c);
        s += p * ((q.x - from.0).powi(2) + (q.y - from.1).powi(2)).sqrt();
        m += p;
    }
    s / m
}

#[test]
fn street_spread_follows_v_t_at_every_cell_size() {
    let t = 60.0;
    for n in [40u16, 20] {
        let w = street_world(n, "");
        let grid = w.grid();
        let l = grid.cell_size();
        let graph = CellGraph::of(&TargetMotion::Streets, &w, &grid).unwrap();
        let start = grid.center(grid.cell_of(sarbox_planner::Point2::new(200.0, 205.0)).unwrap());
        let mut wm = point_model(&grid, (start.x, start.y), 0.5).with_walk(graph.clone(), 0.0);
        run(&mut wm, t);
        let spread = mean_distance(&wm.belief, (start.x, start.y));
        // The walk moves floor(v t / L) whole cells: within one cell of v t.
        assert!((spread - V * t).abs() <= l + 1e-9, "L = {l} m: spread {spread} m vs v t = {} m", V * t);
        // Conserved, and all of it on the car street (never on the footway's cells).
        assert!((wm.belief.mass() - 0.5).abs() < 1e-12, "mass {}", wm.belief.mass());
        for c in grid.cells() {
            if wm.belief.get(c) > 0.0 {
                let street_row = grid.cell_of(sarbox_planner::Point2::new(0.0, 205.0)).unwrap().j;
                assert!(graph.is_on(c) && c.j == street_row, "L = {l}: mass at {c:?} off the street");
            }
        }
        // The same bound fails for diffusion, whose spread depends on the cell size.
        let mut diffusion = point_model(&grid, (start.x, start.y), 0.5);
        run(&mut diffusion, t);
        let d = mean_distance(&diffusion.belief, (start.x, start.y));
        assert!((d - V * t).abs() > l, "L = {l}: diffusion spread {d} m unexpectedly near v t");
    }
}

#[test]
fn street_mass_turns_at_a_junction_and_never_leaves_the_streets() {
    // A T: the east-west street plus a car street north from (205, 205).
    let w = street_world(40, "");
    let mut text_world = w.clone();
    let g = text_world.streets.as_mut().unwrap();
    g.edges[2].kind = "residential".into(); // the north-south street becomes a car street
    let grid = text_world.grid();
    let graph = CellGraph::of(&TargetMotion::Streets, &text_world, &grid).unwrap();
    let mut wm = point_model(&grid, (105.0, 205.0), 0.3).with_walk(graph.clone(), 0.0);
    run(&mut wm, 100.0);
    let on_ns = grid.cells().filter(|c| grid.center(*c).x == 205.0 && grid.center(*c).y != 205.0).map(|c| wm.belief.get(c)).sum::<f64>();
    assert!(on_ns > 0.05, "some mass turned onto the crossing street: {on_ns}");
    assert!((wm.belief.mass() - 0.3).abs() < 1e-12);
    for c in grid.cells() {
        if wm.belief.get(c) > 0.0 {
            assert!(graph.is_on(c), "mass at {c:?} off the streets");
        }
    }
}

#[test]
fn mass_off_the_streets_stays_put() {
    let w = street_world(20, "");
    let grid = w.grid();
    let graph = CellGraph::of(&TargetMotion::Streets, &w, &grid).unwrap();
    let mut wm = point_model(&grid, (105.0, 105.0), 0.2).with_walk(graph, 0.0);
    let before = wm.belief.clone();
    run(&mut wm, 60.0);
    assert_eq!(wm.belief, before);
}

/// A 200 m world with a 60 x 60 m building in the middle (cells 10 m).
fn foot_world(stay_put: f64) -> World {
    let text = format!(
        r#"World(
    name: "f",
    map: (size_m: 200, grid_n: 20),
    start: (position: (x: 5, y: 5)),
    mission: (target_speed_mps: 1.3, target_motion: OnFoot(stay_put: {stay_put})),
    buildings: [(center: (x: 100, y: 100), size: (x: 60, y: 60), height_m: 10)],
    vehicles: [(class: Sedan, colour: Red, position: (x: 20, y: 20))],
    interest: [(class: Sedan, colour: Red)],
)"#
    );
    World::from_str(&text, "f.ron").unwrap()
}

fn foot_model(w: &World, stay_put: f64, uniform_outside: bool) -> (WorldModel, CellGraph) {
    let grid = w.grid();
    let graph = CellGraph::of(&w.mission.target_motion.clone().unwrap(), w, &grid).unwrap();
    let p: Vec<f64> = grid
        .cells()
        .map(|c| {
            if !graph.is_on(c) {
                0.0
            } else if uniform_outside || c == Cell::new(2, 2) {
                0.01
            } else {
                0.0
            }
        })
        .collect();
    let prior = Belief::from_probabilities(&grid, p).unwrap();
    let wm = WorldModel::new(prior, vec![], WorldModelConfig { target_speed_mps: 1.3, ..WorldModelConfig::default() })
        .with_walk(graph.clone(), stay_put);
    (wm, graph)
}

#[test]
fn people_never_walk_into_buildings_and_mass_is_conserved() {
    let w = foot_world(0.3);
    let (mut wm, graph) = foot_model(&w, 0.3, true);
    let grid = w.grid();
    let covered: Vec<Cell> = grid.cells().filter(|c| !graph.is_on(*c)).collect();
    assert_eq!(covered.len(), 36, "the 60 m building covers 6 x 6 cell centres");
    let m0 = wm.belief.mass();
    for _ in 0..600 {
        wm.predict(FRAME_S);
        for c in &covered {
            assert_eq!(wm.belief.get(*c), 0.0, "mass entered the building at {c:?}");
        }
    }
    assert!((wm.belief.mass() - m0).abs() < 1e-9, "{} vs {m0}", wm.belief.mass());
}

#[test]
fn still_people_stay_and_walkers_reach_v_t() {
    let t = 100.0;
    for stay in [0.0, 0.4, 1.0] {
        let w = foot_world(stay);
        let (mut wm, _) = foot_model(&w, stay, false);
        let grid = w.grid();
        let start = Cell::new(2, 2);
        run(&mut wm, t);
        let m = wm.belief.mass();
        let home = wm.belief.get(start) / m;
        assert!(home >= stay - 1e-12, "stay_put {stay}: {home} of the mass at the start");
        // The farthest mass (in cell steps) is floor(v t / L) steps away (unless all stand still).
        let far = grid.cells().filter(|c| wm.belief.get(*c) > 1e-15).map(|c| c.manhattan(start)).max().unwrap();
        let expect = if stay >= 1.0 { 0 } else { (1.3 * t / grid.cell_size()).floor() as u32 };
        assert_eq!(far, expect, "stay_put {stay}");
    }
}

#[test]
fn planner_kernel_keeps_particles_on_the_graph() {
    let w = street_world(20, "");
    let grid = w.grid();
    let graph = CellGraph::of(&TargetMotion::Streets, &w, &grid).unwrap();
    let k = graph.kernel(V, 2.5, 0.0);
    for c in grid.cells() {
        let from = grid.index(c);
        let total: f64 = (0..grid.len()).map(|to| k.probability(from, to)).sum();
        assert!((total - 1.0).abs() < 1e-9);
        if graph.is_on(c) {
            for n in grid.cells().filter(|n| k.probability(from, grid.index(*n)) > 0.0) {
                assert!(graph.is_on(n), "{c:?} -> {n:?} leaves the streets");
            }
        } else {
            assert_eq!(k.probability(from, from), 1.0, "off the streets a particle stays");
        }
    }
}

/// The bundled street world flown closed-loop (Shrinking with the moving-model planner, and
/// Greedy), 3 seeds each: no violation, and the belief stays on the streets. Its prior is on
/// the street cells, the prediction step never moves mass off them, and the cell updates are
/// Bayes' rule, which keeps a zero a zero (a detection that falls off the streets raises
/// nothing there), so the off-street mass is exactly 0 all mission long.
#[test]
fn the_street_world_flies_clean_and_its_belief_stays_on_the_streets() {
    use sarbox_sim::mission::{MissionOptions, MissionSetup};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds/streets.ron");
    let world = World::load(&path).unwrap();
    assert_eq!(world.mission.target_motion, Some(TargetMotion::Streets));
    assert!(world.planner.target_motion_model);
    let setup = MissionSetup::new(&world).unwrap();
    assert!(setup.target_kernel().is_some(), "the planner is handed the street kernel");
    let grid = world.grid();
    let graph = CellGraph::streets(&world, &grid).unwrap();
    let off_street = |v: &[f64]| grid.cells().filter(|c| !graph.is_on(*c)).map(|c| v[grid.index(c)]).sum::<f64>();
    assert_eq!(off_street(setup.prior().values()), 0.0, "the prior lies on the street cells");
    for kind in [sarbox_planner::PlannerKind::Shrinking, sarbox_planner::PlannerKind::Greedy] {
        for seed in 0..3 {
            let mut planner = setup.planner(Some(kind)).unwrap();
            let opts = MissionOptions { seed, belief_snapshots: 31, ..Default::default() };
            let report = setup.fly(planner.as_mut(), &opts, &mut ()).unwrap();
            assert!(report.violations.is_empty(), "{kind:?} seed {seed}: {:?}", report.violations);
            for (t, values) in &report.belief_snapshots {
                let total: f64 = values.iter().sum();
                let off = off_street(values);
                assert_eq!(off, 0.0, "{kind:?} seed {seed} t {t}: {off} of {total} off the streets");
            }
        }
    }
}
