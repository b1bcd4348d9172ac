//! Several drones, one search: a [`TeamMission`] flies K drones (1 to [`MAX_DRONES`]) in one
//! world, each a whole [`Mission`] of its own (start, quadrotor, navigator, referee, camera,
//! perception stream, planner), and one world model fused from every camera.
//!
//! ```text
//! every simulation step, drones 0, 1, ..., K-1 in turn:
//!   the drone takes the fused half of the sensing (world model, tracks, COP) into its observer,
//!   advances one step (deciding first if its epoch is due: its planner sees the shared belief,
//!   the cells any drone visited and, coordinated, the others' current plans as claimed, or,
//!   dec-mcts, the others' last published intents to sample from),
//!   senses into the fused world model, and hands the fused half on
//! then the separation referee judges every pair over the step (team_referee.rs)
//! ```
//!
//! With `mission.team_belief: Decentralised(..)` each drone keeps its own world model instead
//! and only the COP (the ground station's) passes from drone to drone; before its turn a drone
//! takes the others' camera frames that have arrived over the link, and after every drone's
//! turn the frames taken in the step are sent ([`crate::worldmodel::exchange`]).
//!
//! Each drone keeps the single-drone mission's rules: its own referee against the world, its own
//! planning-cost clock and epochs. Drone 0 flies the mission's seed; drone `k > 0` the seed's
//! child `k` ([`crate::seed::child_seed`]), so a team of one is the single-drone mission exactly.
//!
//! # Starts
//! A world's `mission.drones` lists the team's take-off poses (K = its length, or the first K of
//! it). Without that list, a team of K spreads along the *launch edge*: the map edge the world's
//! start is nearest to (ties: south, west, north, east), keeping the start's distance from it.
//! The first drone takes off at the world's start; the others at offsets `+s, -s, +2s, -2s, ...`
//! along the edge, `s = 2 × mission.separation_m`, skipping offsets off the map or from which the
//! start check ([`MissionSetup::start_can_leave_at`]) says the drone cannot leave.
//!
//! # Altitude bands
//! Drone k searches in its own altitude band ([`altitude_band`]): `[h_init, h_max]` cut into
//! bands a separation apart vertically; it takes off at its band's floor and its planner's
//! height adjustment climbs within the band only (a cell that needs more is no-fly for it). Two
//! drones in different bands keep the separation whatever their paths; the separation referee
//! still judges every pair (drones sharing a band, or a navigator path climbing out of its
//! band). The lawnmower a drone falls back on when its planner fails flies in its band too.
//!
//! # What the team reads
//! [`TeamReport`]: the team's COP (completeness, accuracy, latency, time to find all), every
//! drone's own [`MissionReport`] (distance, planning CPU, epochs, violations), the separation
//! breaches, and the duplicated coverage: the share of the grid cells seen by any drone that
//! more than one drone saw (cells with a non-zero detection probability in a frame).

use super::error::MissionError;
use super::events::{EndReason, Frame, MissionSink, Violation};
use super::flight::{Advance, Mission};
use super::observer::Observer;
use super::report::{MissionReport, ReportRecorder};
use super::setup::{MissionOptions, MissionSetup};
use super::start::BoxedIn;
use super::team_referee::{SeparationBreach, SeparationReferee};
use crate::metrics::cop::CopMetrics;
use crate::seed::{self, Stream};
use crate::world::MAX_DRONES;
use crate::worldmodel::exchange::{Exchange, TeamBelief};
use sarbox_planner::geom::AtHeight;
use sarbox_planner::team::{StripAxis, StripLawnmower, TeamPlannerKind, claim, strips};
use sarbox_planner::{Cell, Intent, Observation, Planner, PlannerKind, Point2, Point3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a team could not be flown.
#[derive(Debug, Error)]
pub enum TeamError {
    /// The world or a drone's configuration is unusable.
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// K is not a team size sarbox flies.
    #[error("--drones {0}: a team flies 1 to {MAX_DRONES} drones")]
    Size(usize),
    /// The world lists fewer starts than drones asked for.
    #[error("--drones {asked}: the world lists {listed} starts (mission.drones)")]
    TooFewStarts {
        /// Drones asked for.
        asked: usize,
        /// Starts the world lists.
        listed: usize,
    },
    /// The launch edge has no room for every drone's start.
    #[error("only {found} of {asked} starts fit along the launch edge {spacing_m} m apart")]
    NoRoom {
        /// Drones asked for.
        asked: usize,
        /// Starts found.
        found: usize,
        /// Spacing tried, metres.
        spacing_m: f64,
    },
    /// A listed start is one the drone cannot leave.
    #[error("mission.drones[{drone}]: {why}")]
    Start {
        /// The drone.
        drone: usize,
        /// What the start check found.
        why: BoxedIn,
    },
}

/// A team of drones to fly: how many, and how they plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TeamOptions {
    /// Drones, 1 to [`MAX_DRONES`].
    pub drones: usize,
    /// How they plan (by name: `coordinated`, `independent`, `strips`, `greedy`, `dec-mcts`).
    #[serde(with = "team_kind")]
    pub planner: TeamPlannerKind,
}

