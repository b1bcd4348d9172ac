//! A* and Dijkstra on the fine obstacle raster (8-connected, no corner cutting).
//!
//! Costs are integers (straight step 70, diagonal 99 per pixel), so A*
//! and Dijkstra agree exactly and results never depend on float rounding.
//! The search keeps its scratch arrays between calls (a generation stamp
//! marks what is current), so a query allocates nothing after warm-up.

use crate::airspace::ObstacleRaster;
use crate::geom::Point2;
use crate::geom::distance;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Cost of a straight pixel step (99/70 = 1.41429 approximates sqrt 2 to 0.007%).
pub const STRAIGHT: u32 = 70;
/// Cost of a diagonal pixel step.
pub const DIAGONAL: u32 = 99;
/// Marker for "not reached".
pub const UNREACHED: u32 = u32::MAX;

const NB: [(i32, i32, u32); 8] = [
    (1, 0, STRAIGHT),
    (-1, 0, STRAIGHT),
    (0, 1, STRAIGHT),
    (0, -1, STRAIGHT),
    (1, 1, DIAGONAL),
    (1, -1, DIAGONAL),
    (-1, 1, DIAGONAL),
    (-1, -1, DIAGONAL),
];

/// Octile distance in cost units between two pixels (admissible and consistent).
pub fn octile(a: (usize, usize), b: (usize, usize)) -> u32 {
    let dx = (a.0 as i64 - b.0 as i64).unsigned_abs() as u32;
    let dy = (a.1 as i64 - b.1 as i64).unsigned_abs() as u32;
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    DIAGONAL * lo + STRAIGHT * (hi - lo)
}

/// Reusable A*/Dijkstra workspace for one raster size.
#[derive(Clone, Debug, Default)]
pub struct RasterSearch {
    g: Vec<u32>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    closed: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    expanded: u64,
    /// The last field's costs per padded pixel, and the bucket queue that computed it.
    field: Vec<u32>,
    buckets: Vec<Vec<u32>>,
    current: Vec<u32>,
}

impl RasterSearch {
    /// Pixels expanded by all searches so far (a cost counter for benchmarks).
    pub fn expanded(&self) -> u64 {
        self.expanded
    }

    /// An empty workspace; it sizes itself on first use.
    pub fn new() -> Self {
        Self::default()
    }

    fn reset(&mut self, n: usize) {
        if self.g.len() != n {
            self.g = vec![UNREACHED; n];
            self.parent = vec![u32::MAX; n];
            self.stamp = vec![0; n];
            self.closed = vec![0; n];
            self.generation = 0;
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.closed.iter_mut().for_each(|s| *s = 0);
            self.generation = 1;
        }
        self.heap.clear();
    }

    #[inline]
    fn g_of(&self, k: usize) -> u32 {
        if self.stamp[k] == self.generation { self.g[k] } else { UNREACHED }
    }

    /// Successor pixels of `k` with their step cost (8-connected, no cutting blocked corners).
    #[inline]
    fn for_neighbours(r: &ObstacleRaster, k: usize, mut f: impl FnMut(usize, u32)) {
        let w = r.w as i32;
        let x = (k % r.w) as i32;
        let y = (k / r.w) as i32;
        for (dx, dy, c) in NB {
            let nx = x + dx;
            let ny = y + dy;
            if nx < 0 || ny < 0 || nx >= w || ny >= w {
                continue;
            }
            let nk = (ny * w + nx) as usize;
            if r.blocked[nk] {
                continue;
            }
            if dx != 0 && dy != 0 && (r.blocked[(y * w + nx) as usize] || r.blocked[(ny * w + x) as usize]) {
                continue;
            }
            f(nk, c);
        }
    }

