//! One 2D run driven by its caller: [`Mission2d::advance`] stops at each decision epoch with
//! the observation, [`Mission2d::submit`] flies the plan's steps; [`World2d::run`] is the
//! shortest driver over the two.

use super::run::{EndReason, Run2d, Violation, ViolationKind};
use super::{NOMINAL_SPEED_MPS, World2d, streams};
use crate::held::Held;
use crate::mission::{Decision, SubmitError};
use rand::RngExt;
use sarbox_planner::astar::RasterSearch;
use sarbox_planner::geom::Finite;
use sarbox_planner::{Airspace, Belief, Cell, Observation, Plan, Planner, PlannerError, Point3, SimRng};
use std::sync::Arc;

/// What [`Mission2d::advance`] stopped at.
pub enum Advance2d<'m> {
    /// A decision epoch: plan from the observation, then [`Mission2d::submit`] (or
    /// [`Mission2d::hold`]). Calling `advance` again first returns the same decision.
    Decide(Decision<'m>),
    /// The run is over.
    Ended(&'m EndReason),
}

/// A 2D run in progress: the hidden targets, the belief, the drone's cell and waypoint, and
/// the record so far.
pub struct Mission2d<'w> {
    world: Held<'w, World2d>,
    seed: u64,
    targets: Vec<Cell>,
    found_at: Vec<Option<u32>>,
    belief: Belief,
    visited: Vec<bool>,
    unreachable: Vec<Cell>,
    violations: Vec<Violation>,
    plan_lengths: Vec<u32>,
    search: RasterSearch,
    perception: SimRng,
    planner_rng: SimRng,
    cell: Cell,
    pos: Point3,
    trajectory: Vec<Cell>,
    epochs: u32,
    steps: u32,
    distance_m: f64,
    time_s: f64,
    iterations: u64,
    /// True while an epoch's observation has been handed out and its plan not yet submitted.
    deciding: bool,
    end: Option<EndReason>,
}

impl World2d {
    /// A run of this world with `seed`, ready to [`advance`](Mission2d::advance): targets
    /// placed, the start cell observed.
    pub fn start(&self, seed: u64) -> Mission2d<'_> {
        Mission2d::new(Held::Borrowed(self), seed)
    }

    /// [`start`](Self::start) for a caller that keeps the run between calls (a Python session).
    pub fn start_shared(self: Arc<Self>, seed: u64) -> Mission2d<'static> {
        Mission2d::new(Held::Shared(self), seed)
    }

    /// Flies one mission with `planner`; a function of (scenario, planner, seed) except the CPU time.
    pub fn run(&self, planner: &mut dyn Planner, seed: u64) -> Run2d {
        let mut m = self.start(seed);
        while let Advance2d::Decide(d) = m.advance() {
            let plan = planner.plan(&d.observation, d.rng);
            // Cannot fail: the run has just handed out a decision.
            let _ = m.submit(plan);
        }
        m.into_run()
    }
}

impl<'w> Mission2d<'w> {
    fn new(world: Held<'w, World2d>, seed: u64) -> Self {
        let grid = world.scenario.grid;
        let (_, perception, planner_rng) = streams(seed);
        let targets = world.sample_targets(seed);
        let mut m = Self {
            seed,
            found_at: vec![None; targets.len()],
            targets,
            belief: world.belief0.clone(),
            visited: vec![false; grid.len()],
            unreachable: Vec::new(),
            violations: Vec::new(),
            plan_lengths: Vec::new(),
            search: RasterSearch::new(),
            perception,
            planner_rng,
            cell: world.start_cell,
            pos: world.start_pos,
            trajectory: vec![world.start_cell],
            epochs: 0,
            steps: 0,
            distance_m: 0.0,
            time_s: 0.0,
            iterations: 0,
            deciding: false,
            end: None,
            world,
        };
        m.visited[grid.index(m.cell)] = true;
        m.observe(m.cell, 0);
        m
    }

