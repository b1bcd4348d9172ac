//! Motion models of lost targets: how the world model's belief moves between camera frames,
//! and the cell transition kernel the planner's particles move by.
//!
//! A [`TargetMotion`] names the model in the world file (`mission.target_motion`):
//! - `Diffusion` (also what an absent option means): the isotropic 4-neighbour spread of
//!   [`super::WorldModel::predict`]; its spread grows like `sqrt(v L t / 2)` and so depends on
//!   the cell size `L`, and it leaks into buildings;
//! - `Streets`: vehicles on the world's street graph (`streets`, car kinds only): belief mass
//!   moves only between cells that a street joins;
//! - `OnFoot(stay_put: p)`: people on walkable ground (cells whose centre no building covers),
//!   a share `p` of them standing still.
//!
//! # The persistent walk on a cell graph
//! `Streets` and `OnFoot` share one model, a *persistent random walk with heading channels* on
//! a [`CellGraph`] (which 4-neighbour moves are allowed out of each cell). Each cell's mass is
//! split over five channels: arrived heading West, South, East or North, and standing still.
//! Time accumulates; every `L / v` seconds (the time to drive one cell at the target speed `v`)
//! the walk *hops*: the mass of each heading channel leaves its cell through one of the allowed
//! moves that do not turn back (turning back only at a dead end), split evenly over them, and
//! arrives in the neighbour's channel of that move; the still channel stays. A target that
//! drives keeps driving (it does not dither back and forth as in diffusion), so after `t`
//! seconds the belief of a target last seen in one cell lies `floor(v t / L)` cell steps away
//! along the graph: its spread follows `v t`, within one cell size, whatever the cell size
//! (tested in `sim/tests/worldmodel_motion.rs`). This is the same walk as a vehicle route drawn
//! by [`crate::world::streets::StreetGraph::random_route`] (uniform choice at a junction, no
//! U-turn but at a dead end).
//!
//! Mass is conserved by a hop (every channel's mass goes somewhere) except where two flows
//! meet in a cell above occupancy 1, which is clamped, as in diffusion. Mass never enters a
//! cell the graph does not lead into: a building cell (`OnFoot`) or an off-street cell
//! (`Streets`). Mass that starts where the graph has no moves (off the streets, in a building)
//! stays put: the prior of a street model should lie on the streets (`worlds/streets.ron`
//! puts it there); we do not move or delete it, so a prior that disagrees with the graph keeps
//! its meaning there.
//!
//! Diagonal streets are rasterised into a staircase of 4-neighbour cells, so a hop along them
//! covers `L` of staircase for about `L / sqrt(2)` of street: the bound above holds in
//! staircase (Manhattan) length.

use crate::world::World;
use crate::world::geometry::{in_rotated_rect, point_in_polygon};
use crate::world::streets::is_car_kind;
use sarbox_planner::motion::TargetKernel;
use sarbox_planner::{Cell, Finite, Grid, Move, Point2};
use serde::{Deserialize, Serialize};

/// How lost targets move between frames (`mission.target_motion`; absent = `Diffusion`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum TargetMotion {
    /// Isotropic 4-neighbour diffusion at `target_speed_mps` (spread depends on the cell size).
    Diffusion,
    /// Vehicles on the street graph: mass moves only along car streets (`streets`, car kinds).
    Streets,
    /// People on walkable ground (cells no building covers), walking at `target_speed_mps`.
    OnFoot {
        /// Share of the targets that do not move at all, in [0, 1].
        stay_put: f64,
    },
}

impl TargetMotion {
    /// The share of still targets of this model (0 for the driving models).
    pub fn stay_put(&self) -> f64 {
        match self {
            TargetMotion::OnFoot { stay_put } => *stay_put,
            _ => 0.0,
        }
    }
}

/// Most metres between two route points tested against the street graph: a vehicle's route
/// under a `Streets` model must keep within [`ROUTE_ON_STREET_TOLERANCE_M`] of a car street.
pub const ROUTE_ON_STREET_TOLERANCE_M: f64 = 2.0;

/// Which 4-neighbour moves are allowed out of each cell (bit `Move::index()`), row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct CellGraph {
    grid: Grid,
    moves: Vec<u8>,
}

/// The move that undoes `m`.
fn reverse(m: usize) -> usize {
    // W(0) <-> E(2), S(1) <-> N(3).
    (m + 2) % 4
}

