//! Whole missions: the 300 s neighbourhood mission per planner (it ends at the time limit or
//! when all targets are reported; the bench prints simulated seconds per wall second), and one
//! belief update of the world model.
//!
//! `cargo bench -p sarbox-bench --bench mission`
//!
//! Simulated seconds per wall second = 300 / (time per iteration).

use criterion::{Criterion, criterion_group, criterion_main};
use sarbox_planner::{Cell, PlannerKind};
use sarbox_sim::mission::{MissionOptions, run_world};
use sarbox_sim::world::World;
use sarbox_sim::worldmodel::{FrameNoise, WorldModel, WorldModelConfig};
use std::hint::black_box;

fn neighbourhood() -> World {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/neighborhood.ron");
    let mut w = World::load(path).expect("bundled world loads");
    w.mission.time_limit_s = 300.0;
    w
}

fn missions(c: &mut Criterion) {
    let mut g = c.benchmark_group("mission_300s_neighborhood");
    g.sample_size(10);
    let world = neighbourhood();
    for kind in PlannerKind::ALL {
        let t0 = std::time::Instant::now();
        let r = run_world(&world, Some(kind), &MissionOptions { seed: 1, ..Default::default() }).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        eprintln!(
            "{}: {:.0} s simulated in {:.3} s wall = {:.0}x real time (split: planner {:.3} s, referee {:.3} s, camera {:.3} s, belief {:.3} s, navigator {:.3} s, perception {:.3} s)",
            kind.name(),
            r.duration_s,
            wall,
            r.duration_s / wall,
            r.timing.planner_s,
            r.timing.referee_s,
            r.timing.camera_s,
            r.timing.belief_s,
            r.timing.navigator_s,
            r.timing.perception_s
        );
        g.bench_function(kind.name(), |b| {
            b.iter(|| {
                let r = run_world(black_box(&world), Some(kind), &MissionOptions { seed: 1, ..Default::default() }).unwrap();
                black_box(r.duration_s)
            })
        });
    }
    g.finish();
}

fn belief_update(c: &mut Criterion) {
    let world = neighbourhood();
    let prior = world.belief_prior().unwrap();
    let mut wm = WorldModel::new(prior, world.interest.clone(), WorldModelConfig::default());
    // A typical frame: about 12 seen cells, no detections.
    let seen: Vec<(Cell, f64)> = (0..12).map(|k| (Cell::new(5 + k % 4, 5 + k / 4), 0.6)).collect();
    let noise = FrameNoise { false_positives_per_frame: 0.01, class_confusion: 0.05, colour_confusion: 0.05 };
    c.bench_function("belief_update_one_frame", |b| b.iter(|| black_box(wm.update(1.0, &seen, &[], noise))));
}

criterion_group!(benches, missions, belief_update);
criterion_main!(benches);
