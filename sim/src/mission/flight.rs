//! The mission loop, driven by its caller: [`Mission::advance`] flies one simulation step
//! (decide → fly → referee → sense → update) or stops at a decision epoch with the
//! observation, and [`Mission::submit`] hands the plan back.
//!
//! ```text
//!            ┌────────────── advance ──────────────┐
//!  StepStart ─ end? ──────────────────────────────────────────────▶ Ended(reason)
//!     │  plan flown out (or unreachable), not hovering:
//!     │     the plan searched while flying is ready ─▶ queue it
//!     │     otherwise ─▶ Decide(on the spot) ── submit ─▶ apply the epoch's outcome
//!     ▼
//!  Dispatch: next plan step to the navigator; when it is the plan's last leg and the clock
//!     plans while flying ─▶ Decide(while flying) ── submit ─▶ PlanAhead::Ready, at once
//!     (leg start) or just in time: at a later StepStart, at the leg's expected arrival minus
//!     the expected charge, so the plan is ready as the drone arrives
//!     ▼
//!  Fly: quadrotor step, referee, camera frame, belief update ─▶ Flying
//! ```
//!
//! The caller owns the planner: [`Mission::run`] is the shortest driver (ask the planner at
//! every `Decide`), the CLI, the experiments and Python all fly through it or through their
//! own loop over `advance` / `submit` (the Gymnasium session submits the agent's move).

use super::decide::{EpochOutcome, refuge, resolve_epoch};
use super::error::{Fallback, FallbackAction, MissionError};
use super::events::{ClearanceBreach, Disagreement, EndReason, EpochRecord, MissionSink, Progress, Violation, ViolationKind};
use super::observer::Observer;
use super::referee::{RapierReferee, Referee, scene_verdict};
use super::report::TimingSplit;
use super::setup::{MissionOptions, MissionSetup};
use super::tracking::{CrossTrack, CrossTrackRecorder};
use crate::clock::{CallWork, PlanningClock};
use crate::cpu_time::{Spent, Stopwatch};
use crate::held::Held;
use crate::metrics::cop::CopMetrics;
use crate::physics::navigator::{FollowStatus, NavError, Navigator, NavigatorConfig, PathFollower};
use crate::physics::quadrotor::Quadrotor;
use crate::physics::wind::WindField;
use crate::seed::{self, Stream};
use crate::worldmodel::WorldModel;
use sarbox_planner::geom::distance;
use sarbox_planner::{
    Airspace, Belief, Cell, Lawnmower, Observation, Plan, PlanStats, PlanStep, Planner, PlannerError, Point3, SimRng, Vector3,
};
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;
use thiserror::Error;

/// What [`Mission::advance`] stopped at.
pub enum Advance<'m> {
    /// A decision epoch: plan from the observation, then [`Mission::submit`] the plan.
    /// Calling `advance` again before submitting returns the same decision.
    Decide(Decision<'m>),
    /// One simulation step was flown (or hovered); call `advance` again.
    Flying,
    /// The mission is over (the sink's `end` has been called once).
    Ended(EndReason),
}

/// A decision epoch as the caller sees it: what the planner may know, and its random stream.
pub struct Decision<'m> {
    /// The drone's pose (the predicted one when planning while flying), belief, visited cells,
    /// unreachable cells and the airspace at the epoch's time.
    pub observation: Observation<'m>,
    /// The mission's seeded planner stream (the fallback draws from it after the planner).
    pub rng: &'m mut SimRng,
    /// True when the drone is flying its last leg and the plan is for after it.
    pub while_flying: bool,
}

/// A call the mission's state does not allow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Error)]
pub enum SubmitError {
    /// [`Mission::submit`] was called when no decision was pending.
    #[error("the mission is not waiting for a plan: call advance until it returns Decide")]
    NotDeciding,
}

/// Which decision the mission waits for.
#[derive(Clone, Copy, Debug)]
enum Pending {
    /// The drone is waiting (plan flown out or a waypoint unreachable): plan from where it is.
    OnTheSpot { position: Point3 },
    /// The drone flies the plan's last leg (to `cell`, at `position`): plan for after it.
    WhileFlying { position: Point3, cell: Cell },
}

