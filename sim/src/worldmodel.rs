//! The probabilistic world model: the Bayesian belief update on the planning grid and the
//! tracks that turn noisy detections into COP reports.
//!
//! Each camera frame ([`WorldModel::update`]) runs these steps in order, one function each:
//! 0. *predict* (moving targets only): the belief spreads at `target_speed_mps` over the time
//!    since the last frame ([`WorldModel::predict`]);
//! 1. *associate*: every detection, whatever class and colour it shows, joins the nearest
//!    track within `assoc_radius_m` (widened for moving targets) or starts a new one. A
//!    track's existence log-odds grows with the first hit of each frame; every look votes for
//!    its appearance;
//! 2. *observe cells*: every cell whose ground the camera sees, and where no detection of
//!    interest fell, gets the "searched, nothing found" update `b' = b (1 - pd) / (1 - pd b)`
//!    with the frame's detection probability for that cell; every detection that *looks like*
//!    an entity of interest raises its cell with `b' = b pd / (b pd + (1 - b) pfa)`, where
//!    `pfa` is the chance that this cell shows such a detection without a target (false
//!    positives spread over the seen cells plus confusion of a distractor into the class and
//!    colour of interest);
//! 3. *decay missed tracks*: a track whose place is in view and that was missed this frame
//!    loses existence evidence;
//! 4. *report*: a track's appearance posterior is Bayes over all class x colour combinations
//!    given every look (each look is right with probability (1 - class_confusion)(1 -
//!    colour_confusion), otherwise uniformly one of the wrong ones), so a red SUV seen as a
//!    "red sedan" once and as an SUV ten times is not reported. The track's probability of
//!    being a target of interest is P(exists) x P(appearance is of interest); at
//!    `report_threshold` it becomes a COP report once seen in `min_frames` frames (the most
//!    probable interest appearance, the mean position); a reported track whose appearance or
//!    position changes re-issues (corrects) its report.
//!
//! The steps must keep their order of floating-point operations: missions are compared bit
//! for bit (`tests/golden.rs` hashes them), and a reordered sum changes them.
//!
//! A reported track's cell is set to 0 in the belief: that target is found, and the
//! planner looks for the rest. Its later detections are explained by it: they join its track
//! but raise no cell (otherwise a look that falls across a cell edge would mark the next cell
//! occupied at ~1, and the planner would circle the found target for the rest of the mission).
//! A new track that drifts within `assoc_radius_m` of a reported one is the same target seen
//! twice (`Track::duplicate_of`): it is never reported, so one target is not counted twice
//! and the mission does not end with a target still unfound.

pub mod exchange;
pub mod motion;

use crate::sensing::perception::Detection;
use crate::world::{Colour, EntityOfInterest, VehicleClass};
use sarbox_planner::geom::distance;
use sarbox_planner::{Belief, Cell, Grid, Point2};
use serde::{Deserialize, Serialize};

/// One COP report as the world model issues it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelReport {
    /// Track id; a later report with the same id corrects the earlier one.
    pub track: usize,
    /// Mission time of the report, seconds.
    pub time_s: f64,
    /// Reported class.
    pub class: VehicleClass,
    /// Reported colour.
    pub colour: Colour,
    /// Reported location, metres.
    pub position: Point2,
    /// The track's existence posterior when reported.
    pub confidence: f64,
}

/// A hypothesis that a vehicle of interest stands near `position`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Running mean of associated detection positions.
    pub position: Point2,
    /// Detections associated so far.
    pub hits: u32,
    /// Frames in which the track was detected at least once.
    pub frames_hit: u32,
    /// Existence log-odds.
    pub log_odds: f64,
    /// Looks per (class, colour) as perceived, in first-seen order.
    pub votes: Vec<((VehicleClass, Colour), u32)>,
    /// Probability that the track is a target of interest, after the last update.
    pub p_interest: f64,
    /// The last report issued for this track, if any: (class, colour, position).
    pub reported: Option<(VehicleClass, Colour, Point2)>,
    /// Mission time of the track's last detection, seconds.
    #[serde(default)]
    pub last_seen_s: f64,
    /// The reported track this one turned out to duplicate (it is never reported itself).
    #[serde(default)]
    pub duplicate_of: Option<usize>,
}

