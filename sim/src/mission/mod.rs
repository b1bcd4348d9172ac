//! The closed-loop mission: event-driven decision epochs flying a planner in the 3D scene.
//!
//! One fixed simulation step `sim_dt_s` at a time (no wall clock): the quadrotor follows
//! the navigator's path to the current waypoint; every camera period the frustum is moved
//! with the drone, the seen cells and the noisy detections go into the world model, and
//! new COP reports are recorded. The planner is called (a decision epoch) only when the
//! drone has flown every step of the last plan (Shrinking's whole sequence) or the
//! navigator finds the next waypoint unreachable — exactly the paper's two events. The
//! mission ends when as many targets are reported as the mission asks for, or at the time
//! limit. The invariants (no obstacle contact, no active no-fly volume) are checked every
//! step and every violation is recorded with time and place.

use crate::metrics::cop::{Cop, CopMetrics, Report, ReportId};
use crate::physics::navigator::{FollowStatus, NavError, Navigator, NavigatorConfig, PathFollower};
use crate::physics::quadrotor::{Quadrotor, QuadrotorLimits};
use crate::physics::scene::Scene;
use crate::sensing::camera::{Camera, CoverageSampling};
use crate::sensing::perception::{Detection, PerceptionModel};
use crate::world::{Vehicle, World, WorldError};
use crate::worldmodel::{FrameNoise, ModelReport, WorldModel, WorldModelConfig};
use rand::SeedableRng;
use sarbox_planner::geom::Vector3;
use sarbox_planner::geom::{AtHeight, distance};
use sarbox_planner::{Cell, Lawnmower, Observation, PlanStats, Planner, PlannerConfig, PlannerKind, Point3, SimRng};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::time::Instant;
use thiserror::Error;

/// Why a mission could not be flown at all (bad input, not a bad outcome).
#[derive(Debug, Error)]
pub enum MissionError {
    /// The world file or its derived parameters are invalid.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A component rejected its configuration.
    #[error("{component}: {why}")]
    Setup {
        /// Which component.
        component: &'static str,
        /// What it said.
        why: String,
    },
}

/// Options of one mission run that are not part of the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionOptions {
    /// Master seed of the run.
    pub seed: u64,
    /// Trajectory sample period, seconds.
    pub trajectory_every_s: f64,
    /// Number of belief snapshots kept (start and end included).
    pub belief_snapshots: usize,
    /// Camera ground-coverage sampling.
    pub coverage: CoverageSampling,
}

impl Default for MissionOptions {
    fn default() -> Self {
        Self { seed: 0, trajectory_every_s: 0.5, belief_snapshots: 4, coverage: CoverageSampling::default() }
    }
}

/// One sample of the flown trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySample {
    /// Mission time, seconds.
    pub t_s: f64,
    /// Position, metres.
    pub position: Point3,
    /// Heading, radians from east.
    pub yaw_rad: f64,
}

/// One decision epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// Mission time of the call, seconds.
    pub t_s: f64,
    /// Drone position at the call.
    pub position: Point3,
    /// Cells of the plan, in order.
    pub cells: Vec<Cell>,
    /// Waypoints of the plan.
    pub waypoints: Vec<Point3>,
    /// Planner statistics.
    pub stats: PlanStats,
    /// Set when the planner failed and the fallback (lawnmower) planned instead.
    pub fallback: Option<String>,
}

/// What a recorded invariant violation was.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ViolationKind {
    /// The drone ball touched an obstacle.
    Collision,
    /// The drone was inside an active no-fly volume (its name).
    NoFly(String),
}

/// An invariant violation with time and place.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// Mission time, seconds.
    pub t_s: f64,
    /// Drone position.
    pub position: Point3,
    /// What was violated.
    pub kind: ViolationKind,
}

/// Why the mission ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EndReason {
    /// As many targets reported as the mission asks for.
    AllReported,
    /// The time limit passed.
    TimeLimit,
}

/// Wall-clock split of a run (measurements; never part of deterministic results).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TimingSplit {
    /// Camera coverage and ray casts, seconds.
    pub camera_s: f64,
    /// Perception model, seconds.
    pub perception_s: f64,
    /// World model (belief update and tracks), seconds.
    pub belief_s: f64,
    /// Navigator path planning, seconds.
    pub navigator_s: f64,
    /// Planner calls, seconds.
    pub planner_s: f64,
    /// Everything, seconds.
    pub total_s: f64,
}

