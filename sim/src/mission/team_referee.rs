//! The team's separation referee: every pair of drones, every step, against
//! `mission.separation_m`.
//!
//! Over one simulation step every drone flies a straight segment in the same time, so the gap
//! between two drones is `|d0 + s (d1 - d0)|` for `s` in `[0, 1]` (`d0`, `d1` their offsets at
//! the step's start and end): its least value has a closed form, exact for the flown steps.
//! This is tighter than a swept capsule-capsule test (two drones crossing the same point at
//! different times are not a breach) and than kinematic bodies tested at the end poses only
//! (a close pass in mid-step is one). A breach is a stretch of consecutive steps closer than the
//! separation; it is reported once, with its closest approach, when the pair opens up again
//! (or at the mission's end).

use sarbox_planner::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// A stretch of flight in which two drones of a team were closer than the separation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeparationBreach {
    /// The two drones (indices into the team, the lower first).
    pub drones: (usize, usize),
    /// Mission time of the first step of the stretch, seconds.
    pub t_s: f64,
    /// Mission time of its last step, seconds.
    pub end_t_s: f64,
    /// The first drone's position at the closest approach.
    pub position: Point3,
    /// The least distance between the two drones' centres in the stretch, metres.
    pub closest_m: f64,
}

/// The least distance between two points moving uniformly over the same interval, from `a0` to
/// `a1` and from `b0` to `b1`, and the fraction of the interval at which it happens.
pub fn closest_approach(a0: Point3, a1: Point3, b0: Point3, b1: Point3) -> (f64, f64) {
    let d0: Vector3 = a0 - b0;
    let dd: Vector3 = (a1 - b1) - d0;
    let len2 = dd.norm_squared();
    let s = if len2 > 0.0 { (-d0.dot(&dd) / len2).clamp(0.0, 1.0) } else { 0.0 };
    ((d0 + dd * s).norm(), s)
}

/// Judges every pair of a team's drones each step (see the module doc).
#[derive(Clone, Debug)]
pub struct SeparationReferee {
    separation_m: f64,
    /// The open breach of each pair (row-major over pairs `a < b`).
    open: Vec<Option<SeparationBreach>>,
    drones: usize,
    closed: Vec<SeparationBreach>,
}

impl SeparationReferee {
    /// A referee of `drones` drones keeping `separation_m` apart.
    pub fn new(drones: usize, separation_m: f64) -> Self {
        Self { separation_m, open: vec![None; drones * drones], drones, closed: Vec::new() }
    }

    /// The separation kept, metres.
    pub fn separation_m(&self) -> f64 {
        self.separation_m
    }

    /// One step at mission time `t_s` (its end): drone `k` flew from `before[k]` to `after[k]`.
    pub fn check(&mut self, t_s: f64, before: &[Point3], after: &[Point3]) {
        let n = self.drones.min(before.len()).min(after.len());
        for b in 0..n {
            for a in 0..b {
                let (gap, s) = closest_approach(before[a], after[a], before[b], after[b]);
                let slot = &mut self.open[a * self.drones + b];
                if gap < self.separation_m {
                    let position = before[a] + (after[a] - before[a]) * s;
                    match slot {
                        Some(br) => {
                            br.end_t_s = t_s;
                            if gap < br.closest_m {
                                br.closest_m = gap;
                                br.position = position;
                            }
                        }
                        None => *slot = Some(SeparationBreach { drones: (a, b), t_s, end_t_s: t_s, position, closest_m: gap }),
                    }
                } else if let Some(br) = slot.take() {
                    self.closed.push(br);
                }
            }
        }
    }

    /// Every breach, the open ones closed at the mission's end, in the order they closed.
    pub fn finish(mut self) -> Vec<SeparationBreach> {
        let open: Vec<SeparationBreach> = self.open.iter_mut().filter_map(Option::take).collect();
        self.closed.extend(open);
        self.closed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point3 {
        Point3::new(x, y, 10.0)
    }

    #[test]
    fn closest_approach_finds_a_mid_step_crossing_and_ignores_a_late_one() {
        // Head-on along x, meeting in the middle of the step.
        let (gap, s) = closest_approach(p(0.0, 0.0), p(10.0, 0.0), p(10.0, 1.0), p(0.0, 1.0));
        assert!((gap - 1.0).abs() < 1e-12 && (s - 0.5).abs() < 1e-12, "{gap} {s}");
        // Paths that cross, but one drone passes the crossing long before the other.
        let (gap, _) = closest_approach(p(0.0, 0.0), p(10.0, 0.0), p(5.0, 20.0), p(5.0, 10.0));
        assert!(gap > 9.0, "{gap}");
    }

    #[test]
    fn closest_approach_matches_dense_sampling_of_random_steps() {
        use rand::{RngExt, SeedableRng};
        // Judged without the formula: both drones placed at 10,001 instants of the step. The
        // sampled minimum is at or above the exact one, and at most half a sample's relative
        // motion above it.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let pt = |r: &mut rand_chacha::ChaCha8Rng| {
            Point3::new(r.random_range(-20.0..20.0), r.random_range(-20.0..20.0), r.random_range(5.0..15.0))
        };
        for _ in 0..2000 {
            let (a0, a1, b0, b1) = (pt(&mut rng), pt(&mut rng), pt(&mut rng), pt(&mut rng));
            let (gap, s) = closest_approach(a0, a1, b0, b1);
            let n = 10_000;
            let sampled = (0..=n)
                .map(|i| {
                    let t = i as f64 / n as f64;
                    ((a0 + (a1 - a0) * t) - (b0 + (b1 - b0) * t)).norm()
                })
                .fold(f64::INFINITY, f64::min);
            let rel = ((a1 - a0) - (b1 - b0)).norm();
            assert!(sampled >= gap - 1e-9, "sampled {sampled} below the exact {gap}");
            assert!(sampled <= gap + rel / n as f64, "exact {gap} too small: sampled {sampled}");
            assert!((0.0..=1.0).contains(&s));
        }
    }

    #[test]
    fn a_stretch_too_close_is_one_breach_with_its_closest_approach() {
        let mut r = SeparationReferee::new(3, 5.0);
        let steps = [(30.0, 20.0), (20.0, 3.0), (3.0, 2.0), (2.0, 4.0), (4.0, 30.0), (30.0, 40.0)];
        for (k, (from, to)) in steps.iter().enumerate() {
            let before = [p(0.0, 0.0), p(*from, 0.0), p(100.0, 100.0)];
            let after = [p(0.0, 0.0), p(*to, 0.0), p(100.0, 100.0)];
            r.check(k as f64, &before, &after);
        }
        let b = r.finish();
        assert_eq!(b.len(), 1, "{b:?}");
        assert_eq!(b[0].drones, (0, 1));
        assert_eq!((b[0].t_s, b[0].end_t_s), (1.0, 4.0));
        assert!((b[0].closest_m - 2.0).abs() < 1e-12);
    }
}
