//! The mission loop: one fixed simulation step at a time, decide → fly → referee → sense → update.

use super::decide::{EpochOutcome, decide_epoch, refuge};
use super::error::MissionError;
use super::events::{Disagreement, EndReason, EpochRecord, Frame, MissionSink, Progress, Violation};
use super::referee::{RapierReferee, Referee, SceneReferee};
use super::report::TimingSplit;
use super::setup::{MissionOptions, MissionSetup};
use crate::clock::PlanningClock;
use crate::metrics::cop::{Cop, CopMetrics, Report, ReportId};
use crate::physics::navigator::{FollowStatus, NavError, Navigator, PathFollower};
use crate::physics::quadrotor::Quadrotor;
use crate::seed::{self, Stream};
use crate::sensing::camera::Camera;
use crate::world::Vehicle;
use crate::worldmodel::WorldModel;
use sarbox_planner::geom::distance;
use sarbox_planner::{Airspace, Belief, Cell, Lawnmower, PlanStep, Planner, Point3, SimRng, Vector3};
use std::collections::VecDeque;
use std::time::Instant;

/// A mission in flight: the drone, its sensors, the world model and the COP, advanced one
/// simulation step at a time by [`Mission::step`].
pub struct Mission<'a> {
    setup: &'a MissionSetup,
    planner: &'a mut dyn Planner,
    fallback: Lawnmower,
    quad: Quadrotor,
    nav: Navigator,
    camera: Camera,
    /// The judge of every step: rapier's collision pipeline over the swept motion.
    referee: Box<dyn Referee + 'a>,
    /// The cross-check: the scene's exact ball test at the new pose.
    scene_check: SceneReferee<'a>,
    wm: WorldModel,
    cop: Cop,
    cop_ids: Vec<Option<ReportId>>,
    planner_rng: SimRng,
    perception_rng: SimRng,
    coverage: crate::sensing::camera::CoverageSampling,
    visited: Vec<bool>,
    queue: VecDeque<PlanStep>,
    follower: Option<(PathFollower, Cell)>,
    unreachable: Vec<Cell>,
    airspace_version: u64,
    hover_until: f64,
    /// The planning-cost clock of this run.
    clock: PlanningClock,
    /// A plan computed while flying the last leg, and when it is ready.
    pending: Option<(Vec<PlanStep>, f64)>,
    charged_s: f64,
    waited_s: f64,
    t: f64,
    step_no: u64,
    next_frame: f64,
    next_second: f64,
    last_violation_t: f64,
    last_scene_violation_t: f64,
    distance_m: f64,
    epochs: usize,
    timing: TimingSplit,
    wall: Instant,
}

impl<'a> Mission<'a> {
    pub(super) fn new(setup: &'a MissionSetup, planner: &'a mut dyn Planner, opts: &MissionOptions) -> Result<Self, MissionError> {
        let w = &setup.world;
        let quad = Quadrotor::new(setup.start, w.start.heading_deg.to_radians(), setup.limits)?;
        let nav = Navigator::new(setup.limits, setup.navigator)?;
        let mut visited = vec![false; setup.grid.len()];
        if let Some(c) = setup.grid.cell_of(setup.start.xy()) {
            visited[setup.grid.index(c)] = true;
        }
        Ok(Self {
            fallback: Lawnmower::new(setup.fallback.clone()),
            quad,
            nav,
            camera: setup.camera.clone(),
            referee: Box::new(RapierReferee::new(w, &setup.scene, setup.start)),
            scene_check: SceneReferee::new(&setup.scene),
            wm: WorldModel::new(setup.prior.clone(), w.interest.clone(), setup.world_model.clone()),
            // The COP scores the world model's reports against the truth the planner never sees.
            cop: setup.cop.clone(),
            cop_ids: Vec::new(),
            planner_rng: seed::rng(opts.seed, Stream::Planner),
            perception_rng: seed::rng(opts.seed, Stream::Perception),
            coverage: opts.coverage,
            visited,
            queue: VecDeque::new(),
            follower: None,
            unreachable: Vec::new(),
            airspace_version: setup.scene.version_at(0.0),
            hover_until: 0.0,
            clock: opts.planning.clone().unwrap_or_else(|| setup.planning.clone()),
            pending: None,
            charged_s: 0.0,
            waited_s: 0.0,
            t: 0.0,
            step_no: 0,
            next_frame: 0.0,
            next_second: 1.0,
            last_violation_t: f64::NEG_INFINITY,
            last_scene_violation_t: f64::NEG_INFINITY,
            distance_m: 0.0,
            epochs: 0,
            timing: TimingSplit::default(),
            wall: Instant::now(),
            setup,
            planner,
        })
    }