impl Track {
    /// True when the track's target is found: reported, or a duplicate of a reported track.
    pub fn is_found(&self) -> bool {
        self.reported.is_some() || self.duplicate_of.is_some()
    }
    /// Existence probability.
    pub fn probability(&self) -> f64 {
        1.0 / (1.0 + (-self.log_odds).exp())
    }
    /// Posterior over true appearances given the looks: (appearance, probability), in
    /// `VehicleClass::ALL` x `Colour::ALL` order.
    pub fn appearance_posterior(&self, class_confusion: f64, colour_confusion: f64) -> Vec<((VehicleClass, Colour), f64)> {
        let nc = VehicleClass::ALL.len() as f64;
        let ncol = Colour::ALL.len() as f64;
        let p_class = |seen: VehicleClass, truth: VehicleClass| {
            if seen == truth { 1.0 - class_confusion } else { class_confusion / (nc - 1.0) }
        };
        let p_col = |seen: Colour, truth: Colour| {
            if seen == truth { 1.0 - colour_confusion } else { colour_confusion / (ncol - 1.0) }
        };
        let mut out = Vec::with_capacity(VehicleClass::ALL.len() * Colour::ALL.len());
        for c in VehicleClass::ALL {
            for col in Colour::ALL {
                // Log-likelihood, floored so perfect perception (confusion 0) stays finite.
                let ll: f64 =
                    self.votes.iter().map(|((sc, scol), n)| *n as f64 * (p_class(*sc, c) * p_col(*scol, col)).max(1e-12).ln()).sum();
                out.push(((c, col), ll));
            }
        }
        let m = out.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
        let z: f64 = out.iter().map(|x| (x.1 - m).exp()).sum();
        out.iter_mut().for_each(|x| x.1 = (x.1 - m).exp() / z);
        out
    }
}

/// Settings of the world model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldModelConfig {
    /// Detections closer than this to a track join it, metres.
    pub assoc_radius_m: f64,
    /// Existence posterior at which a track is reported.
    pub report_threshold: f64,
    /// Prior existence probability of a new track.
    pub track_prior: f64,
    /// A reported track whose mean moves more than this re-issues its report, metres.
    pub correction_distance_m: f64,
    /// Frames with a detection a track needs before it may be reported (M-of-N confirmation:
    /// a lone false positive is never reported on its own).
    pub min_frames: u32,
    /// How fast a target may move, m/s (the world's `mission.target_speed_mps`): between frames
    /// the prediction step spreads the belief at this speed, and tracks follow their latest
    /// detections. 0 = static targets: no prediction step, tracks average every detection.
    pub target_speed_mps: f64,
}

impl Default for WorldModelConfig {
    fn default() -> Self {
        Self {
            assoc_radius_m: 6.0,
            report_threshold: 0.8,
            track_prior: 0.05,
            correction_distance_m: 3.0,
            min_frames: 2,
            target_speed_mps: 0.0,
        }
    }
}

/// Least weight of a new detection in a moving target's track position.
pub const MOVING_TRACK_GAIN: f64 = 0.5;

/// Seconds of driving (least, most) the association gate of a moving target's track allows
/// beyond `assoc_radius_m`: at least the lag of a track that follows its detections, at most a
/// few seconds, so a track lost for minutes is not dragged onto another vehicle far away.
pub const MOVING_GATE_S: (f64, f64) = (2.0, 4.0);

/// The belief grid plus the detection tracks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldModel {
    /// The belief the planner sees.
    pub belief: Belief,
    /// Tracks of candidate targets.
    pub tracks: Vec<Track>,
    interest: Vec<EntityOfInterest>,
    cfg: WorldModelConfig,
    /// Per cell: probability that every frame so far missed a target standing there
    /// (for the probability-of-success curve).
    miss: Vec<f64>,
    prior_norm: Vec<f64>,
    /// Time of the last frame, for the prediction step.
    #[serde(default)]
    last_frame_s: Option<f64>,
    /// The motion model of the prediction step when it is not diffusion (see [`motion`]).
    #[serde(skip)]
    walk: Option<motion::PersistentWalk>,
}

