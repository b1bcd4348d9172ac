//! COP (common operating picture) bookkeeping and the paper's COP metrics.
//!
//! A pure library module: no I/O, no clock, no randomness. The mission builds a [`Cop`]
//! from the ground truth (the targets of interest), pushes [`Report`]s as perception
//! confirms detections, may correct a report later with [`Cop::update`], and at the end
//! asks for [`Cop::metrics`]. Every result is a function of the targets, the config and
//! the calls made, in order.
//!
//! # Ground truth
//! The *targets* are the vehicles that match any [`EntityOfInterest`] (class and colour),
//! in the world file's vehicle order ([`targets_of_interest`]). A target is *in scope*
//! from `max(0, appears_at_s)` on (the paper's "target change": the mission start for a
//! static target, its appearance time for one that appears later). A target whose
//! appearance time is after the time limit is never in scope and counts nowhere.
//!
//! # Reports and corrections
//! [`Cop::report`] adds a report (class, colour, ground position, time) and returns its
//! [`ReportId`]. [`Cop::update`] corrects it: the new content replaces the old from the
//! correction's time on (the history is kept, so the COP can be evaluated at any earlier
//! time). The COP at time `t` holds, for every report made at or before `t`, its latest
//! version at or before `t`. Reports are not withdrawn; a correction may move a report
//! anywhere, including away from every target.
//!
//! # Association (which report speaks about which target)
//! At every evaluation time the live reports are matched to the in-scope targets
//! greedily by horizontal distance: all (report, target) pairs with distance <=
//! `location_tolerance_m` (default [`DEFAULT_LOCATION_TOLERANCE_M`] = 10 m, inclusive)
//! are sorted by distance, ties broken by the lower report id and then the lower target
//! index, and a pair is taken when neither side is taken yet. So each target has at most
//! one report and each report at most one target. Association uses location only; the
//! reported class and colour do not influence it. A report left without a target (a
//! false positive, a report beyond the tolerance, a report of a distractor vehicle, or a
//! second report of an already-matched target) is an incorrect report.
//!
//! # Moving targets
//! A target with a route (a moving vehicle) is where its route puts it at each time. A report
//! is judged against where the target was **when the report (or its latest correction) was
//! made**: the association distance is `|report - target.position_at(report.time_s)|`. A report
//! that was right when made stays right while the target drives on; a stale position is not
//! re-scored later (the world model re-issues a report when its track moves, which is a
//! correction with a new time).
//!
//! So "correct" for a report of a target that has moved on since means: *the picture was
//! right when it was drawn*. The report's class, colour and location matched the target at the
//! report's time stamp; it does not claim the target is still there. A COP reader at a later
//! time must read a moving target's report with its time (the target may be up to
//! `target_speed_mps x age` away by now), and completeness at time `t` counts such a report as
//! a target accounted for, not as a target whose current position is known.
//!
//! # Information elements
//! Each target has [`ELEMENTS_PER_TARGET`] = 3 elements: its class, its colour (the one
//! attribute the world schema has) and its location. With an associated report, the
//! class element is correct when the reported class equals the target's, the colour
//! element likewise, and the location element is correct by the association itself
//! (the report lies within the tolerance). Without an associated report all three are
//! missing. A report is *correct* when it is associated and its class and colour are
//! both right, i.e. all three elements of its target are correct.
//!
//! # Time resolution
//! The paper measures at 1 s resolution ([`RESOLUTION_S`]): the completeness series is
//! sampled at whole seconds, and latencies are rounded up to whole seconds. To keep
//! simulation times such as `280 * 0.05 = 14.000000000000002` on the right second, times
//! within [`TIME_EPS_S`] = 1e-9 s after a whole second count as that second (both in
//! the "at or before `t`" rule and in the rounding up).
//!
//! # Metrics
//! See [`CopMetrics`] for the exact definition of every number and the choices made.

use crate::world::{Colour, EntityOfInterest, Route, Vehicle, VehicleClass, World};
use sarbox_planner::Point2;
use sarbox_planner::geom::{Finite, distance};
use serde::{Deserialize, Serialize};

/// Default location tolerance: a report within 10 m of a target can be associated with it.
pub const DEFAULT_LOCATION_TOLERANCE_M: f64 = 10.0;

