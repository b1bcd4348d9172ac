//! The cold first decision of a mission against the grid size N: the bundled 1 km town
//! (`worlds/large.ron`) gridded at N = 20, 40, 80 (50, 25, 12.5 m cells), Shrinking with the
//! default expected-A* leaf and 3000 iterations, the drone at take-off under the briefing's prior.
//!
//! `cargo bench -p sarbox-bench --bench first_decision`
//!
//! Every timed call starts from an empty shortest-path cache (a fresh planner and a fresh
//! [`DistanceCache`]), so it pays for the obstacle raster and every shortest-path field the
//! first search needs: what a mission's first decision costs before any field is shared.
//! Before timing it prints one cold decision each way: the default cache (one field per cell
//! with mass) and [`DistanceCache::with_point_fields`].

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use sarbox_planner::{AtHeight, DistanceCache, Observation, PlannerKind, SimRng, build_planner_sharing};
use sarbox_sim::mission::MissionSetup;
use sarbox_sim::world::World;
use std::hint::black_box;
use std::sync::Arc;

fn first_decision(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/large.ron");
    let mut g = c.benchmark_group("first_decision_large");
    g.sample_size(10);
    for n in [20u16, 40, 80] {
        let mut world = World::load(path).expect("bundled world loads");
        world.map.grid_n = n;
        let setup = MissionSetup::new(&world).expect("the large world at this N");
        let prior = setup.prior().clone();
        let visited = vec![false; setup.grid().len()];
        let obs = Observation {
            time_s: 0.0,
            position: world.start.position.at_height(world.mission.h_init_m),
            belief: &prior,
            visited: &visited,
            targets_remaining: world.targets().count(),
            unreachable: &[],
            airspace: setup.scene(),
        };
        let mut cfg = world.planner_config();
        cfg.kind = PlannerKind::Shrinking;
        let grid = *setup.grid();
        let cold = || {
            let cache = Arc::new(DistanceCache::new());
            let planner = build_planner_sharing(&cfg, &grid, &cache).expect("planner");
            (planner, cache)
        };
        // Once each way: one field per cell with mass (the default), and point fields allowed.
        for points in [false, true] {
            let cache = Arc::new(if points { DistanceCache::new().with_point_fields() } else { DistanceCache::new() });
            let mut planner = build_planner_sharing(&cfg, &grid, &cache).expect("planner");
            let t0 = std::time::Instant::now();
            let c0 = process_cpu_s();
            let plan = planner.plan(&obs, &mut SimRng::seed_from_u64(1)).expect("first decision");
            let cpu = c0.zip(process_cpu_s()).map_or(f64::NAN, |(a, b)| b - a);
            eprintln!(
                "N = {n}{}: cold first decision {:.3} s wall, {cpu:.2} s CPU (all threads, 10 ms ticks), {} fields ({} pixels each), plan of {} cells",
                if points { " (point fields)" } else { "" },
                t0.elapsed().as_secs_f64(),
                cache.fields_computed(),
                plan.stats.field_pixels / u64::from(plan.stats.fields_computed.max(1)),
                plan.steps.len()
            );
        }
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_batched(
                cold,
                |(mut planner, cache)| {
                    let plan = planner.plan(&obs, &mut SimRng::seed_from_u64(1)).expect("first decision");
                    black_box((plan, cache))
                },
                criterion::BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

/// CPU time of this process, all threads (user + system, from `/proc/self/stat`; Linux only).
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are the 12th and 13th.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

criterion_group!(benches, first_decision);
criterion_main!(benches);
