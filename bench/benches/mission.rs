//! Whole missions: the 300 s neighbourhood mission per planner (it ends at the time limit or
//! when all targets are reported; the bench prints simulated seconds per wall second), a team
//! of four coordinated drones on the same world (it prints the real-time factor, each drone's
//! planning and referee time, and the separation referee's cost), and one belief update of the
//! world model.
//!
//! `cargo bench -p sarbox-bench --bench mission`
//!
//! Simulated seconds per wall second = 300 / (time per iteration).

use criterion::{Criterion, criterion_group, criterion_main};
use sarbox_planner::{Cell, PlannerKind, TeamPlannerKind};
use sarbox_sim::mission::{MissionOptions, MissionSetup, SeparationReferee, TeamOptions, run_world};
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

fn team_mission(c: &mut Criterion) {
    let mut g = c.benchmark_group("team_neighborhood");
    g.sample_size(10);
    let world = neighbourhood();
    let setup = MissionSetup::new(&world).unwrap();
    let team = TeamOptions { drones: 4, planner: TeamPlannerKind::Coordinated };
    let opts = MissionOptions { seed: 1, ..Default::default() };
    let t0 = std::time::Instant::now();
    let r = setup.fly_team(&opts, &team).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let each = |f: &dyn Fn(&sarbox_sim::mission::MissionReport) -> f64| {
        r.members.iter().map(|m| format!("{:.3}", f(m))).collect::<Vec<_>>().join(" / ")
    };
    eprintln!(
        "K = 4 coordinated: {:.0} s simulated in {wall:.3} s wall = {:.0}x real time; per drone: planner {} s, referee {} s, camera {} s, belief {} s, navigator {} s",
        r.duration_s,
        r.duration_s / wall,
        each(&|m| m.timing.planner_s),
        each(&|m| m.timing.referee_s),
        each(&|m| m.timing.camera_s),
        each(&|m| m.timing.belief_s),
        each(&|m| m.timing.navigator_s),
    );
    g.bench_function("k4_coordinated", |b| b.iter(|| black_box(setup.fly_team(black_box(&opts), &team).unwrap().duration_s)));
    // The separation referee alone: 6 pairs judged over one 0.1 s step of four drones.
    let mut referee = SeparationReferee::new(4, world.mission.separation());
    let before: Vec<_> = r.members.iter().map(|m| m.trajectory[0].position).collect();
    let after: Vec<_> = r.members.iter().map(|m| m.trajectory[1.min(m.trajectory.len() - 1)].position).collect();
    let mut t = 0.0;
    g.bench_function("separation_referee_step_k4", |b| {
        b.iter(|| {
            t += 0.1;
            referee.check(t, black_box(&before), black_box(&after));
        })
    });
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

criterion_group!(benches, missions, team_mission, belief_update);
criterion_main!(benches);
