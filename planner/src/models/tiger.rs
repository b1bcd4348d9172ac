//! The Tiger problem (Kaelbling, Littman & Cassandra 1998).
//!
//! A tiger is behind one of two doors. The agent may listen (cost 1; it hears
//! the tiger on the correct side with probability `listen_accuracy`) or open a
//! door (+10 if the tiger is behind the other door, -100 if it is behind this
//! one).
//!
//! **Reset.** By default ([`Tiger::reset_on_open`] = true) this is the classic
//! infinite-horizon formulation: after either door is opened the problem
//! resets — the tiger is re-placed uniformly at random, independently of the
//! past — and the agent receives the uninformative observation
//! [`TigerObs::Nothing`]. No state is terminal then; horizons come from the
//! solver's `max_depth`. With `reset_on_open = false` opening a door ends the
//! episode instead (the new state is terminal).

use crate::pomcp::{PomcpConfig, Pomdp, Step};
use rand::{Rng, RngExt};

/// Where the tiger is (the hidden state).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TigerState {
    /// Tiger behind the left door.
    Left,
    /// Tiger behind the right door.
    Right,
    /// A door was opened and `reset_on_open` is false: the episode is over.
    Done,
}

/// What the agent perceives after an action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TigerObs {
    /// Heard the tiger on the left (after a listen).
    HearLeft,
    /// Heard the tiger on the right (after a listen).
    HearRight,
    /// No information (after opening a door).
    Nothing,
}

/// The Tiger POMDP with its parameters (see the module docs for the reset rule).
#[derive(Clone, Debug, PartialEq)]
pub struct Tiger {
    /// Probability that a listen reports the tiger's true side (classic: 0.85).
    pub listen_accuracy: f64,
    /// Reward of a listen (classic: -1).
    pub listen_reward: f64,
    /// Reward of opening the door without the tiger (classic: +10).
    pub open_correct_reward: f64,
    /// Reward of opening the tiger's door (classic: -100).
    pub open_tiger_reward: f64,
    /// True: after an open the tiger is re-placed uniformly and play goes on (classic);
    /// false: an open ends the episode.
    pub reset_on_open: bool,
}

impl Default for Tiger {
    fn default() -> Self {
        Self::classic()
    }
}

impl Tiger {
    /// Action id: listen.
    pub const LISTEN: usize = 0;
    /// Action id: open the left door.
    pub const OPEN_LEFT: usize = 1;
    /// Action id: open the right door.
    pub const OPEN_RIGHT: usize = 2;

    /// The classic parameters: accuracy 0.85, rewards -1 / +10 / -100, reset after an open.
    pub fn classic() -> Self {
        Self { listen_accuracy: 0.85, listen_reward: -1.0, open_correct_reward: 10.0, open_tiger_reward: -100.0, reset_on_open: true }
    }

    /// Samples the uniform initial state (tiger left or right with probability 1/2 each).
    pub fn sample_initial<R: Rng + ?Sized>(&self, rng: &mut R) -> TigerState {
        if rng.random::<bool>() { TigerState::Left } else { TigerState::Right }
    }

    /// Probability of observation `obs` after `action` when the tiger was at `s` before it.
    ///
    /// Only listens are informative; an open always yields [`TigerObs::Nothing`].
    pub fn obs_prob(&self, s: TigerState, action: usize, obs: TigerObs) -> f64 {
        match (action, s, obs) {
            (Self::LISTEN, TigerState::Left, TigerObs::HearLeft) | (Self::LISTEN, TigerState::Right, TigerObs::HearRight) => {
                self.listen_accuracy
            }
            (Self::LISTEN, TigerState::Left, TigerObs::HearRight) | (Self::LISTEN, TigerState::Right, TigerObs::HearLeft) => {
                1.0 - self.listen_accuracy
            }
            (Self::OPEN_LEFT | Self::OPEN_RIGHT, TigerState::Left | TigerState::Right, TigerObs::Nothing) => 1.0,
            _ => 0.0,
        }
    }

    /// Immediate reward of `action` when the tiger is at `s` (0 in the terminal state or for an unknown action).
    pub fn reward(&self, s: TigerState, action: usize) -> f64 {
        match (action, s) {
            (_, TigerState::Done) => 0.0,
            (Self::LISTEN, _) => self.listen_reward,
            (Self::OPEN_LEFT, TigerState::Left) | (Self::OPEN_RIGHT, TigerState::Right) => self.open_tiger_reward,
            (Self::OPEN_LEFT, TigerState::Right) | (Self::OPEN_RIGHT, TigerState::Left) => self.open_correct_reward,
            _ => 0.0,
        }
    }
}

impl Pomdp for Tiger {
    type State = TigerState;
    type Obs = TigerObs;