mod team_kind {
    use sarbox_planner::TeamPlannerKind;
    use serde::{Deserialize, Deserializer, Serializer, de::Error};
    pub fn serialize<S: Serializer>(k: &TeamPlannerKind, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(k.name())
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<TeamPlannerKind, D::Error> {
        let s = String::deserialize(d)?;
        TeamPlannerKind::parse(&s).ok_or_else(|| D::Error::custom(format!("unknown team planner `{s}`")))
    }
}

/// The take-off poses of a team of `drones` in `setup`'s world (see the module doc), at the
/// search altitude, with their headings (radians from east).
pub fn team_starts(setup: &MissionSetup, drones: usize) -> Result<Vec<(Point3, f64)>, TeamError> {
    if !(1..=MAX_DRONES).contains(&drones) {
        return Err(TeamError::Size(drones));
    }
    let w = &setup.world;
    let h = w.mission.h_init_m;
    let layer = |k: usize, p: Point3| Point3::new(p.x, p.y, altitude_band(setup, k, drones).0);
    if !w.mission.drones.is_empty() {
        if drones > w.mission.drones.len() {
            return Err(TeamError::TooFewStarts { asked: drones, listed: w.mission.drones.len() });
        }
        let starts: Vec<(Point3, f64)> = w
            .mission
            .drones
            .iter()
            .take(drones)
            .enumerate()
            .map(|(k, s)| (layer(k, s.position.at_height(h)), s.heading_deg.to_radians()))
            .collect();
        for (drone, (p, _)) in starts.iter().enumerate() {
            setup.start_can_leave_at(*p).map_err(|why| TeamError::Start { drone, why })?;
        }
        return Ok(starts);
    }
    let yaw = w.start.heading_deg.to_radians();
    if drones == 1 {
        return Ok(vec![(setup.start, yaw)]);
    }
    let (size, s0) = (w.map.size_m, w.start.position);
    // The nearest edge (ties: south, west, north, east): along x for south/north, y otherwise.
    let edges = [s0.y, s0.x, size - s0.y, size - s0.x];
    let nearest = (0..4).min_by(|a, b| edges[*a].total_cmp(&edges[*b])).unwrap_or(0);
    let along = if nearest % 2 == 0 { Point2::new(1.0, 0.0) } else { Point2::new(0.0, 1.0) };
    let spacing_m = 2.0 * w.mission.separation();
    let margin = setup.scene.drone_radius_m() + w.mission.clearance_m;
    let mut out = vec![(setup.start, yaw)];
    for k in 1..(8 * MAX_DRONES) {
        if out.len() == drones {
            break;
        }
        // Offsets +s, -s, +2s, -2s, ...
        let step = k.div_ceil(2) as f64 * if k % 2 == 1 { 1.0 } else { -1.0 };
        let q = Point2::new(s0.x + along.x * step * spacing_m, s0.y + along.y * step * spacing_m);
        if !(margin..=size - margin).contains(&q.x) || !(margin..=size - margin).contains(&q.y) {
            continue;
        }
        let p = layer(out.len(), q.at_height(h));
        if setup.scene.is_free(p, 0.0) && setup.start_can_leave_at(p).is_ok() {
            out.push((p, yaw));
        }
    }
    if out.len() < drones {
        return Err(TeamError::NoRoom { asked: drones, found: out.len(), spacing_m });
    }
    Ok(out)
}

/// The altitude band drone `k` of a team of `drones` searches in, `(lowest, highest)` metres:
/// the airspace from `h_init` to `h_max` cut into bands a separation apart vertically (as many
/// as fit with each band at least a separation deep; a larger team shares them in turn, drone
/// k in band k mod bands). A team of one has the whole `[h_init, h_max]`.
pub fn altitude_band(setup: &MissionSetup, k: usize, drones: usize) -> (f64, f64) {
    let m = &setup.world.mission;
    let sep = m.separation();
    let span = m.h_max_m - m.h_init_m + sep;
    let bands = drones.clamp(1, ((span / sep).floor().max(1.0) as usize).max(1));
    let depth = span / bands as f64;
    let lo = m.h_init_m + (k % bands) as f64 * depth;
    (lo, (lo + depth - sep).max(lo).min(m.h_max_m))
}

/// One planner per drone for `kind`, with the run's clock budget when `opts` sets one; drone
/// k's planner's height adjustment keeps to its altitude band ([`altitude_band`]).
pub fn team_planners(
    setup: &MissionSetup,
    kind: TeamPlannerKind,
    starts: &[(Point3, f64)],
    opts: &MissionOptions,
) -> Result<Vec<Box<dyn Planner + Send>>, TeamError> {
    let mut cfg = setup.world.planner_config();
    cfg.kind = match kind {
        TeamPlannerKind::Independent | TeamPlannerKind::Coordinated | TeamPlannerKind::DecMcts => PlannerKind::Shrinking,
        TeamPlannerKind::Greedy => PlannerKind::Greedy,
        TeamPlannerKind::Strips => PlannerKind::Lawnmower,
    };
    let build = |cfg: &sarbox_planner::PlannerConfig| match &opts.planning {
        Some(clock) => setup.planner_with_clock(cfg, clock),
        None => setup.planner_with(cfg),
    };
    let band = |k: usize| {
        let (lo, hi) = altitude_band(setup, k, starts.len());
        let mut c = cfg.clone();
        (c.height.h_init_m, c.height.h_max_m) = (lo, hi);
        c
    };
    if kind != TeamPlannerKind::Strips {
        return (0..starts.len()).map(|k| build(&band(k)).map_err(TeamError::from)).collect();
    }
    // Strips across the direction the starts spread along, handed out in start order.
    let grid = setup.grid;
    let spread = |f: fn(&Point3) -> f64| {
        let v: Vec<f64> = starts.iter().map(|(p, _)| f(p)).collect();
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max) - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let (axis, key): (StripAxis, fn(&Point3) -> f64) =
        if spread(|p| p.x) >= spread(|p| p.y) { (StripAxis::Columns, |p| p.x) } else { (StripAxis::Rows, |p| p.y) };
    let mut order: Vec<usize> = (0..starts.len()).collect();
    order.sort_by(|a, b| key(&starts[*a].0).total_cmp(&key(&starts[*b].0)).then(a.cmp(b)));
    let mut rank = vec![0; starts.len()];
    for (r, d) in order.iter().enumerate() {
        rank[*d] = r;
    }
    Ok(rank
        .iter()
        .enumerate()
        .map(|(k, r)| Box::new(StripLawnmower::in_region(band(k), strips(&grid, axis, *r, starts.len()))) as Box<dyn Planner + Send>)
        .collect())
}

/// Everything a team mission produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeamReport {
    /// World name.
    pub world: String,
    /// The team planner's name.
    pub planner: String,
    /// Master seed (drone 0's; drone k flies its child seed k).
    pub seed: u64,
    /// Drones flown.
    pub drones: usize,
    /// Why it ended.
    pub end: EndReason,
    /// Mission time at the end, seconds.
    pub duration_s: f64,
    /// The team's COP: every drone's reports into the one world model, scored against the truth.
    pub cop: CopMetrics,
    /// Each drone's own record (its distance, epochs, planning CPU, violations against the world).
    pub members: Vec<MissionReport>,
    /// The least separation refereed, metres.
    pub separation_m: f64,
    /// Stretches in which two drones were closer than the separation (a violation each).
    pub separation_breaches: Vec<SeparationBreach>,
    /// Grid cells seen by at least one drone.
    pub seen_cells: usize,
    /// Share of those seen by more than one drone (0 for a team of one).
    pub duplicated_coverage: f64,
    /// A decentralised team's link: frames sent to drones in range, and those delivered.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exchange: Option<ExchangeStats>,
}

