//! One 2D run: the decision-epoch loop of [`World2d::run`] and its record [`Run2d`].

use super::{NOMINAL_SPEED_MPS, World2d, streams};
use rand::RngExt;
use sarbox_planner::astar::RasterSearch;
use sarbox_planner::geom::Finite;
use sarbox_planner::hash::Fnv;
use sarbox_planner::{Airspace, Belief, Cell, Observation, Planner};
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

impl World2d {
    /// Flies one mission with `planner`; a function of (scenario, planner, seed) except the CPU time.
    pub fn run(&self, planner: &mut dyn Planner, seed: u64) -> Run2d {
        let sc = &self.scenario;
        let grid = sc.grid;
        let (_, mut perception, mut prng) = streams(seed);
        let targets = self.sample_targets(seed);
        let m = targets.len();
        let mut found_at: Vec<Option<u32>> = vec![None; m];
        let mut belief = self.belief0.clone();
        let mut visited = vec![false; grid.len()];
        let mut unreachable: Vec<Cell> = Vec::new();
        let mut violations = Vec::new();
        let mut plan_lengths = Vec::new();
        let mut search = RasterSearch::new();

        let mut cell = self.start_cell;
        let mut pos = self.start_pos;
        let mut trajectory = vec![cell];
        let (mut epochs, mut steps, mut distance_m, mut time_s, mut iterations) = (0u32, 0u32, 0.0f64, 0.0f64, 0u64);
        let pd = sc.p_detect;

        // Entering (or starting in) a cell observes it; returns true when a target was found.
        let mut observe = |c: Cell, epoch: u32, belief: &mut Belief, found_at: &mut [Option<u32>]| -> bool {
            let mut hit = false;
            for (k, t) in targets.iter().enumerate() {
                if *t == c && found_at[k].is_none() && perception.random::<f64>() < pd {
                    found_at[k] = Some(epoch);
                    hit = true;
                }
            }
            if hit {
                belief.set(c, 0.0);
            } else {
                belief.observe_empty(c, pd);
            }
            hit
        };
        visited[grid.index(cell)] = true;
        observe(cell, 0, &mut belief, &mut found_at);

        let end = loop {
            let found = found_at.iter().filter(|f| f.is_some()).count();
            if found == m {
                break EndReason::AllFound;
            }
            if epochs >= sc.epoch_limit {
                break EndReason::EpochLimit;
            }
            let obs = Observation {
                time_s: distance_m / NOMINAL_SPEED_MPS,
                position: pos,
                belief: &belief,
                visited: &visited,
                targets_remaining: m - found,
                unreachable: &unreachable,
                airspace: &self.airspace,
            };
            epochs += 1;
            let plan = match planner.plan(&obs, &mut prng) {
                Ok(p) => p,
                Err(e) => break EndReason::PlannerFailed(e.to_string()),
            };
            plan_lengths.push(plan.steps.len() as u32);
            time_s += plan.stats.time_s;
            iterations += plan.stats.iterations as u64;
            if plan.steps.is_empty() {
                break EndReason::EmptyPlan;
            }
            for (k, st) in plan.steps.iter().enumerate() {
                let to = st.cell;
                let bad = |kind| Violation { epoch: epochs, step: k as u32, from: cell, to, kind };
                let kind = if to.i >= grid.n || to.j >= grid.n {
                    Some(ViolationKind::OutsideMap)
                } else if cell.manhattan(to) != 1 {
                    Some(ViolationKind::NotAdjacent)
                } else if !self.is_legal(to) {
                    Some(ViolationKind::NoFlyCell)
                } else if !st.waypoint.is_finite() || grid.cell_of(st.waypoint.xy()) != Some(to) {
                    Some(ViolationKind::WaypointOutsideCell)
                } else if !self.airspace.is_free(st.waypoint, obs_time(distance_m)) {
                    Some(ViolationKind::WaypointBlocked)
                } else {
                    None
                };
                if let Some(kind) = kind {
                    violations.push(bad(kind));
                    break;
                }
                let Some(len) = self.path_length_m(&mut search, pos.xy(), st.waypoint.xy()) else {
                    // The navigator's "unreachable" event: a new decision epoch starts.
                    if !unreachable.contains(&to) {
                        unreachable.push(to);
                    }
                    break;
                };
                distance_m += len;
                steps += 1;
                pos = st.waypoint;
                cell = to;
                trajectory.push(cell);
                visited[grid.index(cell)] = true;
                if observe(cell, epochs, &mut belief, &mut found_at) {
                    // New information: drop the rest of the plan and replan.
                    break;
                }
            }
        };
        let targets_found = found_at.iter().filter(|f| f.is_some()).count();
        Run2d {
            seed,
            epoch_limit: sc.epoch_limit,
            epochs,
            steps,
            distance_m,
            planner_time_s: time_s,
            iterations,
            targets,
            found_at_epoch: found_at,
            targets_found,
            found_all: targets_found == m,
            end,
            trajectory,
            plan_lengths,
            violations,
            unreachable,
            final_belief: belief,
        }
    }
}

fn obs_time(distance_m: f64) -> f64 {
    distance_m / NOMINAL_SPEED_MPS
}
