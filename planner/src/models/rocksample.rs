//! RockSample(n, k) (Smith & Simmons 2004), the standard POMCP benchmark.
//!
//! A rover on an n x n grid knows its position and the positions of k rocks,
//! but not which rocks are good. Actions (ids in this order):
//! North, South, East, West, Sample, Check_1 .. Check_k.
//!
//! - Moving east off the grid is the exit: +10 and the episode ends.
//! - Sampling an unsampled good rock gives +10 and the rock becomes bad;
//!   sampling a bad rock gives -10.
//! - Check_i observes rock i: the answer is correct with probability
//!   eta = (1 + 2^(-d/d0)) / 2, d the Euclidean distance to the rock and d0 the
//!   half-efficiency distance (20 in the standard problem).
//! - Observations are [`RockObs::None`] after moves and samples, `Good`/`Bad`
//!   after checks.
//!
//! **Legal actions** follow the original POMCP code (Silver & Veness 2010,
//! `rocksample.cpp`, `GenerateLegal`): no moving off the north, south or west
//! edge; Sample only on a rock not sampled yet; Check_i only for a rock not
//! sampled yet (a sampled rock is known to be bad). If an illegal action is
//! simulated anyway: a blocked move or a sample off a rock costs -100 and
//! changes nothing (as in the original); re-sampling a sampled rock costs -10
//! (it is bad now; the original charges -100) and checking it reports a
//! (noisy) bad rock. Solvers that respect `legal` never do either.
//!
//! [`RockSample::rollout`](crate::pomcp::Pomdp::rollout) is the original
//! "legal-action random rollout": a uniformly random legal action each step
//! (the return distribution of [`crate::pomcp::random_rollout`], computed
//! faster: a legal-action bit mask, and no observation draw for checks, whose
//! observations a rollout discards).

use crate::pomcp::{Pomcp, PomcpConfig, Pomdp, Step};
use crate::{PlannerError, SimRng};
use rand::{Rng, RngExt};
use std::time::Instant;

/// A RockSample state: rover position, which rocks are good, which were sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RockState {
    /// Rover column (0 = west edge).
    pub x: u8,
    /// Rover row (0 = south edge).
    pub y: u8,
    /// True after the rover left the grid through the east edge (terminal).
    pub exited: bool,
    /// Bit i set: rock i is good.
    pub good: u64,
    /// Bit i set: rock i was sampled (it is bad from then on).
    pub sampled: u64,
}

/// What a RockSample step observes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RockObs {
    /// No information (moves, samples).
    None,
    /// A check reported "good".
    Good,
    /// A check reported "bad".
    Bad,
}

/// The RockSample(n, k) POMDP.
#[derive(Clone, Debug, PartialEq)]
pub struct RockSample {
    size: u8,
    rocks: Vec<(u8, u8)>,
    start: (u8, u8),
    half_efficiency_distance: f64,
    discount: f64,
    /// Rock index at each cell (`y * size + x`), or -1.
    rock_at: Vec<i8>,
    /// Sensor accuracy eta for (cell, rock): `cell * k + rock`.
    eta: Vec<f64>,
    /// Bit i set for every rock i.
    all_rocks: u64,
    /// Rollouts do the original code's work: build the legal-action list and draw every
    /// check's observation ([`crate::pomcp::random_rollout`]); same return distribution.
    generic_rollout: bool,
}

impl RockSample {
    /// Action id: move north (y + 1).
    pub const NORTH: usize = 0;
    /// Action id: move south (y - 1).
    pub const SOUTH: usize = 1;
    /// Action id: move east (x + 1; off the grid = exit).
    pub const EAST: usize = 2;
    /// Action id: move west (x - 1).
    pub const WEST: usize = 3;
    /// Action id: sample the rock under the rover.
    pub const SAMPLE: usize = 4;
    /// Action id of Check_1; Check_i is `CHECK + i - 1` (rock index `i - 1`).
    pub const CHECK: usize = 5;
    /// Reward of the exit.
    pub const EXIT_REWARD: f64 = 10.0;
    /// Reward of sampling a good rock (a bad one gives the negative).
    pub const SAMPLE_REWARD: f64 = 10.0;
    /// Reward of an illegal move or a sample off a rock (as in the original code).
    pub const ILLEGAL_REWARD: f64 = -100.0;