/// Per-frame detection statistics the model needs from the perception model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameNoise {
    /// Expected false detections per frame.
    pub false_positives_per_frame: f64,
    /// Probability that a detection reports the wrong class.
    pub class_confusion: f64,
    /// Probability that a detection reports the wrong colour.
    pub colour_confusion: f64,
}

impl WorldModel {
    /// A world model starting from the prior belief.
    pub fn new(prior: Belief, interest: Vec<EntityOfInterest>, cfg: WorldModelConfig) -> Self {
        let n = prior.values().len();
        let prior_norm = prior.normalized();
        Self { belief: prior, tracks: Vec::new(), interest, cfg, miss: vec![1.0; n], prior_norm, last_frame_s: None, walk: None }
    }

    /// This model with its prediction step moving the belief by a persistent walk on `graph`
    /// ([`motion::PersistentWalk`]) at `target_speed_mps` instead of diffusing it.
    pub fn with_walk(mut self, graph: motion::CellGraph, stay_put: f64) -> Self {
        self.walk = Some(motion::PersistentWalk::new(graph, self.cfg.target_speed_mps, stay_put));
        self
    }

    /// The persistent walk of the prediction step, if the model has one.
    pub fn walk(&self) -> Option<&motion::PersistentWalk> {
        self.walk.as_ref()
    }

    /// True when a perceived class and colour match an entity of interest.
    pub fn looks_like_interest(&self, class: VehicleClass, colour: Colour) -> bool {
        self.interest.iter().any(|e| e.class == class && e.colour == colour)
    }

    /// Probability of success so far: prior mass weighted by the chance it was detected,
    /// `sum_i P0_i (1 - prod_frames (1 - pd_i))`.
    pub fn probability_of_success(&self) -> f64 {
        self.prior_norm.iter().zip(&self.miss).map(|(p, m)| p * (1.0 - m)).sum()
    }

    /// The prediction step for moving targets. With a walk ([`WorldModel::with_walk`]) the
    /// belief moves by it (see [`motion`]); otherwise, diffusion: over `dt_s` seconds a share
    /// `min(1, v dt / L)` of each cell's occupancy flows out, a quarter to each of its four
    /// neighbours (inside the map), with `v` = `target_speed_mps` and `L` the cell size: the
    /// expected share of targets that cross into a neighbouring cell. A first-order (diffusion)
    /// model of a target moving in an unknown direction; every value stays in [0, 1].
    pub fn predict(&mut self, dt_s: f64) {
        if let Some(walk) = &mut self.walk {
            let mut values = self.belief.values().to_vec();
            if walk.advance(&mut values, dt_s) {
                let grid = *self.belief.grid();
                for c in grid.cells() {
                    self.belief.set(c, values[grid.index(c)]);
                }
            }
            return;
        }
        let grid = *self.belief.grid();
        let out = (self.cfg.target_speed_mps * dt_s / grid.cell_size()).clamp(0.0, 1.0);
        if out.is_nan() || out <= 0.0 {
            return;
        }
        let old = self.belief.values().to_vec();
        for c in grid.cells() {
            let k = grid.index(c);
            let mut inflow = 0.0;
            let mut neighbours = 0;
            for m in sarbox_planner::Move::ALL {
                if let Some(n) = grid.step(c, m) {
                    inflow += old[grid.index(n)];
                    neighbours += 1;
                }
            }
            // Flow out only across the edges that lead somewhere; flow in from each neighbour.
            let p = old[k] * (1.0 - out * neighbours as f64 / 4.0) + out / 4.0 * inflow;
            self.belief.set(c, p.clamp(0.0, 1.0));
        }
    }

