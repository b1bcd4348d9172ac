//! Sense and update, at whatever pose the drone is: camera frames at the camera's frame rate,
//! noisy perception of the vehicles where they are at the frame's time, the world model's
//! Bayesian belief update and tracks, and the COP scoring of its reports against the truth.
//!
//! One [`Observer`] serves both ways of flying a search: the in-process [`Mission`](super::Mission)
//! calls it after every flight step with the pose it flew to, and a [`SearchSession`](super::SearchSession)
//! with the poses a real (or simulated) vehicle reports over a link.

use super::events::{Frame, MissionSink};
use super::report::TimingSplit;
use super::setup::{MissionOptions, MissionSetup};
use crate::metrics::cop::{Cop, Report, ReportId};
use crate::seed::{self, Stream};
use crate::sensing::camera::{Camera, CoverageSampling};
use crate::world::Vehicle;
use crate::worldmodel::WorldModel;
use crate::worldmodel::exchange::{SharedFrame, merge_target};
use sarbox_planner::{Cell, Point3, SimRng};
use std::time::Instant;

/// The sensing half of a search: camera, perception stream, world model and COP.
pub(super) struct Observer {
    camera: Camera,
    pub(super) wm: WorldModel,
    pub(super) cop: Cop,
    cop_ids: Vec<Option<ReportId>>,
    perception_rng: SimRng,
    coverage: CoverageSampling,
    next_frame: f64,
    /// A decentralised team's drone: the frames taken since the team last collected them (to
    /// send to the others), and the COP is the ground station's, merging the team's reports.
    pub(super) outbox: Option<Vec<SharedFrame>>,
}

impl Observer {
    /// A fresh observer of `setup`'s world: the prior belief, no reports, the seed's perception stream.
    pub(super) fn new(setup: &MissionSetup, opts: &MissionOptions) -> Self {
        Self {
            camera: setup.camera.clone(),
            wm: setup.world_model(),
            // The COP scores the world model's reports against the truth the planner never sees.
            cop: setup.cop.clone(),
            cop_ids: Vec::new(),
            perception_rng: seed::rng(opts.seed, Stream::Perception),
            coverage: opts.coverage,
            next_frame: 0.0,
            outbox: None,
        }
    }

    /// Exchanges the fused half (world model, COP and its report ids) with `other`'s, keeping
    /// each one's camera, frame clock and perception stream: a team's drones take turns holding
    /// the one world model every camera feeds.
    pub(super) fn swap_fused(&mut self, other: &mut Observer) {
        std::mem::swap(&mut self.wm, &mut other.wm);
        std::mem::swap(&mut self.cop, &mut other.cop);
        std::mem::swap(&mut self.cop_ids, &mut other.cop_ids);
    }

    /// Exchanges the COP alone with `other`'s (a decentralised team: each drone keeps its own
    /// world model and its tracks' report ids; the COP is the ground station's).
    pub(super) fn swap_cop(&mut self, other: &mut Observer) {
        std::mem::swap(&mut self.cop, &mut other.cop);
    }

    /// Takes a frame another drone sent as one of this drone's own at mission time `t` (its
    /// arrival): the world model updates on it and new reports are scored. Not a frame of this
    /// drone's camera: nothing is sent on, and the sink hears only of the reports.
    pub(super) fn absorb(&mut self, setup: &MissionSetup, t: f64, f: &SharedFrame, sink: &mut dyn MissionSink) {
        let new_reports = self.wm.update(t, &f.seen, &f.detections, setup.noise);
        self.score(&new_reports);
        if !new_reports.is_empty() {
            sink.reports(&new_reports);
        }
    }

    /// Scores the world model's new reports in the COP (a track's first report, or its correction).
    fn score(&mut self, new_reports: &[crate::worldmodel::ModelReport]) {
        for r in new_reports {
            if self.cop_ids.len() <= r.track {
                self.cop_ids.resize(r.track + 1, None);
            }
            let item = Report { time_s: r.time_s, class: r.class, colour: r.colour, position: r.position };
            // A decentralised team's ground station: another drone's report of the same target
            // is corrected, not doubled.
            if self.outbox.is_some() && self.cop_ids[r.track].is_none() {
                let radius = self.wm.config().assoc_radius_m;
                self.cop_ids[r.track] = merge_target(&self.cop.latest(), &self.cop_ids, r.position, radius);
            }
            // A report the COP refuses (e.g. past the limit) is simply not scored.
            match self.cop_ids[r.track] {
                None => self.cop_ids[r.track] = self.cop.report(item).ok(),
                Some(id) => {
                    let _ = self.cop.update(id, item);
                }
            }
        }
    }

    /// Mission time of the next camera frame, seconds.
    pub(super) fn next_frame_s(&self) -> f64 {
        self.next_frame
    }

    /// Takes the camera frame due at mission time `t` (if one is: the camera runs at its frame
    /// rate) from `position` looking along `yaw_rad`, perceives it, updates the belief and
    /// tracks, and scores new reports. Returns true when a frame was taken.
    pub(super) fn observe_at(
        &mut self,
        setup: &MissionSetup,
        position: Point3,
        yaw_rad: f64,
        t: f64,
        timing: &mut TimingSplit,
        sink: &mut dyn MissionSink,
    ) -> bool {
        if t + 1e-9 < self.next_frame {
            return false;
        }
        let p = position;
        self.next_frame += self.camera.frame_period_s();
        self.camera.set_pose(p, yaw_rad);
        let t0 = Instant::now();
        let perception = &setup.perception;
        let seen: Vec<(Cell, f64)> = self
            .camera
            .seen_cells(&setup.scene, &setup.grid, &self.coverage, |r| setup.assumed_perception.p_detect(r))
            .into_iter()
            .map(|s| (s.cell, s.p_detect))
            .collect();
        let t1 = Instant::now();
        timing.camera_s += (t1 - t0).as_secs_f64();
        // Vehicles where they are at the frame's time.
        let in_scope: Vec<Vehicle> = setup
            .world
            .vehicles
            .iter()
            .filter(|v| v.appears_at_s <= t)
            .map(|v| if v.is_moving() { Vehicle { position: v.position_at(t), yaw_deg: v.yaw_deg_at(t), ..v.clone() } } else { v.clone() })
            .collect();
        let dets = perception.observe(&self.camera, &setup.scene, &in_scope, t, &mut self.perception_rng);
        let t2 = Instant::now();
        timing.perception_s += (t2 - t1).as_secs_f64();
        let new_reports = self.wm.update(t, &seen, &dets, setup.noise);
        timing.belief_s += t2.elapsed().as_secs_f64();
        self.score(&new_reports);
        if let Some(out) = self.outbox.as_mut() {
            out.push(SharedFrame { t_s: t, position: p, seen: seen.clone(), detections: dets.clone() });
        }
        sink.frame(&Frame { t_s: t, position: p, seen: &seen, detections: &dets });
        if !new_reports.is_empty() {
            sink.reports(&new_reports);
        }
        true
    }
}