    /// The standard RockSample(7, 8): rocks at (2,0) (0,1) (3,1) (6,3) (2,4) (3,4) (5,5) (1,6), start (0,3), d0 = 20, discount 0.95.
    pub fn standard_7_8() -> Self {
        let rocks = [(2, 0), (0, 1), (3, 1), (6, 3), (2, 4), (3, 4), (5, 5), (1, 6)];
        // The standard layout is valid by construction.
        Self::new(7, &rocks, (0, 3), 20.0, 0.95).unwrap_or_else(|e| unreachable!("standard layout: {e}"))
    }

    /// A RockSample on a `size` x `size` grid with rocks at `rocks` ((x, y) cells), the rover starting at `start`.
    ///
    /// Errors name the bad parameter: size 0 or above 255, more than 64 rocks,
    /// a rock or the start off the grid, two rocks on one cell, a
    /// non-positive half-efficiency distance, a discount outside (0, 1].
    pub fn new(
        size: usize,
        rocks: &[(usize, usize)],
        start: (usize, usize),
        half_efficiency_distance: f64,
        discount: f64,
    ) -> Result<Self, PlannerError> {
        if size == 0 || size > 255 {
            return Err(PlannerError::param("size", format!("is {size}; must be in 1..=255")));
        }
        if rocks.len() > 64 {
            return Err(PlannerError::param("rocks", format!("has {} rocks; at most 64 are supported", rocks.len())));
        }
        if start.0 >= size || start.1 >= size {
            return Err(PlannerError::param("start", format!("({}, {}) is off the {size} x {size} grid", start.0, start.1)));
        }
        if !(half_efficiency_distance.is_finite() && half_efficiency_distance > 0.0) {
            return Err(PlannerError::param("half_efficiency_distance", format!("is {half_efficiency_distance}; must be positive")));
        }
        if !(discount > 0.0 && discount <= 1.0) {
            return Err(PlannerError::param("discount", format!("is {discount}; must be in (0, 1]")));
        }
        let mut rock_at = vec![-1i8; size * size];
        for (i, &(x, y)) in rocks.iter().enumerate() {
            if x >= size || y >= size {
                return Err(PlannerError::param("rocks", format!("rock {i} at ({x}, {y}) is off the {size} x {size} grid")));
            }
            if rock_at[y * size + x] >= 0 {
                return Err(PlannerError::param("rocks", format!("rocks {} and {i} share the cell ({x}, {y})", rock_at[y * size + x])));
            }
            rock_at[y * size + x] = i as i8;
        }
        let k = rocks.len();
        let mut eta = vec![0.0; size * size * k];
        for y in 0..size {
            for x in 0..size {
                for (i, &(rx, ry)) in rocks.iter().enumerate() {
                    let d = ((x as f64 - rx as f64).powi(2) + (y as f64 - ry as f64).powi(2)).sqrt();
                    eta[(y * size + x) * k + i] = (1.0 + (-d / half_efficiency_distance).exp2()) * 0.5;
                }
            }
        }
        Ok(Self {
            size: size as u8,
            rocks: rocks.iter().map(|&(x, y)| (x as u8, y as u8)).collect(),
            start: (start.0 as u8, start.1 as u8),
            half_efficiency_distance,
            discount,
            rock_at,
            eta,
            all_rocks: if k == 64 { u64::MAX } else { (1u64 << k) - 1 },
            generic_rollout: false,
        })
    }

    /// This model with rollouts that do the same work as the original C++ POMCP's (`true`:
    /// a legal-action list per step and an observation drawn for every check), for a
    /// like-for-like speed comparison; `false` (the default) is the bit-mask rollout that
    /// skips the discarded observation draws. Both have the same return distribution.
    pub fn with_generic_rollout(mut self, on: bool) -> Self {
        self.generic_rollout = on;
        self
    }

