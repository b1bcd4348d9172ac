//! Soak testing: fly many random missions and count every broken invariant.
//!
//! [`soak`] flies `spec.missions` missions in parallel (rayon); mission `i` flies
//! [`random_world`]`(child_seed(spec.seed, i), spec.size)` with planner
//! `spec.planners[i % len]` and mission seed `child_seed(spec.seed, i)` ([`crate::seed`]). Results are
//! gathered in index order, so the report (except `wall_s`) is a function of the spec
//! alone, on any thread count.
//!
//! What is counted (per mission, see [`MissionCheck`]):
//! - collisions / no-fly incursions: `MissionReport::violations` of each kind, found by the
//!   referee (rapier's collision pipeline over the swept step; at most one per second); beside
//!   them the scene's end-pose cross-check (`scene_violations`) and every step on which the two
//!   judges disagree, with the mission's replay seed;
//! - panics: the mission panicked (caught with `catch_unwind`);
//! - errors: `run_world` returned `Err` (a generated world the simulator refused);
//! - stuck: the drone stayed inside a ball of [`STUCK_RADIUS_M`] for [`STUCK_WINDOW_S`] or more
//!   of mission time while the mission was not over (computed from the trajectory samples;
//!   the trajectory ends when the mission ends, so a finished mission is never stuck);
//! - nan: any non-finite value in the trajectory, epochs, detections, reports, belief
//!   snapshots, success curve, distance, duration or COP metrics;
//! - planner fallbacks: decision epochs whose `fallback` is set (the planner failed or
//!   returned an empty plan, and the lawnmower planned or the drone hovered).

use super::ExperimentError;
use super::engine::{self, Experiment, JobDone, Record};
use crate::mission::{MissionOptions, MissionReport, ViolationKind, run_world};
use crate::seed::child_seed;
use crate::world::random::{RandSize, random_world};
use sarbox_planner::geom::{Finite, distance};
use sarbox_planner::hash::Fnv;
use sarbox_planner::{PlannerKind, Point3};
use serde::{Deserialize, Serialize};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Length of the no-progress window of the stuck check, seconds of mission time.
pub const STUCK_WINDOW_S: f64 = 30.0;
/// The drone is stuck when it stays within this distance of where a window started, metres.
pub const STUCK_RADIUS_M: f64 = 1.0;

/// What a soak flies.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SoakSpec {
    /// Number of missions.
    pub missions: usize,
    /// Master seed; mission `i` uses `child_seed(seed, i)` for its world and its run.
    pub seed: u64,
    /// Planners flown in turn (mission `i` flies `planners[i % len]`); empty = all four.
    pub planners: Vec<PlannerKind>,
    /// Overrides every world's `mission.time_limit_s` when set, seconds.
    pub time_limit_s: Option<f64>,
    /// Size class of the random worlds.
    pub size: RandSize,
    /// Most examples kept per kind of problem.
    pub examples_per_kind: usize,
}

impl Default for SoakSpec {
    fn default() -> Self {
        Self {
            missions: 100,
            seed: 0,
            planners: PlannerKind::ALL.to_vec(),
            time_limit_s: None,
            size: RandSize::Small,
            examples_per_kind: 5,
        }
    }
}

impl SoakSpec {
    /// The planners actually flown (all four when `planners` is empty).
    pub fn planner_kinds(&self) -> Vec<PlannerKind> {
        if self.planners.is_empty() { PlannerKind::ALL.to_vec() } else { self.planners.clone() }
    }
    /// The world and planner of mission `i` (the world's time limit already overridden).
    pub fn mission(&self, i: usize) -> (crate::world::World, PlannerKind, u64) {
        let seed = child_seed(self.seed, i as u64);
        let mut w = random_world(seed, self.size);
        if let Some(t) = self.time_limit_s {
            w.mission.time_limit_s = t;
        }
        let kinds = self.planner_kinds();
        (w, kinds[i % kinds.len()], seed)
    }
}