/// What a decentralised team's link carried.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExchangeStats {
    /// Camera frames sent to another drone within range (each receiver counted; dropped ones too).
    pub frames_sent: usize,
    /// Frames that arrived (the rest were dropped or still in flight at the end).
    pub frames_delivered: usize,
}

impl TeamReport {
    /// Violations in all: every drone's against the world, and the separation breaches.
    pub fn violations(&self) -> usize {
        self.members.iter().map(|m| m.violations.len()).sum::<usize>() + self.separation_breaches.len()
    }
    /// Distance each drone flew, metres.
    pub fn distance_per_drone_m(&self) -> Vec<f64> {
        self.members.iter().map(|m| m.distance_m).collect()
    }
    /// Planner time each drone's planner spent, seconds (a measurement).
    pub fn planning_s_per_drone(&self) -> Vec<f64> {
        self.members.iter().map(MissionReport::planner_time_s).collect()
    }
    /// A hash of everything but the wall-clock measurements (same world, options and seed,
    /// same fingerprint).
    pub fn fingerprint(&self) -> u64 {
        let mut r = self.clone();
        r.members = r.members.iter().map(MissionReport::without_timing).collect();
        crate::fingerprint::fingerprint(&r)
    }
}

/// One drone's events: its report, and the cells its camera saw.
struct DroneSink {
    recorder: ReportRecorder,
    seen: Vec<bool>,
    grid_n: u16,
}

