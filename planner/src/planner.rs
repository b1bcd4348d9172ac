//! The `Planner` trait all four planners implement, and what goes in and out of a decision epoch.

use crate::PlannerError;
use crate::airspace::Airspace;
use crate::belief::Belief;
use crate::geom::Point3;
use crate::grid::Cell;
use serde::{Deserialize, Serialize};

/// The seeded random generator every planner and simulator draws from.
pub type SimRng = rand_chacha::ChaCha8Rng;

/// Everything the planner is told at a decision epoch: what a real drone would know.
#[derive(Clone, Copy)]
pub struct Observation<'a> {
    /// Mission time, seconds.
    pub time_s: f64,
    /// The drone's exact position.
    pub position: Point3,
    /// The current belief map.
    pub belief: &'a Belief,
    /// Cells already visited in this mission (row-major), for the first-visit token.
    pub visited: &'a [bool],
    /// Targets of interest still to be found.
    pub targets_remaining: usize,
    /// Cells the navigator found unreachable; the planner treats them as no-fly.
    pub unreachable: &'a [Cell],
    /// Obstacles and the no-fly volumes, queried at `time_s`.
    pub airspace: &'a dyn Airspace,
}

/// One step of a plan: the cell to enter and the exact waypoint in it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanStep {
    /// The cell entered.
    pub cell: Cell,
    /// The waypoint (valid position closest to the previous one, at the cell's height).
    pub waypoint: Point3,
}

/// What a decision epoch cost.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanStats {
    /// Search iterations (0 for Lawnmower and Greedy).
    pub iterations: u32,
    /// Belief nodes in the search tree.
    pub tree_nodes: u32,
    /// Deepest tree node, in actions.
    pub max_depth: u32,
    /// Wall time of the call, seconds (a measurement, never part of deterministic results).
    pub time_s: f64,
    /// Cells the height adjustment declared no-fly in this epoch.
    pub no_fly_cells: u32,
    /// True when the search started from a node kept from the previous epoch's tree.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub tree_reused: bool,
    /// Simulations the kept node had already received (work this search did not redo; 0 when fresh).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub reused_simulations: u32,
    /// Shortest-path fields this planner needed for the first time in its mission during this
    /// call (each one reverse Dijkstra over the fine raster; counted per planner, so the figure
    /// does not depend on what a shared cache already held).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fields_computed: u32,
    /// Raster pixels those fields run over in all (`fields_computed` x pixels per field): the
    /// work a modelled clock charges for them.
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub field_pixels: u64,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

fn is_zero_u64(n: &u64) -> bool {
    *n == 0
}

/// The plan of one decision epoch: one or more steps, flown in order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Steps in flight order.
    pub steps: Vec<PlanStep>,
    /// Cost of computing it.
    pub stats: PlanStats,
}

/// A search planner: Shrinking POMCP, MCTS, Lawnmower, Greedy, or your own.
pub trait Planner {
    /// Short name used in tables and files.
    fn name(&self) -> &str;
    /// Computes the plan of one decision epoch.
    fn plan(&mut self, obs: &Observation<'_>, rng: &mut SimRng) -> Result<Plan, PlannerError>;
    /// Tells the planner how the targets move over one planning step (a cell transition
    /// kernel; None = they stand still). Planners without a motion model ignore it.
    fn set_target_motion(&mut self, _kernel: Option<std::sync::Arc<crate::TargetKernel>>) {}
    /// Tells the planner what the other drones of its team intend (what each last published,
    /// see [`crate::dec_mcts`]), for its next plans; planners that do not coordinate ignore it.
    fn set_team_intents(&mut self, _others: &[crate::Intent]) {}
    /// What this planner intends after its last plan (its published sequences), when it
    /// publishes any: the Dec-MCTS-style planner does once told the team's intents.
    fn intent(&self) -> Option<&crate::Intent> {
        None
    }
}