/// Information elements per target: class, colour, location.
pub const ELEMENTS_PER_TARGET: usize = 3;

/// Time resolution of the COP metrics (the paper's 1 s).
pub const RESOLUTION_S: f64 = 1.0;

/// Slack that absorbs floating-point drift of simulation times (see the module doc).
pub const TIME_EPS_S: f64 = 1e-9;

/// Rounds a non-negative duration up to whole seconds, with [`TIME_EPS_S`] slack.
fn ceil_s(d: f64) -> f64 {
    ((d - TIME_EPS_S) / RESOLUTION_S).ceil().max(0.0) * RESOLUTION_S
}

/// What can go wrong when building or feeding a COP.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CopError {
    /// A config value is out of range.
    #[error("COP config: {0}")]
    BadConfig(String),
    /// A target has a non-finite position or appearance time.
    #[error("COP target {index}: position and appearance time must be finite")]
    BadTarget {
        /// Index of the target in the list given.
        index: usize,
    },
    /// A report has a non-finite or negative time, or a non-finite position.
    #[error("COP report at t = {time_s} s: the time must be finite and >= 0 and the position finite")]
    BadReport {
        /// The report's time, seconds.
        time_s: f64,
    },
    /// A report or correction comes after the mission time limit.
    #[error("COP report at t = {time_s} s is after the time limit of {limit_s} s")]
    AfterTimeLimit {
        /// The report's time, seconds.
        time_s: f64,
        /// The time limit, seconds.
        limit_s: f64,
    },
    /// A correction names a report that does not exist.
    #[error("COP has no report with id {0}")]
    UnknownReport(usize),
    /// A correction is earlier than the latest version of the report it corrects.
    #[error("correction of COP report {id} at t = {time_s} s is earlier than its latest version at t = {last_s} s")]
    OutOfOrder {
        /// The report corrected.
        id: usize,
        /// The correction's time, seconds.
        time_s: f64,
        /// Time of the report's latest version, seconds.
        last_s: f64,
    },
}

/// Settings of the COP evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CopConfig {
    /// A report within this horizontal distance of a target may be associated with it, metres (inclusive).
    pub location_tolerance_m: f64,
    /// Mission time limit, seconds: the horizon of every metric and the latency penalty's end.
    pub time_limit_s: f64,
}

impl Default for CopConfig {
    fn default() -> Self {
        Self { location_tolerance_m: DEFAULT_LOCATION_TOLERANCE_M, time_limit_s: 300.0 }
    }
}

impl CopConfig {
    /// The default tolerance with the given time limit.
    pub fn new(time_limit_s: f64) -> Self {
        Self { time_limit_s, ..Self::default() }
    }
    /// Checks that the tolerance is finite and >= 0 and the time limit finite and > 0.
    pub fn validate(&self) -> Result<(), CopError> {
        if !(self.location_tolerance_m.is_finite() && self.location_tolerance_m >= 0.0) {
            return Err(CopError::BadConfig(format!("location_tolerance_m = {} must be finite and >= 0", self.location_tolerance_m)));
        }
        if !(self.time_limit_s.is_finite() && self.time_limit_s > 0.0) {
            return Err(CopError::BadConfig(format!("time_limit_s = {} must be finite and > 0", self.time_limit_s)));
        }
        Ok(())
    }
}

/// One ground-truth target of interest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Index of the vehicle in the world's vehicle list (None for hand-made targets).
    pub vehicle: Option<usize>,
    /// True body type.
    pub class: VehicleClass,
    /// True colour.
    pub colour: Colour,
    /// True ground position, metres (at the mission start for a moving target).
    pub position: Point2,
    /// The route of a moving target (None = it stays at `position`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub route: Option<Route>,
    /// Mission time at which the target appears, seconds.
    pub appears_at_s: f64,
}

