//! The start check: can the drone leave its start, and how much of the map can it reach?
//!
//! One function, [`MissionSetup::check_start`], judges every front end's start (`sarbox check`,
//! `run`, `compare`, `frontier`, Python), so they cannot disagree. It asks three questions:
//!
//! 1. **Zones over the take-off that open later.** A volume inactive at t = 0 is no wall then,
//!    but the drone must be out of it before it opens. The check finds the shortest way out on
//!    the navigator's rasters and refuses the start when even that takes longer than the zone
//!    stays closed (at the quadrotor's top speed, plus the time to reach it).
//! 2. **A first leg.** The mission's first move is a leg to a neighbouring cell's valid position
//!    (the planner's height adjustment at t = 0), or, when the navigator reaches none of them,
//!    the mission's own fallback: a step aside to the nearest spot clear of every no-fly volume
//!    about to open ([`super::decide::refuge`]). The same navigator and the same fallback decide
//!    here, so a start the mission can leave passes and one it cannot is refused. (Out of a
//!    zone about to open, the navigator accepts only a way out it can fly before the zone
//!    opens, so a first leg it refuses there is reported as that zone's.)
//! 3. **Reachability.** A flood fill from the start over the navigator's inflated rasters at
//!    every height the height adjustment may use (`h_init`, `h_init + dh`, ... up to `h_max`),
//!    8-connected within a height, vertical moves where a pixel is free at both heights. Walls
//!    are the obstacles and the no-fly volumes active for the whole mission; a volume active for
//!    part of it is not a wall (the drone can wait it out or leave before it opens). A start
//!    from which no cell beyond the start cell's neighbours can be reached is walled in, however
//!    open its own cell is; otherwise the check reports how much of the map is reachable.
//!
//! Approximations: the rasters are the navigator's (inflated by the drone radius, the clearance
//! margin and half a pixel diagonal), so a gap the navigator cannot fly is closed here too; a
//! vertical move is allowed where both heights are free at a pixel, so an altitude band thinner
//! than `dh` between two heights is not seen (the navigator still refuses such a climb in flight).

use super::decide::refuge;
use super::setup::MissionSetup;
use crate::physics::navigator::Navigator;
use crate::physics::prism::ActiveSet;
use sarbox_planner::geom::AtHeight;
use sarbox_planner::{Cell, CellAirspace, Move, ObstacleRaster, Point3};
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};
use std::fmt;
use std::sync::Arc;
use thiserror::Error;

/// What the start check found about a start the drone can leave.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartCheck {
    /// The start cell.
    pub cell: Cell,
    /// Cells with at least one point the drone can reach from its start.
    pub reachable_cells: usize,
    /// Cells of the grid.
    pub total_cells: usize,
    /// Share of the map's area the drone can reach, 0 to 1 (raster pixels, any height).
    pub reachable_share: f64,
    /// The no-fly zones over the take-off that open later, and when the drone can be out of each.
    pub zone_exits: Vec<ZoneExit>,
}

/// A no-fly zone over the take-off that opens after take-off.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZoneExit {
    /// The zone's name.
    pub zone: String,
    /// When it opens, mission seconds.
    pub opens_at_s: f64,
    /// The shortest way out, metres.
    pub exit_m: f64,
    /// The earliest the drone can be out (top speed, plus reaching it), seconds.
    pub exit_s: f64,
}

/// Why the drone cannot leave its start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum BoxedInReason {
    /// The start is not over the map.
    OutsideMap,
    /// No neighbouring cell of the start cell has a valid position up to `h_max`.
    NoFreeNeighbour,
    /// The navigator reaches none of the free neighbouring cells, and there is nowhere to step aside to.
    NavigatorBlocked {
        /// Free neighbouring cells tried.
        tried: usize,
    },
    /// Walled in: no cell beyond the start cell's neighbours can be reached.
    Enclosed {
        /// Cells the drone can reach.
        reachable_cells: usize,
        /// Cells of the grid.
        total_cells: usize,
    },
    /// A no-fly zone opens over the take-off before the drone can be out of it.
    CannotLeaveZone {
        /// The zone's name.
        zone: String,
        /// When it opens, mission seconds.
        opens_at_s: f64,
        /// The earliest the drone can be out, seconds (None: no way out at all).
        exit_s: Option<f64>,
    },
}