impl CellGraph {
    /// The cell-level street adjacency of the world's car streets: every car edge rasterised
    /// into the cells it passes, consecutive cells joined both ways. None without streets.
    pub fn streets(world: &World, grid: &Grid) -> Option<Self> {
        let g = world.streets.as_ref()?;
        let mut moves = vec![0u8; grid.len()];
        let step_m = grid.cell_size() / 16.0;
        for e in g.edges.iter().filter(|e| is_car_kind(&e.kind)) {
            let (Some(&a), Some(&b)) = (g.nodes.get(e.a), g.nodes.get(e.b)) else { continue };
            let len = sarbox_planner::distance(&a, &b);
            if !(len.is_finite() && len > 0.0) {
                continue;
            }
            let samples = (len / step_m).ceil().min(1e6) as usize;
            let mut last: Option<Cell> = None;
            for s in 0..=samples {
                let p = a + (b - a) * (s as f64 / samples as f64);
                let Some(c) = grid.cell_of(p) else { continue };
                if let Some(l) = last
                    && l != c
                {
                    link_cells(grid, &mut moves, l, c);
                }
                last = Some(c);
            }
        }
        Some(Self { grid: *grid, moves })
    }

    /// Walkable ground: every cell whose centre no building (box or polygon footprint) covers,
    /// joined to its walkable 4-neighbours.
    pub fn walkable(world: &World, grid: &Grid) -> Self {
        let covered = |p: Point2| {
            world.buildings.iter().any(|b| in_rotated_rect(p, b.center, b.size, b.yaw_deg, 0.0))
                || world
                    .polygon_buildings
                    .iter()
                    .any(|b| point_in_polygon(p, &b.outline) && !b.holes.iter().any(|h| point_in_polygon(p, h)))
        };
        let free: Vec<bool> = grid.cells().map(|c| !covered(grid.center(c))).collect();
        let mut moves = vec![0u8; grid.len()];
        for c in grid.cells() {
            if !free[grid.index(c)] {
                continue;
            }
            for m in Move::ALL {
                if let Some(n) = grid.step(c, m)
                    && free[grid.index(n)]
                {
                    moves[grid.index(c)] |= 1 << m.index();
                }
            }
        }
        Self { grid: *grid, moves }
    }

    /// The graph of `motion` in `world` (None for `Diffusion`, or `Streets` without streets).
    pub fn of(motion: &TargetMotion, world: &World, grid: &Grid) -> Option<Self> {
        match motion {
            TargetMotion::Diffusion => None,
            TargetMotion::Streets => Self::streets(world, grid),
            TargetMotion::OnFoot { .. } => Some(Self::walkable(world, grid)),
        }
    }

    /// The planning grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// True when a target may move from `c` one cell along `m`.
    pub fn allows(&self, c: Cell, m: Move) -> bool {
        self.moves[self.grid.index(c)] >> m.index() & 1 == 1
    }

    /// True when the graph has any move out of `c` (on a street / walkable).
    pub fn is_on(&self, c: Cell) -> bool {
        self.moves[self.grid.index(c)] != 0
    }

    /// The cell transition kernel of the planner's particles over one planning step of
    /// `step_s` seconds at `speed_mps`: a particle hops with probability `min(1, v step / L)`
    /// to one of the cell's allowed neighbours (evenly), else stays; `stay_put` of the targets
    /// never hop. The planner's particles carry no heading, so this is the walk's cell
    /// marginal: over the few steps of a planning horizon it spreads like the walk.
    pub fn kernel(&self, speed_mps: f64, step_s: f64, stay_put: f64) -> TargetKernel {
        let hop = ((speed_mps * step_s / self.grid.cell_size()).clamp(0.0, 1.0) * (1.0 - stay_put.clamp(0.0, 1.0))).clamp(0.0, 1.0);
        let succ = self
            .grid
            .cells()
            .map(|c| {
                let out: Vec<u32> = Move::ALL
                    .iter()
                    .filter(|&&m| self.allows(c, m))
                    .filter_map(|&m| self.grid.step(c, m))
                    .map(|n| self.grid.index(n) as u32)
                    .collect();
                let mut row = vec![(self.grid.index(c) as u32, if out.is_empty() { 1.0 } else { 1.0 - hop })];
                row.extend(out.iter().map(|&n| (n, hop / out.len() as f64)));
                row.retain(|r| r.1 > 0.0);
                row
            })
            .collect();
        TargetKernel::new(succ)
    }
}