    /// Shortest path cost (in cost units) and pixel path from `start` to `goal` by A*.
    ///
    /// None when either end is blocked or the goal is unreachable.
    pub fn astar(&mut self, r: &ObstacleRaster, start: (usize, usize), goal: (usize, usize)) -> Option<(u32, Vec<(usize, usize)>)> {
        let cost = self.astar_cost(r, start, goal)?;
        let w = r.w;
        let mut path = vec![goal];
        let mut k = goal.1 * w + goal.0;
        let s = start.1 * w + start.0;
        while k != s {
            k = self.parent[k] as usize;
            path.push((k % w, k / w));
        }
        path.reverse();
        Some((cost, path))
    }

    /// Shortest path cost only, by A* with the octile heuristic.
    pub fn astar_cost(&mut self, r: &ObstacleRaster, start: (usize, usize), goal: (usize, usize)) -> Option<u32> {
        if goal.0 >= r.w || goal.1 >= r.w || r.blocked[goal.1 * r.w + goal.0] {
            return None;
        }
        self.astar_to_rect(r, start, (goal.0, goal.1, goal.0, goal.1)).map(|(c, _)| c)
    }

    /// A* from `start` to the nearest free pixel of the inclusive pixel rectangle
    /// `(x0, y0, x1, y1)`; returns the cost and the goal pixel reached.
    pub fn astar_to_rect(
        &mut self,
        r: &ObstacleRaster,
        start: (usize, usize),
        rect: (usize, usize, usize, usize),
    ) -> Option<(u32, (usize, usize))> {
        let w = r.w;
        if start.0 >= w || start.1 >= w {
            return None;
        }
        let s = start.1 * w + start.0;
        if r.blocked[s] {
            return None;
        }
        let (x0, y0, x1, y1) = rect;
        let h = |x: usize, y: usize| octile((x, y), (x.clamp(x0, x1), y.clamp(y0, y1)));
        self.reset(w * w);
        let gen_ = self.generation;
        self.stamp[s] = gen_;
        self.g[s] = 0;
        self.parent[s] = s as u32;
        // Ties on f are broken towards larger g (deeper nodes) to expand fewer pixels.
        let key = |f: u32, g: u32| ((f as u64) << 32) | (u32::MAX - g) as u64;
        self.heap.push(Reverse((key(h(start.0, start.1), 0), s as u32)));
        while let Some(Reverse((_, k))) = self.heap.pop() {
            let k = k as usize;
            if self.closed[k] == gen_ {
                continue;
            }
            self.closed[k] = gen_;
            self.expanded += 1;
            let gk = self.g[k];
            let (kx, ky) = (k % w, k / w);
            if kx >= x0 && kx <= x1 && ky >= y0 && ky <= y1 {
                return Some((gk, (kx, ky)));
            }
            let mut pushes: [(usize, u32); 8] = [(0, 0); 8];
            let mut np = 0;
            Self::for_neighbours(r, k, |nk, c| {
                pushes[np] = (nk, c);
                np += 1;
            });
            for &(nk, c) in &pushes[..np] {
                let ng = gk + c;
                if ng < self.g_of(nk) {
                    self.stamp[nk] = gen_;
                    self.g[nk] = ng;
                    self.parent[nk] = k as u32;
                    self.heap.push(Reverse((key(ng + h(nk % w, nk / w), ng), nk as u32)));
                }
            }
        }
        None
    }

    /// Multi-source Dijkstra: cost from the nearest source to every pixel ([`UNREACHED`] if none).
    ///
    /// Uses a circular bucket queue (Dial's algorithm): step costs are the two integers
    /// [`STRAIGHT`] and [`DIAGONAL`], so buckets replace the heap and a whole field costs
    /// O(pixels) rather than O(pixels log pixels).
    pub fn distance_field(&mut self, r: &ObstacleRaster, sources: &[(usize, usize)]) -> Vec<u32> {
        let padded = PaddedRaster::new(r);
        let dist = self.padded_field(&padded, sources.iter().filter_map(|&(x, y)| padded.index(x, y)));
        let (w, pw) = (r.w, padded.pw);
        let mut out = Vec::with_capacity(w * w);
        for y in 0..w {
            out.extend_from_slice(&dist[(y + 1) * pw + 1..(y + 1) * pw + 1 + w]);
        }
        out
    }