    fn num_actions(&self) -> usize {
        3
    }

    fn is_terminal(&self, s: &TigerState) -> bool {
        *s == TigerState::Done
    }

    fn step<R: Rng + ?Sized>(&self, s: &mut TigerState, a: usize, rng: &mut R) -> Step<TigerObs> {
        if *s == TigerState::Done {
            return Step { obs: TigerObs::Nothing, reward: 0.0, terminal: true };
        }
        let reward = self.reward(*s, a);
        if a == Self::LISTEN {
            let correct = rng.random::<f64>() < self.listen_accuracy;
            let obs = match (*s == TigerState::Left, correct) {
                (true, true) | (false, false) => TigerObs::HearLeft,
                _ => TigerObs::HearRight,
            };
            return Step { obs, reward, terminal: false };
        }
        // An open. (An out-of-range id earns 0 from `reward` and is otherwise treated as an open.)
        if self.reset_on_open {
            *s = self.sample_initial(rng);
            Step { obs: TigerObs::Nothing, reward, terminal: false }
        } else {
            *s = TigerState::Done;
            Step { obs: TigerObs::Nothing, reward, terminal: true }
        }
    }

    /// The uniformly random rollout (the distribution of `random_rollout`; every
    /// action is always legal), without drawing the observations of listens,
    /// which a rollout discards.
    fn rollout<R: Rng + ?Sized>(&self, s: &TigerState, depth: usize, cfg: &PomcpConfig, rng: &mut R) -> f64 {
        let mut s = *s;
        let mut total = 0.0;
        let mut disc = 1.0;
        for _ in depth..cfg.max_depth {
            if s == TigerState::Done {
                break;
            }
            let a = rng.random_range(0..3usize);
            if a == Self::LISTEN {
                total += disc * self.listen_reward;
                disc *= cfg.discount;
                continue;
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn listen_accuracy_is_respected() {
        let t = Tiger::classic();
        let mut rng = crate::SimRng::seed_from_u64(1);
        let n = 100_000;
        let mut hits = 0;
        for _ in 0..n {
            let mut s = TigerState::Left;
            if t.step(&mut s, Tiger::LISTEN, &mut rng).obs == TigerObs::HearLeft {
                hits += 1;
            }
            assert_eq!(s, TigerState::Left, "a listen never moves the tiger");
        }
        let p = hits as f64 / n as f64;
        // SE of the mean is sqrt(0.85 * 0.15 / 1e5) = 0.0011; 5 SE.
        assert!((p - 0.85).abs() < 0.006, "p = {p}");
    }

    #[test]
    fn fast_rollout_has_the_generic_random_rollout_distribution() {
        let t = Tiger::classic();
        let cfg = PomcpConfig { discount: 0.95, max_depth: 30, ..PomcpConfig::default() };
        let mut rng = crate::SimRng::seed_from_u64(3);
        let n = 40_000;
        let (mut fast, mut slow) = (0.0, 0.0);
        let (mut fast2, mut slow2) = (0.0, 0.0);
        for _ in 0..n {
            let s = t.sample_initial(&mut rng);
            let f = t.rollout(&s, 0, &cfg, &mut rng);
            let g = crate::pomcp::random_rollout(&t, &s, 0, &cfg, &mut rng);
            (fast, fast2, slow, slow2) = (fast + f, fast2 + f * f, slow + g, slow2 + g * g);
        }
        let nf = n as f64;
        let (mf, ms) = (fast / nf, slow / nf);
        let se = ((fast2 / nf - mf * mf + slow2 / nf - ms * ms) / nf).sqrt();
        // Two independent means of one distribution: within 4 SE of each other.
        assert!((mf - ms).abs() < 4.0 * se, "fast {mf} vs generic {ms} (SE {se})");
    }

    #[test]
    fn open_rewards_and_reset() {
        let t = Tiger::classic();
        let mut rng = crate::SimRng::seed_from_u64(2);
        let mut s = TigerState::Left;
        let st = t.step(&mut s, Tiger::OPEN_LEFT, &mut rng);
        assert_eq!((st.reward, st.obs, st.terminal), (-100.0, TigerObs::Nothing, false));
        let mut s = TigerState::Left;
        assert_eq!(t.step(&mut s, Tiger::OPEN_RIGHT, &mut rng).reward, 10.0);
        let episodic = Tiger { reset_on_open: false, ..Tiger::classic() };
        let mut s = TigerState::Right;
        let st = episodic.step(&mut s, Tiger::OPEN_LEFT, &mut rng);
        assert_eq!((st.reward, st.terminal, s), (10.0, true, TigerState::Done));
        assert!(episodic.is_terminal(&s));
    }
}
