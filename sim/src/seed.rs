//! The one seed scheme of sarbox, for the 2D surrogate, 3D missions, random worlds and soaks.
//!
//! A run's seed `s` is the key of a ChaCha8 generator (`SimRng::seed_from_u64(s)`); every
//! consumer draws from its own ChaCha *stream* of that key ([`Stream`]), so the streams are
//! independent by construction and adding draws to one never moves another. Changing the
//! planner therefore changes the planner's draws only: on seed `s` every planner faces the
//! same hidden 2D targets and the same 3D perception noise, which the paired comparisons use.
//! Seeds of indexed items (mission `i` of a soak) are words of the [`Stream::Children`]
//! stream ([`child_seed`]). `docs/determinism.md` tabulates the scheme.

use rand::{Rng, SeedableRng};
use sarbox_planner::SimRng;

/// The independent random streams of one seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// A random world's layout ([`crate::world::random::random_world`]).
    World = 0,
    /// The 2D surrogate's hidden target cells (sampled from the initial belief).
    Targets = 1,
    /// Perception: 2D detections, 3D detection noise, confusions and false positives.
    Perception = 2,
    /// The planner's draws (and its lawnmower fallback's).
    Planner = 3,
    /// Seeds of indexed children (the missions of a soak).
    Children = 4,
    /// The wind's gusts ([`crate::physics::wind::WindField`]).
    Gusts = 5,
    /// A decentralised team's link: which frames are dropped ([`crate::worldmodel::exchange`]).
    Exchange = 6,
}

/// The generator of `stream` under `seed`.
///
/// ```
/// use rand::Rng;
/// use sarbox_sim::seed::{Stream, rng};
/// let (mut a, mut b) = (rng(7, Stream::Planner), rng(7, Stream::Perception));
/// assert_ne!(a.next_u64(), b.next_u64());
/// assert_eq!(rng(7, Stream::Planner).next_u64(), rng(7, Stream::Planner).next_u64());
/// ```
pub fn rng(seed: u64, stream: Stream) -> SimRng {
    let mut r = SimRng::seed_from_u64(seed);
    r.set_stream(stream as u64);
    r
}

/// The seed of child number `index` of `master` (word `index` of its children stream: random
/// access, so child `i` does not depend on how many children there are).
pub fn child_seed(master: u64, index: u64) -> u64 {
    let mut r = rng(master, Stream::Children);
    r.set_word_pos(2 * u128::from(index));
    r.next_u64()
}