/// A start the drone cannot leave: the start cell and why.
#[derive(Clone, Debug, PartialEq, Error, Serialize, Deserialize)]
pub struct BoxedIn {
    /// The start cell (None when the start is off the map).
    pub cell: Option<Cell>,
    /// Why.
    pub reason: BoxedInReason,
}

impl fmt::Display for BoxedIn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the drone cannot leave its start")?;
        if let Some(c) = self.cell {
            write!(f, " in cell ({}, {})", c.i, c.j)?;
        }
        write!(f, ": {}", self.reason)
    }
}

impl fmt::Display for BoxedInReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BoxedInReason::OutsideMap => f.write_str("the start is outside the map"),
            BoxedInReason::NoFreeNeighbour => f.write_str("no neighbouring cell of the start cell has a free position up to h_max"),
            BoxedInReason::NavigatorBlocked { tried } => {
                write!(f, "the navigator reaches none of the {tried} free neighbouring cells of the start cell")
            }
            BoxedInReason::Enclosed { reachable_cells, total_cells } => write!(
                f,
                "it is walled in: it can reach only {reachable_cells} of the {total_cells} cells, none beyond the start cell's neighbours"
            ),
            BoxedInReason::CannotLeaveZone { zone, opens_at_s, exit_s: Some(s) } => {
                write!(f, "no-fly zone `{zone}` opens over the take-off at {opens_at_s} s, and the way out takes at least {s:.1} s")
            }
            BoxedInReason::CannotLeaveZone { zone, opens_at_s, exit_s: None } => {
                write!(f, "no-fly zone `{zone}` opens over the take-off at {opens_at_s} s and there is no way out of it")
            }
        }
    }
}

impl fmt::Display for StartCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "reachable: {} of {} cells ({:.0}% of the map)", self.reachable_cells, self.total_cells, 100.0 * self.reachable_share)?;
        for z in &self.zone_exits {
            write!(f, "; leaves no-fly zone `{}` (opens at {} s) in at least {:.1} s", z.zone, z.opens_at_s, z.exit_s)?;
        }
        Ok(())
    }
}

impl MissionSetup {
    /// Checks that the drone can leave its start and reach the map (see the module doc of
    /// `mission/start.rs`); the same check for every front end.
    pub fn check_start(&self) -> Result<StartCheck, BoxedIn> {
        self.check_start_at(self.start)
    }

    /// [`check_start`](Self::check_start) for a drone taking off from `start` (a team's drone;
    /// at the search altitude) instead of the world's start.
    pub fn check_start_at(&self, start: Point3) -> Result<StartCheck, BoxedIn> {
        self.judge_start(start, true).map(|c| c.expect("a full start check reports its coverage"))
    }

    /// [`start_can_leave`](Self::start_can_leave) for a drone taking off from `start`.
    pub fn start_can_leave_at(&self, start: Point3) -> Result<(), BoxedIn> {
        self.judge_start(start, false).map(|_| ())
    }

    /// The verdict of [`check_start`](Self::check_start) alone: the same questions, but the
    /// reachability flood stops at the first point beyond the start cell's neighbours instead of
    /// filling the whole map, so it is cheap on large maps (the importer tries candidate starts
    /// with it).
    pub fn start_can_leave(&self) -> Result<(), BoxedIn> {
        self.start_can_leave_at(self.start)
    }