impl MissionSink for DroneSink {
    fn epoch(&mut self, e: &super::EpochRecord) {
        self.recorder.epoch(e);
    }
    fn unreachable(&mut self, t_s: f64, cell: Cell) {
        self.recorder.unreachable(t_s, cell);
    }
    fn frame(&mut self, f: &Frame<'_>) {
        for (c, p) in f.seen {
            if *p > 0.0 && c.i < self.grid_n && c.j < self.grid_n {
                self.seen[usize::from(c.j) * usize::from(self.grid_n) + usize::from(c.i)] = true;
            }
        }
        self.recorder.frame(f);
    }
    fn reports(&mut self, r: &[crate::worldmodel::ModelReport]) {
        self.recorder.reports(r);
    }
    fn violation(&mut self, v: &Violation) {
        self.recorder.violation(v);
    }
    fn scene_violation(&mut self, v: &Violation) {
        self.recorder.scene_violation(v);
    }
    fn clearance_breach(&mut self, b: &super::ClearanceBreach) {
        self.recorder.clearance_breach(b);
    }
    fn disagreement(&mut self, d: &super::Disagreement) {
        self.recorder.disagreement(d);
    }
    fn step(&mut self, m: &Mission<'_>) {
        self.recorder.step(m);
    }
    fn second(&mut self, m: &Mission<'_>) {
        self.recorder.second(m);
    }
    fn end(&mut self, m: &Mission<'_>, end: EndReason) {
        self.recorder.end(m, end);
    }
}

/// A team in flight (see the module doc); [`TeamMission::run`] flies it to the end.
pub struct TeamMission<'a> {
    setup: &'a MissionSetup,
    kind: TeamPlannerKind,
    opts: MissionOptions,
    members: Vec<Mission<'a>>,
    sinks: Vec<DroneSink>,
    /// The fused half of the sensing between two drones' turns.
    fused: Observer,
    referee: SeparationReferee,
    /// The cells of each drone's last plan (what the coordinated planner claims for it).
    plans: Vec<Vec<Cell>>,
    /// What each drone last published (Dec-MCTS-style; empty until it has planned).
    intents: Vec<Intent>,
    /// A decentralised team's link (None: one world model fuses every camera).
    exchange: Option<Exchange>,
    ended: Option<EndReason>,
}