impl Target {
    /// A hand-made target present from the mission start.
    pub fn new(class: VehicleClass, colour: Colour, position: Point2) -> Self {
        Self { vehicle: None, class, colour, position, appears_at_s: 0.0, route: None }
    }
    /// The same target appearing at `t_s` instead.
    pub fn appearing_at(self, t_s: f64) -> Self {
        Self { appears_at_s: t_s, ..self }
    }
    /// The target for vehicle number `index` of a world.
    pub fn from_vehicle(index: usize, v: &Vehicle) -> Self {
        Self {
            vehicle: Some(index),
            class: v.class,
            colour: v.colour,
            position: v.position,
            appears_at_s: v.appears_at_s,
            route: v.route.clone(),
        }
    }
    /// Where the target is at mission time `t_s` (its route's position, or `position`).
    pub fn position_at(&self, t_s: f64) -> Point2 {
        self.route.as_ref().map_or(self.position, |r| r.position_at(self.position, t_s))
    }
    /// When the target comes into scope: max(0, appears_at_s).
    pub fn scope_start_s(&self) -> f64 {
        self.appears_at_s.max(0.0)
    }
    /// True when the target is in scope at mission time `t_s`.
    pub fn in_scope_at(&self, t_s: f64) -> bool {
        self.scope_start_s() <= t_s + TIME_EPS_S
    }
}

/// The targets of interest among `vehicles`: those matching any entry of `interest`, in vehicle order.
pub fn targets_of_interest(vehicles: &[Vehicle], interest: &[EntityOfInterest]) -> Vec<Target> {
    vehicles.iter().enumerate().filter(|(_, v)| interest.iter().any(|e| e.matches(v))).map(|(i, v)| Target::from_vehicle(i, v)).collect()
}

/// A COP report: what the mission claims about one target, from `time_s` on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Mission time of the report (or of the correction), seconds.
    pub time_s: f64,
    /// Reported body type.
    pub class: VehicleClass,
    /// Reported colour.
    pub colour: Colour,
    /// Reported ground position, metres.
    pub position: Point2,
}

/// Identifies a report across its corrections (ids count up from 0 in push order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ReportId(pub usize);

/// How one target stands in the COP at some time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetStatus {
    /// Index of the target in [`Cop::targets`].
    pub target: usize,
    /// True when the target is in scope (has appeared).
    pub in_scope: bool,
    /// The report associated with it, if any.
    pub report: Option<ReportId>,
    /// Class element correct.
    pub class_ok: bool,
    /// Colour element correct.
    pub colour_ok: bool,
    /// Location element correct (a report is associated within the tolerance).
    pub located: bool,
}

impl TargetStatus {
    /// Number of its information elements correctly reflected (0..=3).
    pub fn elements_ok(&self) -> usize {
        usize::from(self.class_ok) + usize::from(self.colour_ok) + usize::from(self.located)
    }
    /// True when all three elements are correct (the target is correctly reported).
    pub fn correct(&self) -> bool {
        self.elements_ok() == ELEMENTS_PER_TARGET
    }
}

/// How one live report stands in the COP at some time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportStatus {
    /// The report.
    pub id: ReportId,
    /// The target it is associated with, if any.
    pub target: Option<usize>,
    /// True when associated with class and colour right.
    pub correct: bool,
}

/// The evaluated COP at one time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CopState {
    /// Evaluation time, seconds.
    pub time_s: f64,
    /// Every target (in scope or not), in target order.
    pub targets: Vec<TargetStatus>,
    /// Every live report (made at or before the time), in id order.
    pub reports: Vec<ReportStatus>,
}

impl CopState {
    /// Number of targets in scope.
    pub fn in_scope(&self) -> usize {
        self.targets.iter().filter(|t| t.in_scope).count()
    }
    /// Correct information elements of in-scope targets.
    pub fn elements_ok(&self) -> usize {
        self.targets.iter().filter(|t| t.in_scope).map(TargetStatus::elements_ok).sum()
    }
    /// Completeness: correct elements / (3 x in-scope targets); None when no target is in scope.
    pub fn completeness(&self) -> Option<f64> {
        let n = self.in_scope();
        (n > 0).then(|| self.elements_ok() as f64 / (ELEMENTS_PER_TARGET * n) as f64)
    }
    /// Number of correct live reports.
    pub fn reports_correct(&self) -> usize {
        self.reports.iter().filter(|r| r.correct).count()
    }
    /// Accuracy: correct live reports / live reports; None when there are no reports.
    pub fn accuracy(&self) -> Option<f64> {
        let n = self.reports.len();
        (n > 0).then(|| self.reports_correct() as f64 / n as f64)
    }
}

