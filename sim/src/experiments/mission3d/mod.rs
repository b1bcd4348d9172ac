//! The closed-loop 3D comparison on the engine: planners x worlds x seeds, whole missions.
//!
//! Jobs: world, then planner, then perception model, then seed ([`Compare3dSpec::job_list`]). Each world is set up
//! once ([`MissionSetup`](crate::mission::MissionSetup): scene, grid, prior, sensors, the planners' shortest-path cache)
//! and shared by every job on it.
//!
//! # Seeds and pairing
//! Job seed = `seeds.base + s` (wrapping) for seed number `s` ([`Seeds`](crate::experiments::Seeds)), the same for every planner and
//! world. The targets are fixed by the world file; the seed drives the perception noise and
//! the planner's random stream ([`crate::seed`]). Paired rows match runs of a planner and of
//! the baseline on the same world and seed.
//!
//! # Planner configuration
//! A job's planner config is the world's own (`world.planner_config()`, the file's `planner`
//! section with the mission's height parameters) with `kind` replaced, then every matching
//! [`PlannerOverride`] applied in spec order ([`Compare3dSpec::config`]). Wall-time search
//! budgets (`pomcp.max_time_ms`) are refused: they would make a run depend on the machine.
//!
//! # Metrics ([`METRICS_3D`])
//! Per run: the COP metrics of [`CopMetrics`](crate::metrics::cop::CopMetrics) (completeness
//! at the time limit, accuracy, mean latency with never-reported targets at the penalty
//! `time_limit - scope_start`, never-reported count, found share, time to find all), mission
//! time, flight distance, decision epochs, and planner CPU time (a measurement). An undefined
//! value (accuracy without reports, time to find all when a target was never found) is
//! skipped and counted, never read as 0. Success = every target correctly reported.
//!
//! # Modules
//! [`spec`] (what is flown: worlds, planners, perceptions, seeds, overrides; the job list),
//! [`user`] (user planners), [`run`](mod@run) (setting worlds up and flying jobs), [`record`] (what a
//! run leaves), [`metrics`] (the metric list and the table), [`perception`] (the planner ×
//! perception decomposition).

pub mod metrics;
pub mod perception;
pub mod record;
pub mod run;
pub mod spec;
pub mod user;

pub use metrics::{METRICS_3D, mean_success_curve};
pub use perception::{ArmSummary, PerceptionDecomposition, PerceptionMetric, PlannerByPerception, PlannerEffect};
pub use record::{Run3dRecord, RunCurves};
pub use run::{Compare3dRun, run, run_stored, run_with};
pub use spec::{ArmPlanner, Compare3dSpec, Job3d, PlannerOverride};
pub use user::{BuildPlanner, UserPlanner};
