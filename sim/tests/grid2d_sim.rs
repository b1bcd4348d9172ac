//! The 2D surrogate simulator: validation, determinism, belief bookkeeping, step and distance
//! accounting, target placement and the legality checker, flown with small test planners.

use sarbox_planner::geom::{AtHeight, distance};
use sarbox_planner::{
    BeliefShape, Cell, CellAirspace, Grid, HeightParams, Observation, Peak, Plan, PlanStep, Planner, PlannerError, Point2, SimRng,
};
use sarbox_sim::grid2d::{BeliefKind, EndReason, RectM, Run2d, Scenario2d, ViolationKind, World2d, run_2d, streams};
use std::collections::VecDeque;

/// Test double: breadth-first path to the most likely cell (ties: nearest, then row-major), flown whole.
/// It also checks, every epoch, that the belief it is shown is a probability grid whose mass never grows.
#[derive(Default)]
struct GoToBest {
    last_mass: Option<f64>,
    epochs_seen: u32,
}

impl Planner for GoToBest {
    fn name(&self) -> &str {
        "go-to-best"
    }
    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let b = obs.belief;
        assert!(b.values().iter().all(|p| p.is_finite() && (0.0..=1.0).contains(p)), "belief left [0, 1]");
        let mass = b.mass();
        if let Some(m) = self.last_mass {
            assert!(mass <= m + 1e-12, "belief mass grew from {m} to {mass}");
        }
        self.last_mass = Some(mass);
        self.epochs_seen += 1;
        let grid = *b.grid();
        let mut cells = CellAirspace::compute(obs.airspace, &grid, &HeightParams::default(), obs.time_s);
        for c in obs.unreachable {
            cells.forbid(*c);
        }
        let here = grid.cell_of(obs.position.xy()).expect("position on the map");
        let mut parent = vec![usize::MAX; grid.len()];
        let mut q = VecDeque::from([here]);
        parent[grid.index(here)] = grid.index(here);
        let mut best: Option<(f64, Cell)> = None;
        while let Some(c) = q.pop_front() {
            let p = b.get(c);
            if c != here && best.is_none_or(|(bp, _)| p > bp) {
                best = Some((p, c));
            }
            for m in sarbox_planner::Move::ALL {
                if let Some(n) = grid.step(c, m)
                    && parent[grid.index(n)] == usize::MAX
                    && !cells.is_no_fly(n)
                {
                    parent[grid.index(n)] = grid.index(c);
                    q.push_back(n);
                }
            }
        }
        let Some((_, goal)) = best else { return Ok(Plan::default()) };
        let mut seq = vec![goal];
        let mut k = grid.index(goal);
        while parent[k] != grid.index(here) {
            k = parent[k];
            seq.push(grid.cell(k));
        }
        seq.reverse();
        let mut pos = obs.position.xy();
        let steps = seq
            .into_iter()
            .map(|c| {
                let w = cells.waypoint(c, pos).expect("legal cell has a waypoint");
                pos = w.xy();
                PlanStep { cell: c, waypoint: w }
            })
            .collect();
        Ok(Plan { steps, ..Plan::default() })
    }
}

/// Test double that always steps East at the cell centre, whatever is there.
struct AlwaysEast;

impl Planner for AlwaysEast {
    fn name(&self) -> &str {
        "always-east"
    }
    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let grid = *obs.belief.grid();
        let here = grid.cell_of(obs.position.xy()).unwrap();
        let to = Cell::new(here.i + 1, here.j);
        let w = grid.center(to).at_height(obs.position.z);
        Ok(Plan { steps: vec![PlanStep { cell: to, waypoint: w }], ..Plan::default() })
    }
}

fn param_name(e: &PlannerError) -> Option<&str> {
    match e {
        PlannerError::Param { name, .. } => Some(name.as_str()),
        _ => None,
    }
}

fn run(sc: &Scenario2d, seed: u64) -> Run2d {
    run_2d(sc, &mut GoToBest::default(), seed).expect("valid scenario")
}

