//! One decision epoch against the grid size N: the bundled 1 km town (`worlds/large.ron`) gridded
//! at N = 20, 40, 80 (50, 25, 12.5 m cells), Shrinking at the first epoch (the drone at take-off,
//! the briefing's prior), with the A* rollout readings and with iterations scaled as N².
//!
//! `cargo bench -p sarbox-bench --bench epoch_vs_n`
//!
//! The shortest-path fields are warm (computed by the first, untimed call, as in a mission);
//! the cold first epoch is printed once per N.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use sarbox_planner::{AtHeight, Observation, PlannerKind, RolloutKind, SimRng};
use sarbox_sim::mission::MissionSetup;
use sarbox_sim::world::World;
use std::hint::black_box;

fn epoch_vs_n(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/large.ron");
    let mut g = c.benchmark_group("epoch_vs_n_large");
    g.sample_size(10);
    for n in [20u16, 40, 80] {
        let mut world = World::load(path).expect("bundled world loads");
        world.map.grid_n = n;
        let setup = MissionSetup::new(&world).expect("the large world at this N");
        let prior = setup.prior().clone();
        let visited = vec![false; setup.grid().len()];
        let targets = world.targets().count();
        let obs = Observation {
            time_s: 0.0,
            position: world.start.position.at_height(world.mission.h_init_m),
            belief: &prior,
            visited: &visited,
            targets_remaining: targets,
            unreachable: &[],
            airspace: setup.scene(),
        };
        let scaled = 3000 * (u32::from(n) / 20).pow(2);
        for (label, rollout, iterations) in [
            ("expected_astar_3000", RolloutKind::ExpectedAStar, 3000),
            ("astar_3000", RolloutKind::AStar, 3000),
            ("expected_astar_n2", RolloutKind::ExpectedAStar, scaled),
        ] {
            let mut cfg = world.planner_config();
            cfg.kind = PlannerKind::Shrinking;
            cfg.rollout = rollout;
            cfg.pomcp.iterations = iterations;
            let mut planner = setup.planner_with(&cfg).expect("planner");
            let mut rng = SimRng::seed_from_u64(1);
            let t0 = std::time::Instant::now();
            let first = planner.plan(&obs, &mut rng).expect("first epoch");
            eprintln!(
                "N = {n}, {label} ({iterations} iterations): first (cold) epoch {:.3} s, plan of {} cells, tree depth {}",
                t0.elapsed().as_secs_f64(),
                first.steps.len(),
                first.stats.max_depth
            );
            g.bench_function(BenchmarkId::new(label, n), |b| b.iter(|| black_box(planner.plan(&obs, &mut rng).expect("epoch"))));
        }
    }
    g.finish();
}

criterion_group!(benches, epoch_vs_n);
criterion_main!(benches);