    /// Grid side n.
    pub fn size(&self) -> usize {
        self.size as usize
    }
    /// Number of rocks k.
    pub fn num_rocks(&self) -> usize {
        self.rocks.len()
    }
    /// Rock positions (x, y).
    pub fn rocks(&self) -> &[(u8, u8)] {
        &self.rocks
    }
    /// The rover's start cell (x, y).
    pub fn start(&self) -> (u8, u8) {
        self.start
    }
    /// Sensor half-efficiency distance d0.
    pub fn half_efficiency_distance(&self) -> f64 {
        self.half_efficiency_distance
    }
    /// The problem's discount (0.95 in the standard problem); the solver's is `PomcpConfig::discount`.
    pub fn discount(&self) -> f64 {
        self.discount
    }

    /// The original POMCP experiment's solver settings: c = 20 (the reward range), this problem's discount, depth 90.
    pub fn original_pomcp_config(&self, simulations: u32) -> PomcpConfig {
        PomcpConfig {
            c: 20.0,
            discount: self.discount,
            max_depth: 90,
            iterations: simulations,
            max_time_ms: None,
            max_nodes: crate::pomcp::MAX_NODES_LIMIT,
        }
    }

    /// Sensor accuracy eta of checking rock `rock` from cell (x, y); 0.5 for an unknown rock or cell.
    pub fn sensor_accuracy(&self, x: usize, y: usize, rock: usize) -> f64 {
        let n = self.size as usize;
        if x >= n || y >= n || rock >= self.rocks.len() {
            return 0.5;
        }
        self.eta[(y * n + x) * self.rocks.len() + rock]
    }

    /// Samples the initial belief: the start cell, each rock good with probability 1/2 independently (uniform over the 2^k rock states).
    pub fn sample_initial<R: Rng + ?Sized>(&self, rng: &mut R) -> RockState {
        RockState { x: self.start.0, y: self.start.1, exited: false, good: rng.random::<u64>() & self.all_rocks, sampled: 0 }
    }

    #[inline]
    fn rock_under(&self, s: &RockState) -> Option<usize> {
        let r = self.rock_at[s.y as usize * self.size as usize + s.x as usize];
        (r >= 0).then_some(r as usize)
    }

    /// Bit `a` set: action `a` is legal in `s` (0 when terminal).
    #[inline]
    fn legal_mask(&self, s: &RockState) -> u128 {
        if s.exited {
            return 0;
        }
        let on_free_rock = self.rock_under(s).is_some_and(|r| s.sampled >> r & 1 == 0);
        (1u128 << Self::EAST)
            | u128::from(s.y + 1 < self.size) << Self::NORTH
            | u128::from(s.y > 0) << Self::SOUTH
            | u128::from(s.x > 0) << Self::WEST
            | u128::from(on_free_rock) << Self::SAMPLE
            | u128::from(self.all_rocks & !s.sampled) << Self::CHECK
    }
}

/// Index of the `r`-th set bit of `m` (r < popcount(m)).
#[inline]
fn nth_set_bit(mut m: u128, r: usize) -> usize {
    for _ in 0..r {
        m &= m - 1;
    }
    m.trailing_zeros() as usize
}

impl Pomdp for RockSample {
    type State = RockState;
    type Obs = RockObs;

    fn num_actions(&self) -> usize {
        Self::CHECK + self.rocks.len()
    }

    #[inline]
    fn legal(&self, s: &RockState, a: usize) -> bool {
        if s.exited {
            return false;
        }
        match a {
            Self::NORTH => s.y + 1 < self.size,
            Self::SOUTH => s.y > 0,
            Self::EAST => true,
            Self::WEST => s.x > 0,
            Self::SAMPLE => self.rock_under(s).is_some_and(|r| s.sampled >> r & 1 == 0),
            _ => a - Self::CHECK < self.rocks.len() && s.sampled >> (a - Self::CHECK) & 1 == 0,
        }
    }

    fn is_terminal(&self, s: &RockState) -> bool {
        s.exited
    }