/// Per-target outcome of a trial.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetOutcome {
    /// Index of the target in [`Cop::targets`].
    pub target: usize,
    /// Index of its vehicle in the world, if known.
    pub vehicle: Option<usize>,
    /// When it came into scope, seconds.
    pub scope_start_s: f64,
    /// Exact mission time of its first correct report (None = never within the limit).
    pub first_correct_s: Option<f64>,
    /// Latency, whole seconds: ceil(first_correct_s - scope_start_s), or the penalty ceil(time_limit_s - scope_start_s).
    pub latency_s: f64,
    /// True when `latency_s` is the never-reported penalty.
    pub penalised: bool,
}

/// The COP metrics of one trial (all plain values; `None` = undefined, never a stand-in 0 or 1).
///
/// Horizon: every metric covers the trial window `[0, time_limit_s]`. A mission that ends
/// early (e.g. all targets reported) leaves its COP as it is for the rest of the window, so
/// planners are compared over the same window whatever their end time.
///
/// Only targets in scope by the time limit count ("targets" below).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CopMetrics {
    /// Location tolerance used for association, metres.
    pub location_tolerance_m: f64,
    /// The trial window's end (mission time limit), seconds.
    pub time_limit_s: f64,
    /// Targets in scope by the time limit.
    pub targets: usize,
    /// Their information elements, 3 per target.
    pub elements: usize,
    /// Correct elements in the final COP (at the time limit).
    pub elements_correct: usize,
    /// HEADLINE COP completeness: correct elements / elements in the final COP, at the time limit
    /// (None without targets).
    pub completeness: Option<f64>,
    /// Time-average of the running completeness: the mean of the defined samples of
    /// `completeness_series` (None when no sample is defined).
    pub completeness_time_mean: Option<f64>,
    /// Running completeness sampled at 1 s: entry k is the completeness of the COP at t = k s,
    /// k = 0..=floor(time_limit_s), over the targets in scope at that time (None while none is).
    pub completeness_series: Vec<Option<f64>>,
    /// Reports in the final COP (each report counted once, in its latest version; corrections are not extra reports).
    pub reports: usize,
    /// Of those, correct: associated with a target, class and colour right.
    pub reports_correct: usize,
    /// Corrections applied ([`Cop::update`] calls).
    pub corrections: usize,
    /// COP accuracy: reports_correct / reports in the final COP (None with no reports).
    pub accuracy: Option<f64>,
    /// COP reporting latency: mean over targets of `latency_s`, never-reported targets at their
    /// penalty ceil(time_limit_s - scope_start_s) (None without targets).
    pub latency_mean_s: Option<f64>,
    /// Mean latency over the targets that were correctly reported only (None when none was).
    pub latency_mean_found_s: Option<f64>,
    /// Targets never correctly reported within the limit (shown beside the mean latency).
    pub never_reported: usize,
    /// Targets correctly reported at least once within the limit.
    pub found: usize,
    /// found / targets (None without targets).
    pub found_share: Option<f64>,
    /// Mission time by which every target had had its first correct report, rounded up to whole
    /// seconds (None when some target never had one, or there are no targets).
    pub time_to_find_all_s: Option<f64>,
    /// Per-target outcomes, in target order (targets in scope by the limit only).
    pub per_target: Vec<TargetOutcome>,
}

/// The COP of one trial: ground truth, reports with their corrections, and the evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cop {
    config: CopConfig,
    targets: Vec<Target>,
    /// Versions of every report (index = report id), times non-decreasing.
    reports: Vec<Vec<Report>>,
    corrections: usize,
}

impl Cop {
    /// A COP over the given ground-truth targets (checks the config and the targets).
    pub fn new(targets: Vec<Target>, config: CopConfig) -> Result<Self, CopError> {
        config.validate()?;
        if let Some(index) = targets.iter().position(|t| !(t.position.is_finite() && t.appears_at_s.is_finite())) {
            return Err(CopError::BadTarget { index });
        }
        Ok(Self { config, targets, reports: Vec::new(), corrections: 0 })
    }

