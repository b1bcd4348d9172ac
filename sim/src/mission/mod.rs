//! The closed-loop mission: event-driven decision epochs flying a planner in the 3D scene.
//!
//! ```text
//! MissionSetup::new(&world)      once per world (setup.rs): validate; scene, grid, prior,
//!                                camera, perception, COP truth, the planners' distance cache
//!   .start(&options)             one run (flight.rs): drone, navigator, world model, seeded streams
//!   Mission::advance, every sim_dt_s, driven by the caller:
//!     decide   (flight.rs, decide.rs)  at an epoch event it returns Decide(observation); the
//!                                      caller's plan comes back by Mission::submit (lawnmower
//!                                      fallback); the next plan step goes to the navigator
//!     fly      (flight.rs)             the quadrotor follows the navigator's path one step
//!     referee  (referee.rs)            rapier: the swept step against obstacles, vehicles and active
//!                                      no-fly volumes; cross-checked by the scene at the new pose;
//!              (bounds.rs)             both: the map's edge, the ground and the ceiling
//!     sense    (flight.rs)             camera frame: seen cells, noisy detections (sensing/)
//!     update   (flight.rs)             Bayesian belief update, tracks, COP reports (worldmodel.rs)
//!   events → MissionSink (events.rs): ReportRecorder builds the MissionReport (report.rs),
//!                                      ProgressSink drives a progress display
//!   Mission::run(planner, sink)        the shortest driver: ask the planner at every Decide
//!
//! TeamMission (team.rs)          K drones, each a Mission, one fused world model; the separation
//!                                referee (team_referee.rs) judges every pair every step
//! SearchSession (session.rs)     the same sensing (observer.rs) and decisions for a drone flown
//!                                from outside (a MAVLink vehicle): observe_at(pose, t), next_plan
//! ```
//!
//! No wall clock drives anything: one fixed step `sim_dt_s` at a time. The planner is called
//! (a decision epoch) only when the drone has flown every step of the last plan (Shrinking's
//! whole sequence) or the navigator finds the next waypoint unreachable — exactly the paper's
//! two events. The mission ends when as many targets are reported as the mission asks for, or
//! at the time limit. The referee checks every step and every violation is recorded with
//! time and place.

mod bounds;
mod decide;
mod error;
mod events;
mod flight;
mod motion;
mod observer;
mod referee;
mod report;
mod session;
mod setup;
mod start;
mod team;
mod team_referee;
mod tracking;

pub use crate::clock::{PlanningClock, PlanningCost};
pub use bounds::AirspaceBounds;
pub use decide::REFUGE_HORIZON_S;
pub use error::{Fallback, FallbackAction, InvalidStepReason, MissionError, PlanFailure};
pub use events::{
    ClearanceBreach, Disagreement, EndReason, EpochRecord, Frame, MissionSink, Progress, ProgressSink, TrajectorySample, Violation,
    ViolationKind,
};
pub use flight::{Advance, Decision, Mission, SubmitError};
pub use referee::{RapierReferee, Referee, SceneReferee, scene_verdict};
pub use report::{FlightView, MAX_DISAGREEMENTS, MissionReport, PlanningSummary, ReportRecorder, TimingSplit, TreeReuse};
pub use session::{SearchSession, SessionEpoch};
pub use setup::{MissionOptions, MissionSetup};
pub use start::{BoxedIn, BoxedInReason, StartCheck, ZoneExit};
pub use team::{ExchangeStats, TeamError, TeamMission, TeamOptions, TeamReport, altitude_band, drone_seed, team_planners, team_starts};
pub use team_referee::{SeparationBreach, SeparationReferee, closest_approach};
pub use tracking::{CrossTrack, distance_to_segment};

use crate::world::World;
use sarbox_planner::{Planner, PlannerKind};

/// Flies one mission of `world` with `planner` (sets the world up first; to fly many seeds,
/// build one [`MissionSetup`] and call [`MissionSetup::fly`]).
pub fn run_mission(world: &World, planner: &mut dyn Planner, opts: &MissionOptions) -> Result<MissionReport, MissionError> {
    MissionSetup::new(world)?.fly(planner, opts, &mut ())
}

/// Builds the world's own planner (or `kind` instead) and flies one mission.
pub fn run_world(world: &World, kind: Option<PlannerKind>, opts: &MissionOptions) -> Result<MissionReport, MissionError> {
    run_world_with(world, kind, opts, &mut |_| {})
}

/// [`run_world`], calling `progress` once per simulated second.
pub fn run_world_with(
    world: &World,
    kind: Option<PlannerKind>,
    opts: &MissionOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<MissionReport, MissionError> {
    let setup = MissionSetup::new(world)?;
    let mut planner = setup.planner(kind)?;
    setup.fly(planner.as_mut(), opts, &mut ProgressSink(progress))
}