/// Kinds of problem a soak counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum SoakIssue {
    /// The drone touched an obstacle.
    Collision,
    /// The drone entered an active no-fly volume.
    NoFly,
    /// The mission panicked.
    Panic,
    /// No progress for [`STUCK_WINDOW_S`].
    Stuck,
    /// A non-finite number in the results.
    Nan,
    /// The planner failed and the fallback planned.
    Fallback,
    /// The mission returned an error.
    Error,
    /// A problem that a boxed-in drone does not explain (see [`MissionCheck::explained_by_boxed_in`]).
    Unexplained,
    /// The referee (rapier, swept) and the scene's end-pose check disagree on a step.
    Disagreement,
    /// The drone left the airspace box: off the map, into the ground or above the ceiling.
    OutOfBounds,
    /// The drone flew inside the safety clearance (`mission.clearance_m`) without touching.
    ClearanceBreach,
}

/// One example of a problem, enough to reproduce it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SoakExample {
    /// What went wrong.
    pub issue: SoakIssue,
    /// Mission index in the soak.
    pub index: usize,
    /// Seed of the world (`random_world(seed, size)`) and of the run (`MissionOptions::seed`).
    pub seed: u64,
    /// World name.
    pub world: String,
    /// Planner flown.
    pub planner: PlannerKind,
    /// Details (time, place, message).
    pub detail: String,
}

/// The counts of a soak.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SoakReport {
    /// Missions flown.
    pub missions: usize,
    /// Collision violations recorded by the referee (rapier, swept steps).
    pub collisions: usize,
    /// No-fly violations recorded by the referee.
    pub no_fly_incursions: usize,
    /// Collision violations the scene's end-pose cross-check recorded.
    pub scene_collisions: usize,
    /// No-fly violations the scene's cross-check recorded.
    pub scene_no_fly_incursions: usize,
    /// Steps on which the two judges disagreed.
    pub disagreements: usize,
    /// Missions with at least one disagreement.
    pub missions_with_disagreements: usize,
    /// Airspace-box violations (off the map, below ground, above the ceiling) recorded by the referee.
    #[serde(default)]
    pub out_of_bounds: usize,
    /// Stretches flown inside the safety clearance without touching anything (referee), in all.
    #[serde(default)]
    pub clearance_breaches: usize,
    /// Missions with at least one clearance breach.
    #[serde(default)]
    pub missions_with_clearance_breaches: usize,
    /// The smallest gap to an obstacle over every breach, metres (None without a breach).
    #[serde(default)]
    pub closest_breach_m: Option<f64>,
    /// Missions that panicked.
    pub panics: usize,
    /// Missions with a no-progress window (see [`STUCK_WINDOW_S`]).
    pub stuck: usize,
    /// Missions with a non-finite value anywhere in their results.
    pub nan: usize,
    /// Decision epochs that used the fallback.
    pub planner_fallbacks: usize,
    /// Missions that returned an error.
    pub errors: usize,
    /// Missions in which the drone was boxed in at least once (no move for planner and fallback).
    pub boxed_in: usize,
    /// Missions with a problem that [`MissionCheck::explained_by_boxed_in`] does not explain.
    pub unexplained: usize,
    /// Simulated seconds flown in total.
    pub sim_seconds: f64,
    /// Decision epochs in total.
    pub epochs: usize,
    /// Missions per planner, in `PlannerKind::ALL` order: (planner, missions).
    pub per_planner: Vec<(PlannerKind, usize)>,
    /// Up to `examples_per_kind` examples of each problem, in mission order.
    pub examples: Vec<SoakExample>,
    /// Wall time of the soak, seconds (a measurement; not deterministic).
    pub wall_s: f64,
}

impl SoakReport {
    /// True when every problem count is zero.
    pub fn is_clean(&self) -> bool {
        self.collisions
            + self.no_fly_incursions
            + self.out_of_bounds
            + self.panics
            + self.stuck
            + self.nan
            + self.planner_fallbacks
            + self.errors
            == 0
    }
    /// The report with the wall-clock measurement zeroed (equal for equal specs).
    pub fn without_timing(&self) -> SoakReport {
        SoakReport { wall_s: 0.0, ..self.clone() }
    }
}