    /// [`RasterSearch::distance_field`] on a raster padded once ([`PaddedRaster`]): the costs
    /// indexed by padded pixel (see [`PaddedRaster::index`]), in this workspace's buffer (valid
    /// until the next search). `sources` are padded indices; blocked ones are skipped.
    pub fn padded_field(&mut self, padded: &PaddedRaster, sources: impl IntoIterator<Item = usize>) -> &[u32] {
        let pw = padded.pw;
        let blocked = &padded.blocked;
        let dist = &mut self.field;
        dist.clear();
        dist.resize(pw * pw, UNREACHED);
        let nb = DIAGONAL as usize + 1;
        let buckets = &mut self.buckets;
        buckets.resize_with(nb, Vec::new);
        buckets.iter_mut().for_each(Vec::clear);
        let mut pending = 0usize;
        for k in sources {
            if k >= blocked.len() || blocked[k] || dist[k] == 0 {
                continue;
            }
            dist[k] = 0;
            buckets[0].push(k as u32);
            pending += 1;
        }
        // Offsets and costs of the eight moves, in the bit order of [`PaddedRaster::moves`].
        let pwi = pw as isize;
        let off: [isize; 8] = [1, -1, pwi, -pwi, pwi + 1, pwi - 1, -pwi + 1, -pwi - 1];
        let cost: [u32; 8] = [STRAIGHT, STRAIGHT, STRAIGHT, STRAIGHT, DIAGONAL, DIAGONAL, DIAGONAL, DIAGONAL];
        let moves = &padded.moves;
        let mut d: u32 = 0;
        let mut cur = std::mem::take(&mut self.current);
        while pending > 0 {
            let b = d as usize % nb;
            std::mem::swap(&mut cur, &mut buckets[b]);
            for &k in &cur {
                pending -= 1;
                let k = k as usize;
                if dist[k] != d {
                    continue; // stale: settled cheaper already
                }
                let ki = k as isize;
                // Only the moves the raster allows from here (free target, no corner cut).
                let mut m = moves[k];
                while m != 0 {
                    let j = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let nk = (ki + off[j]) as usize;
                    let nd = d + cost[j];
                    if nd < dist[nk] {
                        dist[nk] = nd;
                        // (d + c) mod nb, from d mod nb = b without a division (c < nb)
                        let nbk = b + cost[j] as usize;
                        buckets[if nbk >= nb { nbk - nb } else { nbk }].push(nk as u32);
                        pending += 1;
                    }
                }
            }
            cur.clear();
            d += 1;
        }
        self.current = cur;
        self.expanded += ((pw - 2) * (pw - 2)) as u64;
        &self.field
    }
}

/// An obstacle raster with a blocked one-pixel border: neighbours become fixed index offsets
/// with no bounds tests in the Dijkstra's inner loop (about twice as fast as the bounded loop).
/// Built once per raster, shared by every field computed on it.
#[derive(Clone, Debug)]
pub struct PaddedRaster {
    /// Side of the padded raster (the raster's side + 2).
    pub pw: usize,
    /// Blocked flags, row-major over the padded raster.
    pub blocked: Vec<bool>,
    /// Per padded pixel, the moves a path may take from it: bits 0-3 the straight steps
    /// (+x, -x, +y, -y), bits 4-7 the diagonals (+x+y, -x+y, +x-y, -x-y), each set when the pixel
    /// reached is free and, for a diagonal, both straight pixels beside it are free (no corner
    /// cutting). Read once per settled pixel instead of up to 16 blocked flags; 0 on blocked
    /// pixels and the border.
    pub moves: Vec<u8>,
}

