//! The shortest-path table behind the paper's A* rollout.
//!
//! The paper values a leaf by f(L), L the A* path length on the fine obstacle
//! raster from the drone's exact position to the target cell. Running A*
//! once per rollout (thousands per epoch) is the bottleneck the paper itself
//! fought with C code. Inside the tree the drone only ever stands on a cell's
//! sample-lattice point, so every length is a function of (lattice point,
//! target cell) and is memoised: a miss runs one A* on the fine raster; a
//! target cell asked for often enough gets a whole reverse Dijkstra field
//! (the same lengths, A* and Dijkstra agree exactly on integer costs —
//! tested), after which its lookups are O(1). Everything is kept across
//! iterations and epochs until the airspace changes.

use crate::airspace::{Airspace, ObstacleRaster};
use crate::astar::{RasterSearch, UNREACHED, cost_to_m};
use crate::geom::Vec2;
use crate::grid::{Cell, Grid};
use std::hash::{BuildHasherDefault, Hasher};

/// Shortest-path lengths from every sample-lattice point of the grid to each target cell.
#[derive(Clone, Debug)]
pub struct DistanceTable {
    grid: Grid,
    k: usize,
    key: (u64, u64, u64),
    raster: ObstacleRaster,
    search: RasterSearch,
    /// Per target cell: metres from each lattice point (cell-major, k*k per cell); NaN = unreachable.
    fields: Vec<Option<Box<[f32]>>>,
    computed: usize,
    misses: Vec<u32>,
    memo: std::collections::HashMap<u64, f32, BuildHasherDefault<Mix>>,
    astar_calls: u64,
}

/// Misses on one target cell after which its whole Dijkstra field is computed.
const FIELD_AFTER: u32 = 1;
/// Memo entries kept before the memo is cleared (bounds memory on large grids).
const MEMO_CAP: usize = 4_000_000;

/// A fast hasher for the memo's packed u64 keys (a multiplicative mix; keys are not adversarial).
#[derive(Default, Clone, Copy)]
pub struct Mix(u64);

impl Hasher for Mix {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ *b as u64).wrapping_mul(0x100_0000_01b3);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (x ^ (x >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9) ^ (x >> 32);
    }
}

impl DistanceTable {
    /// An empty table; [`DistanceTable::prepare`] fills the raster.
    pub fn new() -> Self {
        Self {
            grid: Grid::new(1, 1.0),
            k: 1,
            key: (u64::MAX, 0, 0),
            raster: ObstacleRaster::free(1.0, 1.0),
            search: RasterSearch::new(),
            fields: Vec::new(),
            computed: 0,
            misses: Vec::new(),
            memo: Default::default(),
            astar_calls: 0,
        }
    }

    /// Makes the table match this airspace (version at `t_s`), grid, raster resolution and height.
    /// Keeps all computed fields when nothing changed.
    pub fn prepare(&mut self, air: &dyn Airspace, grid: &Grid, k: usize, res_m: f64, h: f64, t_s: f64) {
        let key = (air.version_at(t_s), res_m.to_bits() ^ h.to_bits().rotate_left(17), (grid.n as u64) << 32 | k as u64);
        if key == self.key && grid == &self.grid {
            return;
        }
        self.key = key;
        self.grid = *grid;
        self.k = k.max(1);
        self.raster = ObstacleRaster::from_airspace(air, res_m, h, t_s);
        self.fields = vec![None; grid.len()];
        self.computed = 0;
        self.misses = vec![0; grid.len()];
        self.memo.clear();
    }

    /// Computes the field of every cell now (for static airspaces shared by many runs).
    pub fn complete(&mut self) {
        for t in 0..self.grid.len() {
            if self.fields[t].is_none() {
                let f = self.compute_field(self.grid.cell(t));
                self.fields[t] = Some(f);
            }
        }
    }

    /// True when this table was prepared for the same airspace version, grid, lattice and raster.
    pub fn same_key(&self, other: &DistanceTable) -> bool {
        self.key == other.key && self.grid == other.grid
    }

    /// The length from `from` to `target` if its field is already computed (no work, no mutation).
    pub fn lookup(&self, from: Vec2, target: Cell) -> Option<f64> {
        let li = self.lattice_index(from)?;
        let d = self.fields[self.grid.index(target)].as_ref()?[li];
        Some(if d.is_nan() { from.dist(self.grid.center(target)) } else { d as f64 })
    }

    /// Number of target-cell fields computed so far (each is one full Dijkstra).
    pub fn fields_computed(&self) -> usize {
        self.computed
    }

    /// Number of single A* searches run so far (memo misses before a field existed).
    pub fn astar_calls(&self) -> u64 {
        self.astar_calls
    }

    /// The fine raster the lengths are measured on.
    pub fn raster(&self) -> &ObstacleRaster {
        &self.raster
    }

