//! FNV-1a (64-bit): the one hash behind every sarbox fingerprint (airspaces, scenes, runs,
//! golden hashes). Not for security; chosen because it is tiny, stable across versions and
//! platforms, and hashes f64 values by their exact bits.

use crate::geom::Point3;
use crate::grid::Cell;

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// An FNV-1a 64 hasher; feed values in a fixed order, read [`Fnv::finish`].
///
/// ```
/// use sarbox_planner::hash::{Fnv, fnv1a};
/// let mut h = Fnv::new();
/// h.u64(7);
/// assert_eq!(h.finish(), fnv1a([7]));
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv {
    /// A hasher at the FNV offset basis.
    pub const fn new() -> Self {
        Fnv(OFFSET)
    }
    /// Hashes raw bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        for x in b {
            self.0 ^= u64::from(*x);
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }
    /// Hashes a u64 (its little-endian bytes).
    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    /// Hashes an f64 by its bits (so -0.0 and 0.0 differ, and every NaN payload counts).
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    /// Hashes a point's coordinates' bits, x, y, z.
    pub fn point(&mut self, p: Point3) {
        self.f64(p.x);
        self.f64(p.y);
        self.f64(p.z);
    }
    /// Hashes a cell as one word `(i << 16) | j`.
    pub fn cell(&mut self, c: Cell) {
        self.u64((u64::from(c.i) << 16) | u64::from(c.j));
    }
    /// Hashes a string, length-prefixed (so "ab","c" and "a","bc" differ).
    pub fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.bytes(s.as_bytes());
    }
    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// FNV-1a over 64-bit words (each as little-endian bytes).
pub fn fnv1a(words: impl IntoIterator<Item = u64>) -> u64 {
    let mut h = Fnv::new();
    for w in words {
        h.u64(w);
    }
    h.finish()
}