/// Where the mission stands between two calls.
#[derive(Clone, Copy, Debug)]
enum Phase {
    /// A simulation step starts at the next `advance`.
    StepStart,
    /// Waiting for the plan of a decision epoch.
    Deciding(Pending),
    /// Plans are in: the next plan step goes to the navigator, then the step is flown.
    Dispatch,
    /// The step's decisions are made: fly, referee, sense, update.
    Fly,
    /// Over.
    Ended(EndReason),
}

/// What a planner call spent, for the clock: its measured time and a refused plan's work.
#[derive(Clone, Debug)]
pub(super) struct Work {
    pub(super) spent: Spent,
    pub(super) refused: Option<PlanStats>,
}

/// The charge of `clock` (resolved when its run started) for a call that planned `plan` (and
/// maybe a refused plan before it).
pub(super) fn charge(clock: &PlanningClock, work: &Work, plan: &Plan) -> f64 {
    let refused = work.refused.as_ref();
    let call = CallWork {
        iterations: u64::from(plan.stats.iterations) + refused.map_or(0, |r| u64::from(r.iterations)),
        field_pixels: plan.stats.field_pixels + refused.map_or(0, |r| r.field_pixels),
        spent_s: work.spent.cpu_s.unwrap_or(work.spent.wall_s),
    };
    // The run resolved its clock when it started: a platform name is known here.
    clock.charge_s(&call).expect("the run's clock was validated at start")
}

/// Why a search at mission time `t` with `reported` targets reported is over, if it is.
pub(super) fn end_reason_at(setup: &MissionSetup, reported: usize, t: f64) -> Option<EndReason> {
    if t >= setup.world.mission.time_limit_s {
        return Some(EndReason::TimeLimit);
    }
    let expected = setup.expected_targets;
    (reported >= expected && expected > 0).then_some(EndReason::AllReported)
}

/// A search to start while flying the last leg (just in time): when, and from where.
#[derive(Clone, Copy, Debug)]
struct PlanAheadAsk {
    /// Mission time at which to start it.
    at_s: f64,
    /// The leg's waypoint (the predicted pose).
    position: Point3,
    /// The leg's cell.
    cell: Cell,
}

/// Plan-while-flying: the plan searched during the last leg, and when it is ready.
#[derive(Clone, Debug, Default)]
enum PlanAhead {
    /// No plan was searched while flying.
    #[default]
    None,
    /// A plan searched while flying, ready at mission time `ready_at_s` (its search's charge).
    Ready { steps: Vec<PlanStep>, ready_at_s: f64 },
    /// A search while flying failed; the planner is busy with it until `until_s`.
    Busy { until_s: f64 },
}