/// Diffusion's kernel for the planner: a particle hops with probability `min(1, v step / L)`
/// to one of the in-map 4-neighbours, each a quarter (the rest stays), as
/// [`super::WorldModel::predict`] spreads the belief.
pub fn diffusion_kernel(grid: &Grid, speed_mps: f64, step_s: f64) -> TargetKernel {
    let out = (speed_mps * step_s / grid.cell_size()).clamp(0.0, 1.0);
    let succ = grid
        .cells()
        .map(|c| {
            let ns: Vec<u32> = Move::ALL.iter().filter_map(|&m| grid.step(c, m)).map(|n| grid.index(n) as u32).collect();
            let mut row = vec![(grid.index(c) as u32, 1.0 - out * ns.len() as f64 / 4.0)];
            row.extend(ns.iter().map(|&n| (n, out / 4.0)));
            row.retain(|r| r.1 > 0.0);
            row
        })
        .collect();
    TargetKernel::new(succ)
}

/// Joins two cells a street passes in turn (both ways); a street that crosses a cell corner
/// diagonally goes through the corner cell on the x side (a 4-neighbour staircase).
fn link_cells(grid: &Grid, moves: &mut [u8], a: Cell, b: Cell) {
    let di = b.i as i32 - a.i as i32;
    let dj = b.j as i32 - a.j as i32;
    if di.abs() + dj.abs() == 1 {
        link(grid, moves, a, b);
        return;
    }
    if di.abs() == 1 && dj.abs() == 1 {
        // A street crossing a cell corner: through the corner cell on the x side.
        let mid = Cell::new(b.i, a.j);
        link(grid, moves, a, mid);
        link(grid, moves, mid, b);
    }
    // Larger jumps cannot happen with samples 1/16 of a cell apart.
}

fn link(grid: &Grid, moves: &mut [u8], a: Cell, b: Cell) {
    for m in Move::ALL {
        if grid.step(a, m) == Some(b) {
            moves[grid.index(a)] |= 1 << m.index();
            moves[grid.index(b)] |= 1 << reverse(m.index());
        }
    }
}

/// Channels of the walk per cell: four arrival headings (in `Move::ALL` order) and still.
const CHANNELS: usize = 5;
const STILL: usize = 4;

/// The walk's state beside the belief: per cell, the shares of its mass in each channel, and
/// the seconds accumulated towards the next hop.
#[derive(Clone, Debug, PartialEq)]
pub struct PersistentWalk {
    graph: CellGraph,
    speed_mps: f64,
    stay_put: f64,
    /// Per cell, `CHANNELS` shares summing to 1.
    shares: Vec<[f64; CHANNELS]>,
    pending_s: f64,
}

impl PersistentWalk {
    /// A walk on `graph` at `speed_mps` with `stay_put` of the targets still; every cell's moving
    /// mass starts spread evenly over the four headings.
    pub fn new(graph: CellGraph, speed_mps: f64, stay_put: f64) -> Self {
        let s = stay_put.clamp(0.0, 1.0);
        let m = (1.0 - s) / 4.0;
        let shares = vec![[m, m, m, m, s]; graph.grid.len()];
        Self { graph, speed_mps, stay_put: s, shares, pending_s: 0.0 }
    }

    /// The cell graph the walk moves on.
    pub fn graph(&self) -> &CellGraph {
        &self.graph
    }

    /// Seconds of one hop (one cell at the target speed); infinite when the targets stand still.
    pub fn hop_s(&self) -> f64 {
        if self.speed_mps > 0.0 { self.graph.grid.cell_size() / self.speed_mps } else { f64::INFINITY }
    }

    /// Moves `values` (the belief, row-major) on by `dt_s` seconds: as many hops as whole
    /// [`hop_s`](Self::hop_s) periods have accumulated. Returns true when it hopped.
    pub fn advance(&mut self, values: &mut [f64], dt_s: f64) -> bool {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return false;
        }
        let hop = self.hop_s();
        if !hop.is_finite() {
            return false;
        }
        let mut hopped = false;
        self.pending_s += dt_s;
        // A relative epsilon so that frames summing to a whole hop do hop.
        while self.pending_s >= hop * (1.0 - 1e-9) {
            self.pending_s -= hop;
            self.hop(values);
            hopped = true;
        }
        self.pending_s = self.pending_s.max(0.0);
        hopped
    }

    /// One hop of every channel (see the module doc).
    fn hop(&mut self, values: &mut [f64]) {
        let g = &self.graph.grid;
        let mut next = vec![[0.0; CHANNELS]; g.len()];
        for c in g.cells() {
            let k = g.index(c);
            let mass = values[k];
            if mass <= 0.0 {
                continue;
            }
            let sh = self.shares[k];
            next[k][STILL] += mass * sh[STILL];
            let allowed = self.graph.moves[k];
            for h in 0..4 {
                let m = mass * sh[h];
                if m <= 0.0 {
                    continue;
                }
                if allowed == 0 {
                    // Off the graph: the mass stays where it is.
                    next[k][h] += m;
                    continue;
                }
                let ahead = allowed & !(1 << reverse(h));
                let options = if ahead != 0 { ahead } else { allowed };
                let n_opt = options.count_ones() as f64;
                for (o, mv) in Move::ALL.iter().enumerate() {
                    if options >> o & 1 == 1
                        && let Some(n) = g.step(c, *mv)
                    {
                        next[g.index(n)][o] += m / n_opt;
                    }
                }
            }
        }
        for (k, ch) in next.iter().enumerate() {
            let total: f64 = ch.iter().sum();
            values[k] = total.clamp(0.0, 1.0);
            if total > 0.0 {
                let mut s = [0.0; CHANNELS];
                for h in 0..CHANNELS {
                    s[h] = ch[h] / total;
                }
                self.shares[k] = s;
            } else {
                let m = (1.0 - self.stay_put) / 4.0;
                self.shares[k] = [m, m, m, m, self.stay_put];
            }
        }
    }
}