    /// A COP for a world: its targets of interest, its time limit, the default tolerance.
    pub fn for_world(world: &World) -> Result<Self, CopError> {
        Self::new(targets_of_interest(&world.vehicles, &world.interest), CopConfig::new(world.mission.time_limit_s))
    }

    /// The config.
    pub fn config(&self) -> &CopConfig {
        &self.config
    }

    /// The ground-truth targets, in order.
    pub fn targets(&self) -> &[Target] {
        &self.targets
    }

    /// Number of reports pushed (not counting corrections).
    pub fn len(&self) -> usize {
        self.reports.len()
    }

    /// True when no report has been pushed.
    pub fn is_empty(&self) -> bool {
        self.reports.is_empty()
    }

    /// Number of corrections applied.
    pub fn corrections(&self) -> usize {
        self.corrections
    }

    fn check(&self, r: &Report) -> Result<(), CopError> {
        if !(r.time_s.is_finite() && r.time_s >= 0.0 && r.position.is_finite()) {
            return Err(CopError::BadReport { time_s: r.time_s });
        }
        if r.time_s > self.config.time_limit_s + TIME_EPS_S {
            return Err(CopError::AfterTimeLimit { time_s: r.time_s, limit_s: self.config.time_limit_s });
        }
        Ok(())
    }

    /// Adds a report; it is in the COP from `r.time_s` on.
    pub fn report(&mut self, r: Report) -> Result<ReportId, CopError> {
        self.check(&r)?;
        self.reports.push(vec![r]);
        Ok(ReportId(self.reports.len() - 1))
    }

    /// Corrects report `id`: `new` replaces it from `new.time_s` on (not earlier than its latest version).
    pub fn update(&mut self, id: ReportId, new: Report) -> Result<(), CopError> {
        self.check(&new)?;
        let versions = self.reports.get_mut(id.0).ok_or(CopError::UnknownReport(id.0))?;
        let last_s = versions.last().map_or(0.0, |v| v.time_s);
        if new.time_s < last_s {
            return Err(CopError::OutOfOrder { id: id.0, time_s: new.time_s, last_s });
        }
        versions.push(new);
        self.corrections += 1;
        Ok(())
    }

    /// All versions of report `id`, oldest first.
    pub fn history(&self, id: ReportId) -> Option<&[Report]> {
        self.reports.get(id.0).map(Vec::as_slice)
    }

    /// The version of report `id` in the COP at time `t_s` (None if unknown or not yet made).
    pub fn current(&self, id: ReportId, t_s: f64) -> Option<&Report> {
        self.reports.get(id.0)?.iter().rev().find(|v| v.time_s <= t_s + TIME_EPS_S)
    }

    /// The latest version of every report, in id order (the COP as it stands after all calls).
    pub fn latest(&self) -> Vec<(ReportId, Report)> {
        self.reports.iter().enumerate().filter_map(|(i, v)| v.last().map(|r| (ReportId(i), *r))).collect()
    }

    /// Evaluates the COP at mission time `t_s`: association, element status, report correctness.
    pub fn state_at(&self, t_s: f64) -> CopState {
        let live: Vec<(ReportId, &Report)> =
            (0..self.reports.len()).filter_map(|i| self.current(ReportId(i), t_s).map(|r| (ReportId(i), r))).collect();
        let tol = self.config.location_tolerance_m;
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (li, (_, r)) in live.iter().enumerate() {
            for (ti, t) in self.targets.iter().enumerate() {
                if !t.in_scope_at(t_s) {
                    continue;
                }
                // A report is scored against where the target was when the report was made.
                let d = distance(&r.position, &t.position_at(r.time_s));
                if d <= tol {
                    pairs.push((d, li, ti));
                }
            }
        }
        // live is in id order, so comparing live indices compares report ids.
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut report_target: Vec<Option<usize>> = vec![None; live.len()];
        let mut target_report: Vec<Option<usize>> = vec![None; self.targets.len()];
        for (_, li, ti) in pairs {
            if report_target[li].is_none() && target_report[ti].is_none() {
                report_target[li] = Some(ti);
                target_report[ti] = Some(li);
            }
        }
        let targets = self
            .targets
            .iter()
            .enumerate()
            .map(|(ti, t)| match target_report[ti] {
                Some(li) => {
                    let r = live[li].1;
                    TargetStatus {
                        target: ti,
                        in_scope: true,
                        report: Some(live[li].0),
                        class_ok: r.class == t.class,
                        colour_ok: r.colour == t.colour,
                        located: true,
                    }
                }
                None => TargetStatus {
                    target: ti,
                    in_scope: t.in_scope_at(t_s),
                    report: None,
                    class_ok: false,
                    colour_ok: false,
                    located: false,
                },
            })
            .collect::<Vec<_>>();
        let reports = live
            .iter()
            .enumerate()
            .map(|(li, (id, _))| ReportStatus {
                id: *id,
                target: report_target[li],
                correct: report_target[li].is_some_and(|ti| targets[ti].correct()),
            })
            .collect();
        CopState { time_s: t_s, targets, reports }
    }