impl PaddedRaster {
    /// Pads `r`.
    pub fn new(r: &ObstacleRaster) -> Self {
        let w = r.w;
        let pw = w + 2;
        let mut blocked = vec![true; pw * pw];
        for y in 0..w {
            blocked[(y + 1) * pw + 1..(y + 1) * pw + 1 + w].copy_from_slice(&r.blocked[y * w..(y + 1) * w]);
        }
        let mut moves = vec![0u8; pw * pw];
        let p = pw as isize;
        // (offset, the two straight offsets that must be free; 0 = none for a straight step)
        let steps: [(isize, isize, isize); 8] =
            [(1, 0, 0), (-1, 0, 0), (p, 0, 0), (-p, 0, 0), (p + 1, 1, p), (p - 1, -1, p), (-p + 1, 1, -p), (-p - 1, -1, -p)];
        for y in 1..pw - 1 {
            for x in 1..pw - 1 {
                let k = (y * pw + x) as isize;
                if blocked[k as usize] {
                    continue;
                }
                let free = |o: isize| !blocked[(k + o) as usize];
                let mut m = 0u8;
                for (j, &(o, a, c)) in steps.iter().enumerate() {
                    if free(o) && (a == 0 || (free(a) && free(c))) {
                        m |= 1 << j;
                    }
                }
                moves[k as usize] = m;
            }
        }
        Self { pw, blocked, moves }
    }
    /// Padded index of raster pixel (x, y), None off the raster.
    pub fn index(&self, x: usize, y: usize) -> Option<usize> {
        (x + 2 < self.pw && y + 2 < self.pw).then(|| (y + 1) * self.pw + x + 1)
    }
}

/// Converts a raster path cost to metres.
pub fn cost_to_m(cost: u32, res_m: f64) -> f64 {
    cost as f64 / STRAIGHT as f64 * res_m
}

/// Shortest collision-free path length in metres between two map points on the raster,
/// or None when one end is blocked or no path exists.
///
/// The path runs between the pixels holding the two points; the ends are joined
/// to their pixel centres by straight lines.
pub fn path_length_m(search: &mut RasterSearch, r: &ObstacleRaster, from: Point2, to: Point2) -> Option<f64> {
    let a = r.pixel_of(from)?;
    let b = r.pixel_of(to)?;
    let c = search.astar_cost(r, a, b)?;
    Some(cost_to_m(c, r.res_m) + distance(&from, &r.center(a.0, a.1)) + distance(&to, &r.center(b.0, b.1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raster(w: usize, blocked: &[(usize, usize)]) -> ObstacleRaster {
        let mut r = ObstacleRaster::free(w as f64, 1.0);
        for &(x, y) in blocked {
            r.blocked[y * w + x] = true;
        }
        r
    }

    #[test]
    fn straight_and_diagonal_costs() {
        let r = raster(10, &[]);
        let mut s = RasterSearch::new();
        assert_eq!(s.astar_cost(&r, (0, 0), (5, 0)), Some(5 * STRAIGHT));
        assert_eq!(s.astar_cost(&r, (0, 0), (3, 3)), Some(3 * DIAGONAL));
        assert_eq!(s.astar_cost(&r, (0, 0), (4, 2)), Some(2 * DIAGONAL + 2 * STRAIGHT));
    }

    #[test]
    fn wall_forces_detour_and_enclosure_is_unreachable() {
        // Vertical wall at x = 5 from y = 0..8, gap at the top (y = 8, 9).
        let wall: Vec<_> = (0..8).map(|y| (5, y)).collect();
        let r = raster(10, &wall);
        let mut s = RasterSearch::new();
        let (c, path) = s.astar(&r, (0, 0), (9, 0)).unwrap();
        assert!(c > 9 * STRAIGHT);
        assert!(path.iter().all(|&(x, y)| !r.is_blocked(x, y)));
        let ring = [(3, 3), (4, 3), (5, 3), (3, 4), (5, 4), (3, 5), (4, 5), (5, 5)];
        let r = raster(10, &ring);
        assert_eq!(s.astar_cost(&r, (0, 0), (4, 4)), None);
        assert_eq!(s.distance_field(&r, &[(0, 0)])[4 * 10 + 4], UNREACHED);
    }

    #[test]
    fn no_corner_cutting() {
        let r = raster(3, &[(1, 0), (0, 1)]);
        let mut s = RasterSearch::new();
        assert_eq!(s.astar_cost(&r, (0, 0), (1, 1)), None);
    }
}
