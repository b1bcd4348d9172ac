//! Route kinematics: where a vehicle driving its [`Route`] is, and which way it faces, at a
//! mission time. The schema holds the route as written; the mission's camera frames, the
//! physics scene and the COP's ground truth all ask these functions, so every part of the
//! simulation sees a moving vehicle at the same place and heading.

use super::schema::{Route, RouteMode, Vehicle};
use sarbox_planner::geom::{Point2, distance};

/// Where a route's clock puts a vehicle (see [`Route::state`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum RouteState {
    /// Not moving: before `start_s`, or the route cannot be driven (no length, bad numbers).
    Waiting,
    /// On leg `leg`, at this fraction of its length in [0, 1] (1 only when rounding ends the path).
    OnLeg { leg: usize, fraction: f64 },
    /// A `Once` route is over: at the end of the last leg.
    Done,
}

impl Route {
    /// Number of legs: one per waypoint, plus the closing leg back to the start for `Loop`.
    pub fn leg_count(&self) -> usize {
        match (self.waypoints.len(), self.mode) {
            (0, _) => 0,
            (n, RouteMode::Once) => n,
            (n, RouteMode::Loop) => n + 1,
        }
    }

    /// Leg `i` (from, to) of the route driven from `start` (the vehicle's `position`); for `Loop`
    /// the last leg runs from the last waypoint back to `start`. None past the last leg.
    pub fn leg(&self, start: Point2, i: usize) -> Option<(Point2, Point2)> {
        if i >= self.leg_count() {
            return None;
        }
        let at = |k: usize| if k == 0 || k > self.waypoints.len() { start } else { self.waypoints[k - 1] };
        Some((at(i), at(i + 1)))
    }

    /// Every leg (from, to) of the route driven from `start`, in order.
    pub fn legs(&self, start: Point2) -> impl Iterator<Item = (Point2, Point2)> + '_ {
        (0..self.leg_count()).filter_map(move |i| self.leg(start, i))
    }

    /// Length of the whole path driven from `start` (closing leg included for `Loop`), metres.
    pub fn length_m(&self, start: Point2) -> f64 {
        self.legs(start).map(|(a, b)| distance(&a, &b)).sum()
    }

    /// Where the route's clock puts the vehicle at mission time `t_s`. Never panics; a
    /// non-finite time, speed, start or path length gives `Waiting`.
    fn state(&self, start: Point2, t_s: f64) -> RouteState {
        let ok = t_s.is_finite() && self.start_s.is_finite() && self.speed_mps.is_finite() && self.speed_mps > 0.0;
        if !ok || t_s < self.start_s {
            return RouteState::Waiting;
        }
        let length = self.length_m(start);
        if !(length.is_finite() && length > 0.0) {
            return RouteState::Waiting;
        }
        let elapsed = t_s - self.start_s;
        let driven = elapsed * self.speed_mps;
        let mut s = match self.mode {
            RouteMode::Once if driven >= length => return RouteState::Done,
            RouteMode::Once => driven,
            RouteMode::Loop if driven.is_finite() => driven % length,
            // So late that the distance overflows: wrap the time by the lap time instead.
            RouteMode::Loop => (elapsed % (length / self.speed_mps)) * self.speed_mps,
        };
        if !(s.is_finite() && s >= 0.0) {
            return RouteState::Waiting;
        }
        let mut last = None;
        for (i, (a, b)) in self.legs(start).enumerate() {
            let d = distance(&a, &b);
            if d > 0.0 {
                if s < d {
                    return RouteState::OnLeg { leg: i, fraction: s / d };
                }
                last = Some(i);
            }
            s -= d;
        }
        // Rounding left a sliver past the end: the end of the last leg with a length.
        match last {
            Some(leg) => RouteState::OnLeg { leg, fraction: 1.0 },
            None => RouteState::Waiting,
        }
    }

    /// Where the route driven from `start` puts a vehicle at mission time `t_s` (see
    /// [`Vehicle::position_at`]); `start` for any non-finite input.
    pub fn position_at(&self, start: Point2, t_s: f64) -> Point2 {
        let p = match self.state(start, t_s) {
            RouteState::Waiting => start,
            RouteState::OnLeg { leg, fraction } => match self.leg(start, leg) {
                Some((a, b)) => a + (b - a) * fraction,
                None => start,
            },
            RouteState::Done => self.waypoints.last().copied().unwrap_or(start),
        };
        if p.x.is_finite() && p.y.is_finite() { p } else { start }
    }

    /// Heading of leg `i`, degrees counter-clockwise from east; a zero-length leg keeps the
    /// heading of the nearest earlier leg with a length, else None.
    fn heading_deg(&self, start: Point2, i: usize) -> Option<f64> {
        (0..=i).rev().find_map(|j| {
            let (a, b) = self.leg(start, j)?;
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let h = dy.atan2(dx).to_degrees();
            (dx.hypot(dy) > 0.0 && h.is_finite()).then_some(h)
        })
    }
}

impl Vehicle {
    /// Where the vehicle is at mission time `t_s`: `position` without a route; with one, the
    /// point reached after driving (t_s - start_s) * speed_mps along the path [position,
    /// waypoints...] (wrapping round for `Loop`, stopping at the last waypoint for `Once`),
    /// and `position` before `start_s`. A non-finite `t_s` gives `position`.
    pub fn position_at(&self, t_s: f64) -> Point2 {
        match &self.route {
            None => self.position,
            Some(r) => r.position_at(self.position, t_s),
        }
    }

    /// The vehicle's heading at mission time `t_s`, degrees counter-clockwise from east:
    /// `yaw_deg` without a route; with one, the direction of the current leg (the first leg
    /// while waiting to start, the last leg once a `Once` route is over; a zero-length leg
    /// keeps the previous leg's direction, or `yaw_deg` when there is none).
    pub fn yaw_deg_at(&self, t_s: f64) -> f64 {
        let Some(r) = &self.route else {
            return self.yaw_deg;
        };
        let leg = match r.state(self.position, t_s) {
            RouteState::Waiting => 0,
            RouteState::OnLeg { leg, .. } => leg,
            RouteState::Done => r.leg_count().saturating_sub(1),
        };
        r.heading_deg(self.position, leg).unwrap_or(self.yaw_deg)
    }

    /// True when the vehicle ever moves: it has a route with a positive finite speed, a finite
    /// start time and a path of positive finite length.
    pub fn is_moving(&self) -> bool {
        self.route.as_ref().is_some_and(|r| {
            let l = r.length_m(self.position);
            r.speed_mps.is_finite() && r.speed_mps > 0.0 && r.start_s.is_finite() && l.is_finite() && l > 0.0
        })
    }
}