    /// The start check; with `coverage`, the whole reachable map is measured too.
    fn judge_start(&self, start: Point3, coverage: bool) -> Result<Option<StartCheck>, BoxedIn> {
        let grid = &self.grid;
        let Some(here) = grid.cell_of(start.xy()) else { return Err(BoxedIn { cell: None, reason: BoxedInReason::OutsideMap }) };
        let boxed = |reason| BoxedIn { cell: Some(here), reason };
        let mut nav = Navigator::new(self.limits, self.navigator).map_err(|_| boxed(BoxedInReason::NavigatorBlocked { tried: 0 }))?;
        let layers = Layers::build(self, &mut nav);
        let zone_exits = self.zone_exits(start, &layers).map_err(boxed)?;
        if let Err(why) = self.first_leg(here, start, &mut nav) {
            // Over the take-off of a zone about to open, the first leg is its way out.
            return Err(boxed(match zone_exits.first() {
                Some(z) => BoxedInReason::CannotLeaveZone { zone: z.zone.clone(), opens_at_s: z.opens_at_s, exit_s: Some(z.exit_s) },
                None => why,
            }));
        }
        let total_cells = grid.len();
        let has_far_cells = (0..grid.n).any(|i| (0..grid.n).any(|j| Cell::new(i, j).chebyshev(here) >= 2));
        if !coverage {
            // Stop at the first reachable pixel beyond the start cell's neighbours: `beyond` below.
            let (reach, found) = layers.flood_until(start, |node| layers.cell_of(node).chebyshev(here) >= 2);
            if !found && has_far_cells {
                let (reachable_cells, _, _) = layers.coverage(&reach, here);
                return Err(boxed(BoxedInReason::Enclosed { reachable_cells, total_cells }));
            }
            return Ok(None);
        }
        let (reach, _) = layers.flood_until(start, |_| false);
        let (reachable_cells, reachable_share, beyond) = layers.coverage(&reach, here);
        if !beyond && has_far_cells {
            return Err(boxed(BoxedInReason::Enclosed { reachable_cells, total_cells }));
        }
        Ok(Some(StartCheck { cell: here, reachable_cells, total_cells, reachable_share, zone_exits }))
    }

    /// The mission's first leg: to a neighbouring cell's valid position, else the fallback's step aside.
    fn first_leg(&self, here: Cell, start: Point3, nav: &mut Navigator) -> Result<(), BoxedInReason> {
        let cells = CellAirspace::compute(&self.scene, &self.grid, &self.world.height_params(), 0.0);
        let mut tried = 0;
        for m in Move::ALL {
            let Some(c) = self.grid.step(here, m) else { continue };
            let Some(wp) = cells.waypoint(c, start.xy()) else { continue };
            tried += 1;
            if nav.plan(&self.scene, start, wp, 0.0).is_ok() {
                return Ok(());
            }
        }
        if refuge(&self.scene, nav, &self.grid, start, 0.0).is_some() {
            return Ok(());
        }
        Err(if tried == 0 { BoxedInReason::NoFreeNeighbour } else { BoxedInReason::NavigatorBlocked { tried } })
    }

    /// The no-fly zones over the take-off that open during the mission, each with its shortest
    /// way out; refused when the drone cannot be out before one opens.
    fn zone_exits(&self, start: Point3, layers: &Layers) -> Result<Vec<ZoneExit>, BoxedInReason> {
        let limit = self.world.mission.time_limit_s;
        let mut out = Vec::new();
        for (k, v) in self.scene.no_fly().iter().enumerate() {
            if v.active_at(0.0) || !v.active_during(0.0, limit) {
                continue;
            }
            let only = ActiveSet::of([k]);
            if self.scene.is_free_with(start, &only, 0.0) {
                continue;
            }
            let opens_at_s = v.no_earlier_than_s.unwrap_or(0.0);
            let exit_m = layers.shortest_exit(start, |p| self.scene.is_free_with(p, &only, 0.0));
            let Some(exit_m) = exit_m else {
                return Err(BoxedInReason::CannotLeaveZone { zone: v.name.clone(), opens_at_s, exit_s: None });
            };
            let (v_max, a_max) = (self.limits.max_speed_mps, self.limits.max_accel_mps2);
            let exit_s = exit_m / v_max + v_max / a_max;
            if exit_s >= opens_at_s {
                return Err(BoxedInReason::CannotLeaveZone { zone: v.name.clone(), opens_at_s, exit_s: Some(exit_s) });
            }
            out.push(ZoneExit { zone: v.name.clone(), opens_at_s, exit_m, exit_s });
        }
        Ok(out)
    }
}

