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
//! tested), and every later lookup is O(1).
//!
//! The same lengths can be had the other way round: one Dijkstra from a lattice point gives
//! its length to every cell (the raster's paths are reversible, so the numbers are equal bit
//! for bit). The expected-A* leaf needs every cell with belief mass from each lattice point it
//! evaluates; a first search on a fine grid evaluates fewer points than there are such cells
//! (the 1 km town at N = 80: 112 points, 700 cells), so with
//! [`DistanceCache::with_point_fields`] it asks for points' fields there (see `LeafMemo` in
//! `search_pomdp.rs` for the rule; off by default, see that method for why).
//!
//! A [`DistanceCache`] keeps one [`DistanceTable`] per airspace version (a no-fly window
//! that opens and closes again finds its old table) and is shared, thread-safe, by every
//! planner that flies the same world: one mission's epochs, and every seed of an
//! experiment. A field is computed once by whichever planner asks first; its values do
//! not depend on who computed it, so sharing changes speed only, never a result.

use crate::airspace::{Airspace, ObstacleRaster};
use crate::astar::{PaddedRaster, RasterSearch, UNREACHED, cost_to_m};
use crate::geom::{Point2, distance};
use crate::grid::{Cell, Grid};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

/// Tables a cache keeps (the most recently used ones; each is one airspace version).
const TABLES_KEPT: usize = 4;

/// What a table was built for: airspace version and geometry, raster, height, grid, lattice.
type TableKey = (u64, u64, u64);

/// Shortest-path fields shared by every planner flying one world, one table per airspace version.
#[derive(Debug, Default)]
pub struct DistanceCache {
    tables: Mutex<Vec<Arc<DistanceTable>>>,
    computed: Arc<AtomicUsize>,
    sequential: bool,
    point_fields: bool,
}

impl DistanceCache {
    /// An empty cache (tables are built on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty cache whose tables compute every field on the thread that asks for it, never in
    /// parallel: for a clock that charges the planning thread's own CPU time, which would not
    /// see fields computed on other threads. Same values, more wall time.
    pub fn sequential() -> Self {
        Self { sequential: true, ..Self::default() }
    }

    /// This cache, letting a search take one field from each lattice point its leaves need
    /// instead of one per cell with belief mass where that is expected to be fewer fields (see
    /// `LeafMemo` in `search_pomdp.rs`): the same lengths bit for bit, a faster first decision on
    /// a fine grid (the 1 km town at N = 80: 112 fields instead of 700), but over a whole mission
    /// up to twice the field work (later searches need new points until the cells' fields are
    /// taken after all), so off by default.
    pub fn with_point_fields(mut self) -> Self {
        self.point_fields = true;
        self
    }

    /// The table of this airspace (its version at `t_s`), grid, lattice of `k` x `k` points per
    /// cell, raster resolution and height: found, or built (raster only; fields fill lazily).
    pub fn table(&self, air: &dyn Airspace, grid: &Grid, k: usize, res_m: f64, h: f64, t_s: f64) -> Arc<DistanceTable> {
        let key = (
            air.version_at(t_s) ^ air.fingerprint().rotate_left(29),
            res_m.to_bits() ^ h.to_bits().rotate_left(17),
            (grid.n as u64) << 32 | k as u64,
        );
        // A poisoned lock only means another thread panicked mid-lookup; the list is still valid.
        let mut tables = self.tables.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(i) = tables.iter().position(|t| t.key == key && t.grid == *grid) {
            let t = tables.remove(i);
            tables.push(Arc::clone(&t));
            return t;
        }
        let t = Arc::new(DistanceTable::new(
            *grid,
            k,
            key,
            ObstacleRaster::from_airspace(air, res_m, h, t_s),
            Arc::clone(&self.computed),
            self.sequential,
            self.point_fields,
        ));
        tables.push(Arc::clone(&t));
        if tables.len() > TABLES_KEPT {
            tables.remove(0);
        }
        t
    }

    /// Number of shortest-path fields (of a target cell or from a lattice point) computed so far
    /// by all tables (each is one full Dijkstra).
    pub fn fields_computed(&self) -> usize {
        self.computed.load(Ordering::Relaxed)
    }
}