impl<'a> TeamMission<'a> {
    /// A team taking off from `starts` (one drone each, as [`team_starts`] makes them) that
    /// plans as `kind`, ready to fly; `planner_names` are the names the drones' reports give.
    pub fn new(
        setup: &'a MissionSetup,
        opts: &MissionOptions,
        starts: &[(Point3, f64)],
        kind: TeamPlannerKind,
        planner_names: &[&str],
    ) -> Result<Self, TeamError> {
        if !(1..=MAX_DRONES).contains(&starts.len()) {
            return Err(TeamError::Size(starts.len()));
        }
        let exchange = match setup.world.mission.team_belief {
            Some(TeamBelief::Decentralised { range_m, delay_s, drop }) => {
                Some(Exchange::new(range_m, delay_s, drop, seed::rng(opts.seed, Stream::Exchange)))
            }
            Some(TeamBelief::Centralised) | None => None,
        };
        let mut members = Vec::with_capacity(starts.len());
        let mut sinks = Vec::with_capacity(starts.len());
        for (k, (p, yaw)) in starts.iter().enumerate() {
            let o = MissionOptions { seed: drone_seed(opts.seed, k), ..opts.clone() };
            // The navigator and the lawnmower fallback keep to the drone's band too (a team of
            // one: `[h_init, h_max]`, as alone).
            let band = altitude_band(setup, k, starts.len());
            let mut m = Mission::borrowed_at(setup, &o, *p, *yaw, band)?;
            if exchange.is_some() {
                // Its own world model; its frames go out over the link.
                m.observer.outbox = Some(Vec::new());
            }
            let name = planner_names.get(k).copied().unwrap_or(kind.name());
            sinks.push(DroneSink {
                recorder: ReportRecorder::new(&m, name, &o),
                seen: vec![false; setup.grid.len()],
                grid_n: setup.grid.n,
            });
            members.push(m);
        }
        Ok(Self {
            setup,
            kind,
            opts: opts.clone(),
            fused: Observer::new(setup, opts),
            referee: SeparationReferee::new(starts.len(), setup.world.mission.separation()),
            plans: vec![Vec::new(); starts.len()],
            intents: vec![Intent::default(); starts.len()],
            exchange,
            members,
            sinks,
            ended: None,
        })
    }

    /// Drones in the team.
    pub fn drones(&self) -> usize {
        self.members.len()
    }

    /// Mission time, seconds.
    pub fn time_s(&self) -> f64 {
        self.members.iter().map(Mission::time_s).fold(0.0, f64::max)
    }

    /// Each drone's position.
    pub fn positions(&self) -> Vec<Point3> {
        self.members.iter().map(Mission::position).collect()
    }

    /// The belief drone `k` plans on: its own world model's (decentralised), else the fused one.
    pub fn belief(&self, k: usize) -> &sarbox_planner::Belief {
        match (&self.exchange, self.members.get(k)) {
            (Some(_), Some(m)) => m.belief(),
            _ => &self.fused.wm.belief,
        }
    }

    /// Why the team's mission ended, once it has.
    pub fn ended(&self) -> Option<EndReason> {
        self.ended
    }

    /// Flies one simulation step of every drone (each deciding first if its epoch is due, with
    /// `planners[k]`), then referees the separation; returns the end once the mission is over.
    pub fn step(&mut self, planners: &mut [Box<dyn Planner + Send>]) -> Option<EndReason> {
        if self.ended.is_some() {
            return self.ended;
        }
        let before = self.positions();
        let mut ends = 0;
        for k in 0..self.members.len() {
            let end = if let Some(x) = self.exchange.as_mut() {
                // Decentralised: its own world model, the ground station's COP; first the
                // frames that have arrived for it.
                let t = self.members[k].time_s();
                let arrived = x.receive(k, t);
                self.members[k].observer.swap_cop(&mut self.fused);
                for f in &arrived {
                    self.members[k].observer.absorb(self.setup, t, f, &mut self.sinks[k]);
                }
                let end = self.advance_drone(k, planners[k].as_mut());
                self.members[k].observer.swap_cop(&mut self.fused);
                end
            } else {
                self.members[k].observer.swap_fused(&mut self.fused);
                let end = self.advance_drone(k, planners[k].as_mut());
                self.members[k].observer.swap_fused(&mut self.fused);
                end
            };
            ends += usize::from(end.is_some());
        }
        let after = self.positions();
        if let Some(x) = self.exchange.as_mut() {
            for (k, m) in self.members.iter_mut().enumerate() {
                let frames = m.observer.outbox.as_mut().map(std::mem::take).unwrap_or_default();
                x.send(k, frames, &after);
            }
        }
        self.referee.check(self.time_s(), &before, &after);
        if ends == self.members.len() {
            self.ended = self.members.iter().find_map(Mission::ended);
        }
        self.ended
    }