    /// Advances one simulation step, sending its events to `sink`; `Some` once the mission is over.
    pub fn step(&mut self, sink: &mut dyn MissionSink) -> Option<EndReason> {
        if self.t >= self.setup.world.mission.time_limit_s {
            return Some(EndReason::TimeLimit);
        }
        let expected = self.setup.expected_targets;
        if self.wm.reported_count() >= expected && expected > 0 {
            return Some(EndReason::AllReported);
        }
        self.decide(sink);
        let before = self.fly();
        self.referee(before, sink);
        self.sense_and_update(sink);
        sink.step(self);
        if self.t + 1e-9 >= self.next_second {
            self.next_second += 1.0;
            sink.second(self);
        }
        None
    }

    /// Flies the mission to its end and tells `sink`.
    pub fn run(&mut self, sink: &mut dyn MissionSink) -> EndReason {
        let end = loop {
            if let Some(end) = self.step(sink) {
                break end;
            }
        };
        self.timing.total_s = self.wall.elapsed().as_secs_f64();
        sink.end(self, end);
        end
    }

    /// Decide: at a decision epoch (the last plan is flown out, or a waypoint proved
    /// unreachable) ask the planner — or take the plan computed while flying — then hand the
    /// next plan step to the navigator.
    fn decide(&mut self, sink: &mut dyn MissionSink) {
        if self.follower.is_some() || self.t < self.hover_until {
            return;
        }
        if self.queue.is_empty() {
            match self.pending.take() {
                Some((steps, ready_at)) => {
                    self.queue.extend(steps);
                    if ready_at > self.t {
                        // The leg was shorter than the search: wait for the rest of it.
                        self.waited_s += ready_at - self.t;
                        self.hover_until = ready_at;
                    }
                }
                None => {
                    let position = self.quad.position();
                    if let Some((steps, charge)) = self.epoch(position, None, sink) {
                        self.queue.extend(steps);
                        // The planning cost: the drone hovers while the planner thinks.
                        self.waited_s += charge;
                        self.hover_until = self.hover_until.max(self.t + charge);
                    }
                }
            }
        }
        if self.t >= self.hover_until
            && let Some(step) = self.queue.pop_front()
        {
            let t0 = Instant::now();
            let res = self.nav.plan(&self.setup.scene, self.quad.position(), step.waypoint, self.t);
            self.timing.navigator_s += t0.elapsed().as_secs_f64();
            match res {
                Ok(path) => {
                    self.follower = Some((PathFollower::new(&path), step.cell));
                    if self.clock.plan_while_flying && self.queue.is_empty() {
                        // The last leg of the plan: search the next one from where it ends.
                        let (t, cell) = (self.t, step.cell);
                        if let Some((steps, charge)) = self.epoch(step.waypoint, Some(cell), sink) {
                            self.pending = Some((steps, t + charge));
                        }
                    }
                }
                Err(NavError::Unreachable { .. }) | Err(NavError::BadInput { .. }) => {
                    self.unreachable.push(step.cell);
                    sink.unreachable(self.t, step.cell);
                    self.queue.clear();
                }
            }
        }
    }