    #[inline]
    fn step<R: Rng + ?Sized>(&self, s: &mut RockState, a: usize, rng: &mut R) -> Step<RockObs> {
        let none = |reward: f64| Step { obs: RockObs::None, reward, terminal: false };
        if s.exited {
            return Step { obs: RockObs::None, reward: 0.0, terminal: true };
        }
        match a {
            Self::NORTH if s.y + 1 < self.size => {
                s.y += 1;
                none(0.0)
            }
            Self::SOUTH if s.y > 0 => {
                s.y -= 1;
                none(0.0)
            }
            Self::EAST if s.x + 1 < self.size => {
                s.x += 1;
                none(0.0)
            }
            Self::EAST => {
                s.exited = true;
                Step { obs: RockObs::None, reward: Self::EXIT_REWARD, terminal: true }
            }
            Self::WEST if s.x > 0 => {
                s.x -= 1;
                none(0.0)
            }
            Self::NORTH | Self::SOUTH | Self::WEST => none(Self::ILLEGAL_REWARD),
            Self::SAMPLE => match self.rock_under(s) {
                Some(r) => {
                    let bit = 1u64 << r;
                    let was_good = s.good & bit != 0;
                    s.sampled |= bit;
                    s.good &= !bit;
                    none(if was_good { Self::SAMPLE_REWARD } else { -Self::SAMPLE_REWARD })
                }
                None => none(Self::ILLEGAL_REWARD),
            },
            _ => {
                let r = a - Self::CHECK;
                let k = self.rocks.len();
                if r >= k {
                    return none(Self::ILLEGAL_REWARD);
                }
                let eta = self.eta[(s.y as usize * self.size as usize + s.x as usize) * k + r];
                let correct = rng.random::<f64>() < eta;
                let good = s.good >> r & 1 != 0;
                Step { obs: if good == correct { RockObs::Good } else { RockObs::Bad }, reward: 0.0, terminal: false }
            }
        }
    }

    fn rollout<R: Rng + ?Sized>(&self, s: &RockState, depth: usize, cfg: &PomcpConfig, rng: &mut R) -> f64 {
        // The legal-action random rollout, computed without building the legal
        // list: the legal set is {legal moves and Sample} + {Check_i, i unsampled}.
        // A check changes neither the state nor the reward, and a rollout
        // discards observations, so when the uniform draw lands on a check the
        // step only spends its time (no observation is drawn, and which rock
        // does not matter). Same return distribution as `random_rollout`.
        if self.generic_rollout {
            return crate::pomcp::random_rollout(self, s, depth, cfg, rng);
        }
        let mut s = *s;
        let mut total = 0.0;
        let mut disc = 1.0;
        let mut free_rocks = (self.all_rocks & !s.sampled).count_ones() as usize;
        for _ in depth..cfg.max_depth {
            if s.exited {
                break;
            }
            let low = self.legal_mask(&s) as u32 & 0b1_1111;
            let n_low = LOW_COUNT[low as usize] as usize;
            let r = rng.random_range(0..n_low + free_rocks);
            if r >= n_low {
                disc *= cfg.discount;
                continue;
            }
            let a = nth_set_bit(u128::from(low), r);
            if a == Self::SAMPLE {
                free_rocks -= 1;
            }
            let st = self.step(&mut s, a, rng);
            total += disc * st.reward;
            disc *= cfg.discount;
            if st.terminal {
                break;
            }
        }
        total
    }
}

/// Number of set bits of a 5-bit value (the default x86-64 target has no popcnt instruction).
const LOW_COUNT: [u8; 32] = {
    let mut t = [0u8; 32];
    let mut i = 0;
    while i < 32 {
        t[i] = (i as u32).count_ones() as u8;
        i += 1;
    }
    t
};

/// What one real RockSample episode ([`run_episode`]) did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeOutcome {
    /// Sum of gamma^t r_t over the real steps (gamma = the solver's discount).
    pub discounted_return: f64,
    /// Sum of the real rewards.
    pub undiscounted_return: f64,
    /// Real steps taken (at most the horizon).
    pub steps: u32,
    /// True when the rover exited before the horizon.
    pub exited: bool,
    /// Simulations run over all searches.
    pub simulations: u64,
    /// Wall time of the searches and belief updates in seconds (a measurement, not a result).
    pub planning_seconds: f64,
    /// Steps whose matched child held no particles, so the belief was refilled by rejection.
    pub rejection_refills: u32,
    /// Steps where even rejection found no consistent particle (the observation was then ignored).
    pub particle_failures: u32,
}

