//! The belief map: per-cell probability that a cell holds a target of interest.
//!
//! Each cell carries an independent occupancy probability in [0, 1] (the
//! paper's `B_t(i, j)`). The planner works with its normalised form
//! `P_i = p_i / sum_j p_j` (token reward, sparsity test, target sampling).
//! Keeping cells independent lets the Bayesian "searched, nothing found" and
//! "detection" updates touch one cell at a time and keeps every value a
//! probability, for one target or many.

use crate::PlannerError;
use crate::geom::Point2;
use crate::geom::{Finite, distance};
use crate::grid::{Cell, Grid};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// One Gaussian bump of prior mass, for peaked priors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Peak {
    /// Centre of the bump in map metres.
    #[serde(with = "crate::geom::serde_xy")]
    pub center: Point2,
    /// Standard deviation in metres.
    pub sigma_m: f64,
    /// Relative weight of this bump against the others.
    #[serde(default = "one")]
    pub weight: f64,
}

/// Relative weight below which a cell of a peaked belief is zero.
pub const PEAK_CUTOFF: f64 = 1e-3;

fn one() -> f64 {
    1.0
}

/// Shapes of the initial belief that the planner-side code can build by itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum BeliefShape {
    /// Equal mass in every cell.
    Uniform,
    /// A sum of Gaussian peaks (the paper's sparse "one peak" and "three peaks" beliefs).
    /// Cells below [`PEAK_CUTOFF`] of the highest cell are exactly zero, so the belief is
    /// sparse as in the paper and its non-zero region (the Lawnmower's sweep area) is finite.
    Peaks(Vec<Peak>),
    /// Raw non-negative weights per cell, row-major (j * N + i), N² values.
    Raster(Vec<f64>),
}

impl BeliefShape {
    /// The paper's single-peak prior: one bump in the north-east quarter.
    pub fn one_peak(grid: &Grid) -> Self {
        let l = grid.size_m;
        BeliefShape::Peaks(vec![Peak { center: Point2::new(0.75 * l, 0.75 * l), sigma_m: 0.08 * l, weight: 1.0 }])
    }
    /// The paper's three-peak prior: three separated bumps.
    pub fn three_peaks(grid: &Grid) -> Self {
        let l = grid.size_m;
        BeliefShape::Peaks(vec![
            Peak { center: Point2::new(0.2 * l, 0.8 * l), sigma_m: 0.05 * l, weight: 1.0 },
            Peak { center: Point2::new(0.8 * l, 0.75 * l), sigma_m: 0.05 * l, weight: 1.0 },
            Peak { center: Point2::new(0.7 * l, 0.2 * l), sigma_m: 0.05 * l, weight: 1.0 },
        ])
    }
    /// Relative weight of each cell (not yet scaled), row-major.
    pub fn weights(&self, grid: &Grid) -> Result<Vec<f64>, PlannerError> {
        grid.validate()?;
        let n = grid.len();
        let w = match self {
            BeliefShape::Uniform => vec![1.0; n],
            BeliefShape::Peaks(peaks) => {
                if peaks.is_empty() {
                    return Err(PlannerError::param("belief.peaks", "needs at least one peak"));
                }
                // Evaluating the prior costs cells x peaks: refuse absurd products up front.
                if peaks.len().saturating_mul(n) > 20_000_000 {
                    return Err(PlannerError::param(
                        "belief.peaks",
                        format!("{} peaks on {n} cells is too much work (cells x peaks <= 20 000 000)", peaks.len()),
                    ));
                }
                for (k, p) in peaks.iter().enumerate() {
                    if !(p.sigma_m.is_finite() && p.sigma_m > 0.0) {
                        return Err(PlannerError::param(format!("belief.peaks[{k}].sigma_m"), "must be positive"));
                    }
                    if !(p.weight.is_finite() && p.weight >= 0.0) {
                        return Err(PlannerError::param(format!("belief.peaks[{k}].weight"), "must be non-negative"));
                    }
                    if !p.center.is_finite() {
                        return Err(PlannerError::param(format!("belief.peaks[{k}].center"), "must be finite"));
                    }
                }
                let mut w: Vec<f64> = grid
                    .cells()
                    .map(|c| {
                        let x = grid.center(c);
                        peaks.iter().map(|p| p.weight * (-(distance(&x, &p.center).powi(2)) / (2.0 * p.sigma_m * p.sigma_m)).exp()).sum()
                    })
                    .collect();
                let max = w.iter().cloned().fold(0.0, f64::max);
                w.iter_mut().filter(|x| **x < PEAK_CUTOFF * max).for_each(|x| *x = 0.0);
                w
            }
            BeliefShape::Raster(v) => {
                if v.len() != n {
                    return Err(PlannerError::param(
                        "belief.raster",
                        format!("has {} values, the {}x{} grid needs {}", v.len(), grid.n, grid.n, n),
                    ));
                }
                v.clone()
            }
        };
        check_weights(&w)?;
        Ok(w)
    }
}