/// What one mission contributed to a soak.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MissionCheck {
    /// Collision violations (referee).
    pub collisions: usize,
    /// No-fly violations (referee).
    pub no_fly: usize,
    /// Airspace-box violations: off the map, below ground, above the ceiling (referee).
    #[serde(default)]
    pub out_of_bounds: usize,
    /// Stretches flown inside the safety clearance (referee).
    #[serde(default)]
    pub clearance_breaches: usize,
    /// The smallest gap to an obstacle over those stretches, metres.
    #[serde(default)]
    pub closest_breach_m: Option<f64>,
    /// Collision violations (scene cross-check).
    pub scene_collisions: usize,
    /// No-fly violations (scene cross-check).
    pub scene_no_fly: usize,
    /// Steps the two judges disagreed on.
    pub disagreements: usize,
    /// The first disagreement: time, positions and both verdicts.
    pub first_disagreement: Option<String>,
    /// Panic message, if it panicked.
    pub panic: Option<String>,
    /// Error message, if it returned an error.
    pub error: Option<String>,
    /// The first no-progress window found: (start time, end time, position).
    pub stuck: Option<(f64, f64, Point3)>,
    /// Where the first non-finite value was found.
    pub nan: Option<String>,
    /// Epochs with a fallback.
    pub fallbacks: usize,
    /// The first fallback: (time, reason).
    pub first_fallback: Option<(f64, String)>,
    /// First violation: (time, position, kind).
    pub first_violation: Option<String>,
    /// The first epoch where neither the planner nor the fallback found a move and the drone
    /// hovered (boxed in): (time, position).
    pub boxed_in: Option<(f64, Point3)>,
    /// Time and position of every no-fly violation.
    pub no_fly_at: Vec<(f64, Point3)>,
    /// Mission time flown, seconds.
    pub duration_s: f64,
    /// Decision epochs.
    pub epochs: usize,
}

impl MissionCheck {
    /// True when the mission shows any problem at all.
    pub fn has_problem(&self) -> bool {
        self.collisions + self.no_fly + self.out_of_bounds + self.fallbacks > 0
            || self.panic.is_some()
            || self.error.is_some()
            || self.stuck.is_some()
            || self.nan.is_some()
    }
    /// True when every problem of the mission follows from the drone being boxed in: the
    /// planner and the lawnmower fallback found no move, so the drone hovered where it was
    /// (known limitation, see `docs/determinism.md`). Then the only problems are the fallback
    /// epochs, no-fly violations at the hover point (a zone opening over the hovering drone)
    /// and a stuck window at the hover point; never a collision, panic, error or NaN.
    pub fn explained_by_boxed_in(&self) -> bool {
        let Some((t_b, p_b)) = self.boxed_in else { return false };
        let near = |p: Point3| distance(&p, &p_b) < STUCK_RADIUS_M;
        self.collisions == 0
            && self.out_of_bounds == 0
            && self.panic.is_none()
            && self.error.is_none()
            && self.nan.is_none()
            && self.no_fly_at.iter().all(|(t, p)| *t >= t_b && near(*p))
            && self.stuck.is_none_or(|(_, end, p)| end > t_b && near(p))
    }
}

/// One soak mission's outcome (an engine record).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SoakRecord {
    /// Mission index in the soak.
    pub job: usize,
    /// Seed of the world and of the run.
    pub seed: u64,
    /// World name.
    pub world: String,
    /// Planner flown.
    pub planner: PlannerKind,
    /// What the mission showed.
    pub check: MissionCheck,
}

impl Record for SoakRecord {
    fn job(&self) -> usize {
        self.job
    }
    fn fingerprint(&self) -> u64 {
        let mut h = Fnv::new();
        h.u64(self.seed);
        h.str(&format!("{:?}", self.check));
        h.finish()
    }
    fn describe(&self) -> String {
        format!("{} on {}", self.planner.name(), self.world)
    }
    fn without_timing(&self) -> Self {
        self.clone()
    }
}

impl Experiment for SoakSpec {
    type Job = ();
    type Record = SoakRecord;
    fn jobs(&self) -> Vec<()> {
        vec![(); self.missions]
    }
    fn run_job(&self, i: usize, _: &()) -> Result<SoakRecord, ExperimentError> {
        let (world, planner, seed) = self.mission(i);
        let check = check_mission(&world, planner, seed);
        Ok(SoakRecord { job: i, seed, world: world.name, planner, check })
    }
}