    /// Drone `k` (holding the fused sensing) advances one step, deciding on the way if asked.
    fn advance_drone(&mut self, k: usize, planner: &mut dyn Planner) -> Option<EndReason> {
        loop {
            match self.members[k].advance(&mut self.sinks[k]) {
                Advance::Flying => return None,
                Advance::Ended(end) => return Some(end),
                Advance::Decide(_) => {}
            }
            // What the drone is told of the others: the cells they visited and, coordinated,
            // the cells of their current plans not yet visited (claimed).
            let grid = &self.setup.grid;
            let mut others = vec![false; grid.len()];
            for (j, m) in self.members.iter().enumerate() {
                if j != k {
                    others.iter_mut().zip(m.visited()).for_each(|(o, v)| *o |= *v);
                }
            }
            if self.kind.claims() {
                let claimed: Vec<Cell> = (0..self.plans.len())
                    .filter(|j| *j != k)
                    .flat_map(|j| self.plans[j].iter().copied())
                    .filter(|c| !others[grid.index(*c)] && !self.members[k].visited()[grid.index(*c)])
                    .collect();
                claim(&mut others, grid, claimed);
            }
            let Advance::Decide(d) = self.members[k].advance(&mut self.sinks[k]) else {
                unreachable!("a pending decision is handed out again")
            };
            let mut visited = d.observation.visited.to_vec();
            visited.iter_mut().zip(&others).for_each(|(v, o)| *v |= *o);
            let obs = Observation { visited: &visited, ..d.observation };
            if self.kind.shares_intents() {
                let others: Vec<Intent> = (0..self.intents.len()).filter(|j| *j != k).map(|j| self.intents[j].clone()).collect();
                planner.set_team_intents(&others);
            }
            let plan = planner.plan(&obs, d.rng);
            if let Ok(p) = &plan {
                self.plans[k] = p.steps.iter().map(|s| s.cell).collect();
            }
            if self.kind.shares_intents() {
                // A failed search publishes nothing: the others stop counting on its old plan.
                self.intents[k] = planner.intent().cloned().unwrap_or_default();
            }
            // Cannot fail: the drone has just handed out a decision.
            let _ = self.members[k].submit(plan);
        }
    }

    /// Flies the team to its end with one planner per drone.
    pub fn run(&mut self, planners: &mut [Box<dyn Planner + Send>]) -> EndReason {
        loop {
            if let Some(end) = self.step(planners) {
                return end;
            }
        }
    }

    /// The team's report (call once the mission has ended).
    pub fn finish(self) -> TeamReport {
        let n = self.setup.grid.len();
        let mut count = vec![0u8; n];
        for s in &self.sinks {
            count.iter_mut().zip(&s.seen).for_each(|(c, v)| *c += u8::from(*v));
        }
        let seen_cells = count.iter().filter(|c| **c > 0).count();
        let dup = count.iter().filter(|c| **c > 1).count();
        TeamReport {
            world: self.setup.world.name.clone(),
            planner: self.kind.name().to_string(),
            seed: self.opts.seed,
            drones: self.members.len(),
            end: self.ended.unwrap_or(EndReason::TimeLimit),
            duration_s: self.time_s(),
            cop: self.fused.cop.metrics(),
            separation_m: self.referee.separation_m(),
            separation_breaches: self.referee.finish(),
            members: self.sinks.into_iter().map(|s| s.recorder.finish()).collect(),
            seen_cells,
            duplicated_coverage: if seen_cells > 0 { dup as f64 / seen_cells as f64 } else { 0.0 },
            exchange: self.exchange.as_ref().map(|x| ExchangeStats { frames_sent: x.sent(), frames_delivered: x.delivered() }),
        }
    }
}

/// The seed drone `k` of a team flies: the mission's own for drone 0, its child `k` otherwise.
pub fn drone_seed(seed: u64, k: usize) -> u64 {
    if k == 0 { seed } else { crate::seed::child_seed(seed, k as u64) }
}

impl MissionSetup {
    /// Flies a team of `team.drones` drones planning as `team.planner` (starts and planners as
    /// [`team_starts`] and [`team_planners`] make them) and returns its report.
    pub fn fly_team(&self, opts: &MissionOptions, team: &TeamOptions) -> Result<TeamReport, TeamError> {
        let starts = team_starts(self, team.drones)?;
        let mut planners = team_planners(self, team.planner, &starts, opts)?;
        let names: Vec<String> = planners.iter().map(|p| p.name().to_string()).collect();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut mission = TeamMission::new(self, opts, &starts, team.planner, &names)?;
        mission.run(&mut planners);
        Ok(mission.finish())
    }
}
