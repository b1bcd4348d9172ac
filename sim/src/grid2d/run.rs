//! The record of one 2D run, [`Run2d`], and what can go wrong in it.

use sarbox_planner::hash::Fnv;
use sarbox_planner::{Belief, Cell};
use serde::{Deserialize, Serialize};

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum EndReason {
    /// Every target was found.
    AllFound,
    /// The decision-epoch limit was reached first.
    EpochLimit,
    /// The planner returned an error (its message).
    PlannerFailed(String),
    /// The planner returned a plan with no steps.
    EmptyPlan,
}

/// What was wrong with a plan step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ViolationKind {
    /// The step's cell is outside the grid.
    OutsideMap,
    /// The step's cell is not a W/S/E/N neighbour of the drone's cell.
    NotAdjacent,
    /// The step enters an obstacle or no-fly cell.
    NoFlyCell,
    /// The waypoint is not inside the step's cell (or not finite).
    WaypointOutsideCell,
    /// The waypoint is not free for a drone-sized ball.
    WaypointBlocked,
}

/// A rejected plan step (the drone did not fly it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// Decision epoch (1-based) whose plan held the step.
    pub epoch: u32,
    /// Index of the step in that plan.
    pub step: u32,
    /// The drone's cell.
    pub from: Cell,
    /// The cell the step asked for.
    pub to: Cell,
    /// What was wrong.
    pub kind: ViolationKind,
}

/// The record of one 2D run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run2d {
    /// The run's seed.
    pub seed: u64,
    /// The scenario's epoch limit (runs that hit it count as this many epochs).
    pub epoch_limit: u32,
    /// Decision epochs used (planner calls).
    pub epochs: u32,
    /// Cell-to-cell moves flown.
    pub steps: u32,
    /// Flight distance, metres (A* path lengths on the raster between waypoints).
    pub distance_m: f64,
    /// Planner CPU time, seconds (sum of `PlanStats::time_s`; a measurement, not deterministic).
    pub planner_time_s: f64,
    /// Search iterations over all epochs (sum of `PlanStats::iterations`).
    pub iterations: u64,
    /// The true target cells (hidden from the planner).
    pub targets: Vec<Cell>,
    /// For each target, the epoch in which it was found (None = not found).
    pub found_at_epoch: Vec<Option<u32>>,
    /// Number of targets found.
    pub targets_found: usize,
    /// True when every target was found.
    pub found_all: bool,
    /// Why the run stopped.
    pub end: EndReason,
    /// Cells visited in order, starting with the start cell.
    pub trajectory: Vec<Cell>,
    /// Number of steps of each epoch's plan (as planned, not as flown).
    pub plan_lengths: Vec<u32>,
    /// Rejected plan steps; a correct planner has none.
    pub violations: Vec<Violation>,
    /// Cells found unreachable by the navigator during the run.
    pub unreachable: Vec<Cell>,
    /// The belief at the end of the run.
    pub final_belief: Belief,
}

impl Run2d {
    /// Decision epochs to find every target, counting a run that did not find them all as `epoch_limit`.
    pub fn epochs_to_find_all(&self) -> u32 {
        if self.found_all { self.epochs } else { self.epoch_limit }
    }
    /// The record with the wall-clock measurement zeroed: equal for equal inputs.
    pub fn without_timing(&self) -> Run2d {
        Run2d { planner_time_s: 0.0, ..self.clone() }
    }
    /// A 64-bit FNV-1a hash of everything deterministic in the run (not the planner time).
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv::new();
        h.u64(self.seed);
        h.u64(self.epoch_limit as u64);
        h.u64(self.epochs as u64);
        h.u64(self.steps as u64);
        h.u64(self.distance_m.to_bits());
        h.u64(self.iterations);
        for c in &self.targets {
            h.cell(*c);
        }
        for f in &self.found_at_epoch {
            h.u64(f.map_or(u64::MAX, |e| e as u64));
        }
        h.u64(self.found_all as u64);
        h.bytes(format!("{:?}", self.end).as_bytes());
        for c in &self.trajectory {
            h.cell(*c);
        }
        for l in &self.plan_lengths {
            h.u64(*l as u64);
        }
        for v in &self.violations {
            h.bytes(format!("{v:?}").as_bytes());
        }
        for c in &self.unreachable {
            h.cell(*c);
        }
        for p in self.final_belief.values() {
            h.u64(p.to_bits());
        }
        h.finish()
    }
}