    /// Advances to the next decision epoch, or the end (every target found, or the epoch limit).
    pub fn advance(&mut self) -> Advance2d<'_> {
        if !self.deciding && self.end.is_none() {
            let found = self.found();
            if found == self.targets.len() {
                self.end = Some(EndReason::AllFound);
            } else if self.epochs >= self.world.scenario.epoch_limit {
                self.end = Some(EndReason::EpochLimit);
            } else {
                self.epochs += 1;
                self.deciding = true;
            }
        }
        if let Some(end) = &self.end {
            return Advance2d::Ended(end);
        }
        Advance2d::Decide(Decision {
            observation: Observation {
                time_s: obs_time(self.distance_m),
                position: self.pos,
                belief: &self.belief,
                visited: &self.visited,
                targets_remaining: self.targets.len() - self.found(),
                unreachable: &self.unreachable,
                airspace: &self.world.airspace,
            },
            rng: &mut self.planner_rng,
            while_flying: false,
        })
    }

    /// Flies the pending epoch's plan: each step must enter an adjacent legal cell at a free
    /// waypoint inside it (else a [`Violation`] and the rest is dropped); a waypoint the raster
    /// cannot reach is the "unreachable" event; a detection ends the plan early. A planner
    /// error or an empty plan ends the run.
    pub fn submit(&mut self, plan: Result<Plan, PlannerError>) -> Result<(), SubmitError> {
        if !self.deciding {
            return Err(SubmitError::NotDeciding);
        }
        self.deciding = false;
        let plan = match plan {
            Ok(p) => p,
            Err(e) => {
                self.end = Some(EndReason::PlannerFailed(e.to_string()));
                return Ok(());
            }
        };
        self.plan_lengths.push(plan.steps.len() as u32);
        self.time_s += plan.stats.time_s;
        self.iterations += plan.stats.iterations as u64;
        if plan.steps.is_empty() {
            self.end = Some(EndReason::EmptyPlan);
            return Ok(());
        }
        let grid = self.world.scenario.grid;
        for (k, st) in plan.steps.iter().enumerate() {
            let to = st.cell;
            let kind = if to.i >= grid.n || to.j >= grid.n {
                Some(ViolationKind::OutsideMap)
            } else if self.cell.manhattan(to) != 1 {
                Some(ViolationKind::NotAdjacent)
            } else if !self.world.is_legal(to) {
                Some(ViolationKind::NoFlyCell)
            } else if !st.waypoint.is_finite() || grid.cell_of(st.waypoint.xy()) != Some(to) {
                Some(ViolationKind::WaypointOutsideCell)
            } else if !self.world.airspace.is_free(st.waypoint, obs_time(self.distance_m)) {
                Some(ViolationKind::WaypointBlocked)
            } else {
                None
            };
            if let Some(kind) = kind {
                self.violations.push(Violation { epoch: self.epochs, step: k as u32, from: self.cell, to, kind });
                break;
            }
            let Some(len) = self.world.path_length_m(&mut self.search, self.pos.xy(), st.waypoint.xy()) else {
                // The navigator's "unreachable" event: a new decision epoch starts.
                if !self.unreachable.contains(&to) {
                    self.unreachable.push(to);
                }
                break;
            };
            self.distance_m += len;
            self.steps += 1;
            self.pos = st.waypoint;
            self.cell = to;
            self.trajectory.push(to);
            self.visited[grid.index(to)] = true;
            if self.observe(to, self.epochs) {
                // New information: drop the rest of the plan and replan.
                break;
            }
        }
        Ok(())
    }

    /// Spends the pending epoch without moving (an agent's move into no legal cell): the epoch
    /// counts, nothing is flown, nothing is recorded as a violation.
    pub fn hold(&mut self) -> Result<(), SubmitError> {
        if !self.deciding {
            return Err(SubmitError::NotDeciding);
        }
        self.deciding = false;
        self.plan_lengths.push(0);
        Ok(())
    }

    /// Entering (or starting in) a cell observes it; returns true when a target was found.
    fn observe(&mut self, c: Cell, epoch: u32) -> bool {
        let pd = self.world.scenario.p_detect;
        let mut hit = false;
        for (k, t) in self.targets.iter().enumerate() {
            if *t == c && self.found_at[k].is_none() && self.perception.random::<f64>() < pd {
                self.found_at[k] = Some(epoch);
                hit = true;
            }
        }
        if hit {
            self.belief.set(c, 0.0);
        } else {
            self.belief.observe_empty(c, pd);
        }
        hit
    }

    fn found(&self) -> usize {
        self.found_at.iter().filter(|f| f.is_some()).count()
    }

    /// Targets found so far.
    pub fn targets_found(&self) -> usize {
        self.found()
    }
    /// Hidden targets of the run.
    pub fn target_count(&self) -> usize {
        self.targets.len()
    }
    /// The drone's cell.
    pub fn cell(&self) -> Cell {
        self.cell
    }
    /// The drone's position (its last waypoint).
    pub fn position(&self) -> Point3 {
        self.pos
    }
    /// The belief now.
    pub fn belief(&self) -> &Belief {
        &self.belief
    }
    /// Cells entered so far (row-major), the start cell included.
    pub fn visited(&self) -> &[bool] {
        &self.visited
    }
    /// Decision epochs so far (the pending one included).
    pub fn epochs(&self) -> u32 {
        self.epochs
    }
    /// Flight distance so far, metres.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }
    /// Why the run ended, once it has.
    pub fn end(&self) -> Option<&EndReason> {
        self.end.as_ref()
    }

    /// The run's record (complete once it has ended).
    pub fn into_run(self) -> Run2d {
        let targets_found = self.found();
        let m = self.targets.len();
        Run2d {
            seed: self.seed,
            epoch_limit: self.world.scenario.epoch_limit,
            epochs: self.epochs,
            steps: self.steps,
            distance_m: self.distance_m,
            planner_time_s: self.time_s,
            iterations: self.iterations,
            targets: self.targets,
            found_at_epoch: self.found_at,
            targets_found,
            found_all: targets_found == m,
            end: self.end.unwrap_or(EndReason::EpochLimit),
            trajectory: self.trajectory,
            plan_lengths: self.plan_lengths,
            violations: self.violations,
            unreachable: self.unreachable,
            final_belief: self.belief,
        }
    }
}

/// Mission time of the 2D surrogate: distance at the nominal speed.
fn obs_time(distance_m: f64) -> f64 {
    distance_m / NOMINAL_SPEED_MPS
}
