//! sarbox-sim: the simulators that fly sarbox's planners — a parry3d (rapier's geometry layer) world that
//! stands in for AirSim (buildings, trees, timed no-fly volumes, a kinematic quadrotor, a
//! navigator, a forward camera with occlusion and noisy perception, the Bayesian world
//! model and COP bookkeeping), and the paper's 2D surrogate simulator.

#![warn(missing_docs)]

/// The sarbox version (one number for the whole workspace), written into every result file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub mod experiments;
pub mod grid2d;
pub mod metrics;
pub mod mission;
pub mod physics;
pub mod seed;
pub mod sensing;
pub mod world;
pub mod worldmodel;
