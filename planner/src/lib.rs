//! sarbox-planner: the planning half of "Shrinking POMCP: A Framework for Real-Time UAV
//! Search and Rescue" — the search POMDP, a generic POMCP, the Shrinking action sequence,
//! A* rollouts, valid positions with height adjustment, and the Lawnmower and Greedy
//! baselines. No I/O: time and randomness come in as arguments.

#![warn(missing_docs)]

pub mod airspace;
pub mod astar;
pub mod baselines;
pub mod belief;
pub mod config;
pub mod dec_mcts;
pub mod error;
pub mod geom;
pub mod grid;
pub mod hash;
pub mod height;
pub mod models;
pub mod motion;
pub mod planner;
pub mod pomcp;
pub mod reuse;
pub mod rollout;
pub mod search_pomdp;
pub mod shrinking;
pub mod team;

pub use airspace::{Airspace, ObstacleRaster, RasterAirspace};
pub use baselines::{Greedy, Lawnmower};
pub use belief::{Belief, BeliefShape, Peak};
pub use config::{BeliefReading, PlannerConfig, PlannerKind, RolloutKind};
pub use dec_mcts::Intent;
pub use error::PlannerError;
pub use geom::{AtHeight, Finite, Isometry3, Point2, Point3, Vector2, Vector3, distance};
pub use grid::{Cell, Grid, Move};
pub use height::{CellAirspace, CellSlot, HeightParams};
pub use motion::TargetKernel;
pub use planner::{Observation, Plan, PlanStats, PlanStep, Planner, SimRng};
pub use pomcp::{Pomcp, PomcpConfig, Pomdp, SearchStats, Step};
pub use rollout::DistanceCache;
pub use shrinking::{ShrinkingPomcp, build_planner, build_planner_sharing};
pub use team::{StripAxis, StripLawnmower, TeamPlannerKind};