/// Plays one real RockSample episode with POMCP, as in the original experiments.
///
/// Each real step rebuilds the tree with `cfg.iterations` simulations from the
/// current root belief (a particle set, sampled with replacement; the first
/// step samples the uniform initial belief directly), takes
/// `best_action(ROOT)`, applies it to the hidden true state (drawn from the
/// initial belief with `env_rng`) and moves the belief to the particles the
/// search stored in the matched child `(action, observation)`.
///
/// **Refill by rejection.** If the matched child was never created or holds
/// no particles, the new belief is rebuilt by rejection: previous-root
/// particles are drawn uniformly, stepped with the real action, and kept when
/// their observation equals the real one, until as many particles as the old
/// root held are collected or 20 times that many draws were made. If that
/// finds none (counted in `particle_failures`), the stepped particles are
/// kept regardless of the observation so the episode can go on.
///
/// The episode ends on the exit or after `horizon` real steps. `cfg` is
/// validated first; a bad field is an error naming it. (The RNG type is
/// concrete so the whole episode is compiled, optimised, in this crate.)
pub fn run_episode(
    model: &RockSample,
    cfg: &PomcpConfig,
    horizon: usize,
    env_rng: &mut SimRng,
    plan_rng: &mut SimRng,
) -> Result<EpisodeOutcome, PlannerError> {
    cfg.validate()?;
    let mut solver = Pomcp::new(model, cfg.clone()).keep_particles(true);
    let mut truth = model.sample_initial(env_rng);
    let mut belief: Vec<RockState> = Vec::new();
    let mut out = EpisodeOutcome::default();
    let mut disc = 1.0;
    for _ in 0..horizon {
        if truth.exited {
            break;
        }
        let t0 = Instant::now();
        let stats = if belief.is_empty() {
            solver.search(model, |r: &mut SimRng| model.sample_initial(r), plan_rng)
        } else {
            let b = &belief;
            solver.search(model, |r: &mut SimRng| b[r.random_range(0..b.len())], plan_rng)
        };
        out.simulations += u64::from(stats.iterations);
        // Every legal action is tried before UCB, so the root always has a best action
        // unless no action is legal (never in RockSample: East always is).
        let Some(a) = solver.best_action(Pomcp::<RockSample>::ROOT) else { break };
        let real = model.step(&mut truth, a, env_rng);
        out.discounted_return += disc * real.reward;
        out.undiscounted_return += real.reward;
        disc *= cfg.discount;
        out.steps += 1;
        let child = solver.child(Pomcp::<RockSample>::ROOT, a, &real.obs);
        let kept = child.map(|c| solver.take_particles(c)).unwrap_or_default();
        if real.terminal {
            out.exited = true;
            out.planning_seconds += t0.elapsed().as_secs_f64();
            break;
        }
        belief = if kept.is_empty() {
            out.rejection_refills += 1;
            let prev = solver.take_particles(Pomcp::<RockSample>::ROOT);
            let (b, ok) = refill_by_rejection(model, &prev, a, real.obs, plan_rng);
            if !ok {
                out.particle_failures += 1;
            }
            b
        } else {
            kept
        };
        out.planning_seconds += t0.elapsed().as_secs_f64();
    }
    Ok(out)
}

