//! Planner benchmarks: one decision epoch of each planner on the paper's 20 x 20 map with
//! obstacles (3000 iterations, c = sqrt 2), the fine-raster A*, a distance field, and the
//! valid positions + height adjustment of a whole grid.
//!
//! `cargo bench -p sarbox-bench --bench planner`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use sarbox_planner::astar::RasterSearch;
use sarbox_planner::rollout::DistanceCache;
use sarbox_planner::*;
use sarbox_sim::grid2d::{BeliefKind, Scenario2d, World2d};
use std::hint::black_box;
use std::sync::Arc;

fn epoch(c: &mut Criterion) {
    let mut g = c.benchmark_group("epoch_paper_map");
    g.sample_size(20);
    for kind in [BeliefKind::Uniform, BeliefKind::OnePeak, BeliefKind::ThreePeaks] {
        let sc = Scenario2d::paper(kind);
        let world = World2d::new(&sc).unwrap();
        // A warm cache: every field computed before timing, as in a long experiment.
        let cache = Arc::new(DistanceCache::new());
        cache
            .table(world.airspace(), &sc.grid, sc.height.samples_per_side, sc.raster_m, sc.height.h_init_m, 0.0)
            .complete(&mut RasterSearch::new());
        let belief = world.initial_belief().clone();
        let visited = vec![false; sc.grid.len()];
        for pk in PlannerKind::ALL {
            let mut cfg = PlannerConfig::of(pk);
            cfg.height = sc.height.clone();
            cfg.raster_m = sc.raster_m;
            let mut planner: Box<dyn Planner> = match pk {
                PlannerKind::Shrinking | PlannerKind::Mcts => {
                    Box::new(ShrinkingPomcp::new(cfg.clone()).unwrap().with_distance_cache(Arc::clone(&cache)))
                }
                _ => build_planner(&cfg, &sc.grid).unwrap(),
            };
            let mut rng = SimRng::seed_from_u64(1);
            let obs = Observation {
                time_s: 0.0,
                position: world.start_position(),
                belief: &belief,
                visited: &visited,
                targets_remaining: 1,
                unreachable: &[],
                airspace: world.airspace(),
            };
            g.bench_function(BenchmarkId::new(pk.name(), kind.name()), |b| b.iter(|| black_box(planner.plan(&obs, &mut rng).unwrap())));
        }
    }
    g.finish();
}

fn raster(c: &mut Criterion) {
    let sc = Scenario2d::paper(BeliefKind::OnePeak);
    let world = World2d::new(&sc).unwrap();
    let r = ObstacleRaster::from_airspace(world.airspace(), 1.0, 10.0, 0.0);
    let mut s = RasterSearch::new();
    let mut g = c.benchmark_group("raster_1m_400x400");
    g.bench_function("astar_corner_to_corner", |b| b.iter(|| black_box(s.astar_cost(&r, (5, 5), (394, 390)))));
    g.bench_function("distance_field", |b| b.iter(|| black_box(s.distance_field(&r, &[(200, 380)]))));
    g.finish();
    let mut g = c.benchmark_group("height_adjustment");
    g.throughput(Throughput::Elements(sc.grid.len() as u64));
    g.bench_function("whole_grid_20x20_raster_airspace", |b| {
        b.iter(|| black_box(CellAirspace::compute(world.airspace(), &sc.grid, &sc.height, 0.0)))
    });
    g.finish();
}

criterion_group!(benches, epoch, raster);
criterion_main!(benches);