    /// Folds one camera frame in; returns the reports (new or corrected) it produced.
    ///
    /// `seen` lists the cells whose ground was seen with their detection probability. The
    /// steps of the module doc run in order: predict (moving targets), associate, observe
    /// cells, decay missed tracks, report.
    pub fn update(&mut self, time_s: f64, seen: &[(Cell, f64)], detections: &[Detection], noise: FrameNoise) -> Vec<ModelReport> {
        self.predict_since_last_frame(time_s);
        let frame = Frame::new(time_s, seen, *self.belief.grid(), noise);
        let assoc = self.associate(&frame, detections);
        self.observe_cells(&frame, detections, &assoc.explained);
        self.decay_missed_tracks(&frame, &assoc.touched);
        self.report(&frame, &assoc.touched)
    }

    /// Step 0: with a target speed, the prediction step ([`WorldModel::predict`]) over the
    /// time since the last frame (none before the first frame).
    fn predict_since_last_frame(&mut self, time_s: f64) {
        if let Some(last) = self.last_frame_s
            && self.cfg.target_speed_mps > 0.0
        {
            self.predict(time_s - last);
        }
        self.last_frame_s = Some(time_s);
    }

    /// Step 1: every detection, whatever its appearance, joins the nearest track inside the
    /// association gate or starts a new one; existence log-odds and appearance votes grow.
    fn associate(&mut self, f: &Frame<'_>, detections: &[Detection]) -> Association {
        let mut touched = vec![false; self.tracks.len()];
        let mut explained = vec![false; detections.len()];
        for (di, d) in detections.iter().enumerate() {
            let pd = detection_pd(f.seen, f.grid.cell_of(d.position_estimate));
            let llr = (pd / f.pfa_any).ln();
            match self.nearest_track(f.time_s, d.position_estimate) {
                Some(k) => {
                    // A detection on a found target is explained by it: it must not raise the
                    // belief where it falls, or the found target would keep a cell next to its
                    // own at ~1 and draw the planner back for the rest of the mission.
                    explained[di] = self.tracks[k].is_found();
                    self.join_track(k, d, f.time_s, llr, !touched[k]);
                    touched[k] = true;
                }
                None => {
                    let p0 = self.cfg.track_prior;
                    self.tracks.push(Track {
                        position: d.position_estimate,
                        hits: 1,
                        frames_hit: 1,
                        log_odds: (p0 / (1.0 - p0)).ln() + llr,
                        votes: vec![((d.class, d.colour), 1)],
                        p_interest: 0.0,
                        reported: None,
                        last_seen_s: f.time_s,
                        duplicate_of: None,
                    });
                    touched.push(true);
                }
            }
        }
        Association { touched, explained }
    }

    /// The track a detection at `at` joins: the nearest (lowest index on a tie) inside the
    /// association gate.
    fn nearest_track(&self, time_s: f64, at: Point2) -> Option<usize> {
        self.tracks
            .iter()
            .enumerate()
            .map(|(k, t)| (k, distance(&t.position, &at), t.last_seen_s))
            // A moving target may have driven on since its track was last seen (and its track
            // lags its detections): allow MOVING_GATE_S.0..=.1 seconds of driving.
            .filter(|(_, r, seen)| {
                let dt = (time_s - seen).clamp(MOVING_GATE_S.0, MOVING_GATE_S.1);
                *r <= self.cfg.assoc_radius_m + self.cfg.target_speed_mps * dt
            })
            .map(|(k, r, _)| (k, r))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .map(|(k, _)| k)
    }

