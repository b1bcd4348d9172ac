//! The shortest-path table behind the paper's A* rollout.
//!
//! The paper values a leaf by f(L), L the A* path length on the fine obstacle
//! raster from the drone's exact position to the target cell. Running A*
//! once per rollout (thousands per epoch) is the bottleneck the paper itself
//! fought with C code. Inside the tree the drone only ever stands on a cell's
//! sample-lattice point, so every length is a function of (lattice point,
//! target cell): the first time a target cell is asked for, one reverse
//! multi-source Dijkstra over the same raster gives its length from every
//! lattice point (A* and Dijkstra agree exactly on these integer costs —
//! tested), and every later lookup is O(1). Tables are kept across iterations
//! and epochs, and per airspace version, so a no-fly window that opens and
//! closes again finds its old table.

use crate::airspace::{Airspace, ObstacleRaster};
use crate::astar::{RasterSearch, UNREACHED, cost_to_m};
use crate::geom::Vec2;
use crate::grid::{Cell, Grid};

/// Tables kept for airspace versions other than the current one.
const RETIRED_CAP: usize = 3;

#[derive(Clone, Debug)]
struct TableState {
    grid: Grid,
    k: usize,
    key: (u64, u64, u64),
    raster: ObstacleRaster,
    /// Per target cell: metres from each lattice point (cell-major, k*k per cell); NaN = unreachable.
    fields: Vec<Option<Box<[f32]>>>,
}

/// Shortest-path lengths from every sample-lattice point of the grid to each target cell.
#[derive(Clone, Debug)]
pub struct DistanceTable {
    cur: TableState,
    retired: Vec<TableState>,
    search: RasterSearch,
    computed: usize,
}

impl DistanceTable {
    /// An empty table; [`DistanceTable::prepare`] fills the raster.
    pub fn new() -> Self {
        Self {
            cur: TableState {
                grid: Grid::new(1, 1.0),
                k: 1,
                key: (u64::MAX, 0, 0),
                raster: ObstacleRaster::free(1.0, 1.0),
                fields: vec![None],
            },
            retired: Vec::new(),
            search: RasterSearch::new(),
            computed: 0,
        }
    }

    /// Makes the table match this airspace (version at `t_s`), grid, raster resolution and height.
    /// Keeps computed fields when nothing changed, and brings back a recent version's table.
    pub fn prepare(&mut self, air: &dyn Airspace, grid: &Grid, k: usize, res_m: f64, h: f64, t_s: f64) {
        let key = (
            air.version_at(t_s) ^ air.fingerprint().rotate_left(29),
            res_m.to_bits() ^ h.to_bits().rotate_left(17),
            (grid.n as u64) << 32 | k as u64,
        );
        if key == self.cur.key && grid == &self.cur.grid {
            return;
        }
        let next = match self.retired.iter().position(|s| s.key == key && s.grid == *grid) {
            Some(i) => self.retired.remove(i),
            None => TableState {
                grid: *grid,
                k: k.max(1),
                key,
                raster: ObstacleRaster::from_airspace(air, res_m, h, t_s),
                fields: vec![None; grid.len()],
            },
        };
        let old = std::mem::replace(&mut self.cur, next);
        if old.key.0 != u64::MAX {
            self.retired.push(old);
            if self.retired.len() > RETIRED_CAP {
                self.retired.remove(0);
            }
        }
    }

    /// Computes the field of every cell now (for static airspaces shared by many runs).
    pub fn complete(&mut self) {
        for t in 0..self.cur.grid.len() {
            self.field(t);
        }
    }

    /// True when this table was prepared for the same airspace version, grid, lattice and raster.
    pub fn same_key(&self, other: &DistanceTable) -> bool {
        self.cur.key == other.cur.key && self.cur.grid == other.cur.grid
    }

    /// Number of target-cell fields computed so far (each is one full Dijkstra).
    pub fn fields_computed(&self) -> usize {
        self.computed
    }

    /// The fine raster the lengths are measured on.
    pub fn raster(&self) -> &ObstacleRaster {
        &self.cur.raster
    }

    fn lattice_index(&self, p: Vec2) -> Option<usize> {
        let s = &self.cur;
        let c = s.grid.cell_of(p)?;
        let cs = s.grid.cell_size();
        let k = s.k;
        let a = (((p.x - c.i as f64 * cs) / cs * k as f64) as usize).min(k - 1);
        let b = (((p.y - c.j as f64 * cs) / cs * k as f64) as usize).min(k - 1);
        Some(s.grid.index(c) * k * k + b * k + a)
    }

    fn field(&mut self, t: usize) -> &[f32] {
        if self.cur.fields[t].is_none() {
            let f = self.compute_field(self.cur.grid.cell(t));
            self.cur.fields[t] = Some(f);
            self.computed += 1;
        }
        self.cur.fields[t].as_deref().expect("filled above")
    }

    fn compute_field(&mut self, target: Cell) -> Box<[f32]> {
        let s = &self.cur;
        let cs = s.grid.cell_size();
        let r = &s.raster;
        let (x0, y0) = (target.i as f64 * cs, target.j as f64 * cs);
        // Sources: the free pixels whose centres (x + 0.5) res lie in the target cell.
        let lo = |v: f64| ((v / r.res_m - 0.5).ceil().max(0.0) as usize).min(r.w);
        let mut sources = Vec::new();
        for y in lo(y0)..lo(y0 + cs) {
            for x in lo(x0)..lo(x0 + cs) {
                if !r.is_blocked(x, y) {
                    sources.push((x, y));
                }
            }
        }
        let field = self.search.distance_field(r, &sources);
        let k = s.k;
        let mut out = vec![f32::NAN; s.grid.len() * k * k];
        for ci in 0..s.grid.len() {
            let c = s.grid.cell(ci);
            for b in 0..k {
                for a in 0..k {
                    let p = Vec2::new((c.i as f64 + (a as f64 + 0.5) / k as f64) * cs, (c.j as f64 + (b as f64 + 0.5) / k as f64) * cs);
                    if let Some((px, py)) = r.pixel_of(p) {
                        let d = field[py * r.w + px];
                        if d != UNREACHED {
                            out[ci * k * k + b * k + a] = cost_to_m(d, r.res_m) as f32;
                        }
                    }
                }
            }
        }
        out.into_boxed_slice()
    }

    /// The length from `from` to `target` if its field is already computed (no work, no mutation).
    pub fn lookup(&self, from: Vec2, target: Cell) -> Option<f64> {
        let li = self.lattice_index(from)?;
        let d = self.cur.fields[self.cur.grid.index(target)].as_ref()?[li];
        Some(if d.is_nan() { from.dist(self.cur.grid.center(target)) } else { d as f64 })
    }

    /// Shortest path length in metres on the fine raster from `from` (snapped to its cell's
    /// nearest sample-lattice point) to the nearest free pixel of `target`. Where no raster
    /// path exists at the planning height (the start pixel is inside an obstacle the drone
    /// overflies, or the target is walled in), falls back to the straight-line distance.
    pub fn length_m(&mut self, from: Vec2, target: Cell) -> f64 {
        let Some(li) = self.lattice_index(from) else { return f64::INFINITY };
        let t = self.cur.grid.index(target);
        let d = self.field(t)[li];
        if d.is_nan() { from.dist(self.cur.grid.center(target)) } else { d as f64 }
    }
}

impl Default for DistanceTable {
    fn default() -> Self {
        Self::new()
    }
}