/// The problems of a world's motion model: `stay_put` outside [0, 1], a `Streets` model
/// without car streets, and (under `Streets`) a vehicle route that leaves the car streets by
/// more than [`ROUTE_ON_STREET_TOLERANCE_M`] (each route point and each leg, sampled every
/// metre). Paths name the field.
pub(crate) fn motion_issues(w: &World) -> Vec<crate::world::error::Issue> {
    use crate::world::error::Issue;
    let mut out = Vec::new();
    match &w.mission.target_motion {
        None | Some(TargetMotion::Diffusion) => {}
        Some(TargetMotion::OnFoot { stay_put }) => {
            if !(stay_put.is_finite() && (0.0..=1.0).contains(stay_put)) {
                out.push(Issue::new(
                    "mission.target_motion.stay_put",
                    format!("is {stay_put}; must be in [0, 1] (the share of targets that do not move)"),
                ));
            }
        }
        Some(TargetMotion::Streets) => {
            let edges: Vec<(Point2, Point2)> = w
                .streets
                .iter()
                .flat_map(|g| {
                    g.edges.iter().filter(|e| is_car_kind(&e.kind)).filter_map(|e| Some((*g.nodes.get(e.a)?, *g.nodes.get(e.b)?)))
                })
                .collect();
            if edges.is_empty() {
                out.push(Issue::new(
                    "mission.target_motion",
                    "is Streets, but the world has no car street (a `streets` graph with edges of a car kind, e.g. \"residential\")",
                ));
                return out;
            }
            let off =
                |p: Point2| edges.iter().map(|&(a, b)| crate::world::geometry::dist_point_segment(p, a, b)).fold(f64::INFINITY, f64::min);
            let tol = ROUTE_ON_STREET_TOLERANCE_M;
            for (i, veh) in w.vehicles.iter().enumerate() {
                let Some(r) = &veh.route else { continue };
                if !veh.position.is_finite() || r.waypoints.iter().any(|p| !p.is_finite()) {
                    continue; // reported by the route checks
                }
                let d = off(veh.position);
                if d > tol {
                    out.push(Issue::new(
                        format!("vehicles[{i}].position"),
                        format!("starts a route {d:.1} m from the nearest car street; under target_motion: Streets a route keeps within {tol} m of one"),
                    ));
                    continue;
                }
                for (k, (a, b)) in r.legs(veh.position).enumerate() {
                    let len = sarbox_planner::distance(&a, &b);
                    let n = (len.ceil() as usize).clamp(1, 100_000);
                    let worst = (0..=n)
                        .map(|s| a + (b - a) * (s as f64 / n as f64))
                        .map(|p| (off(p), p))
                        .fold((0.0, a), |m, x| if x.0 > m.0 { x } else { m });
                    if worst.0 > tol {
                        // The Loop's closing leg back to the start has no waypoint of its own.
                        let (path, leg) = if k < r.waypoints.len() {
                            (format!("vehicles[{i}].route.waypoints[{k}]"), "the leg to this waypoint")
                        } else {
                            (format!("vehicles[{i}].route"), "the closing leg back to the start")
                        };
                        out.push(Issue::new(
                            path,
                            format!(
                                "{leg} passes ({:.1}, {:.1}), {:.1} m from the nearest car street; under target_motion: Streets a route keeps within {tol} m of one",
                                worst.1.x,
                                worst.1.y,
                                worst.0
                            ),
                        ));
                        break;
                    }
                }
            }
        }
    }
    out
}
