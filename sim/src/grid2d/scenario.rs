//! The 2D surrogate's scenario: map, building rectangles, no-fly cells, start, prior, targets.

use sarbox_planner::{BeliefShape, Cell, Grid, HeightParams, PlannerError, Point2};
use serde::{Deserialize, Serialize};

use super::World2d;

/// An axis-aligned rectangle in map metres: a building footprint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RectM {
    /// West edge, metres.
    pub x0: f64,
    /// South edge, metres.
    pub y0: f64,
    /// East edge, metres.
    pub x1: f64,
    /// North edge, metres.
    pub y1: f64,
}

impl RectM {
    /// Builds a rectangle from its west, south, east and north edges.
    pub const fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self { x0, y0, x1, y1 }
    }
    /// True when the point lies in the closed rectangle.
    pub fn contains(&self, p: Point2) -> bool {
        p.x >= self.x0 && p.x <= self.x1 && p.y >= self.y0 && p.y <= self.y1
    }
}

/// The paper's three prior belief types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum BeliefKind {
    /// Equal mass everywhere.
    Uniform,
    /// One Gaussian peak (sparse belief with one peak).
    OnePeak,
    /// Three Gaussian peaks (sparse belief with three peaks).
    ThreePeaks,
}

impl BeliefKind {
    /// All three, in the paper's table order.
    pub const ALL: [BeliefKind; 3] = [BeliefKind::Uniform, BeliefKind::OnePeak, BeliefKind::ThreePeaks];
    /// Lower-case identifier used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            BeliefKind::Uniform => "uniform",
            BeliefKind::OnePeak => "one_peak",
            BeliefKind::ThreePeaks => "three_peaks",
        }
    }
    /// Human-readable label used in table headers.
    pub fn label(self) -> &'static str {
        match self {
            BeliefKind::Uniform => "Uniform Belief",
            BeliefKind::OnePeak => "One Peak",
            BeliefKind::ThreePeaks => "Three Peaks",
        }
    }
    /// Parses [`BeliefKind::name`] (also accepts `one-peak`, `onepeak`, ...).
    pub fn from_name(s: &str) -> Option<Self> {
        let k: String = s.chars().filter(|c| c.is_ascii_alphanumeric()).collect::<String>().to_ascii_lowercase();
        match k.as_str() {
            "uniform" => Some(BeliefKind::Uniform),
            "onepeak" => Some(BeliefKind::OnePeak),
            "threepeaks" => Some(BeliefKind::ThreePeaks),
            _ => None,
        }
    }
    /// The belief shape of this kind on a grid (the planner crate's paper priors).
    pub fn shape(self, grid: &Grid) -> BeliefShape {
        match self {
            BeliefKind::Uniform => BeliefShape::Uniform,
            BeliefKind::OnePeak => BeliefShape::one_peak(grid),
            BeliefKind::ThreePeaks => BeliefShape::three_peaks(grid),
        }
    }
}

/// A 2D surrogate scenario: map, obstacles, no-fly cells, start, prior and targets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario2d {
    /// The planning grid (paper: N = 20 over L = 400 m).
    pub grid: Grid,
    /// Building footprints in metres; blocked at every height.
    pub obstacles: Vec<RectM>,
    /// Cells closed wholly to flight (no-fly zones).
    pub no_fly_cells: Vec<Cell>,
    /// Start position of the drone, metres.
    #[serde(with = "sarbox_planner::geom::serde_xy")]
    pub start: Point2,
    /// Prior belief shape.
    pub belief: BeliefShape,
    /// Number of hidden targets M (the paper's 2D runs: 1).
    pub targets: usize,
    /// Probability that entering a target's cell detects it, in (0, 1].
    pub p_detect: f64,
    /// Decision-epoch limit of a run (paper: 100).
    pub epoch_limit: u32,
    /// Pixel size of the obstacle raster, metres.
    pub raster_m: f64,
    /// Radius of the drone-sized ball used in free-space tests, metres.
    pub drone_radius_m: f64,
    /// Valid-position lattice and height adjustment used to decide which cells are legal
    /// (keep equal to the planners' `PlannerConfig::height`).
    pub height: HeightParams,
}

impl Default for Scenario2d {
    fn default() -> Self {
        Self::paper(BeliefKind::Uniform)
    }
}

impl Scenario2d {
    /// The paper-style 2D scenario: 400 m map, N = 20, six buildings, three no-fly cells,
    /// start in the south-west corner cell, one target, p_detect 1, 100 epochs.
    pub fn paper(kind: BeliefKind) -> Self {
        let grid = Grid::new(20, 400.0);
        Self {
            grid,
            obstacles: vec![
                RectM::new(60.0, 140.0, 110.0, 180.0),
                RectM::new(160.0, 40.0, 200.0, 100.0),
                RectM::new(140.0, 220.0, 200.0, 260.0),
                RectM::new(240.0, 140.0, 300.0, 175.0),
                RectM::new(330.0, 200.0, 370.0, 240.0),
                RectM::new(220.0, 330.0, 255.0, 380.0),
            ],
            no_fly_cells: vec![Cell::new(9, 9), Cell::new(10, 9), Cell::new(5, 13)],
            start: Point2::new(10.0, 10.0),
            belief: kind.shape(&grid),
            targets: 1,
            p_detect: 1.0,
            epoch_limit: 100,
            raster_m: 1.0,
            drone_radius_m: 1.0,
            height: HeightParams::default(),
        }
    }
    /// An obstacle-free scenario on `grid` (start at the south-west cell centre), for tests.
    pub fn open(grid: Grid, belief: BeliefShape) -> Self {
        let cs = grid.cell_size();
        Self {
            grid,
            obstacles: Vec::new(),
            no_fly_cells: Vec::new(),
            start: Point2::new(0.5 * cs, 0.5 * cs),
            belief,
            ..Self::paper(BeliefKind::Uniform)
        }
    }
    /// The same scenario with the prior replaced by a paper belief type.
    pub fn with_belief(mut self, kind: BeliefKind) -> Self {
        self.belief = kind.shape(&self.grid);
        self
    }
    /// Checks every field, naming the bad one; never panics.
    pub fn validate(&self) -> Result<(), PlannerError> {
        World2d::new(self).map(|_| ())
    }
}