    /// One decision epoch from `position`: the planner (or its fallback) plans; returns the
    /// plan's steps and the clock's charge. `arriving` is the cell of the leg being flown when
    /// planning while flying (counted as visited; no fallback hover or step-aside then, since
    /// the drone is not waiting: a failed search simply leaves the next epoch to arrival).
    fn epoch(&mut self, position: Point3, arriving: Option<Cell>, sink: &mut dyn MissionSink) -> Option<(Vec<PlanStep>, f64)> {
        let scene = &self.setup.scene;
        // Cells found unreachable under one set of active volumes may be reachable under the
        // next: forget them when the airspace changes.
        let version = scene.version_at(self.t);
        if version != self.airspace_version {
            self.airspace_version = version;
            self.unreachable.clear();
        }
        let predicted_visits;
        let visited: &[bool] = match arriving {
            Some(cell) => {
                let mut v = self.visited.clone();
                v[self.setup.grid.index(cell)] = true;
                predicted_visits = v;
                &predicted_visits
            }
            None => &self.visited,
        };
        let t0 = Instant::now();
        let obs = sarbox_planner::Observation {
            time_s: self.t,
            position,
            belief: &self.wm.belief,
            visited,
            targets_remaining: self.setup.expected_targets.saturating_sub(self.wm.reported_count()).max(1),
            unreachable: &self.unreachable,
            airspace: scene,
        };
        let outcome = decide_epoch(&mut *self.planner, &mut self.fallback, &obs, &mut self.planner_rng);
        let wall_s = t0.elapsed().as_secs_f64();
        self.timing.planner_s += wall_s;
        let (cells, waypoints, stats, fallback, steps) = match outcome {
            EpochOutcome::Planned { plan, fallback } => {
                let cells = plan.steps.iter().map(|s| s.cell).collect();
                let waypoints = plan.steps.iter().map(|s| s.waypoint).collect();
                let fallback = fallback.map(|reason| super::Fallback { reason, action: super::FallbackAction::Lawnmower });
                (cells, waypoints, plan.stats, fallback, Some(plan.steps))
            }
            EpochOutcome::Failed { .. } if arriving.is_some() => return None,
            EpochOutcome::Failed { reason } => {
                // Nothing can be planned (boxed in). Hover a second and ask again — but first
                // step aside if a no-fly volume is about to open over the drone.
                let escape = refuge(scene, &mut self.nav, &self.setup.grid, position, self.t);
                let action = match escape {
                    Some(step) => {
                        self.queue.push_back(step);
                        super::FallbackAction::SteppedAside
                    }
                    None => {
                        self.hover_until = self.t + 1.0;
                        super::FallbackAction::Hovered
                    }
                };
                self.unreachable.clear();
                let waypoints = escape.map(|p| p.waypoint).into_iter().collect();
                (vec![], waypoints, Default::default(), Some(super::Fallback { reason, action }), None)
            }
        };
        let charge_s = self.clock.charge_s(stats.iterations, wall_s);
        self.charged_s += charge_s;
        self.epochs += 1;
        sink.epoch(&EpochRecord { t_s: self.t, position, cells, waypoints, stats, fallback, charge_s, while_flying: arriving.is_some() });
        Some((steps.unwrap_or_default(), charge_s))
    }

    /// Fly: one quadrotor step along the navigator's path (or hover); returns the pose before.
    fn fly(&mut self) -> Point3 {
        let dt = self.setup.world.mission.sim_dt_s;
        let grid = &self.setup.grid;
        let before = self.quad.position();
        if let Some((f, cell)) = self.follower.as_mut() {
            if f.step(&mut self.quad, dt) == FollowStatus::Arrived {
                self.visited[grid.index(*cell)] = true;
                self.follower = None;
            }
        } else {
            self.quad.step_velocity(Vector3::zeros(), dt);
        }
        self.step_no += 1;
        // t from the step count, not a running sum, so long missions do not drift.
        self.t = self.step_no as f64 * dt;
        let p = self.quad.position();
        self.distance_m += distance(&p, &before);
        if let Some(c) = grid.cell_of(p.xy()) {
            // Overflying a cell counts as visiting it for the first-visit token.
            self.visited[grid.index(c)] = true;
        }
        before
    }

    /// Referee: the swept step against obstacles, vehicles and active no-fly volumes (rapier),
    /// cross-checked by the scene's test of the new pose; a violation is recorded at most once
    /// per second of mission time and judge, a disagreement every step it happens.
    fn referee(&mut self, before: Point3, sink: &mut dyn MissionSink) {
        let (p, t) = (self.quad.position(), self.t);
        let t0 = Instant::now();
        let verdict = self.referee.check(before, p, t);
        let scene = self.scene_check.check(before, p, t);
        self.timing.referee_s += t0.elapsed().as_secs_f64();
        if verdict != scene {
            sink.disagreement(&Disagreement { t_s: t, from: before, to: p, referee: verdict.clone(), scene: scene.clone() });
        }
        if let Some(kind) = verdict
            && t - self.last_violation_t >= 1.0
        {
            sink.violation(&Violation { t_s: t, position: p, kind });
            self.last_violation_t = t;
        }
        if let Some(kind) = scene
            && t - self.last_scene_violation_t >= 1.0
        {
            sink.scene_violation(&Violation { t_s: t, position: p, kind });
            self.last_scene_violation_t = t;
        }
    }