#[test]
fn paper_presets_validate() {
    for k in BeliefKind::ALL {
        let sc = Scenario2d::paper(k);
        sc.validate().unwrap();
        let w = World2d::new(&sc).unwrap();
        assert_eq!(sc.grid.n, 20);
        assert_eq!(sc.grid.size_m, 400.0);
        assert_eq!(sc.targets, 1);
        assert_eq!(w.start_cell(), Cell::new(0, 0));
        for c in &sc.no_fly_cells {
            assert!(!w.is_legal(*c), "no-fly cell {c:?} must be illegal");
            assert_eq!(w.initial_belief().get(*c), 0.0);
        }
        // A building that covers a cell wholly makes it illegal; one that covers half leaves it legal.
        assert!(!w.is_legal(Cell::new(3, 7)));
        assert!(w.is_legal(Cell::new(5, 7)));
        assert!((w.initial_belief().mass() - 1.0).abs() < 0.2);
    }
}

#[test]
fn same_seed_same_run_and_different_seeds_differ() {
    for k in BeliefKind::ALL {
        let sc = Scenario2d::paper(k);
        let a = run(&sc, 7);
        let b = run(&sc, 7);
        assert_eq!(a.without_timing(), b.without_timing());
        assert_eq!(a.fingerprint(), b.fingerprint());
    }
    let sc = Scenario2d::paper(BeliefKind::Uniform);
    let fps: std::collections::BTreeSet<u64> = (0..10).map(|s| run(&sc, s).fingerprint()).collect();
    assert!(fps.len() > 5, "different seeds should give different runs");
}

#[test]
fn bad_scenarios_name_the_field() {
    let base = Scenario2d::paper(BeliefKind::OnePeak);

    let mut sc = base.clone();
    sc.grid.n = 0;
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("grid.n"));
    assert!(run_2d(&sc, &mut GoToBest::default(), 0).is_err());
    sc.grid.n = 60000;
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("grid.n"));
    let mut sc = base.clone();
    sc.grid.size_m = -1.0;
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("grid.size_m"));

    let mut sc = base.clone();
    sc.start = Point2::new(80.0, 160.0); // inside the first building
    let e = sc.validate().unwrap_err();
    assert!(matches!(&e, PlannerError::Start { why, .. } if why.contains("obstacle")), "{e}");

    let mut sc = base.clone();
    sc.start = Point2::new(-5.0, 10.0);
    let e = sc.validate().unwrap_err();
    assert!(matches!(&e, PlannerError::Start { why, .. } if why.contains("outside")), "{e}");
    sc.start = Point2::new(10.0, f64::NAN);
    assert!(matches!(sc.validate().unwrap_err(), PlannerError::Start { .. }));

    let mut sc = base.clone();
    sc.start = Point2::new(190.0, 190.0); // no-fly cell (9, 9)
    let e = sc.validate().unwrap_err();
    assert!(matches!(&e, PlannerError::Start { why, .. } if why.contains("no-fly")), "{e}");

    for pd in [0.0, -0.1, 1.5, f64::NAN] {
        let mut sc = base.clone();
        sc.p_detect = pd;
        assert_eq!(param_name(&sc.validate().unwrap_err()), Some("p_detect"), "p_detect = {pd}");
    }

    let mut sc = base.clone();
    sc.belief = BeliefShape::Raster(vec![0.0; 400]);
    let e = sc.validate().unwrap_err();
    assert_eq!(param_name(&e), Some("belief"), "{e}");
    assert!(e.to_string().contains("no mass"), "{e}");

    let mut sc = base.clone();
    let mut w = vec![1.0; 400];
    w[17] = -1.0;
    sc.belief = BeliefShape::Raster(w);
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("belief"));

    // Mass only inside no-fly cells: no place a target could be found.
    let mut sc = base.clone();
    let mut w = vec![0.0; 400];
    w[sc.grid.index(Cell::new(9, 9))] = 1.0;
    sc.belief = BeliefShape::Raster(w);
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("belief"));

    let mut sc = base.clone();
    sc.targets = 0;
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("targets"));

    let mut sc = base.clone();
    sc.epoch_limit = 0;
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("epoch_limit"));

    let mut sc = base.clone();
    sc.raster_m = 0.0;
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("raster_m"));

    let mut sc = base.clone();
    sc.no_fly_cells.push(Cell::new(20, 3));
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("no_fly_cells[3]"));

    let mut sc = base.clone();
    sc.obstacles.push(RectM::new(10.0, 10.0, 5.0, 20.0));
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("obstacles[6]"));

    let mut sc = base;
    sc.belief = BeliefShape::Peaks(vec![Peak { center: Point2::new(1.0, 1.0), sigma_m: -3.0, weight: 1.0 }]);
    assert_eq!(param_name(&sc.validate().unwrap_err()), Some("belief.peaks[0].sigma_m"));
}

