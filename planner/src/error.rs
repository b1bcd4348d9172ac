//! Errors of the planner crate.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Everything that can go wrong when configuring or calling a planner.
#[derive(Debug, Clone, PartialEq, Error, Serialize, Deserialize)]
pub enum PlannerError {
    /// A parameter is outside its allowed range; `name` is the parameter, `why` what to change.
    #[error("invalid parameter `{name}`: {why}")]
    Param {
        /// The parameter's name as it appears in configs.
        name: String,
        /// What is wrong and what is allowed.
        why: String,
    },
    /// The drone's start position is unusable.
    #[error("invalid start position ({x:.1}, {y:.1}): {why}")]
    Start {
        /// East coordinate.
        x: f64,
        /// North coordinate.
        y: f64,
        /// What is wrong.
        why: String,
    },
    /// No move is possible: every neighbour cell is outside the map or no-fly.
    #[error("no legal move from cell ({i}, {j}): every neighbour is outside the map or no-fly")]
    Boxed {
        /// Column of the drone's cell.
        i: u16,
        /// Row of the drone's cell.
        j: u16,
    },
    /// A user's planner failed while planning (for a Python planner: the last line of the
    /// exception's traceback, e.g. `ZeroDivisionError: division by zero`).
    #[error("planner `{planner}` failed: {message}")]
    Failed {
        /// The planner's name.
        planner: String,
        /// What went wrong.
        message: String,
    },
}

impl PlannerError {
    /// Shorthand for a [`PlannerError::Param`].
    pub fn param(name: impl Into<String>, why: impl Into<String>) -> Self {
        PlannerError::Param { name: name.into(), why: why.into() }
    }
}