/// Flies the soak (parallel; deterministic except `wall_s`).
pub fn soak(spec: &SoakSpec) -> SoakReport {
    soak_stored(spec, &|_| {}, &engine::NoStore)
}

/// [`soak`], calling `progress` per finished mission and resuming from (and keeping finished
/// missions in) `store`: an interrupted soak run again with the same store flies only the
/// missions it had not finished, and its report equals the uninterrupted one (`wall_s` aside).
pub fn soak_stored(spec: &SoakSpec, progress: &(dyn Fn(&JobDone) + Sync), store: &dyn engine::JobStore) -> SoakReport {
    let t0 = std::time::Instant::now();
    // A soak job never fails: a mission's error or panic is what it counts.
    let records = engine::run_stored(spec, None, progress, store).unwrap_or_default();
    let mut r = SoakReport::from_records(spec, &records);
    r.wall_s = t0.elapsed().as_secs_f64();
    r
}

impl SoakReport {
    /// The counts of a soak's records (in mission order).
    pub fn from_records(spec: &SoakSpec, records: &[SoakRecord]) -> SoakReport {
        let mut r = SoakReport { missions: records.len(), ..SoakReport::default() };
        let mut per: Vec<(PlannerKind, usize)> = PlannerKind::ALL.iter().map(|k| (*k, 0)).collect();
        let mut n_ex = std::collections::BTreeMap::<SoakIssue, usize>::new();
        let mut example = |r: &mut SoakReport, issue, i, seed, world: &str, planner, detail: String| {
            let n = n_ex.entry(issue).or_insert(0);
            if *n < spec.examples_per_kind {
                *n += 1;
                r.examples.push(SoakExample { issue, index: i, seed, world: world.to_string(), planner, detail });
            }
        };
        for rec in records {
            let (i, seed, world, kind, c) = (rec.job, rec.seed, &rec.world, rec.planner, &rec.check);
            if let Some(p) = per.iter_mut().find(|p| p.0 == kind) {
                p.1 += 1;
            }
            r.sim_seconds += c.duration_s;
            r.boxed_in += c.boxed_in.is_some() as usize;
            if c.has_problem() && !c.explained_by_boxed_in() {
                r.unexplained += 1;
                let d = format!(
                    "collisions {}, no-fly {} (first: {:?}), fallbacks {} (first: {:?}), stuck {:?}, boxed in {:?}",
                    c.collisions, c.no_fly, c.first_violation, c.fallbacks, c.first_fallback, c.stuck, c.boxed_in
                );
                example(&mut r, SoakIssue::Unexplained, i, seed, world, kind, d);
            }
            r.epochs += c.epochs;
            r.collisions += c.collisions;
            r.no_fly_incursions += c.no_fly;
            r.out_of_bounds += c.out_of_bounds;
            if c.out_of_bounds > 0 {
                example(&mut r, SoakIssue::OutOfBounds, i, seed, world, kind, c.first_violation.clone().unwrap_or_default());
            }
            r.clearance_breaches += c.clearance_breaches;
            if c.clearance_breaches > 0 {
                r.missions_with_clearance_breaches += 1;
                let d = format!("{} stretch(es); closest {:.3} m", c.clearance_breaches, c.closest_breach_m.unwrap_or(f64::NAN));
                example(&mut r, SoakIssue::ClearanceBreach, i, seed, world, kind, d);
            }
            if let Some(m) = c.closest_breach_m {
                r.closest_breach_m = Some(r.closest_breach_m.map_or(m, |o: f64| o.min(m)));
            }
            r.scene_collisions += c.scene_collisions;
            r.scene_no_fly_incursions += c.scene_no_fly;
            r.disagreements += c.disagreements;
            if c.disagreements > 0 {
                r.missions_with_disagreements += 1;
                let d = format!("{} step(s); first: {}", c.disagreements, c.first_disagreement.clone().unwrap_or_default());
                example(&mut r, SoakIssue::Disagreement, i, seed, world, kind, d);
            }
            if c.collisions > 0 {
                example(&mut r, SoakIssue::Collision, i, seed, world, kind, c.first_violation.clone().unwrap_or_default());
            }
            if c.no_fly > 0 {
                example(&mut r, SoakIssue::NoFly, i, seed, world, kind, c.first_violation.clone().unwrap_or_default());
            }
            if let Some(p) = &c.panic {
                r.panics += 1;
                example(&mut r, SoakIssue::Panic, i, seed, world, kind, p.clone());
            }
            if let Some(e) = &c.error {
                r.errors += 1;
                example(&mut r, SoakIssue::Error, i, seed, world, kind, e.clone());
            }
            if let Some((a, b, p)) = c.stuck {
                r.stuck += 1;
                let d = format!("within {STUCK_RADIUS_M} m of ({:.1}, {:.1}, {:.1}) from t = {a:.1} s to {b:.1} s", p.x, p.y, p.z);
                example(&mut r, SoakIssue::Stuck, i, seed, world, kind, d);
            }
            if let Some(n) = &c.nan {
                r.nan += 1;
                example(&mut r, SoakIssue::Nan, i, seed, world, kind, n.clone());
            }
            if c.fallbacks > 0 {
                r.planner_fallbacks += c.fallbacks;
                let (t, why) = c.first_fallback.clone().unwrap_or_default();
                example(
                    &mut r,
                    SoakIssue::Fallback,
                    i,
                    seed,
                    world,
                    kind,
                    format!("{} epoch(s); first at t = {t:.2} s: {why}", c.fallbacks),
                );
            }
        }
        r.per_planner = per;
        r
    }
}