/// A mission in flight: the drone, its sensors, the world model and the COP, driven by
/// [`Mission::advance`] and [`Mission::submit`] (or [`Mission::run`] with a planner).
///
/// ```
/// use sarbox_planner::{Lawnmower, Planner, PlannerConfig, PlannerKind};
/// use sarbox_sim::mission::{Advance, MissionOptions, MissionSetup};
/// use sarbox_sim::world::World;
///
/// let mut world = World::from_str(include_str!("../../../worlds/small.ron"), "small.ron")?;
/// world.mission.time_limit_s = 20.0;
/// let setup = MissionSetup::new(&world)?;
/// let mut planner = Lawnmower::new(PlannerConfig { kind: PlannerKind::Lawnmower, ..world.planner_config() });
/// let mut mission = setup.start(&MissionOptions::default())?;
/// let mut decisions = 0;
/// let end = loop {
///     let plan = match mission.advance(&mut ()) {
///         Advance::Decide(d) => {
///             decisions += 1;
///             planner.plan(&d.observation, d.rng)
///         }
///         Advance::Flying => continue,
///         Advance::Ended(end) => break end,
///     };
///     mission.submit(plan)?;
/// };
/// assert!(decisions > 0 && mission.time_s() >= 20.0);
/// # let _ = end;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Mission<'a> {
    /// The setup a mission flies in: borrowed (experiments, the CLI) or shared (a Python session).
    setup: Held<'a, MissionSetup>,
    fallback: Lawnmower,
    quad: Quadrotor,
    nav: Navigator,
    /// The judge of every step: rapier's collision pipeline over the swept motion.
    referee: RapierReferee,
    /// Camera, perception, world model and COP: the sensing half, shared with [`SearchSession`](super::SearchSession)
    /// (a team's drones take turns holding the one fused world model in it).
    pub(super) observer: Observer,
    planner_rng: SimRng,
    visited: Vec<bool>,
    /// The visited cells a plan searched while flying assumes (the leg's cell counted).
    predicted_visited: Vec<bool>,
    queue: VecDeque<PlanStep>,
    follower: Option<(PathFollower, Cell)>,
    unreachable: Vec<Cell>,
    airspace_version: u64,
    hover_until: f64,
    /// The planning-cost clock of this run.
    clock: PlanningClock,
    phase: Phase,
    plan_ahead: PlanAhead,
    /// The search planned while flying that has yet to start (just in time).
    plan_ahead_ask: Option<PlanAheadAsk>,
    /// The charge of the last epoch the planner itself planned (what the next is expected to cost).
    last_charge_s: Option<f64>,
    /// When the pending decision was handed out (its wall time is the planner call's).
    asked_at: Option<Stopwatch>,
    /// Epoch records made by `submit`, delivered to the sink at the next `advance`.
    unsent: Vec<EpochRecord>,
    charged_s: f64,
    waited_s: f64,
    t: f64,
    step_no: u64,
    next_second: f64,
    last_violation_t: f64,
    last_scene_violation_t: f64,
    /// The stretch inside the safety clearance being flown, if any.
    breach: Option<ClearanceBreach>,
    /// The world's wind, stepped with the mission (None in still air).
    wind: Option<WindField>,
    /// Where the drone holds station while it hovers in wind.
    hold: Option<Point3>,
    /// The cross-track error of every flight step in wind.
    cross_track: CrossTrackRecorder,
    distance_m: f64,
    epochs: usize,
    timing: TimingSplit,
    wall: Instant,
}

impl<'a> Mission<'a> {
    pub(super) fn borrowed(setup: &'a MissionSetup, opts: &MissionOptions) -> Result<Self, MissionError> {
        let start = (setup.start, setup.world.start.heading_deg.to_radians());
        Self::new(Held::Borrowed(setup), opts, start)
    }

    /// A mission whose drone takes off from `start` heading `yaw_rad` and searches in the
    /// altitude band `(lowest, highest)` metres (a team's drone): its navigator climbs over
    /// obstacles to the band's top at most, and its lawnmower fallback flies within the band.
    pub(super) fn borrowed_at(
        setup: &'a MissionSetup,
        opts: &MissionOptions,
        start: Point3,
        yaw_rad: f64,
        (lowest_m, highest_m): (f64, f64),
    ) -> Result<Self, MissionError> {
        let mut m = Self::new(Held::Borrowed(setup), opts, (start, yaw_rad))?;
        m.nav = Navigator::new(setup.limits, NavigatorConfig { ceiling_m: Some(highest_m), ..setup.navigator })?;
        let mut fallback = setup.fallback.clone();
        (fallback.height.h_init_m, fallback.height.h_max_m) = (lowest_m, highest_m);
        m.fallback = Lawnmower::new(fallback);
        Ok(m)
    }