#[test]
fn belief_stays_a_probability_grid_over_a_run() {
    for (k, pd) in [(BeliefKind::Uniform, 1.0), (BeliefKind::ThreePeaks, 0.6), (BeliefKind::OnePeak, 0.8)] {
        let mut sc = Scenario2d::paper(k);
        sc.p_detect = pd;
        sc.targets = 2;
        for seed in 0..5 {
            let mut p = GoToBest::default();
            let r = run_2d(&sc, &mut p, seed).unwrap();
            assert_eq!(p.epochs_seen, r.epochs);
            let v = r.final_belief.values();
            assert!(v.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)));
            // Every visited cell was searched: with p_detect = 1 nothing is left there.
            if pd == 1.0 {
                for c in &r.trajectory {
                    assert_eq!(r.final_belief.get(*c), 0.0, "visited cell {c:?} keeps mass");
                }
            }
        }
    }
}

#[test]
fn runs_terminate_and_count_steps_and_distance_consistently() {
    for k in BeliefKind::ALL {
        let sc = Scenario2d::paper(k);
        let w = World2d::new(&sc).unwrap();
        let cs = sc.grid.cell_size();
        let lattice = cs / sc.height.samples_per_side as f64;
        for seed in 0..10 {
            let r = w.run(&mut GoToBest::default(), seed);
            assert!(r.epochs <= sc.epoch_limit);
            assert!(matches!(r.end, EndReason::AllFound | EndReason::EpochLimit), "{:?}", r.end);
            assert_eq!(r.found_all, r.end == EndReason::AllFound);
            assert_eq!(r.trajectory.len(), r.steps as usize + 1);
            assert_eq!(r.plan_lengths.len(), r.epochs as usize);
            assert!(r.steps <= r.plan_lengths.iter().sum::<u32>());
            assert!(r.violations.is_empty(), "{:?}", r.violations);
            for p in r.trajectory.windows(2) {
                assert_eq!(p[0].manhattan(p[1]), 1);
                assert!(w.is_legal(p[1]));
            }
            // Each move crosses a cell border from one lattice point to another: at least one lattice spacing.
            assert!(r.distance_m >= r.steps as f64 * lattice - 1e-9, "{} m for {} steps", r.distance_m, r.steps);
            // ... and, around these small buildings, never more than a few cells.
            assert!(r.distance_m <= r.steps as f64 * 4.0 * cs, "{} m for {} steps", r.distance_m, r.steps);
            if r.found_all {
                let t = r.targets[0];
                assert_eq!(r.trajectory.last(), Some(&t), "the run ends on the target cell");
                assert_eq!(r.found_at_epoch[0], Some(r.epochs));
                assert_eq!(r.epochs_to_find_all(), r.epochs);
            } else {
                assert_eq!(r.epochs_to_find_all(), sc.epoch_limit);
            }
        }
    }
}

#[test]
fn open_map_distance_is_close_to_straight_lines() {
    let grid = Grid::new(10, 200.0);
    let sc = Scenario2d::open(grid, BeliefShape::Uniform);
    let r = run(&sc, 3);
    assert!(r.found_all);
    let cs = grid.cell_size();
    // Between waypoints of neighbouring cells on an empty map: at most the lattice's worst case
    // (sqrt(5) cells) times the 8-connected raster's detour (< 8.3 %), plus the pixel ends.
    let worst = r.steps as f64 * (5f64.sqrt() * cs * 1.083 + 2.0);
    assert!(r.distance_m <= worst, "{} > {}", r.distance_m, worst);
}

#[test]
fn a_target_detection_ends_the_plan_and_the_epoch_limit_stops_the_run() {
    // One peak, many targets, tight limit: the run stops at the limit.
    let mut sc = Scenario2d::paper(BeliefKind::Uniform);
    sc.targets = 50;
    sc.epoch_limit = 3;
    let r = run(&sc, 1);
    assert_eq!(r.epochs, 3);
    assert_eq!(r.end, EndReason::EpochLimit);
    assert!(!r.found_all);
    assert_eq!(r.epochs_to_find_all(), 3);
}