/// Flies one mission of `world` with planner `kind` and seed `seed`, and checks it.
pub fn check_mission(world: &crate::world::World, kind: PlannerKind, seed: u64) -> MissionCheck {
    check_flight(|| run_world(world, Some(kind), &MissionOptions { seed, ..MissionOptions::default() }))
}

/// [`check_mission`] with the referee built from `referee_world` instead of `world`: a
/// mismatch injected between the two judges, to show that the soak catches one.
pub fn check_mission_judged_by(
    world: &crate::world::World,
    referee_world: &crate::world::World,
    kind: PlannerKind,
    seed: u64,
) -> MissionCheck {
    check_flight(|| {
        let opts = MissionOptions { seed, ..MissionOptions::default() };
        let setup = crate::mission::MissionSetup::new(world)?;
        let mut planner = setup.planner(Some(kind))?;
        let mut mission = setup.start(&opts)?;
        mission.judge_with_world(referee_world).map_err(crate::mission::MissionError::from)?;
        let mut recorder = crate::mission::ReportRecorder::new(&mission, planner.name(), &opts);
        mission.run(planner.as_mut(), &mut recorder);
        Ok(recorder.finish())
    })
}

fn check_flight(fly: impl FnOnce() -> Result<MissionReport, crate::mission::MissionError>) -> MissionCheck {
    let res = catch_unwind(AssertUnwindSafe(fly));
    let mut c = MissionCheck::default();
    match res {
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "non-string panic payload".to_string());
            c.panic = Some(msg);
        }
        Ok(Err(e)) => c.error = Some(e.to_string()),
        Ok(Ok(r)) => check_report(&r, &mut c),
    }
    c
}