    /// Adds detection `d` to track `k`; `first_this_frame` says whether it is the track's first
    /// hit in this frame (only that one counts for existence, further looks only vote).
    fn join_track(&mut self, k: usize, d: &Detection, time_s: f64, llr: f64, first_this_frame: bool) {
        let moving = self.cfg.target_speed_mps > 0.0;
        let t = &mut self.tracks[k];
        t.hits += 1;
        t.last_seen_s = time_s;
        // Static targets: the mean of every detection. Moving ones: weight the latest
        // detection at least MOVING_TRACK_GAIN, so the track keeps up.
        let w = if moving { (1.0 / t.hits as f64).max(MOVING_TRACK_GAIN) } else { 1.0 / t.hits as f64 };
        t.position = Point2::new(
            t.position.x + w * (d.position_estimate.x - t.position.x),
            t.position.y + w * (d.position_estimate.y - t.position.y),
        );
        if first_this_frame {
            t.log_odds += llr;
            t.frames_hit += 1;
        }
        match t.votes.iter_mut().find(|v| v.0 == (d.class, d.colour)) {
            Some(v) => v.1 += 1,
            None => t.votes.push(((d.class, d.colour), 1)),
        }
    }

    /// Step 2: the belief update of the cells. Every seen cell where no unexplained detection
    /// of interest fell is searched and found empty; every such detection raises its cell.
    /// Every seen cell also enters the probability of success.
    fn observe_cells(&mut self, f: &Frame<'_>, detections: &[Detection], explained: &[bool]) {
        let of_interest: Vec<&Detection> =
            detections.iter().zip(explained).filter(|(d, e)| !**e && self.looks_like_interest(d.class, d.colour)).map(|(d, _)| d).collect();
        let hit_cells: Vec<Cell> = of_interest.iter().filter_map(|d| f.grid.cell_of(d.position_estimate)).collect();
        for &(cell, pd) in f.seen {
            let k = f.grid.index(cell);
            self.miss[k] *= 1.0 - pd.clamp(0.0, 1.0);
            if !hit_cells.contains(&cell) {
                self.belief.observe_empty(cell, pd);
            }
        }
        for d in &of_interest {
            if let Some(c) = f.grid.cell_of(d.position_estimate) {
                self.belief.observe_detection(c, detection_pd(f.seen, Some(c)), f.pfa_lookalike);
            }
        }
    }

    /// Step 3: a track in view and not detected this frame loses evidence.
    fn decay_missed_tracks(&mut self, f: &Frame<'_>, touched: &[bool]) {
        for (k, t) in self.tracks.iter_mut().enumerate() {
            if touched[k] {
                continue;
            }
            if let Some(c) = f.grid.cell_of(t.position)
                && let Some(&(_, pd)) = f.seen.iter().find(|s| s.0 == c)
            {
                t.log_odds += ((1.0 - pd).max(1e-6) / (1.0 - f.pfa_any)).ln();
            }
        }
    }

    /// Step 4: every track hit this frame, or already reported, gets its probability of being
    /// a target of interest; one that reaches the threshold is reported, a reported one whose
    /// appearance or position changed re-issues its report, and a new track on a reported
    /// target is marked its duplicate instead.
    fn report(&mut self, f: &Frame<'_>, touched: &[bool]) -> Vec<ModelReport> {
        let mut out = Vec::new();
        // Reported tracks (id, current position), for the duplicate test below.
        let mut found: Vec<(usize, Point2)> =
            self.tracks.iter().enumerate().filter(|(_, t)| t.reported.is_some()).map(|(k, t)| (k, t.position)).collect();
        for (k, &touched_now) in touched.iter().enumerate() {
            // A second track on a reported target (a detection that fell just outside the
            // association radius started it, and it has since drifted onto the reported one) is
            // not a new target: reporting it would count one target twice and end the mission
            // early with a target still unfound.
            if self.tracks[k].reported.is_none() && self.tracks[k].duplicate_of.is_none() {
                let pos = self.tracks[k].position;
                self.tracks[k].duplicate_of = found.iter().find(|(_, q)| distance(q, &pos) <= self.cfg.assoc_radius_m).map(|(u, _)| *u);
            }
            let t = &mut self.tracks[k];
            if t.duplicate_of.is_some() || (!touched_now && t.reported.is_none()) {
                continue; // nothing new to decide
            }
            let Some((class, colour)) = update_interest(t, &self.interest, f.noise) else { continue };
            let issue = match t.reported {
                None => t.p_interest >= self.cfg.report_threshold && t.frames_hit >= self.cfg.min_frames,
                Some((c, col, pos)) => c != class || col != colour || distance(&pos, &t.position) > self.cfg.correction_distance_m,
            };
            if issue {
                if t.reported.is_none() {
                    found.push((k, t.position));
                }
                t.reported = Some((class, colour, t.position));
                out.push(ModelReport { track: k, time_s: f.time_s, class, colour, position: t.position, confidence: t.p_interest });
                if let Some(c) = f.grid.cell_of(t.position) {
                    self.belief.set(c, 0.0);
                }
            }
        }
        out
    }

