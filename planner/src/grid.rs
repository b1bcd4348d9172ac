//! The planning grid: the L x L map cut into N x N cells, and the four moves.

use crate::geom::Point2;
use serde::{Deserialize, Serialize};

/// Largest grid side N any sarbox grid may have (a million cells; the paper uses 20). World
/// files and 2D scenarios both refuse more, before anything of that size is allocated.
pub const MAX_GRID_N: u16 = 1000;

/// One grid cell, `(i, j)` = (column counted east, row counted north).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Cell {
    /// Column index, 0 at the west edge.
    pub i: u16,
    /// Row index, 0 at the south edge.
    pub j: u16,
}

impl Cell {
    /// Builds a cell from its column and row.
    pub const fn new(i: u16, j: u16) -> Self {
        Self { i, j }
    }
    /// Manhattan distance in cells.
    pub fn manhattan(self, o: Cell) -> u32 {
        (self.i as i32 - o.i as i32).unsigned_abs() + (self.j as i32 - o.j as i32).unsigned_abs()
    }
    /// Chebyshev (king-move) distance in cells: 1 for the eight cells around this one.
    pub fn chebyshev(self, o: Cell) -> u32 {
        (self.i as i32 - o.i as i32).unsigned_abs().max((self.j as i32 - o.j as i32).unsigned_abs())
    }
}

/// The paper's action set: move to the adjacent cell West, South, East or North.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Move {
    /// One cell towards -x.
    West,
    /// One cell towards -y.
    South,
    /// One cell towards +x.
    East,
    /// One cell towards +y.
    North,
}

impl Move {
    /// All four moves in the paper's order (W, S, E, N); index = action id.
    pub const ALL: [Move; 4] = [Move::West, Move::South, Move::East, Move::North];
    /// Column and row offset of the move.
    pub const fn delta(self) -> (i32, i32) {
        match self {
            Move::West => (-1, 0),
            Move::South => (0, -1),
            Move::East => (1, 0),
            Move::North => (0, 1),
        }
    }
    /// Action id 0..4 used in search trees.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// The N x N planning grid over an L x L map whose south-west corner is the origin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Cells per side (the paper's N).
    pub n: u16,
    /// Map side length in metres (the paper's L).
    pub size_m: f64,
}

impl Grid {
    /// Builds a grid; callers validate with [`Grid::validate`].
    pub const fn new(n: u16, size_m: f64) -> Self {
        Self { n, size_m }
    }
    /// Checks N > 0 and L finite and positive.
    pub fn validate(&self) -> Result<(), crate::PlannerError> {
        if self.n == 0 {
            return Err(crate::PlannerError::param("grid.n", "must be at least 1"));
        }
        if !(self.size_m.is_finite() && self.size_m > 0.0) {
            return Err(crate::PlannerError::param("grid.size_m", "must be a positive finite length"));
        }
        Ok(())
    }
    /// Side of one cell in metres (L / N).
    pub fn cell_size(&self) -> f64 {
        self.size_m / self.n as f64
    }
    /// Number of cells (N²).
    pub fn len(&self) -> usize {
        self.n as usize * self.n as usize
    }
    /// True for a 0 x 0 grid.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// Row-major index of a cell (j * N + i).
    pub fn index(&self, c: Cell) -> usize {
        c.j as usize * self.n as usize + c.i as usize
    }
    /// Cell of a row-major index.
    pub fn cell(&self, idx: usize) -> Cell {
        Cell::new((idx % self.n as usize) as u16, (idx / self.n as usize) as u16)
    }
    /// The cell holding a point, or None outside the map.
    pub fn cell_of(&self, p: Point2) -> Option<Cell> {
        if !(p.x >= 0.0 && p.y >= 0.0 && p.x <= self.size_m && p.y <= self.size_m) {
            return None;
        }
        let cs = self.cell_size();
        let last = self.n as f64 - 1.0;
        let i = (p.x / cs).floor().min(last);
        let j = (p.y / cs).floor().min(last);
        Some(Cell::new(i as u16, j as u16))
    }
    /// Centre of a cell in metres.
    pub fn center(&self, c: Cell) -> Point2 {
        let cs = self.cell_size();
        Point2::new((c.i as f64 + 0.5) * cs, (c.j as f64 + 0.5) * cs)
    }
    /// The neighbour reached by a move, or None if it leaves the map.
    pub fn step(&self, c: Cell, m: Move) -> Option<Cell> {
        let (di, dj) = m.delta();
        let i = c.i as i32 + di;
        let j = c.j as i32 + dj;
        if i < 0 || j < 0 || i >= self.n as i32 || j >= self.n as i32 { None } else { Some(Cell::new(i as u16, j as u16)) }
    }
    /// Iterates over all cells in row-major order.
    pub fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        (0..self.len()).map(|k| self.cell(k))
    }
}