fn check_report(r: &MissionReport, c: &mut MissionCheck) {
    c.duration_s = r.duration_s;
    c.epochs = r.epochs.len();
    for v in &r.violations {
        match v.kind {
            ViolationKind::Collision => c.collisions += 1,
            ViolationKind::NoFly(_) => {
                c.no_fly += 1;
                c.no_fly_at.push((v.t_s, v.position));
            }
            ViolationKind::OffMap | ViolationKind::BelowGround | ViolationKind::AboveCeiling => c.out_of_bounds += 1,
        }
        if c.first_violation.is_none() {
            c.first_violation =
                Some(format!("{:?} at t = {:.2} s, ({:.2}, {:.2}, {:.2})", v.kind, v.t_s, v.position.x, v.position.y, v.position.z));
        }
    }
    for v in &r.scene_violations {
        match v.kind {
            ViolationKind::Collision => c.scene_collisions += 1,
            ViolationKind::NoFly(_) => c.scene_no_fly += 1,
            ViolationKind::OffMap | ViolationKind::BelowGround | ViolationKind::AboveCeiling => {}
        }
    }
    c.clearance_breaches = r.clearance_breaches.len();
    c.closest_breach_m = r.clearance_breaches.iter().map(|b| b.closest_m).reduce(f64::min);
    c.disagreements = r.disagreement_count;
    c.first_disagreement = r.disagreements.first().map(|d| {
        format!(
            "t = {:.2} s, ({:.2}, {:.2}, {:.2}) -> ({:.2}, {:.2}, {:.2}): referee {:?}, scene {:?}",
            d.t_s, d.from.x, d.from.y, d.from.z, d.to.x, d.to.y, d.to.z, d.referee, d.scene
        )
    });
    for e in &r.epochs {
        if let Some(why) = &e.fallback {
            c.fallbacks += 1;
            if c.first_fallback.is_none() {
                c.first_fallback = Some((e.t_s, why.to_string()));
            }
            if c.boxed_in.is_none() && e.cells.is_empty() {
                c.boxed_in = Some((e.t_s, e.position));
            }
        }
    }
    c.stuck = stuck_window(&r.trajectory.iter().map(|s| (s.t_s, s.position)).collect::<Vec<_>>(), STUCK_WINDOW_S, STUCK_RADIUS_M);
    c.nan = first_non_finite(r);
}

/// The first window of at least `window_s` during which every sample stays within `radius_m`
/// of the window's first sample: (start time, end time, start position); None when the drone
/// always made progress. Samples must be in time order.
pub fn stuck_window(samples: &[(f64, Point3)], window_s: f64, radius_m: f64) -> Option<(f64, f64, Point3)> {
    for (i, &(t0, p0)) in samples.iter().enumerate() {
        for &(t, p) in &samples[i + 1..] {
            if distance(&p, &p0) >= radius_m {
                break;
            }
            if t - t0 >= window_s {
                return Some((t0, t, p0));
            }
        }
    }
    None
}

/// Where the first non-finite number of a report is, or None when every value is finite.
pub fn first_non_finite(r: &MissionReport) -> Option<String> {
    let v3 = |p: &Point3| p.is_finite();
    let f = |x: f64| x.is_finite();
    if !f(r.duration_s) || !f(r.distance_m) {
        return Some("duration_s or distance_m".into());
    }
    if let Some(k) = r.trajectory.iter().position(|s| !(f(s.t_s) && v3(&s.position) && f(s.yaw_rad))) {
        return Some(format!("trajectory[{k}]"));
    }
    for (k, e) in r.epochs.iter().enumerate() {
        if !(f(e.t_s) && v3(&e.position) && e.waypoints.iter().all(v3)) {
            return Some(format!("epochs[{k}]"));
        }
    }
    if let Some(k) = r.detections.iter().position(|d| !(d.position_estimate.is_finite() && f(d.range_m) && f(d.time_s))) {
        return Some(format!("detections[{k}]"));
    }
    if let Some(k) = r.reports.iter().position(|m| !(m.position.is_finite() && f(m.time_s) && f(m.confidence))) {
        return Some(format!("reports[{k}]"));
    }
    for (k, (t, b)) in r.belief_snapshots.iter().enumerate() {
        if !f(*t) || !b.iter().all(|x| f(*x)) {
            return Some(format!("belief_snapshots[{k}]"));
        }
    }
    if let Some(k) = r.success_curve.iter().position(|(t, p)| !(f(*t) && f(*p))) {
        return Some(format!("success_curve[{k}]"));
    }
    let m = &r.cop;
    let opts = [m.completeness, m.completeness_time_mean, m.accuracy, m.latency_mean_s, m.latency_mean_found_s, m.found_share];
    if !f(m.location_tolerance_m) || !f(m.time_limit_s) || opts.iter().flatten().any(|x| !f(*x)) {
        return Some("cop".into());
    }
    if m.completeness_series.iter().flatten().any(|x| !f(*x)) {
        return Some("cop.completeness_series".into());
    }
    None
}
