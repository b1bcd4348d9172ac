//! The probabilistic world model: the Bayesian belief update on the planning grid and the
//! tracks that turn noisy detections into COP reports.
//!
//! Each camera frame:
//! 1. every cell whose ground the camera sees, and where no detection of interest fell,
//!    gets the "searched, nothing found" update `b' = b (1 - pd) / (1 - pd b)` with the
//!    frame's detection probability for that cell;
//! 2. every detection that *looks like* an entity of interest raises its cell with
//!    `b' = b pd / (b pd + (1 - b) pfa)`, where `pfa` is the chance that this cell shows
//!    such a detection without a target (false positives spread over the seen cells plus
//!    confusion of a distractor into the class and colour of interest);
//! 3. every detection, whatever class and colour it shows, is associated with a track
//!    (nearest within `assoc_radius_m`). A track's existence log-odds grows with each hit
//!    and shrinks each frame its place is in view and missed. Its appearance posterior is
//!    Bayes over all class x colour combinations given every look (each look is right with
//!    probability (1 - class_confusion)(1 - colour_confusion), otherwise uniformly one of
//!    the wrong ones), so a red SUV seen as a "red sedan" once and as an SUV ten times is
//!    not reported. The track's probability of being a target of interest is
//!    P(exists) x P(appearance is of interest); at `report_threshold` it becomes a COP
//!    report once seen in `min_frames` frames (the most probable interest appearance, the
//!    mean position); a reported
//!    track whose appearance or position changes re-issues (corrects) its report.
//!
//! A reported track's cell is set to 0 in the belief: that target is found, and the
//! planner looks for the rest. Its later detections are explained by it: they join its track
//! but raise no cell (otherwise a look that falls across a cell edge would mark the next cell
//! occupied at ~1, and the planner would circle the found target for the rest of the mission).
//! A new track that drifts within `assoc_radius_m` of a reported one is the same target seen
//! twice (`Track::duplicate_of`): it is never reported, so one target is not counted twice
//! and the mission does not end with a target still unfound.

