//! POMCP simulations per second on the classic models (criterion throughput =
//! simulations): RockSample(7,8) with the original POMCP settings (c = 20,
//! discount 0.95, depth 90, legal-action random rollouts, particles kept in
//! every node and the matched child's particles taken after the search), and
//! Tiger (c = 110, discount 0.95, depth 90, particles kept).
//!
//! Run: `cargo bench -p sarbox-bench --bench pomcp`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use sarbox_planner::models::rocksample::{RockObs, RockSample};
use sarbox_planner::models::tiger::{Tiger, TigerObs};
use sarbox_planner::{Pomcp, PomcpConfig, SimRng};
use std::hint::black_box;

fn rocksample(c: &mut Criterion) {
    let model = RockSample::standard_7_8();
    let mut g = c.benchmark_group("pomcp_rocksample_7_8");
    for sims in [1024u32, 16384] {
        let cfg = model.original_pomcp_config(sims);
        let mut solver = Pomcp::new(&model, cfg).keep_particles(true);
        let mut rng = SimRng::seed_from_u64(7);
        g.throughput(Throughput::Elements(u64::from(sims)));
        g.bench_function(format!("search_start_belief_{sims}"), |b| {
            b.iter(|| {
                solver.search(&model, |r: &mut SimRng| model.sample_initial(r), &mut rng);
                let a = solver.best_action(Pomcp::<RockSample>::ROOT).unwrap_or(RockSample::EAST);
                // The belief update: take the particles of the child a real step would match.
                let obs = if a >= RockSample::CHECK { RockObs::Good } else { RockObs::None };
                let kept = solver.child(Pomcp::<RockSample>::ROOT, a, &obs).map(|ch| solver.take_particles(ch)).unwrap_or_default();
                black_box(kept.len())
            })
        });
    }
    g.finish();
}

fn tiger(c: &mut Criterion) {
    let model = Tiger::classic();
    let mut g = c.benchmark_group("pomcp_tiger");
    let sims = 1024u32;
    let cfg = PomcpConfig {
        c: 110.0,
        discount: 0.95,
        max_depth: 90,
        iterations: sims,
        max_time_ms: None,
        max_nodes: sarbox_planner::pomcp::MAX_NODES_LIMIT,
    };
    let mut solver = Pomcp::new(&model, cfg).keep_particles(true);
    let mut rng = SimRng::seed_from_u64(8);
    g.throughput(Throughput::Elements(u64::from(sims)));
    g.bench_function("search_uniform_1024", |b| {
        b.iter(|| {
            solver.search(&model, |r: &mut SimRng| model.sample_initial(r), &mut rng);
            let kept = solver
                .child(Pomcp::<Tiger>::ROOT, Tiger::LISTEN, &TigerObs::HearLeft)
                .map(|ch| solver.take_particles(ch))
                .unwrap_or_default();
            black_box(kept.len())
        })
    });
    g.finish();
}

criterion_group!(benches, rocksample, tiger);
criterion_main!(benches);