    /// The world model's settings.
    pub fn config(&self) -> &WorldModelConfig {
        &self.cfg
    }

    /// Number of tracks that have been reported.
    pub fn reported_count(&self) -> usize {
        self.tracks.iter().filter(|t| t.reported.is_some()).count()
    }
}

/// What every step of one frame's update reads: the frame, its grid and its false-alarm rates.
struct Frame<'a> {
    time_s: f64,
    seen: &'a [(Cell, f64)],
    grid: Grid,
    noise: FrameNoise,
    /// Chance a seen cell shows a detection of any appearance without a vehicle in it (false
    /// positives spread over the seen cells): the existence evidence of a hit or a miss.
    pfa_any: f64,
    /// Chance a seen cell shows a look-alike of interest without a target in it: false
    /// positives of that appearance plus a confused distractor (bounded guess: one distractor
    /// per cell, confused into the one class-and-colour of interest).
    pfa_lookalike: f64,
}

impl<'a> Frame<'a> {
    fn new(time_s: f64, seen: &'a [(Cell, f64)], grid: Grid, noise: FrameNoise) -> Self {
        let n_seen = seen.len().max(1) as f64;
        let pfa_any = (noise.false_positives_per_frame / n_seen).clamp(1e-6, 0.5);
        let n_classes = VehicleClass::ALL.len() as f64;
        let n_colours = Colour::ALL.len() as f64;
        let confusion = (noise.class_confusion / (n_classes - 1.0)) * (noise.colour_confusion / (n_colours - 1.0))
            + noise.class_confusion / (n_classes - 1.0) * 0.1
            + noise.colour_confusion / (n_colours - 1.0) * 0.1;
        let pfa_lookalike = (noise.false_positives_per_frame / n_seen / (n_classes * n_colours) + confusion).clamp(1e-6, 0.5);
        Self { time_s, seen, grid, noise, pfa_any, pfa_lookalike }
    }
}

/// What association tells the later steps.
struct Association {
    /// Per track (new ones included): detected in this frame.
    touched: Vec<bool>,
    /// Per detection: it joined a found track, so it raises no cell.
    explained: Vec<bool>,
}

/// The detection probability a detection in `cell` is weighed with: the frame's value for the
/// cell if it was seen, else 0.5 (position noise put it outside the seen ground), at least 0.05.
fn detection_pd(seen: &[(Cell, f64)], cell: Option<Cell>) -> f64 {
    seen.iter().find(|s| Some(s.0) == cell).map(|s| s.1).unwrap_or(0.5).max(0.05)
}

/// Sets the track's probability of being a target of interest (existence x the appearance
/// posterior's mass on the entities of interest); returns its most probable appearance of
/// interest (None without entities of interest).
fn update_interest(t: &mut Track, interest: &[EntityOfInterest], noise: FrameNoise) -> Option<(VehicleClass, Colour)> {
    let post = t.appearance_posterior(noise.class_confusion, noise.colour_confusion);
    let of_interest = |a: &(VehicleClass, Colour)| interest.iter().any(|e| e.class == a.0 && e.colour == a.1);
    let best = post
        .iter()
        .filter(|(a, _)| of_interest(a))
        .fold(None::<((VehicleClass, Colour), f64)>, |b, x| if b.is_none_or(|b| x.1 > b.1) { Some(*x) } else { b });
    let p_app: f64 = post.iter().filter(|(a, _)| of_interest(a)).map(|x| x.1).sum();
    t.p_interest = t.probability() * p_app;
    best.map(|(a, _)| a)
}