/// The navigator's rasters at every height the height adjustment may fly, against the walls of
/// the whole mission (obstacles, and the no-fly volumes active all the time).
struct Layers {
    heights: Vec<f64>,
    rasters: Vec<Arc<ObstacleRaster>>,
    w: usize,
    res_m: f64,
    cell_size_m: f64,
    n: u16,
}

impl Layers {
    fn build(setup: &MissionSetup, nav: &mut Navigator) -> Self {
        let hp = setup.world.height_params();
        let limit = setup.world.mission.time_limit_s;
        let walls = ActiveSet::of(setup.scene.no_fly().iter().enumerate().filter(|(_, v)| v.active_throughout(0.0, limit)).map(|(k, _)| k));
        let mut heights = vec![setup.start.z];
        let mut h = hp.h_init_m;
        while h <= hp.h_max_m + 1e-9 {
            if (h - setup.start.z).abs() > 1e-6 {
                heights.push(h);
            }
            if hp.dh_m <= 0.0 {
                break;
            }
            h += hp.dh_m;
        }
        heights.sort_by(f64::total_cmp);
        let rasters: Vec<_> = heights.iter().map(|&h| nav.raster(&setup.scene, h, &walls)).collect();
        let (w, res_m) = (rasters[0].w, rasters[0].res_m);
        Self { heights, rasters, w, res_m, cell_size_m: setup.grid.cell_size(), n: setup.grid.n }
    }

    fn free(&self, l: usize, x: usize, y: usize) -> bool {
        !self.rasters[l].is_blocked(x, y)
    }

    fn index(&self, l: usize, x: usize, y: usize) -> usize {
        (l * self.w + y) * self.w + x
    }

    /// The free pixels the start is joined to: its own, or the nearest free ones around it
    /// (the raster is inflated, so a start close to a wall sits on a blocked pixel).
    fn seeds(&self, start: Point3) -> Vec<(usize, usize, usize)> {
        let l = self.heights.iter().position(|h| (h - start.z).abs() < 1e-6).unwrap_or(0);
        let r = &self.rasters[l];
        let Some((x0, y0)) = r.pixel_of(start.xy()) else { return Vec::new() };
        for radius in 0..=4i64 {
            let mut found = Vec::new();
            for dy in -radius..=radius {
                for dx in -radius..=radius {
                    let (x, y) = (x0 as i64 + dx, y0 as i64 + dy);
                    if x < 0 || y < 0 || x >= self.w as i64 || y >= self.w as i64 {
                        continue;
                    }
                    if self.free(l, x as usize, y as usize) {
                        found.push((l, x as usize, y as usize));
                    }
                }
            }
            if !found.is_empty() {
                return found;
            }
        }
        Vec::new()
    }