/// Everything one mission produced: a plain serialisable value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    /// World name.
    pub world: String,
    /// Planner name.
    pub planner: String,
    /// Master seed.
    pub seed: u64,
    /// Why it ended.
    pub end: EndReason,
    /// Mission time at the end, seconds.
    pub duration_s: f64,
    /// Distance flown, metres.
    pub distance_m: f64,
    /// Targets the mission looks for.
    pub expected_targets: usize,
    /// Trajectory samples.
    pub trajectory: Vec<TrajectorySample>,
    /// Decision epochs.
    pub epochs: Vec<EpochRecord>,
    /// Every detection of interest-like or other vehicles.
    pub detections: Vec<Detection>,
    /// COP reports in time order (a repeated track id is a correction).
    pub reports: Vec<ModelReport>,
    /// Belief snapshots: (time, occupancy per cell).
    pub belief_snapshots: Vec<(f64, Vec<f64>)>,
    /// Probability of success over time, sampled each second: (time, PoS).
    pub success_curve: Vec<(f64, f64)>,
    /// Cells the navigator found unreachable: (time, cell).
    pub unreachable: Vec<(f64, Cell)>,
    /// Invariant violations (empty in a correct run).
    pub violations: Vec<Violation>,
    /// COP completeness, accuracy, latency and the rest, scored against the ground truth.
    pub cop: CopMetrics,
    /// Wall-clock split (measurement only).
    pub timing: TimingSplit,
}

impl MissionReport {
    /// Planner CPU time over all epochs, seconds (measurement).
    pub fn planner_time_s(&self) -> f64 {
        self.epochs.iter().map(|e| e.stats.time_s).sum()
    }
}

/// Derives an independent stream seed from the master seed (SplitMix64 of seed ^ stream tag).
pub fn stream_seed(master: u64, stream: u64) -> u64 {
    let mut z = master ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Random stream tags (documented so runs can be reproduced piecewise).
pub mod streams {
    /// The planner's stream.
    pub const PLANNER: u64 = 1;
    /// The perception model's stream.
    pub const PERCEPTION: u64 = 2;
}

/// A live view of a mission in flight, for progress displays.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Mission time, seconds.
    pub t_s: f64,
    /// Decision epochs so far.
    pub epochs: usize,
    /// Targets reported so far.
    pub reported: usize,
    /// Targets the mission looks for.
    pub expected: usize,
}

/// Flies one mission of `world` with `planner`.
pub fn run_mission(world: &World, planner: &mut dyn Planner, opts: &MissionOptions) -> Result<MissionReport, MissionError> {
    run_mission_with(world, planner, opts, &mut |_| {})
}

