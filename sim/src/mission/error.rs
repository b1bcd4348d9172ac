//! Why a mission cannot be flown (bad input), and why a decision epoch fell back to another plan.

use crate::clock::ClockError;
use crate::metrics::cop::CopError;
use crate::physics::navigator::NavError;
use crate::physics::quadrotor::QuadrotorError;
use crate::physics::scene::SceneError;
use crate::sensing::camera::CameraError;
use crate::sensing::perception::PerceptionError;
use crate::world::WorldError;
use sarbox_planner::{Cell, PlannerError, Point3};
use serde::{Deserialize, Serialize};
use std::fmt;
use thiserror::Error;

/// Why a mission could not be flown at all (bad input, not a bad outcome): one variant per
/// component that checks its configuration when the mission is set up.
#[derive(Debug, Error)]
pub enum MissionError {
    /// The world file or its derived parameters are invalid.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The collision scene refused the world's geometry.
    #[error("scene: {0}")]
    Scene(#[from] SceneError),
    /// The quadrotor's limits or start pose are invalid.
    #[error("quadrotor: {0}")]
    Quadrotor(#[from] QuadrotorError),
    /// The navigator refused its configuration.
    #[error("navigator: {0}")]
    Navigator(#[from] NavError),
    /// The camera's parameters are invalid.
    #[error("camera: {0}")]
    Camera(#[from] CameraError),
    /// The perception model's parameters are invalid.
    #[error("perception: {0}")]
    Perception(#[from] PerceptionError),
    /// The COP ground truth or its settings are invalid.
    #[error("COP: {0}")]
    Cop(#[from] CopError),
    /// The planner refused its configuration.
    #[error("planner: {0}")]
    Planner(#[from] PlannerError),
    /// The planning-cost clock is unusable (cost, platform or anytime budget).
    #[error("planning clock: {0}")]
    Clock(#[from] ClockError),
}

/// Why the planner's own plan was not flown in a decision epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum PlanFailure {
    /// The planner returned an error.
    Planner(PlannerError),
    /// The planner returned a plan without steps while targets remain.
    EmptyPlan,
    /// A step of the plan is unusable: its cell is outside the grid, or its waypoint is not a
    /// finite point of the map (a user's planner; the built-in ones never do this).
    InvalidStep {
        /// Step number, from 0.
        step: usize,
        /// What is wrong with it.
        why: InvalidStepReason,
    },
}

/// What makes a plan step unusable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum InvalidStepReason {
    /// The step's cell is outside the `n` x `n` grid (it would index past the belief or alias another cell).
    CellOutsideGrid {
        /// The cell asked for.
        cell: Cell,
        /// Cells per side of the grid.
        n: u16,
    },
    /// The step's waypoint is not a finite point over the map.
    WaypointOffMap {
        /// The waypoint asked for.
        waypoint: Point3,
    },
}

impl fmt::Display for InvalidStepReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InvalidStepReason::CellOutsideGrid { cell, n } => write!(f, "cell ({}, {}) is outside the {n} x {n} grid", cell.i, cell.j),
            InvalidStepReason::WaypointOffMap { waypoint: w } => {
                write!(f, "waypoint ({}, {}, {}) is not a point over the map", w.x, w.y, w.z)
            }
        }
    }
}

impl fmt::Display for PlanFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanFailure::Planner(e) => write!(f, "{e}"),
            PlanFailure::EmptyPlan => f.write_str("empty plan"),
            PlanFailure::InvalidStep { step, why } => write!(f, "plan step {step}: {why}"),
        }
    }
}

/// What the mission did instead of the planner's plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FallbackAction {
    /// The lawnmower planned this epoch.
    Lawnmower,
    /// The lawnmower could not plan either; the drone moved aside from a no-fly volume about to open over it.
    SteppedAside,
    /// Nothing could be planned; the drone hovered for a second.
    Hovered,
}

/// A decision epoch in which the planner's plan was not flown: why, and what was done instead.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fallback {
    /// Why the planner's plan was not flown.
    pub reason: PlanFailure,
    /// What the mission did instead.
    pub action: FallbackAction,
}

impl fmt::Display for Fallback {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.reason)?;
        match self.action {
            FallbackAction::Lawnmower => Ok(()),
            FallbackAction::SteppedAside => f.write_str("; fallback failed too: stepping aside"),
            FallbackAction::Hovered => f.write_str("; fallback failed too: hovering"),
        }
    }
}