fn check_weights(w: &[f64]) -> Result<(), PlannerError> {
    if let Some(k) = w.iter().position(|x| !x.is_finite() || *x < 0.0) {
        return Err(PlannerError::param("belief", format!("cell {k} has weight {} (must be finite and >= 0)", w[k])));
    }
    if w.iter().sum::<f64>() <= 0.0 {
        return Err(PlannerError::param("belief", "has no mass: every cell is zero"));
    }
    Ok(())
}

/// The belief map over the planning grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Belief {
    grid: Grid,
    p: Vec<f64>,
}

impl Belief {
    /// Builds a belief whose cells hold `expected_targets` in total (each cell capped at 1).
    pub fn from_shape(grid: &Grid, shape: &BeliefShape, expected_targets: f64) -> Result<Self, PlannerError> {
        let w = shape.weights(grid)?;
        Self::from_weights(grid, &w, expected_targets)
    }
    /// Builds a belief from raw non-negative weights scaled to `expected_targets` total mass.
    pub fn from_weights(grid: &Grid, w: &[f64], expected_targets: f64) -> Result<Self, PlannerError> {
        grid.validate()?;
        if w.len() != grid.len() {
            return Err(PlannerError::param("belief", format!("has {} cells, grid has {}", w.len(), grid.len())));
        }
        check_weights(w)?;
        if !(expected_targets.is_finite() && expected_targets > 0.0) {
            return Err(PlannerError::param("expected_targets", "must be positive"));
        }
        let s: f64 = w.iter().sum();
        let p = w.iter().map(|x| (x / s * expected_targets).min(1.0)).collect();
        Ok(Self { grid: *grid, p })
    }
    /// Builds a belief directly from occupancy probabilities (each in [0, 1]).
    pub fn from_probabilities(grid: &Grid, p: Vec<f64>) -> Result<Self, PlannerError> {
        grid.validate()?;
        if p.len() != grid.len() {
            return Err(PlannerError::param("belief", format!("has {} cells, grid has {}", p.len(), grid.len())));
        }
        if let Some(k) = p.iter().position(|x| !(x.is_finite() && (0.0..=1.0).contains(x))) {
            return Err(PlannerError::param("belief", format!("cell {k} = {} is not a probability", p[k])));
        }
        Ok(Self { grid: *grid, p })
    }
    /// The grid this belief lives on.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// Occupancy probability of a cell.
    pub fn get(&self, c: Cell) -> f64 {
        self.p[self.grid.index(c)]
    }
    /// Occupancy probabilities, row-major.
    pub fn values(&self) -> &[f64] {
        &self.p
    }
    /// Sum of all occupancy probabilities (expected number of targets left).
    pub fn mass(&self) -> f64 {
        self.p.iter().sum()
    }
    /// The normalised belief `P_i = p_i / sum_j p_j` of every cell (all zero if no mass).
    pub fn normalized(&self) -> Vec<f64> {
        let s = self.mass();
        if s <= 0.0 {
            return vec![0.0; self.p.len()];
        }
        self.p.iter().map(|x| x / s).collect()
    }
    /// Bayesian "searched, nothing found" update of one cell with detection probability `pd`.
    pub fn observe_empty(&mut self, c: Cell, pd: f64) {
        let k = self.grid.index(c);
        let b = self.p[k];
        let pd = pd.clamp(0.0, 1.0);
        let den = 1.0 - pd * b;
        self.p[k] = if den <= 0.0 { 0.0 } else { (b * (1.0 - pd) / den).clamp(0.0, 1.0) };
    }
    /// Bayesian update of one cell after a detection (`pd` true-positive, `pfa` false-positive rate).
    pub fn observe_detection(&mut self, c: Cell, pd: f64, pfa: f64) {
        let k = self.grid.index(c);
        let b = self.p[k];
        let num = b * pd;
        let den = num + (1.0 - b) * pfa;
        self.p[k] = if den <= 0.0 { b } else { (num / den).clamp(0.0, 1.0) };
    }
    /// Sets a cell's probability (for example 0 once its target is confirmed and reported).
    pub fn set(&mut self, c: Cell, p: f64) {
        let k = self.grid.index(c);
        self.p[k] = p.clamp(0.0, 1.0);
    }
    /// Samples `m` distinct cells with probability proportional to the belief (no replacement).
    ///
    /// Returns fewer than `m` cells only when fewer than `m` cells have mass.
    pub fn sample_cells<R: Rng + ?Sized>(&self, m: usize, rng: &mut R, out: &mut Vec<Cell>) {
        out.clear();
        let mut total = self.mass();
        while out.len() < m && total > 1e-300 {
            let mut u = rng.random::<f64>() * total;
            let mut pick = None;
            for (k, &w) in self.p.iter().enumerate() {
                if w <= 0.0 || out.iter().any(|c| self.grid.index(*c) == k) {
                    continue;
                }
                pick = Some(k);
                if u < w {
                    break;
                }
                u -= w;
            }
            let Some(k) = pick else { break };
            out.push(self.grid.cell(k));
            total -= self.p[k];
        }
    }
}