    fn lattice_index(&self, p: Vec2) -> Option<usize> {
        let c = self.grid.cell_of(p)?;
        let cs = self.grid.cell_size();
        let k = self.k;
        let a = (((p.x - c.i as f64 * cs) / cs * k as f64) as usize).min(k - 1);
        let b = (((p.y - c.j as f64 * cs) / cs * k as f64) as usize).min(k - 1);
        Some(self.grid.index(c) * k * k + b * k + a)
    }

    fn compute_field(&mut self, target: Cell) -> Box<[f32]> {
        let cs = self.grid.cell_size();
        let r = &self.raster;
        let (x0, y0) = (target.i as f64 * cs, target.j as f64 * cs);
        let mut sources = Vec::new();
        for y in 0..r.w {
            let cy = (y as f64 + 0.5) * r.res_m;
            if cy < y0 || cy >= y0 + cs {
                continue;
            }
            for x in 0..r.w {
                let cx = (x as f64 + 0.5) * r.res_m;
                if cx >= x0 && cx < x0 + cs && !r.is_blocked(x, y) {
                    sources.push((x, y));
                }
            }
        }
        let field = self.search.distance_field(&self.raster, &sources);
        let k = self.k;
        let mut out = vec![f32::NAN; self.grid.len() * k * k];
        for ci in 0..self.grid.len() {
            let c = self.grid.cell(ci);
            for b in 0..k {
                for a in 0..k {
                    let p = Vec2::new((c.i as f64 + (a as f64 + 0.5) / k as f64) * cs, (c.j as f64 + (b as f64 + 0.5) / k as f64) * cs);
                    if let Some((px, py)) = self.raster.pixel_of(p) {
                        let d = field[py * self.raster.w + px];
                        if d != UNREACHED {
                            out[ci * k * k + b * k + a] = cost_to_m(d, self.raster.res_m) as f32;
                        }
                    }
                }
            }
        }
        self.computed += 1;
        out.into_boxed_slice()
    }

    fn lattice_point(&self, li: usize) -> Vec2 {
        let k = self.k;
        let c = self.grid.cell(li / (k * k));
        let (a, b) = (li % k, (li / k) % k);
        let cs = self.grid.cell_size();
        Vec2::new((c.i as f64 + (a as f64 + 0.5) / k as f64) * cs, (c.j as f64 + (b as f64 + 0.5) / k as f64) * cs)
    }

    fn astar_length(&mut self, li: usize, target: Cell) -> f32 {
        self.astar_calls += 1;
        let p = self.lattice_point(li);
        let cs = self.grid.cell_size();
        let r = &self.raster;
        let Some(start) = r.pixel_of(p) else { return f32::NAN };
        // Pixels whose centres lie in the target cell.
        let lo = |v: f64| ((v / r.res_m - 0.5).ceil().max(0.0) as usize).min(r.w - 1);
        let hi = |v: f64| (((v / r.res_m - 0.5).ceil() as usize).saturating_sub(1)).min(r.w - 1);
        let (x0, y0) = (target.i as f64 * cs, target.j as f64 * cs);
        let rect = (lo(x0), lo(y0), hi(x0 + cs).max(lo(x0)), hi(y0 + cs).max(lo(y0)));
        match self.search.astar_to_rect(&self.raster, start, rect) {
            Some((c, _)) => cost_to_m(c, self.raster.res_m) as f32,
            None => f32::NAN,
        }
    }

    /// Shortest path length in metres on the fine raster from `from` (snapped to its cell's
    /// nearest sample-lattice point) to the nearest free pixel of `target`. Where no raster
    /// path exists at the planning height (the start pixel is inside an obstacle the drone
    /// overflies, or the target is walled in), falls back to the straight-line distance.
    pub fn length_m(&mut self, from: Vec2, target: Cell) -> f64 {
        let Some(li) = self.lattice_index(from) else { return f64::INFINITY };
        let t = self.grid.index(target);
        let d = if let Some(f) = &self.fields[t] {
            f[li]
        } else {
            let key = (li as u64) << 32 | t as u64;
            match self.memo.get(&key) {
                Some(d) => *d,
                None => {
                    self.misses[t] += 1;
                    if self.misses[t] >= FIELD_AFTER {
                        let f = self.compute_field(target);
                        let d = f[li];
                        self.fields[t] = Some(f);
                        d
                    } else {
                        let d = self.astar_length(li, target);
                        if self.memo.len() >= MEMO_CAP {
                            self.memo.clear();
                        }
                        self.memo.insert(key, d);
                        d
                    }
                }
            }
        };
        if d.is_nan() { from.dist(self.grid.center(target)) } else { d as f64 }
    }
}

impl Default for DistanceTable {
    fn default() -> Self {
        Self::new()
    }
}