/// Shortest-path lengths from every sample-lattice point of the grid to each target cell, for
/// one airspace version; fields are filled on first use and never change afterwards.
#[derive(Debug)]
pub struct DistanceTable {
    grid: Grid,
    k: usize,
    key: TableKey,
    raster: ObstacleRaster,
    /// The raster with a blocked border, as every field's Dijkstra reads it.
    padded: PaddedRaster,
    /// Padded pixel of each sample-lattice point (cell-major, k*k per cell).
    lattice_px: Vec<u32>,
    /// Free pixels of each cell, padded indices: the sources of its field.
    sources: Vec<Vec<u32>>,
    /// Per target cell: metres from each lattice point (cell-major, k*k per cell); NaN = unreachable.
    fields: Vec<OnceLock<Box<[f32]>>>,
    /// Per lattice point: metres to each cell (row-major); NaN = unreachable. The same numbers
    /// as `fields`, read the other way round: one Dijkstra from the point answers every cell.
    from_fields: Vec<OnceLock<Box<[f32]>>>,
    computed: Arc<AtomicUsize>,
    /// Fill missing fields on the calling thread only ([`DistanceCache::sequential`]).
    sequential: bool,
    /// Searches may take lattice points' fields ([`DistanceCache::with_point_fields`]).
    point_fields: bool,
}

impl DistanceTable {
    fn new(
        grid: Grid,
        k: usize,
        key: TableKey,
        raster: ObstacleRaster,
        computed: Arc<AtomicUsize>,
        sequential: bool,
        point_fields: bool,
    ) -> Self {
        let k = k.max(1);
        let padded = PaddedRaster::new(&raster);
        let cs = grid.cell_size();
        let r = &raster;
        let mut lattice_px = vec![u32::MAX; grid.len() * k * k];
        let mut sources = Vec::with_capacity(grid.len());
        for ci in 0..grid.len() {
            let c = grid.cell(ci);
            for b in 0..k {
                for a in 0..k {
                    let p = Point2::new((c.i as f64 + (a as f64 + 0.5) / k as f64) * cs, (c.j as f64 + (b as f64 + 0.5) / k as f64) * cs);
                    if let Some(i) = r.pixel_of(p).and_then(|(px, py)| padded.index(px, py)) {
                        lattice_px[ci * k * k + b * k + a] = i as u32;
                    }
                }
            }
            // Sources: the free pixels whose centres (x + 0.5) res lie in the cell.
            let (x0, y0) = (c.i as f64 * cs, c.j as f64 * cs);
            let lo = |v: f64| ((v / r.res_m - 0.5).ceil().max(0.0) as usize).min(r.w);
            let mut src = Vec::new();
            for y in lo(y0)..lo(y0 + cs) {
                for x in lo(x0)..lo(x0 + cs) {
                    if !r.is_blocked(x, y)
                        && let Some(i) = padded.index(x, y)
                    {
                        src.push(i as u32);
                    }
                }
            }
            sources.push(src);
        }
        let points = lattice_px.len();
        Self {
            grid,
            k,
            key,
            raster,
            padded,
            lattice_px,
            sources,
            fields: (0..grid.len()).map(|_| OnceLock::new()).collect(),
            from_fields: (0..points).map(|_| OnceLock::new()).collect(),
            computed,
            sequential,
            point_fields,
        }
    }

    /// Computes the fields of `targets` (row-major cell indices) that are still missing, in
    /// parallel. The values do not depend on which thread computes a field, so the table is the
    /// same on any thread count; only the wall time changes.
    pub fn fill(&self, targets: &[usize]) {
        let missing: Vec<usize> = targets.iter().copied().filter(|&t| t < self.fields.len() && self.fields[t].get().is_none()).collect();
        if missing.len() < 2 || self.sequential {
            return; // computed where each is asked for, on the calling thread
        }
        missing.par_iter().for_each_init(RasterSearch::new, |search, &t| {
            self.field(t, search);
        });
    }

    /// Computes the field of every cell now (e.g. to time the cold start, or before sharing).
    pub fn complete(&self, search: &mut RasterSearch) {
        for t in 0..self.grid.len() {
            self.field(t, search);
        }
    }

    /// Number of this table's fields computed so far.
    pub fn fields_ready(&self) -> usize {
        self.fields.iter().filter(|f| f.get().is_some()).count()
    }

    /// True when searches may take lattice points' fields ([`DistanceCache::with_point_fields`]).
    pub fn point_fields(&self) -> bool {
        self.point_fields
    }

    /// True when the field of target cell `t` (row-major) is computed.
    pub fn has_field(&self, t: usize) -> bool {
        self.fields.get(t).is_some_and(|f| f.get().is_some())
    }

    /// True when the lengths from lattice point `li` to every cell are computed.
    pub fn has_from(&self, li: usize) -> bool {
        self.from_fields.get(li).is_some_and(|f| f.get().is_some())
    }