/// A sampler over the normalised belief built once per decision epoch (O(log N²) draws).
#[derive(Clone, Debug)]
pub struct CellSampler {
    cdf: Vec<f64>,
    weights: Vec<f64>,
}

impl CellSampler {
    /// Prepares sampling from a belief.
    pub fn new(b: &Belief) -> Self {
        let weights = b.values().to_vec();
        let mut acc = 0.0;
        let cdf = weights
            .iter()
            .map(|w| {
                acc += w;
                acc
            })
            .collect();
        Self { cdf, weights }
    }
    /// Total mass.
    pub fn total(&self) -> f64 {
        *self.cdf.last().unwrap_or(&0.0)
    }
    /// Draws `m` distinct cell indices proportional to weight (rejection on repeats).
    pub fn sample_distinct<R: Rng + ?Sized>(&self, m: usize, rng: &mut R, out: &mut Vec<u32>) {
        out.clear();
        let total = self.total();
        let nonzero = self.weights.iter().filter(|w| **w > 0.0).count();
        let m = m.min(nonzero);
        let mut tries = 0usize;
        while out.len() < m {
            let u = rng.random::<f64>() * total;
            let k = self.cdf.partition_point(|c| *c <= u).min(self.cdf.len() - 1);
            tries += 1;
            if self.weights[k] > 0.0 && !out.contains(&(k as u32)) {
                out.push(k as u32);
            } else if tries > 64 * (m + 1) {
                // Mass concentrated in a few cells: finish with a deterministic scan so we never spin.
                for (k, w) in self.weights.iter().enumerate() {
                    if out.len() >= m {
                        break;
                    }
                    if *w > 0.0 && !out.contains(&(k as u32)) {
                        out.push(k as u32);
                    }
                }
            }
        }
    }
}
