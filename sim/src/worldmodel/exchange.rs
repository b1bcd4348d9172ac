//! How a team's drones share what their cameras see (`mission.team_belief`).
//!
//! - [`TeamBelief::Centralised`] (the default): one world model fuses every camera at once.
//! - [`TeamBelief::Decentralised`]: each drone keeps its own world model (belief and tracks).
//!   Its own camera frames update it at once; each frame is also sent to every other drone,
//!   and reaches drone `j` only if the two are within `range_m` when it is sent (3D distance),
//!   is not dropped (probability `drop`, drawn from the seed's exchange stream), and arrives
//!   `delay_s` later: drone `j`'s world model then takes it as a frame of its own at the
//!   arrival time (the seen cells' "nothing found" update and the detections).
//!
//! [`Exchange`] is the link: it routes the frames sent in one simulation step and hands each
//! drone what has arrived for it.

use crate::sensing::perception::Detection;
use rand::RngExt;
use sarbox_planner::geom::distance;
use sarbox_planner::{Cell, Point3, SimRng};
use serde::{Deserialize, Serialize};

/// How a team's world models are kept (`mission.team_belief`; absent = `Centralised`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum TeamBelief {
    /// One world model fuses every drone's camera at once.
    Centralised,
    /// One world model per drone; the others' camera frames arrive over a lossy, delayed,
    /// range-limited link (see the module doc).
    Decentralised {
        /// Communication range: a frame reaches a drone within this distance of the sender
        /// when it is sent, metres (> 0).
        range_m: f64,
        /// Delay from sending a frame to its arrival, seconds (>= 0).
        delay_s: f64,
        /// Probability that a frame in range is lost, in [0, 1].
        drop: f64,
    },
}

/// One camera frame as a drone sends it to the others.
#[derive(Clone, Debug, PartialEq)]
pub struct SharedFrame {
    /// Mission time of the frame, seconds.
    pub t_s: f64,
    /// The sender's position when it took it.
    pub position: Point3,
    /// The cells whose ground it saw, with their detection probability.
    pub seen: Vec<(Cell, f64)>,
    /// Its detections.
    pub detections: Vec<Detection>,
}

/// The decentralised team's link (see the module doc).
pub struct Exchange {
    range_m: f64,
    delay_s: f64,
    drop: f64,
    rng: SimRng,
    /// Frames in flight: (arrival time, receiver, frame), in sending order.
    in_flight: Vec<(f64, usize, SharedFrame)>,
    sent: usize,
    delivered: usize,
}

/// Slack on arrival times, so a frame due at a step's time is not a step late from rounding.
const ARRIVAL_EPS_S: f64 = 1e-9;

impl Exchange {
    /// A link with the `Decentralised` settings, drawing its drops from `rng`.
    pub fn new(range_m: f64, delay_s: f64, drop: f64, rng: SimRng) -> Self {
        Self { range_m, delay_s, drop, rng, in_flight: Vec::new(), sent: 0, delivered: 0 }
    }

    /// Drone `from` sends `frames`; the drones are at `positions` (the receivers' positions at
    /// the frames' time). Each other drone in range gets each frame unless it is dropped.
    pub fn send(&mut self, from: usize, frames: Vec<SharedFrame>, positions: &[Point3]) {
        for f in frames {
            for (to, p) in positions.iter().enumerate() {
                if to == from || distance(&f.position, p) > self.range_m {
                    continue;
                }
                self.sent += 1;
                // Draw only when the drop is in doubt: drop = 0 and drop = 1 use no randomness.
                let lost = self.drop >= 1.0 || (self.drop > 0.0 && self.rng.random_range(0.0..1.0) < self.drop);
                if !lost {
                    self.in_flight.push((f.t_s + self.delay_s, to, f.clone()));
                }
            }
        }
    }

    /// The frames that have arrived at drone `to` by mission time `t_s`, in sending order.
    pub fn receive(&mut self, to: usize, t_s: f64) -> Vec<SharedFrame> {
        let mut out = Vec::new();
        let mut keep = Vec::with_capacity(self.in_flight.len());
        for (at, k, f) in self.in_flight.drain(..) {
            if k == to && at <= t_s + ARRIVAL_EPS_S {
                out.push(f);
            } else {
                keep.push((at, k, f));
            }
        }
        self.in_flight = keep;
        self.delivered += out.len();
        out
    }

    /// Frames sent to a drone in range so far (dropped ones included).
    pub fn sent(&self) -> usize {
        self.sent
    }

    /// Frames delivered so far.
    pub fn delivered(&self) -> usize {
        self.delivered
    }
}

/// How the ground station merges the team's reports into one COP: a drone's new report within
/// `radius_m` of a live report of another drone is a correction of that report, not a second
/// one (so a target reported by two drones counts once). Returns the report to correct.
pub fn merge_target(
    latest: &[(crate::metrics::cop::ReportId, crate::metrics::cop::Report)],
    own: &[Option<crate::metrics::cop::ReportId>],
    at: sarbox_planner::Point2,
    radius_m: f64,
) -> Option<crate::metrics::cop::ReportId> {
    latest
        .iter()
        .filter(|(id, _)| !own.contains(&Some(*id)))
        .map(|(id, r)| (distance(&r.position, &at), *id))
        .filter(|(d, _)| *d <= radius_m)
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.0.cmp(&b.1.0)))
        .map(|x| x.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn frame(t: f64, x: f64) -> SharedFrame {
        SharedFrame { t_s: t, position: Point3::new(x, 0.0, 10.0), seen: vec![(Cell::new(0, 0), 0.9)], detections: vec![] }
    }

    #[test]
    fn a_frame_reaches_only_drones_in_range_and_only_after_the_delay() {
        let mut x = Exchange::new(50.0, 2.0, 0.0, SimRng::seed_from_u64(1));
        let at = [Point3::new(0.0, 0.0, 10.0), Point3::new(40.0, 0.0, 10.0), Point3::new(60.0, 0.0, 10.0)];
        x.send(0, vec![frame(1.0, 0.0)], &at);
        assert_eq!(x.sent(), 1, "drone 2 is out of range");
        assert!(x.receive(1, 2.9).is_empty(), "not before the delay");
        assert_eq!(x.receive(1, 3.0).len(), 1);
        assert!(x.receive(1, 10.0).is_empty(), "delivered once");
        assert!(x.receive(2, 10.0).is_empty() && x.receive(0, 10.0).is_empty());
    }

    #[test]
    fn drops_follow_the_probability_and_drop_one_loses_everything() {
        let at = [Point3::new(0.0, 0.0, 10.0), Point3::new(1.0, 0.0, 10.0)];
        let mut x = Exchange::new(50.0, 0.0, 0.25, SimRng::seed_from_u64(3));
        x.send(0, (0..4000).map(|k| frame(k as f64, 0.0)).collect(), &at);
        let got = x.receive(1, 1e9).len() as f64 / 4000.0;
        // 4000 frames at p = 0.75 kept: standard error 0.0068.
        assert!((got - 0.75).abs() < 0.035, "{got}");
        let mut x = Exchange::new(50.0, 0.0, 1.0, SimRng::seed_from_u64(3));
        x.send(0, vec![frame(0.0, 0.0); 10], &at);
        assert_eq!((x.sent(), x.receive(1, 1e9).len()), (10, 0));
    }
}