    /// The trial's COP metrics over `[0, time_limit_s]` (see [`CopMetrics`] for the definitions).
    pub fn metrics(&self) -> CopMetrics {
        let limit = self.config.time_limit_s;
        let counted: Vec<usize> = (0..self.targets.len()).filter(|&i| self.targets[i].in_scope_at(limit)).collect();

        // The COP changes only at report/correction times and scope starts: evaluate there.
        let mut events: Vec<f64> = vec![0.0];
        events.extend(self.reports.iter().flatten().map(|r| r.time_s));
        events.extend(counted.iter().map(|&i| self.targets[i].scope_start_s()));
        events.retain(|&t| t <= limit + TIME_EPS_S);
        events.sort_by(f64::total_cmp);
        events.dedup();
        let mut first_correct: Vec<Option<f64>> = vec![None; self.targets.len()];
        for &e in &events {
            let st = self.state_at(e);
            for ts in st.targets.iter().filter(|ts| ts.correct()) {
                first_correct[ts.target].get_or_insert(e);
            }
        }

        let per_target: Vec<TargetOutcome> = counted
            .iter()
            .map(|&i| {
                let t = &self.targets[i];
                let s = t.scope_start_s();
                let fc = first_correct[i];
                TargetOutcome {
                    target: i,
                    vehicle: t.vehicle,
                    scope_start_s: s,
                    first_correct_s: fc,
                    latency_s: ceil_s(fc.unwrap_or(limit) - s),
                    penalised: fc.is_none(),
                }
            })
            .collect();

        let n = counted.len();
        let found = per_target.iter().filter(|o| !o.penalised).count();
        let mean_of = |xs: Vec<f64>| (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64);
        let latency_mean_s = mean_of(per_target.iter().map(|o| o.latency_s).collect());
        let latency_mean_found_s = mean_of(per_target.iter().filter(|o| !o.penalised).map(|o| o.latency_s).collect());
        let time_to_find_all_s =
            if n > 0 && found == n { per_target.iter().filter_map(|o| o.first_correct_s).max_by(f64::total_cmp).map(ceil_s) } else { None };

        let samples = ((limit + TIME_EPS_S) / RESOLUTION_S).floor() as usize;
        let completeness_series: Vec<Option<f64>> = (0..=samples).map(|k| self.state_at(k as f64 * RESOLUTION_S).completeness()).collect();
        let completeness_time_mean = mean_of(completeness_series.iter().flatten().copied().collect());

        let fin = self.state_at(limit);
        CopMetrics {
            location_tolerance_m: self.config.location_tolerance_m,
            time_limit_s: limit,
            targets: n,
            elements: ELEMENTS_PER_TARGET * n,
            elements_correct: fin.elements_ok(),
            completeness: fin.completeness(),
            completeness_time_mean,
            completeness_series,
            reports: fin.reports.len(),
            reports_correct: fin.reports_correct(),
            corrections: self.corrections,
            accuracy: fin.accuracy(),
            latency_mean_s,
            latency_mean_found_s,
            never_reported: n - found,
            found,
            found_share: (n > 0).then(|| found as f64 / n as f64),
            time_to_find_all_s,
            per_target,
        }
    }
}