/// Flies one mission, calling `progress` once per simulated second.
pub fn run_mission_with(
    world: &World,
    planner: &mut dyn Planner,
    opts: &MissionOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<MissionReport, MissionError> {
    world.validate()?;
    let wall = Instant::now();
    let mut timing = TimingSplit::default();
    let setup = |component: &'static str| move |e: String| MissionError::Setup { component, why: e };
    let scene = Scene::build(world).map_err(|e| setup("scene")(e.to_string()))?;
    let grid = world.grid();
    let prior = world.belief_prior()?;
    let interest = world.interest.clone();
    let wm_cfg = WorldModelConfig { report_threshold: world.mission.report_threshold, ..WorldModelConfig::default() };
    let mut wm = WorldModel::new(prior, interest, wm_cfg);
    let limits = QuadrotorLimits::from(&world.quadrotor);
    let h0 = world.mission.h_init_m;
    let start = world.start.position.at_height(h0);
    let mut quad = Quadrotor::new(start, world.start.heading_deg.to_radians(), limits).map_err(|e| setup("quadrotor")(e.to_string()))?;
    let mut nav = Navigator::new(limits, NavigatorConfig::default()).map_err(|e| setup("navigator")(e.to_string()))?;
    let mut camera = Camera::new(&world.camera).map_err(|e| setup("camera")(e.to_string()))?;
    let perception = PerceptionModel::new(&world.perception).map_err(|e| setup("perception")(e.to_string()))?;
    let noise = {
        let p = perception.params();
        FrameNoise {
            false_positives_per_frame: p.false_positives_per_frame,
            class_confusion: p.class_confusion,
            colour_confusion: p.colour_confusion,
        }
    };
    let mut planner_rng = SimRng::seed_from_u64(stream_seed(opts.seed, streams::PLANNER));
    let mut perception_rng = SimRng::seed_from_u64(stream_seed(opts.seed, streams::PERCEPTION));
    let mut fallback =
        Lawnmower::new(PlannerConfig { kind: PlannerKind::Lawnmower, height: world.height_params(), ..world.planner_config() });

    let expected = world.targets().count();
    let dt = world.mission.sim_dt_s;
    let limit = world.mission.time_limit_s;
    let latency = world.mission.planning_latency_s.unwrap_or(0.0);
    let frame_period = camera.frame_period_s();
    let vehicles: Vec<Vehicle> = world.vehicles.clone();

    let mut visited = vec![false; grid.len()];
    if let Some(c) = grid.cell_of(start.xy()) {
        visited[grid.index(c)] = true;
    }
    // The COP scores the world model's reports against the truth the planner never sees.
    let mut cop = Cop::for_world(world).map_err(|e| setup("cop")(e.to_string()))?;
    let mut cop_ids: Vec<Option<ReportId>> = Vec::new();
    let mut report = MissionReport {
        world: world.name.clone(),
        planner: planner.name().to_string(),
        seed: opts.seed,
        end: EndReason::TimeLimit,
        duration_s: 0.0,
        distance_m: 0.0,
        expected_targets: expected,
        trajectory: Vec::new(),
        epochs: Vec::new(),
        detections: Vec::new(),
        reports: Vec::new(),
        belief_snapshots: vec![(0.0, wm.belief.values().to_vec())],
        success_curve: vec![(0.0, 0.0)],
        unreachable: Vec::new(),
        violations: Vec::new(),
        cop: cop.metrics(),
        timing,
    };
    let snap_every = if opts.belief_snapshots > 2 { limit / (opts.belief_snapshots - 1) as f64 } else { f64::INFINITY };
    let mut next_snap = snap_every;
    let mut next_traj = 0.0;
    let mut next_frame = 0.0;
    let mut next_curve = 1.0;
    let mut hover_until = 0.0_f64;
    let mut queue: VecDeque<sarbox_planner::PlanStep> = VecDeque::new();
    let mut follower: Option<(PathFollower, Cell)> = None;
    let mut unreachable: Vec<Cell> = Vec::new();
    let mut airspace_version = sarbox_planner::Airspace::version_at(&scene, 0.0);
    let mut t = 0.0_f64;
    let mut step_no: u64 = 0;
    let mut last_violation_t = f64::NEG_INFINITY;

    while t < limit {
        if wm.reported_count() >= expected && expected > 0 {
            report.end = EndReason::AllReported;
            break;
        }
        // Decision epoch: the plan is flown out (or a waypoint proved unreachable).
        if follower.is_none() && t >= hover_until {
            if queue.is_empty() {
                // Cells found unreachable under one set of active volumes may be reachable
                // under the next: forget them when the airspace changes.
                let version = sarbox_planner::Airspace::version_at(&scene, t);
                if version != airspace_version {
                    airspace_version = version;
                    unreachable.clear();
                }
                let targets_remaining = expected.saturating_sub(wm.reported_count()).max(1);
                let obs = Observation {
                    time_s: t,
                    position: quad.position(),
                    belief: &wm.belief,
                    visited: &visited,
                    targets_remaining,
                    unreachable: &unreachable,
                    airspace: &scene,
                };
                let t0 = Instant::now();
                let (plan, why) = match planner.plan(&obs, &mut planner_rng) {
                    Ok(p) if !p.steps.is_empty() => (Some(p), None),
                    Ok(_) => (None, Some("empty plan".to_string())),
                    Err(e) => (None, Some(e.to_string())),
                };
                let (plan, why) = match (plan, why) {
                    (Some(p), None) => (Some(p), None),
                    (_, why) => (fallback.plan(&obs, &mut planner_rng).ok().filter(|p| !p.steps.is_empty()), why),
                };
                timing.planner_s += t0.elapsed().as_secs_f64();
                match plan {
                    Some(p) => {
                        report.epochs.push(EpochRecord {
                            t_s: t,
                            position: quad.position(),
                            cells: p.steps.iter().map(|s| s.cell).collect(),
                            waypoints: p.steps.iter().map(|s| s.waypoint).collect(),
                            stats: p.stats.clone(),
                            fallback: why,
                        });
                        queue.extend(p.steps);
                    }
                    None => {
                        // Nothing can be planned (boxed in). Hover a second and ask again — but
                        // first step aside if a no-fly volume is about to open over the drone.
                        let escape = refuge(&scene, &mut nav, &grid, quad.position(), t);
                        report.epochs.push(EpochRecord {
                            t_s: t,
                            position: quad.position(),
                            cells: vec![],
                            waypoints: escape.map(|p| p.waypoint).into_iter().collect(),
                            stats: PlanStats::default(),
                            fallback: Some(
                                why.unwrap_or_default()
                                    + if escape.is_some() {
                                        "; fallback failed too: stepping aside"
                                    } else {
                                        "; fallback failed too: hovering"
                                    },
                            ),
                        });
                        if let Some(step) = escape {
                            queue.push_back(step);
                        } else {
                            hover_until = t + 1.0;
                        }
                        unreachable.clear();
                    }
                }
                // A modelled planning latency: the drone hovers while the planner thinks.
                hover_until = hover_until.max(t + latency);
            }
            if t >= hover_until
                && let Some(step) = queue.pop_front()
            {
                let t0 = Instant::now();
                let res = nav.plan(&scene, quad.position(), step.waypoint, t);
                timing.navigator_s += t0.elapsed().as_secs_f64();
                match res {
                    Ok(path) => follower = Some((PathFollower::new(&path), step.cell)),
                    Err(NavError::Unreachable { .. }) | Err(NavError::BadInput { .. }) => {
                        unreachable.push(step.cell);
                        report.unreachable.push((t, step.cell));
                        queue.clear();
                    }
                }
            }
        }
        // Fly one step.
        let before = quad.position();
        if let Some((f, cell)) = follower.as_mut() {
            if f.step(&mut quad, dt) == FollowStatus::Arrived {
                visited[grid.index(*cell)] = true;
                follower = None;
            }
        } else {
            quad.step_velocity(Vector3::zeros(), dt);
        }
        step_no += 1;
        t = step_no as f64 * dt;
        let p = quad.position();
        report.distance_m += distance(&p, &before);
        if let Some(c) = grid.cell_of(p.xy()) {
            // Overflying a cell counts as visiting it for the first-visit token.
            visited[grid.index(c)] = true;
        }
        // Invariants, every step (a violation is recorded once per second at most).
        let kind = if scene.intersects_obstacle(p) {
            Some(ViolationKind::Collision)
        } else {
            scene.in_no_fly(p, t).map(|k| ViolationKind::NoFly(scene.no_fly()[k].name.clone()))
        };
        if let Some(kind) = kind
            && t - last_violation_t >= 1.0
        {
            report.violations.push(Violation { t_s: t, position: p, kind });
            last_violation_t = t;
        }
        // Camera frame.
        if t + 1e-9 >= next_frame {
            next_frame += frame_period;
            camera.set_pose(p, quad.yaw_rad());
            let t0 = Instant::now();
            let seen: Vec<(Cell, f64)> = camera
                .seen_cells(&scene, &grid, &opts.coverage, |r| perception.p_detect(r))
                .into_iter()
                .map(|s| (s.cell, s.p_detect))
                .collect();
            let t1 = Instant::now();
            timing.camera_s += (t1 - t0).as_secs_f64();
            let in_scope: Vec<Vehicle> = vehicles.iter().filter(|v| v.appears_at_s <= t).cloned().collect();
            let dets = perception.observe(&camera, &scene, &in_scope, t, &mut perception_rng);
            let t2 = Instant::now();
            timing.perception_s += (t2 - t1).as_secs_f64();
            let new_reports = wm.update(t, &seen, &dets, noise);
            timing.belief_s += t2.elapsed().as_secs_f64();
            for r in &new_reports {
                if cop_ids.len() <= r.track {
                    cop_ids.resize(r.track + 1, None);
                }
                let item = Report { time_s: r.time_s, class: r.class, colour: r.colour, position: r.position };
                // A report the COP refuses (e.g. past the limit) is simply not scored.
                match cop_ids[r.track] {
                    None => cop_ids[r.track] = cop.report(item).ok(),
                    Some(id) => {
                        let _ = cop.update(id, item);
                    }
                }
            }
            report.detections.extend(dets);
            report.reports.extend(new_reports);
        }
        if t + 1e-9 >= next_traj {
            report.trajectory.push(TrajectorySample { t_s: t, position: p, yaw_rad: quad.yaw_rad() });
            next_traj += opts.trajectory_every_s;
        }
        if t + 1e-9 >= next_curve {
            report.success_curve.push((t, wm.probability_of_success()));
            next_curve += 1.0;
            progress(&Progress { t_s: t, epochs: report.epochs.len(), reported: wm.reported_count(), expected });
        }
        if t + 1e-9 >= next_snap {
            report.belief_snapshots.push((t, wm.belief.values().to_vec()));
            next_snap += snap_every;
        }
    }
    report.duration_s = t;
    report.belief_snapshots.push((t, wm.belief.values().to_vec()));
    report.success_curve.push((t, wm.probability_of_success()));
    report.cop = cop.metrics();
    timing.total_s = wall.elapsed().as_secs_f64();
    report.timing = timing;
    Ok(report)
}

/// Seconds ahead a hovering drone looks for no-fly volumes about to open over it.
const REFUGE_HORIZON_S: f64 = 60.0;

/// A place to wait when no plan exists: `None` while the drone's own spot stays clear of
/// every no-fly volume for [`REFUGE_HORIZON_S`]; otherwise the nearest sample-lattice point of
/// the map (at the drone's height) that stays clear that long and that the navigator can reach.
fn refuge(scene: &Scene, nav: &mut Navigator, grid: &sarbox_planner::Grid, p: Point3, t: f64) -> Option<sarbox_planner::PlanStep> {
    let soon = scene.active_during(t, t + REFUGE_HORIZON_S);
    if scene.is_free_with(p, &soon, 0.0) {
        return None;
    }
    let k = 5;
    let cs = grid.cell_size();
    let mut cands: Vec<(f64, Cell, Point3)> = Vec::new();
    for cell in grid.cells() {
        for b in 0..k {
            for a in 0..k {
                let q = Point3::new(
                    (cell.i as f64 + (a as f64 + 0.5) / k as f64) * cs,
                    (cell.j as f64 + (b as f64 + 0.5) / k as f64) * cs,
                    p.z,
                );
                if scene.is_free_with(q, &soon, 0.0) {
                    cands.push((distance(&q, &p), cell, q));
                }
            }
        }
    }
    cands.sort_by(|x, y| x.0.total_cmp(&y.0));
    // A handful of the nearest: the navigator escapes a zone that is free now but opens soon.
    cands
        .into_iter()
        .take(12)
        .find(|c| nav.plan(scene, p, c.2, t).is_ok())
        .map(|(_, cell, q)| sarbox_planner::PlanStep { cell, waypoint: q })
}

/// Convenience: builds the world's own planner (or `kind` instead) and flies one mission.
pub fn run_world(world: &World, kind: Option<PlannerKind>, opts: &MissionOptions) -> Result<MissionReport, MissionError> {
    run_world_with(world, kind, opts, &mut |_| {})
}

/// [`run_world`] with a progress callback (see [`run_mission_with`]).
pub fn run_world_with(
    world: &World,
    kind: Option<PlannerKind>,
    opts: &MissionOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<MissionReport, MissionError> {
    let mut cfg = world.planner_config();
    if let Some(k) = kind {
        cfg.kind = k;
    }
    let mut planner =
        sarbox_planner::build_planner(&cfg, &world.grid()).map_err(|e| MissionError::Setup { component: "planner", why: e.to_string() })?;
    run_mission_with(world, planner.as_mut(), opts, progress)
}