use crate::sensing::perception::Detection;
use crate::world::{Colour, EntityOfInterest, VehicleClass};
use sarbox_planner::geom::distance;
use sarbox_planner::{Belief, Cell, Point2};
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
        Self { belief: prior, tracks: Vec::new(), interest, cfg, miss: vec![1.0; n], prior_norm, last_frame_s: None }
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

    /// The prediction step for moving targets: over `dt_s` seconds a share
    /// `min(1, v dt / L)` of each cell's occupancy flows out, a quarter to each of its four
    /// neighbours (inside the map), with `v` = `target_speed_mps` and `L` the cell size: the
    /// expected share of targets that cross into a neighbouring cell. A first-order (diffusion)
    /// model of a target moving in an unknown direction; every value stays in [0, 1].
    pub fn predict(&mut self, dt_s: f64) {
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
    /// `seen` lists the cells whose ground was seen with their detection probability. With a
    /// target speed, the prediction step ([`WorldModel::predict`]) runs first over the time
    /// since the last frame.
    pub fn update(&mut self, time_s: f64, seen: &[(Cell, f64)], detections: &[Detection], noise: FrameNoise) -> Vec<ModelReport> {
        if let Some(last) = self.last_frame_s
            && self.cfg.target_speed_mps > 0.0
        {
            self.predict(time_s - last);
        }
        self.last_frame_s = Some(time_s);
        let grid = *self.belief.grid();
        let n_seen = seen.len().max(1) as f64;
        // Track association and existence update: every detection, any appearance.
        let pfa_any = (noise.false_positives_per_frame / n_seen).clamp(1e-6, 0.5);
        let mut touched = vec![false; self.tracks.len()];
        // A detection that joins a track already reported (or a duplicate of one) shows a target
        // that is found: it must not raise the belief where it falls, or the found target would
        // keep a cell next to its own at ~1 and draw the planner back for the rest of the mission.
        let mut explained = vec![false; detections.len()];
        for (di, d) in detections.iter().enumerate() {
            let near = self
                .tracks
                .iter()
                .enumerate()
                .map(|(k, t)| (k, distance(&t.position, &d.position_estimate), t.last_seen_s))
                // A moving target may have driven on since its track was last seen (and its track
                // lags its detections): allow MOVING_GATE_S.0..=.1 seconds of driving.
                .filter(|(_, r, seen)| {
                    let dt = (time_s - seen).clamp(MOVING_GATE_S.0, MOVING_GATE_S.1);
                    *r <= self.cfg.assoc_radius_m + self.cfg.target_speed_mps * dt
                })
                .map(|(k, r, _)| (k, r))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            let pd = seen.iter().find(|s| Some(s.0) == grid.cell_of(d.position_estimate)).map(|s| s.1).unwrap_or(0.5).max(0.05);
            let llr = (pd / pfa_any).ln();
            match near {
                Some((k, _)) => {
                    explained[di] = self.tracks[k].is_found();
                    let t = &mut self.tracks[k];
                    t.hits += 1;
                    t.last_seen_s = time_s;
                    // Static targets: the mean of every detection. Moving ones: weight the
                    // latest detection at least MOVING_TRACK_GAIN, so the track keeps up.
                    let w =
                        if self.cfg.target_speed_mps > 0.0 { (1.0 / t.hits as f64).max(MOVING_TRACK_GAIN) } else { 1.0 / t.hits as f64 };
                    t.position = Point2::new(
                        t.position.x + w * (d.position_estimate.x - t.position.x),
                        t.position.y + w * (d.position_estimate.y - t.position.y),
                    );
                    // One hit per frame counts for existence; further looks only vote.
                    if !touched[k] {
                        t.log_odds += llr;
                        t.frames_hit += 1;
                    }
                    match t.votes.iter_mut().find(|v| v.0 == (d.class, d.colour)) {
                        Some(v) => v.1 += 1,
                        None => t.votes.push(((d.class, d.colour), 1)),
                    }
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
                        last_seen_s: time_s,
                        duplicate_of: None,
                    });
                    touched.push(true);
                }
            }
        }
        let of_interest: Vec<&Detection> = detections
            .iter()
            .zip(&explained)
            .filter(|(d, e)| !**e && self.looks_like_interest(d.class, d.colour))
            .map(|(d, _)| d)
            .collect();
        let hit_cells: Vec<Cell> = of_interest.iter().filter_map(|d| grid.cell_of(d.position_estimate)).collect();
        // Chance a seen cell shows a look-alike detection without a target in it: false
        // positives spread over the seen cells, plus a confused distractor (bounded guess:
        // one distractor per cell, confused into the one class-and-colour of interest).
        let n_classes = VehicleClass::ALL.len() as f64;
        let n_colours = Colour::ALL.len() as f64;
        let confusion = (noise.class_confusion / (n_classes - 1.0)) * (noise.colour_confusion / (n_colours - 1.0))
            + noise.class_confusion / (n_classes - 1.0) * 0.1
            + noise.colour_confusion / (n_colours - 1.0) * 0.1;
        let pfa = (noise.false_positives_per_frame / n_seen / (n_classes * n_colours) + confusion).clamp(1e-6, 0.5);
        for &(cell, pd) in seen {
            let k = grid.index(cell);
            self.miss[k] *= 1.0 - pd.clamp(0.0, 1.0);
            if !hit_cells.contains(&cell) {
                self.belief.observe_empty(cell, pd);
            }
        }
        for d in &of_interest {
            if let Some(c) = grid.cell_of(d.position_estimate) {
                let pd = seen.iter().find(|s| s.0 == c).map(|s| s.1).unwrap_or(0.5).max(0.05);
                self.belief.observe_detection(c, pd, pfa);
            }
        }
        // A track in view and not detected this frame loses evidence.
        for (k, t) in self.tracks.iter_mut().enumerate() {
            if touched[k] {
                continue;
            }
            if let Some(c) = grid.cell_of(t.position)
                && let Some(&(_, pd)) = seen.iter().find(|s| s.0 == c)
            {
                t.log_odds += ((1.0 - pd).max(1e-6) / (1.0 - pfa_any)).ln();
            }
        }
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
            let post = t.appearance_posterior(noise.class_confusion, noise.colour_confusion);
            let best = post
                .iter()
                .filter(|(a, _)| self.interest.iter().any(|e| e.class == a.0 && e.colour == a.1))
                .fold(None::<((VehicleClass, Colour), f64)>, |b, x| if b.is_none_or(|b| x.1 > b.1) { Some(*x) } else { b });
            let p_app: f64 =
                post.iter().filter(|(a, _)| self.interest.iter().any(|e| e.class == a.0 && e.colour == a.1)).map(|x| x.1).sum();
            t.p_interest = t.probability() * p_app;
            let Some(((class, colour), _)) = best else { continue };
            let issue = match t.reported {
                None => t.p_interest >= self.cfg.report_threshold && t.frames_hit >= self.cfg.min_frames,
                Some((c, col, pos)) => c != class || col != colour || distance(&pos, &t.position) > self.cfg.correction_distance_m,
            };
            if issue {
                if t.reported.is_none() {
                    found.push((k, t.position));
                }
                t.reported = Some((class, colour, t.position));
                out.push(ModelReport { track: k, time_s, class, colour, position: t.position, confidence: t.p_interest });
                if let Some(c) = grid.cell_of(t.position) {
                    self.belief.set(c, 0.0);
                }
            }
        }
        out
    }

    /// Number of tracks that have been reported.
    pub fn reported_count(&self) -> usize {
        self.tracks.iter().filter(|t| t.reported.is_some()).count()
    }
}