    /// Sense and update: at the camera's frame rate, the seen cells and noisy detections go
    /// into the world model (Bayesian belief update, tracks), and new COP reports are scored.
    fn sense_and_update(&mut self, sink: &mut dyn MissionSink) {
        if self.t + 1e-9 < self.next_frame {
            return;
        }
        let (t, p) = (self.t, self.quad.position());
        let setup = self.setup;
        self.next_frame += self.camera.frame_period_s();
        self.camera.set_pose(p, self.quad.yaw_rad());
        let t0 = Instant::now();
        let perception = &setup.perception;
        let seen: Vec<(Cell, f64)> = self
            .camera
            .seen_cells(&setup.scene, &setup.grid, &self.coverage, |r| perception.p_detect(r))
            .into_iter()
            .map(|s| (s.cell, s.p_detect))
            .collect();
        let t1 = Instant::now();
        self.timing.camera_s += (t1 - t0).as_secs_f64();
        // Vehicles where they are at the frame's time.
        let in_scope: Vec<Vehicle> = setup
            .world
            .vehicles
            .iter()
            .filter(|v| v.appears_at_s <= t)
            .map(|v| if v.is_moving() { Vehicle { position: v.position_at(t), yaw_deg: v.yaw_deg_at(t), ..v.clone() } } else { v.clone() })
            .collect();
        let dets = perception.observe(&self.camera, &setup.scene, &in_scope, t, &mut self.perception_rng);
        let t2 = Instant::now();
        self.timing.perception_s += (t2 - t1).as_secs_f64();
        let new_reports = self.wm.update(t, &seen, &dets, setup.noise);
        self.timing.belief_s += t2.elapsed().as_secs_f64();
        for r in &new_reports {
            if self.cop_ids.len() <= r.track {
                self.cop_ids.resize(r.track + 1, None);
            }
            let item = Report { time_s: r.time_s, class: r.class, colour: r.colour, position: r.position };
            // A report the COP refuses (e.g. past the limit) is simply not scored.
            match self.cop_ids[r.track] {
                None => self.cop_ids[r.track] = self.cop.report(item).ok(),
                Some(id) => {
                    let _ = self.cop.update(id, item);
                }
            }
        }
        sink.frame(&Frame { t_s: t, position: p, seen: &seen, detections: &dets });
        if !new_reports.is_empty() {
            sink.reports(&new_reports);
        }
    }

    /// The world being flown.
    pub fn setup(&self) -> &MissionSetup {
        self.setup
    }
    /// Mission time, seconds.
    pub fn time_s(&self) -> f64 {
        self.t
    }
    /// The drone's position.
    pub fn position(&self) -> Point3 {
        self.quad.position()
    }
    /// The drone's heading, radians from east.
    pub fn yaw_rad(&self) -> f64 {
        self.quad.yaw_rad()
    }
    /// The current belief (what the planner sees).
    pub fn belief(&self) -> &Belief {
        &self.wm.belief
    }
    /// Probability that a target drawn from the prior would have been detected by now.
    pub fn probability_of_success(&self) -> f64 {
        self.wm.probability_of_success()
    }
    /// Targets reported so far.
    pub fn reported(&self) -> usize {
        self.wm.reported_count()
    }
    /// Targets the mission looks for.
    pub fn expected_targets(&self) -> usize {
        self.setup.expected_targets
    }
    /// Decision epochs so far.
    pub fn epochs(&self) -> usize {
        self.epochs
    }
    /// Distance flown so far, metres.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }
    /// The COP metrics of the reports so far, scored against the ground truth.
    pub fn cop_metrics(&self) -> CopMetrics {
        self.cop.metrics()
    }
    /// Wall-clock split so far (a measurement, never part of a result).
    pub fn timing(&self) -> TimingSplit {
        self.timing
    }
    /// The planning-cost clock of this run.
    pub fn planning_clock(&self) -> &PlanningClock {
        &self.clock
    }
    /// Mission seconds charged for planner calls so far.
    pub fn planning_charged_s(&self) -> f64 {
        self.charged_s
    }
    /// Mission seconds the drone has hovered waiting for plans so far.
    pub fn planning_waited_s(&self) -> f64 {
        self.waited_s
    }
    /// The planner's name.
    pub fn planner_name(&self) -> &str {
        self.planner.name()
    }
    /// The live progress numbers.
    pub fn progress(&self) -> Progress {
        Progress { t_s: self.t, epochs: self.epochs, reported: self.reported(), expected: self.setup.expected_targets }
    }
}