    /// The neighbours of a node: 8 in its layer, and the same pixel one layer up and down.
    fn neighbours(&self, (l, x, y): (usize, usize, usize), mut f: impl FnMut((usize, usize, usize), f64)) {
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                if dx == 0 && dy == 0 {
                    continue;
                }
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx >= self.w as i64 || ny >= self.w as i64 {
                    continue;
                }
                let (nx, ny) = (nx as usize, ny as usize);
                if self.free(l, nx, ny) {
                    let step = if dx != 0 && dy != 0 { std::f64::consts::SQRT_2 } else { 1.0 };
                    f((l, nx, ny), step * self.res_m);
                }
            }
        }
        for nl in [l.wrapping_sub(1), l + 1] {
            if nl < self.heights.len() && self.free(nl, x, y) {
                f((nl, x, y), (self.heights[nl] - self.heights[l]).abs());
            }
        }
    }

    /// The nodes reachable from the start (breadth first), and whether the fill stopped early
    /// at a node where `stop` holds (then only the nodes seen so far are marked).
    fn flood_until(&self, start: Point3, stop: impl Fn((usize, usize, usize)) -> bool) -> (Vec<bool>, bool) {
        let mut seen = vec![false; self.heights.len() * self.w * self.w];
        let mut q = VecDeque::new();
        for s in self.seeds(start) {
            let k = self.index(s.0, s.1, s.2);
            if !seen[k] {
                seen[k] = true;
                q.push_back(s);
            }
        }
        while let Some(node) = q.pop_front() {
            if stop(node) {
                return (seen, true);
            }
            self.neighbours(node, |nb, _| {
                let k = self.index(nb.0, nb.1, nb.2);
                if !seen[k] {
                    seen[k] = true;
                    q.push_back(nb);
                }
            });
        }
        (seen, false)
    }

    /// The grid cell of a node's pixel centre.
    fn cell_of(&self, (_, x, y): (usize, usize, usize)) -> Cell {
        let n = self.n as usize;
        let c = self.rasters[0].center(x, y);
        let i = ((c.x / self.cell_size_m).floor().max(0.0) as usize).min(n - 1);
        let j = ((c.y / self.cell_size_m).floor().max(0.0) as usize).min(n - 1);
        Cell::new(i as u16, j as u16)
    }

    /// Reachable cells, the reachable share of the map's area, and whether any reachable point
    /// lies beyond the start cell's neighbours.
    fn coverage(&self, reach: &[bool], here: Cell) -> (usize, f64, bool) {
        let n = self.n as usize;
        let mut cells = vec![false; n * n];
        let mut pixels = 0usize;
        let mut beyond = false;
        for y in 0..self.w {
            for x in 0..self.w {
                if !(0..self.heights.len()).any(|l| reach[self.index(l, x, y)]) {
                    continue;
                }
                pixels += 1;
                let c = self.cell_of((0, x, y));
                cells[c.j as usize * n + c.i as usize] = true;
                beyond |= c.chebyshev(here) >= 2;
            }
        }
        (cells.iter().filter(|c| **c).count(), pixels as f64 / (self.w * self.w) as f64, beyond)
    }

    /// The length of the shortest way from the start to a pixel where `outside` holds (Dijkstra).
    fn shortest_exit(&self, start: Point3, outside: impl Fn(Point3) -> bool) -> Option<f64> {
        let mut dist = vec![f64::INFINITY; self.heights.len() * self.w * self.w];
        let mut heap = BinaryHeap::new();
        for s in self.seeds(start) {
            let p = self.point(s);
            let d = sarbox_planner::geom::distance(&start, &p);
            let k = self.index(s.0, s.1, s.2);
            if d < dist[k] {
                dist[k] = d;
                heap.push((Reverse(Ordered(d)), s));
            }
        }
        while let Some((Reverse(Ordered(d)), node)) = heap.pop() {
            if d > dist[self.index(node.0, node.1, node.2)] {
                continue;
            }
            if outside(self.point(node)) {
                return Some(d);
            }
            self.neighbours(node, |nb, step| {
                let k = self.index(nb.0, nb.1, nb.2);
                if d + step < dist[k] {
                    dist[k] = d + step;
                    heap.push((Reverse(Ordered(d + step)), nb));
                }
            });
        }
        None
    }

    fn point(&self, (l, x, y): (usize, usize, usize)) -> Point3 {
        self.rasters[l].center(x, y).at_height(self.heights[l])
    }
}

/// An f64 with a total order, for the Dijkstra heap.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ordered(f64);

impl Eq for Ordered {}

impl PartialOrd for Ordered {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ordered {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}