#[test]
fn targets_are_sampled_where_the_belief_has_mass() {
    let sc = Scenario2d::paper(BeliefKind::OnePeak);
    let w = World2d::new(&sc).unwrap();
    let b = w.initial_belief();
    let peak = Point2::new(300.0, 300.0);
    let mut near = 0;
    for seed in 0..300 {
        let t = w.sample_targets(seed);
        assert_eq!(t.len(), 1);
        assert!(b.get(t[0]) > 0.0);
        assert!(w.is_legal(t[0]));
        if distance(&sc.grid.center(t[0]), &peak) <= 3.0 * 0.08 * 400.0 {
            near += 1;
        }
    }
    assert!(near >= 280, "only {near} / 300 targets within 3 sigma of the peak");

    // A raster prior with mass in three cells only: targets land exactly there.
    let mut sc = Scenario2d::paper(BeliefKind::Uniform);
    let cells = [Cell::new(2, 2), Cell::new(15, 3), Cell::new(7, 18)];
    let mut wts = vec![0.0; 400];
    for c in cells {
        wts[sc.grid.index(c)] = 1.0;
    }
    sc.belief = BeliefShape::Raster(wts);
    sc.targets = 2;
    let w = World2d::new(&sc).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    for seed in 0..60 {
        let t = w.sample_targets(seed);
        assert_eq!(t.len(), 2);
        assert_ne!(t[0], t[1]);
        assert!(t.iter().all(|c| cells.contains(c)));
        seen.extend(t);
    }
    assert_eq!(seen.len(), 3);
    // The run faces the same targets sample_targets reports.
    assert_eq!(run(&sc, 11).targets, w.sample_targets(11));
}

#[test]
fn random_streams_are_independent_and_seeded() {
    use rand::RngExt;
    let (mut a, mut b, mut c) = streams(5);
    let (x, y, z): (u64, u64, u64) = (a.random(), b.random(), c.random());
    assert!(x != y && y != z && x != z);
    let (mut a2, _, _) = streams(5);
    assert_eq!(x, a2.random::<u64>());
    let (mut a3, _, _) = streams(6);
    assert_ne!(x, a3.random::<u64>());
}

#[test]
fn entering_an_obstacle_or_no_fly_cell_is_recorded_as_a_violation() {
    // Start just west of no-fly cell (9, 9): the first East step is illegal and not flown.
    let mut sc = Scenario2d::paper(BeliefKind::Uniform);
    sc.start = Point2::new(170.0, 190.0);
    sc.epoch_limit = 4;
    let r = run_2d(&sc, &mut AlwaysEast, 0).unwrap();
    assert_eq!(r.epochs, 4);
    assert_eq!(r.steps, 0);
    assert_eq!(r.trajectory, vec![Cell::new(8, 9)]);
    assert_eq!(r.violations.len(), 4);
    assert!(r.violations.iter().all(|v| v.kind == ViolationKind::NoFlyCell && v.to == Cell::new(9, 9)));

    // Same against a building cell wholly covered (cell (3, 7) of the first building).
    let mut sc = Scenario2d::paper(BeliefKind::Uniform);
    sc.start = Point2::new(50.0, 150.0);
    sc.epoch_limit = 1;
    let r = run_2d(&sc, &mut AlwaysEast, 0).unwrap();
    assert_eq!(r.violations.len(), 1);
    assert_eq!(r.violations[0].kind, ViolationKind::NoFlyCell);

    // A planner that teleports is caught too.
    struct Jump;
    impl Planner for Jump {
        fn name(&self) -> &str {
            "jump"
        }
        fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
            let g = *obs.belief.grid();
            let c = Cell::new(5, 5);
            assert!(obs.airspace.is_free(g.center(c).at_height(10.0), 0.0));
            Ok(Plan { steps: vec![PlanStep { cell: c, waypoint: g.center(c).at_height(10.0) }], ..Plan::default() })
        }
    }
    let r = run_2d(&Scenario2d::paper(BeliefKind::Uniform), &mut Jump, 0).unwrap();
    assert!(r.violations.iter().all(|v| v.kind == ViolationKind::NotAdjacent));
    assert_eq!(r.steps, 0);
}