/// Rejection refill (see [`run_episode`]); the flag is false when no particle matched.
fn refill_by_rejection<R: Rng + ?Sized>(
    model: &RockSample,
    prev: &[RockState],
    a: usize,
    obs: RockObs,
    rng: &mut R,
) -> (Vec<RockState>, bool) {
    if prev.is_empty() {
        return (Vec::new(), false);
    }
    let target = prev.len();
    let mut out = Vec::with_capacity(target);
    for _ in 0..20 * target {
        let mut s = prev[rng.random_range(0..prev.len())];
        if model.step(&mut s, a, rng).obs == obs {
            out.push(s);
            if out.len() >= target {
                break;
            }
        }
    }
    if !out.is_empty() {
        return (out, true);
    }
    let fallback = prev
        .iter()
        .map(|&p| {
            let mut s = p;
            model.step(&mut s, a, rng);
            s
        })
        .collect();
    (fallback, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pomcp::random_rollout;
    use rand::SeedableRng;

    #[test]
    fn standard_layout_and_legal_actions() {
        let m = RockSample::standard_7_8();
        assert_eq!(m.num_actions(), 13);
        let s = RockState { x: 0, y: 3, exited: false, good: 0, sampled: 0 };
        // At (0, 3): N, S, E legal, W not, no rock under the rover, all 8 checks.
        let legal: Vec<usize> = (0..13).filter(|&a| m.legal(&s, a)).collect();
        assert_eq!(legal, [0, 1, 2, 5, 6, 7, 8, 9, 10, 11, 12]);
        for (r, &a) in legal.iter().enumerate() {
            assert_eq!(nth_set_bit(m.legal_mask(&s), r), a);
        }
        // On rock 1 at (0, 1), already sampled rock 3.
        let s = RockState { x: 0, y: 1, exited: false, good: 0b10, sampled: 0b1000 };
        let legal: Vec<usize> = (0..13).filter(|&a| m.legal(&s, a)).collect();
        assert_eq!(legal, [0, 1, 2, 4, 5, 6, 7, 9, 10, 11, 12]);
        for (r, &a) in legal.iter().enumerate() {
            assert_eq!(nth_set_bit(m.legal_mask(&s), r), a);
        }
    }

    #[test]
    fn rewards_and_exit() {
        let m = RockSample::standard_7_8();
        let mut rng = SimRng::seed_from_u64(3);
        let mut s = RockState { x: 0, y: 1, exited: false, good: 0b10, sampled: 0 };
        assert_eq!(m.step(&mut s, RockSample::SAMPLE, &mut rng).reward, 10.0);
        assert_eq!((s.good, s.sampled), (0, 0b10));
        assert_eq!(m.step(&mut s, RockSample::SAMPLE, &mut rng).reward, -10.0, "a sampled rock is bad");
        let mut s = RockState { x: 6, y: 0, exited: false, good: 0, sampled: 0 };
        let st = m.step(&mut s, RockSample::EAST, &mut rng);
        assert!(st.terminal && s.exited && st.reward == 10.0);
        assert!(m.is_terminal(&s));
    }

    #[test]
    fn sensor_accuracy_formula() {
        let m = RockSample::standard_7_8();
        assert_eq!(m.sensor_accuracy(2, 0, 0), 1.0);
        // Rock 3 at (6, 3) from (0, 3): d = 6, eta = (1 + 2^-0.3) / 2.
        assert!((m.sensor_accuracy(0, 3, 3) - (1.0 + 2f64.powf(-0.3)) / 2.0).abs() < 1e-12);
        // Empirical check frequency, distance 6: eta ~ 0.906; 2e5 draws, SE 0.00065.
        let mut rng = SimRng::seed_from_u64(4);
        let n = 200_000;
        let good = (0..n)
            .filter(|_| {
                let mut s = RockState { x: 0, y: 3, exited: false, good: 0b1000, sampled: 0 };
                m.step(&mut s, RockSample::CHECK + 3, &mut rng).obs == RockObs::Good
            })
            .count();
        assert!((good as f64 / n as f64 - m.sensor_accuracy(0, 3, 3)).abs() < 0.004);
    }

    #[test]
    fn legal_mask_agrees_with_legal() {
        let m = RockSample::standard_7_8();
        let mut rng = SimRng::seed_from_u64(5);
        for _ in 0..2000 {
            let s = RockState {
                x: rng.random_range(0..7),
                y: rng.random_range(0..7),
                exited: rng.random_range(0..20) == 0,
                good: rng.random::<u64>() & 0xff,
                sampled: rng.random::<u64>() & 0xff,
            };
            let mask = m.legal_mask(&s);
            for a in 0..m.num_actions() {
                assert_eq!(mask >> a & 1 == 1, m.legal(&s, a), "{s:?} action {a}");
            }
            assert_eq!(mask >> m.num_actions(), 0);
        }
    }

    #[test]
    fn fast_rollout_has_the_generic_random_rollout_distribution() {
        let m = RockSample::standard_7_8();
        let cfg = m.original_pomcp_config(1);
        let mut rng = SimRng::seed_from_u64(5);
        let n = 40_000;
        let (mut fast, mut slow) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            let s = m.sample_initial(&mut rng);
            fast.push(m.rollout(&s, 0, &cfg, &mut rng));
            slow.push(random_rollout(&m, &s, 0, &cfg, &mut rng));
        }
        let stats = |v: &[f64]| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            (mean, v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0))
        };
        let ((mf, vf), (ms, vs)) = (stats(&fast), stats(&slow));
        let se = ((vf + vs) / n as f64).sqrt();
        // Two independent means of the same distribution: 4 SE of the difference.
        assert!((mf - ms).abs() < 4.0 * se, "fast {mf} vs generic {ms}, SE {se}");
        assert!((vf.sqrt() - vs.sqrt()).abs() < 0.05 * vs.sqrt(), "sd {} vs {}", vf.sqrt(), vs.sqrt());
    }

    #[test]
    fn generic_rollout_is_the_generic_random_rollout() {
        // The like-for-like option must do exactly the generic rollout's work and draws.
        let m = RockSample::standard_7_8().with_generic_rollout(true);
        let cfg = m.original_pomcp_config(1);
        let (mut a, mut b) = (SimRng::seed_from_u64(9), SimRng::seed_from_u64(9));
        for _ in 0..2000 {
            let s = m.sample_initial(&mut a);
            let _ = m.sample_initial(&mut b);
            assert_eq!(m.rollout(&s, 0, &cfg, &mut a), random_rollout(&m, &s, 0, &cfg, &mut b));
        }
        assert_ne!(RockSample::standard_7_8(), m, "the option is part of the model");
    }

    #[test]
    fn rejection_refill_keeps_only_matching_particles() {
        let m = RockSample::standard_7_8();
        let mut rng = SimRng::seed_from_u64(6);
        // Rover on rock 0 at (2, 0): a check of rock 0 is exact (eta = 1).
        let prev: Vec<RockState> = (0..64).map(|i| RockState { x: 2, y: 0, exited: false, good: i & 1, sampled: 0 }).collect();
        let (b, ok) = refill_by_rejection(&m, &prev, RockSample::CHECK, RockObs::Good, &mut rng);
        assert!(ok && b.len() == prev.len());
        assert!(b.iter().all(|s| s.good & 1 == 1));
        // No particle can produce the observation: the observation is ignored, flagged.
        let bad: Vec<RockState> = prev.iter().filter(|s| s.good & 1 == 0).copied().collect();
        let (b, ok) = refill_by_rejection(&m, &bad, RockSample::CHECK, RockObs::Good, &mut rng);
        assert!(!ok && b.len() == bad.len());
        assert_eq!(refill_by_rejection(&m, &[], RockSample::EAST, RockObs::None, &mut rng).0, vec![]);
    }

    #[test]
    fn tiny_budget_episodes_run_and_refill() {
        let m = RockSample::standard_7_8();
        let cfg = m.original_pomcp_config(4);
        let mut refills = 0;
        for seed in 0..20 {
            let out = run_episode(&m, &cfg, 90, &mut SimRng::seed_from_u64(seed), &mut SimRng::seed_from_u64(100 + seed)).unwrap();
            assert!(out.steps >= 1 && out.steps <= 90);
            assert_eq!(out.simulations, 4 * u64::from(out.steps));
            refills += out.rejection_refills;
        }
        assert!(refills > 0, "4 simulations per step must sometimes miss the real observation");
        let bad = PomcpConfig { discount: 0.0, ..cfg };
        assert!(run_episode(&m, &bad, 90, &mut SimRng::seed_from_u64(0), &mut SimRng::seed_from_u64(1)).is_err());
    }

    #[test]
    fn bad_parameters_are_errors() {
        assert!(RockSample::new(0, &[], (0, 0), 20.0, 0.95).is_err());
        assert!(RockSample::new(5, &[(5, 0)], (0, 0), 20.0, 0.95).is_err());
        assert!(RockSample::new(5, &[(1, 1), (1, 1)], (0, 0), 20.0, 0.95).is_err());
        assert!(RockSample::new(5, &[], (0, 9), 20.0, 0.95).is_err());
        assert!(RockSample::new(5, &[], (0, 0), 0.0, 0.95).is_err());
        assert!(RockSample::new(5, &[], (0, 0), 20.0, 1.5).is_err());
    }
}