    /// Computes, if missing, the lengths from lattice point `li` (see
    /// [`DistanceTable::lattice_index`]) to every cell: one Dijkstra from the point instead of one
    /// per cell, for a search that needs many cells from few points. Paths on the raster are
    /// reversible (a step costs the same both ways and the corner rule reads the same two
    /// pixels), so each length equals the one the target cell's own field holds at `li`, bit for
    /// bit; [`DistanceTable::length_at`] then reads it from here.
    pub fn fill_from(&self, li: usize, search: &mut RasterSearch) {
        if li < self.from_fields.len() {
            self.from_fields[li].get_or_init(|| {
                self.computed.fetch_add(1, Ordering::Relaxed);
                self.compute_from_field(li, search)
            });
        }
    }

    fn compute_from_field(&self, li: usize, search: &mut RasterSearch) -> Box<[f32]> {
        let px = self.lattice_px[li];
        let dist = search.padded_field(&self.padded, (px != u32::MAX).then_some(px as usize));
        let res = self.raster.res_m;
        // A cell's length is that of its nearest free pixel, as its field's sources are.
        self.sources
            .iter()
            .map(|src| match src.iter().map(|&i| dist[i as usize]).min() {
                Some(d) if d != UNREACHED => cost_to_m(d, res) as f32,
                _ => f32::NAN,
            })
            .collect()
    }

    /// What the table was built for (airspace version and geometry, raster, height, grid,
    /// lattice): equal keys, equal fields.
    pub fn key(&self) -> (u64, u64, u64) {
        self.key
    }

    /// Pixels of the raster one field's Dijkstra runs over (the work unit of a field).
    pub fn field_pixels(&self) -> u64 {
        (self.raster.w as u64) * (self.raster.w as u64)
    }

    /// The fine raster the lengths are measured on.
    pub fn raster(&self) -> &ObstacleRaster {
        &self.raster
    }

    /// Index of the sample-lattice point `p` snaps to (cell-major, k x k per cell), None off the map.
    pub fn lattice_index(&self, p: Point2) -> Option<usize> {
        let c = self.grid.cell_of(p)?;
        let cs = self.grid.cell_size();
        let k = self.k;
        let a = (((p.x - c.i as f64 * cs) / cs * k as f64) as usize).min(k - 1);
        let b = (((p.y - c.j as f64 * cs) / cs * k as f64) as usize).min(k - 1);
        Some(self.grid.index(c) * k * k + b * k + a)
    }

    fn field(&self, t: usize, search: &mut RasterSearch) -> &[f32] {
        self.fields[t].get_or_init(|| {
            self.computed.fetch_add(1, Ordering::Relaxed);
            self.compute_field(self.grid.cell(t), search)
        })
    }

    fn compute_field(&self, target: Cell, search: &mut RasterSearch) -> Box<[f32]> {
        let t = self.grid.index(target);
        let dist = search.padded_field(&self.padded, self.sources[t].iter().map(|&i| i as usize));
        let res = self.raster.res_m;
        self.lattice_px
            .iter()
            .map(|&i| match dist.get(i as usize) {
                Some(&d) if d != UNREACHED => cost_to_m(d, res) as f32,
                _ => f32::NAN,
            })
            .collect()
    }

    /// The length from `from` to `target` if its field is already computed (no work, no mutation).
    pub fn lookup(&self, from: Point2, target: Cell) -> Option<f64> {
        let li = self.lattice_index(from)?;
        let t = self.grid.index(target);
        let d = match self.from_fields[li].get() {
            Some(row) => row[t],
            None => self.fields[t].get()?[li],
        };
        Some(if d.is_nan() { distance(&from, &self.grid.center(target)) } else { d as f64 })
    }

    /// Shortest path length in metres on the fine raster from `from` (snapped to its cell's
    /// nearest sample-lattice point) to the nearest free pixel of `target`. Where no raster
    /// path exists at the planning height (the start pixel is inside an obstacle the drone
    /// overflies, or the target is walled in), falls back to the straight-line distance.
    /// `search` is the scratch the Dijkstra of a missing field runs in.
    pub fn length_m(&self, from: Point2, target: Cell, search: &mut RasterSearch) -> f64 {
        let Some(li) = self.lattice_index(from) else { return f64::INFINITY };
        self.length_at(li, from, self.grid.index(target), search)
    }

    /// [`DistanceTable::length_m`] with `from`'s lattice index `li` (see
    /// [`DistanceTable::lattice_index`]) already known and the target as a row-major index.
    pub fn length_at(&self, li: usize, from: Point2, target: usize, search: &mut RasterSearch) -> f64 {
        let d = match self.from_fields[li].get() {
            Some(row) => row[target],
            None => self.field(target, search)[li],
        };
        if d.is_nan() { distance(&from, &self.grid.center(self.grid.cell(target))) } else { d as f64 }
    }
}
