//! sarbox-sim: the simulators that fly sarbox's planners — a parry3d (rapier's geometry layer) world that
//! stands in for AirSim (buildings, trees, timed no-fly volumes, a kinematic quadrotor, a
//! navigator, a forward camera with occlusion and noisy perception, the Bayesian world
//! model and COP bookkeeping), and the paper's 2D surrogate simulator.

#![warn(missing_docs)]

pub mod camera;
pub mod cop;
pub mod experiment;
pub mod experiment3d;
pub mod grid2d;
pub mod mission;
pub mod navigator;
pub mod perception;
pub mod quadrotor;
pub mod randworld;
pub mod scene;
pub mod soak;
pub mod stats;
pub mod world;
pub mod worldmodel;