    pub(super) fn shared(setup: Arc<MissionSetup>, opts: &MissionOptions) -> Result<Mission<'static>, MissionError> {
        let start = (setup.start, setup.world.start.heading_deg.to_radians());
        Mission::new(Held::Shared(setup), opts, start)
    }

    fn new(setup: Held<'a, MissionSetup>, opts: &MissionOptions, (start, yaw_rad): (Point3, f64)) -> Result<Self, MissionError> {
        let w = &setup.world;
        let mut quad = Quadrotor::new(start, yaw_rad, setup.limits)?;
        let wind = w.wind.as_ref().map(|spec| WindField::new(spec, seed::rng(opts.seed, Stream::Gusts)));
        // Hovering at take-off already in that wind.
        quad.trim_for_wind(wind.as_ref().map_or(Vector3::zeros(), WindField::velocity));
        let nav = Navigator::new(setup.limits, setup.navigator)?;
        let mut visited = vec![false; setup.grid.len()];
        if let Some(c) = setup.grid.cell_of(start.xy()) {
            visited[setup.grid.index(c)] = true;
        }
        Ok(Self {
            fallback: Lawnmower::new(setup.fallback.clone()),
            quad,
            nav,
            referee: RapierReferee::new(w, &setup.scene, start),
            observer: Observer::new(&setup, opts),
            planner_rng: seed::rng(opts.seed, Stream::Planner),
            predicted_visited: visited.clone(),
            visited,
            queue: VecDeque::new(),
            follower: None,
            unreachable: Vec::new(),
            airspace_version: setup.scene.version_at(0.0),
            hover_until: 0.0,
            clock: {
                let mut clock = opts.planning.clone().unwrap_or_else(|| setup.planning.clone());
                clock.cost = clock.cost.resolved()?;
                clock
            },
            phase: Phase::StepStart,
            plan_ahead: PlanAhead::None,
            plan_ahead_ask: None,
            last_charge_s: None,
            asked_at: None,
            unsent: Vec::new(),
            charged_s: 0.0,
            waited_s: 0.0,
            t: 0.0,
            step_no: 0,
            next_second: 1.0,
            last_violation_t: f64::NEG_INFINITY,
            last_scene_violation_t: f64::NEG_INFINITY,
            breach: None,
            wind,
            hold: None,
            cross_track: CrossTrackRecorder::default(),
            distance_m: 0.0,
            epochs: 0,
            timing: TimingSplit::default(),
            wall: Instant::now(),
            setup,
        })
    }

    /// Flies the mission to its end with `planner`, telling `sink` every event: the shortest
    /// driver over [`advance`](Self::advance) and [`submit`](Self::submit).
    pub fn run(&mut self, planner: &mut dyn Planner, sink: &mut dyn MissionSink) -> EndReason {
        loop {
            let plan = match self.advance(sink) {
                Advance::Decide(d) => planner.plan(&d.observation, d.rng),
                Advance::Flying => continue,
                Advance::Ended(end) => return end,
            };
            // Cannot fail: the mission has just handed out a decision.
            let _ = self.submit(plan);
        }
    }

    /// Judges the rest of the mission with a rapier referee built from `world` instead of the
    /// mission's own (same map, other obstacles): the way tests inject a mismatch between the
    /// two judges and check that every disagreement is recorded.
    pub fn judge_with_world(&mut self, world: &crate::world::World) -> Result<(), crate::physics::scene::SceneError> {
        let scene = crate::physics::scene::Scene::build(world)?;
        self.referee = RapierReferee::new(world, &scene, self.quad.position());
        Ok(())
    }

    /// Advances the mission to the next thing its caller must know: a decision epoch
    /// (plan, then [`submit`](Self::submit)), one flown simulation step, or the end.
    pub fn advance(&mut self, sink: &mut dyn MissionSink) -> Advance<'_> {
        for e in self.unsent.drain(..) {
            sink.epoch(&e);
        }
        loop {
            match self.phase {
                Phase::Ended(end) => return Advance::Ended(end),
                Phase::Deciding(pending) => break Advance::Decide(self.decision(pending)),
                Phase::StepStart => {
                    if let Some(end) = self.end_reason() {
                        self.timing.total_s = self.wall.elapsed().as_secs_f64();
                        self.phase = Phase::Ended(end);
                        if let Some(b) = self.breach.take() {
                            sink.clearance_breach(&b);
                        }
                        sink.end(self, end);
                        return Advance::Ended(end);
                    }
                    self.phase = self.decide();
                }
                Phase::Dispatch => self.phase = self.dispatch(sink),
                Phase::Fly => {
                    self.phase = Phase::StepStart;
                    let before = self.fly();
                    self.referee(before, sink);
                    self.sense_and_update(sink);
                    sink.step(self);
                    if self.t + 1e-9 >= self.next_second {
                        self.next_second += 1.0;
                        sink.second(self);
                    }
                    return Advance::Flying;
                }
            }
        }
    }

    /// Hands the mission the plan of the pending decision epoch (the planner's answer, an
    /// error included: the lawnmower then plans instead, as for an empty or unusable plan).
    pub fn submit(&mut self, plan: Result<Plan, PlannerError>) -> Result<(), SubmitError> {
        let Phase::Deciding(pending) = self.phase else { return Err(SubmitError::NotDeciding) };
        let asked = self.asked_at.take().map(|w| w.spent());
        let (position, while_flying) = match pending {
            Pending::OnTheSpot { position } => (position, false),
            Pending::WhileFlying { position, .. } => (position, true),
        };
        let t0 = Stopwatch::start();
        let outcome = {
            let visited = if while_flying { &self.predicted_visited } else { &self.visited };
            let obs = observation(&self.setup, &self.observer.wm, visited, &self.unreachable, self.t, position);
            resolve_epoch(plan, &mut self.fallback, &obs, &mut self.planner_rng)
        };
        // A decision submitted without being asked for (no stopwatch) spent only the fallback's time.
        let spent = asked.map_or(t0.spent(), |a| a.plus(t0.spent()));
        self.timing.planner_s += spent.wall_s;
        self.phase = match pending {
            Pending::OnTheSpot { position } => {
                let steps = self.apply_on_the_spot(outcome, position, spent);
                self.queue.extend(steps);
                Phase::Dispatch
            }
            Pending::WhileFlying { position, .. } => {
                if let EpochOutcome::Planned { plan, fallback, refused } = outcome {
                    let t = self.t;
                    let charge_s = self.record(
                        position,
                        &plan,
                        fallback.map(|reason| Fallback { reason, action: FallbackAction::Lawnmower }),
                        Work { spent, refused },
                        true,
                    );
                    self.plan_ahead = PlanAhead::Ready { steps: plan.steps, ready_at_s: t + charge_s };
                } else if let EpochOutcome::Failed { refused, .. } = outcome {
                    // A failed search while flying is not an epoch (the drone is not waiting),
                    // but it took its time: the next search cannot start before it is over.
                    let charge_s = self.charge(&Work { spent, refused }, &Plan::default());
                    self.charged_s += charge_s;
                    self.plan_ahead = PlanAhead::Busy { until_s: self.t + charge_s };
                }
                Phase::Fly
            }
        };
        Ok(())
    }

    /// Why the mission is over, if it is.
    fn end_reason(&self) -> Option<EndReason> {
        end_reason_at(&self.setup, self.observer.wm.reported_count(), self.t)
    }

    /// Decide, at the start of a step: while the drone flies a leg or hovers there is nothing
    /// to decide. Once the plan is flown out, the plan searched while flying is queued (the
    /// drone waits for the rest of its search if the leg was shorter), or an epoch starts.
    fn decide(&mut self) -> Phase {
        if self.follower.is_some()
            && let Some(a) = self.plan_ahead_ask
            && self.t + 1e-9 >= a.at_s
        {
            self.plan_ahead_ask = None;
            return self.ask(Pending::WhileFlying { position: a.position, cell: a.cell });
        }
        if self.follower.is_some() || self.t < self.hover_until {
            return Phase::Fly;
        }
        // Arrived before the just-in-time search was due (the leg was quicker than expected,
        // or it ended early): plan on the spot instead.
        self.plan_ahead_ask = None;
        if !self.queue.is_empty() {
            return Phase::Dispatch;
        }
        match std::mem::take(&mut self.plan_ahead) {
            PlanAhead::Ready { steps, ready_at_s } => {
                self.queue.extend(steps);
                if ready_at_s > self.t {
                    self.waited_s += ready_at_s - self.t;
                    self.hover_until = ready_at_s;
                }
                Phase::Dispatch
            }
            PlanAhead::Busy { until_s } if until_s > self.t => {
                self.waited_s += until_s - self.t;
                self.hover_until = until_s;
                Phase::Fly
            }
            PlanAhead::None | PlanAhead::Busy { .. } => self.ask(Pending::OnTheSpot { position: self.quad.position() }),
        }
    }

    /// Dispatch: the next plan step to the navigator (unless the drone still hovers for a
    /// plan). On the plan's last leg, a clock that plans while flying asks for the next plan.
    fn dispatch(&mut self, sink: &mut dyn MissionSink) -> Phase {
        if self.t < self.hover_until {
            return Phase::Fly;
        }
        let Some(step) = self.queue.pop_front() else { return Phase::Fly };
        let t0 = Instant::now();
        let res = self.nav.plan(&self.setup.scene, self.quad.position(), step.waypoint, self.t);
        self.timing.navigator_s += t0.elapsed().as_secs_f64();
        match res {
            Ok(path) => {
                self.follower = Some((PathFollower::new(&path), step.cell));
                if self.clock.plan_while_flying && self.queue.is_empty() {
                    let at_s = self.clock.plan_ahead_at(self.t, path.est_duration_s, self.last_charge_s);
                    if at_s <= self.t {
                        return self.ask(Pending::WhileFlying { position: step.waypoint, cell: step.cell });
                    }
                    self.plan_ahead_ask = Some(PlanAheadAsk { at_s, position: step.waypoint, cell: step.cell });
                }
            }
            Err(NavError::Unreachable { .. }) | Err(NavError::BadInput { .. }) => {
                self.unreachable.push(step.cell);
                sink.unreachable(self.t, step.cell);
                self.queue.clear();
            }
        }
        Phase::Fly
    }

    /// Opens a decision epoch: the observation is built when the caller asks for it.
    fn ask(&mut self, pending: Pending) -> Phase {
        // Cells found unreachable under one set of active volumes may be reachable under the
        // next: forget them when the airspace changes.
        let version = self.setup.scene.version_at(self.t);
        if version != self.airspace_version {
            self.airspace_version = version;
            self.unreachable.clear();
        }
        if let Pending::WhileFlying { cell, .. } = pending {
            self.predicted_visited.clone_from(&self.visited);
            self.predicted_visited[self.setup.grid.index(cell)] = true;
        }
        Phase::Deciding(pending)
    }

    /// The pending decision, borrowed from the mission's state.
    fn decision(&mut self, pending: Pending) -> Decision<'_> {
        self.asked_at.get_or_insert_with(Stopwatch::start);
        let (position, while_flying) = match pending {
            Pending::OnTheSpot { position } => (position, false),
            Pending::WhileFlying { position, .. } => (position, true),
        };
        let visited = if while_flying { &self.predicted_visited } else { &self.visited };
        Decision {
            observation: observation(&self.setup, &self.observer.wm, visited, &self.unreachable, self.t, position),
            rng: &mut self.planner_rng,
            while_flying,
        }
    }

    /// Applies an on-the-spot epoch's outcome: its steps to fly, or — when nothing could be
    /// planned (boxed in) — a step aside from a no-fly volume about to open over the drone, or
    /// a second's hover before asking again. The drone hovers for the clock's charge.
    fn apply_on_the_spot(&mut self, outcome: EpochOutcome, position: Point3, spent: Spent) -> Vec<PlanStep> {
        let (steps, charge_s) = match outcome {
            EpochOutcome::Planned { plan, fallback, refused } => {
                let fallback = fallback.map(|reason| Fallback { reason, action: FallbackAction::Lawnmower });
                let charge_s = self.record(position, &plan, fallback, Work { spent, refused }, false);
                (plan.steps, charge_s)
            }
            EpochOutcome::Failed { reason, refused } => {
                let escape = refuge(&self.setup.scene, &mut self.nav, &self.setup.grid, position, self.t);
                let action = match escape {
                    Some(step) => {
                        self.queue.push_back(step);
                        FallbackAction::SteppedAside
                    }
                    None => {
                        self.hover_until = self.t + 1.0;
                        FallbackAction::Hovered
                    }
                };
                self.unreachable.clear();
                let waypoints = escape.map(|p| p.waypoint).into_iter().collect();
                let plan = Plan::default();
                let work = Work { spent, refused };
                let charge_s = self.record_with(position, &plan, vec![], waypoints, Some(Fallback { reason, action }), work, false);
                (Vec::new(), charge_s)
            }
        };
        // The planning cost: the drone hovers while the planner thinks.
        self.waited_s += charge_s;
        self.hover_until = self.hover_until.max(self.t + charge_s);
        steps
    }

    /// Charges and records an epoch that planned `plan`; returns the charge.
    fn record(&mut self, position: Point3, plan: &Plan, fallback: Option<Fallback>, work: Work, while_flying: bool) -> f64 {
        let cells = plan.steps.iter().map(|s| s.cell).collect();
        let waypoints = plan.steps.iter().map(|s| s.waypoint).collect();
        self.record_with(position, plan, cells, waypoints, fallback, work, while_flying)
    }

    #[allow(clippy::too_many_arguments)]
    fn record_with(
        &mut self,
        position: Point3,
        plan: &Plan,
        cells: Vec<Cell>,
        waypoints: Vec<Point3>,
        fallback: Option<Fallback>,
        work: Work,
        while_flying: bool,
    ) -> f64 {
        let charge_s = self.charge(&work, plan);
        if fallback.is_none() {
            self.last_charge_s = Some(charge_s);
        }
        self.charged_s += charge_s;
        self.epochs += 1;
        self.unsent.push(EpochRecord {
            t_s: self.t,
            position,
            cells,
            waypoints,
            stats: plan.stats.clone(),
            fallback,
            charge_s,
            while_flying,
            refused: work.refused,
        });
        charge_s
    }

    /// The clock's charge for a call that planned `plan` (and maybe a refused plan before it).
    fn charge(&self, work: &Work, plan: &Plan) -> f64 {
        charge(&self.clock, work, plan)
    }

    /// Fly: one quadrotor step along the navigator's path (or hover); returns the pose before.
    fn fly(&mut self) -> Point3 {
        let dt = self.setup.world.mission.sim_dt_s;
        let grid = &self.setup.grid;
        let before = self.quad.position();
        if let Some(wind) = self.wind.as_mut() {
            // In wind: the drone flies its leg (or holds station) against the gusts; the
            // controller cancels the push it measured last step.
            let w = wind.step(dt);
            let leg = match self.follower.as_mut() {
                Some((f, cell)) => {
                    let leg = f.leg();
                    if f.step_in_wind(&mut self.quad, w, dt) == FollowStatus::Arrived {
                        self.visited[grid.index(*cell)] = true;
                        self.follower = None;
                        self.hold = leg.map(|l| l.1);
                    }
                    leg
                }
                None => None,
            };
            let leg = leg.unwrap_or_else(|| {
                let hold = *self.hold.get_or_insert(before);
                self.quad.step_toward_in_wind(hold, hold, w, dt);
                (hold, hold)
            });
            self.cross_track.push(self.quad.position(), leg.0, leg.1);
        } else if let Some((f, cell)) = self.follower.as_mut() {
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
        let collided = matches!(verdict, Some(ViolationKind::Collision));
        let scene = scene_verdict(&self.setup.scene, p, t);
        // The airspace box is one rule for both judges (its geometry is exact: no second opinion).
        let out = self.setup.bounds.verdict(p);
        let (verdict, scene) = (verdict.or_else(|| out.clone()), scene.or(out));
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
        self.judge_clearance(before, p, t, collided, sink);
    }

    /// Clearance: the step swept with a ball of `radius + clearance` against the obstacles; a
    /// step that touches none but is not clear opens or extends a breach, the next clear step
    /// (or a collision, or the mission's end) closes it.
    fn judge_clearance(&mut self, before: Point3, p: Point3, t: f64, collided: bool, sink: &mut dyn MissionSink) {
        let scene = &self.setup.scene;
        // The world's clearance (the scene keeps it plus the wind's drift bound when planning).
        let (r, c) = (scene.drone_radius_m(), self.setup.world.mission.clearance_m);
        if c <= 0.0 {
            return;
        }
        let t0 = Instant::now();
        let swept_breach = !collided && !scene.sweep_clear_of_obstacles(before, p, r + c);
        // Parry's cast may call a step that stays a few millimetres outside the ball a hit
        // (GJK stops within a tolerance; docs/determinism.md measures up to 4 mm): the gap is
        // the exact distance sampled every 1 cm along the step, and a step whose samples all
        // keep the clearance plus the 5 mm they can miss between them is clear (one too close to
        // call is sampled again at 0.1 mm).
        let mut gap = if swept_breach { closest_gap_along(scene, before, p, 0.01) - r } else { f64::INFINITY };
        if swept_breach && gap >= c && gap < c + 0.005 {
            // Too close to call at 1 cm: look again at 0.1 mm.
            gap = closest_gap_along(scene, before, p, 1e-4) - r;
            gap = if gap >= c + 5e-5 { f64::INFINITY } else { gap };
        }
        if swept_breach && gap < c + 0.005 {
            match &mut self.breach {
                Some(b) => {
                    b.end_t_s = t;
                    b.closest_m = b.closest_m.min(gap);
                }
                None => self.breach = Some(ClearanceBreach { t_s: t, end_t_s: t, position: p, closest_m: gap }),
            }
        } else if let Some(b) = self.breach.take() {
            sink.clearance_breach(&b);
        }
        self.timing.referee_s += t0.elapsed().as_secs_f64();
    }

    /// Sense and update: at the camera's frame rate, the seen cells and noisy detections go
    /// into the world model (Bayesian belief update, tracks), and new COP reports are scored.
    fn sense_and_update(&mut self, sink: &mut dyn MissionSink) {
        let (t, p, yaw) = (self.t, self.quad.position(), self.quad.yaw_rad());
        self.observer.observe_at(&self.setup, p, yaw, t, &mut self.timing, sink);
    }

    /// The cross-track error so far (None in still air, where the drone flies its legs exactly).
    pub fn cross_track(&self) -> Option<CrossTrack> {
        self.wind.as_ref().map(|_| self.cross_track.summary(self.setup.wind_drift_m))
    }
    /// The wind velocity during the last step, m/s (zero in still air).
    pub fn wind_mps(&self) -> Vector3 {
        self.wind.as_ref().map_or(Vector3::zeros(), WindField::velocity)
    }
    /// The world being flown.
    pub fn setup(&self) -> &MissionSetup {
        &self.setup
    }
    /// True while the mission waits for [`submit`](Self::submit).
    pub fn is_deciding(&self) -> bool {
        matches!(self.phase, Phase::Deciding(_))
    }
    /// Why the mission ended, once it has.
    pub fn ended(&self) -> Option<EndReason> {
        match self.phase {
            Phase::Ended(end) => Some(end),
            _ => None,
        }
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
        &self.observer.wm.belief
    }
    /// Cells visited so far (row-major): the start cell, every cell flown over or arrived in.
    pub fn visited(&self) -> &[bool] {
        &self.visited
    }
    /// Probability that a target drawn from the prior would have been detected by now.
    pub fn probability_of_success(&self) -> f64 {
        self.observer.wm.probability_of_success()
    }
    /// Targets reported so far.
    pub fn reported(&self) -> usize {
        self.observer.wm.reported_count()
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
        self.observer.cop.metrics()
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
    /// The live progress numbers.
    pub fn progress(&self) -> Progress {
        Progress { t_s: self.t, epochs: self.epochs, reported: self.reported(), expected: self.setup.expected_targets }
    }
}

/// What the planner is told at a decision at time `t` from `position`: the belief, the visited
/// and unreachable cells, the airspace, and the targets that remain (at least one, so a
/// planner always has something to look for: a world without targets still flies its mission).
pub(super) fn observation<'m>(
    setup: &'m MissionSetup,
    wm: &'m WorldModel,
    visited: &'m [bool],
    unreachable: &'m [Cell],
    t: f64,
    position: Point3,
) -> Observation<'m> {
    Observation {
        time_s: t,
        position,
        belief: &wm.belief,
        visited,
        targets_remaining: setup.expected_targets.saturating_sub(wm.reported_count()).max(1),
        unreachable,
        airspace: &setup.scene,
    }
}

/// The smallest exact distance from the obstacles to the segment `a -> b`, sampled every
/// `step_m` (an upper bound within `step_m / 2` of the true closest approach: distance is
/// 1-Lipschitz).
fn closest_gap_along(scene: &crate::physics::scene::Scene, a: Point3, b: Point3, step_m: f64) -> f64 {
    let n = ((b - a).norm() / step_m).ceil().max(1.0) as usize;
    (0..=n).map(|i| scene.obstacle_distance(a + (b - a) * (i as f64 / n as f64))).fold(f64::INFINITY, f64::min)
}
