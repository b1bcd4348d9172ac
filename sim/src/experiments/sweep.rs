//! The paper's hyperparameter sweep on the 2D surrogate: discount x alpha x belief, one
//! planner (Shrinking POMCP), many seeds; the numbers of its table in the paper's layout.

use super::ExperimentError;
use super::engine::Spec;
use super::grid2d::{Grid2dSpec, Job2d, Run2dRecord, align, paper_base, planner_err, worlds};
use super::seeds::Seeds;
use super::table::Comparison;
use crate::grid2d::{BeliefKind, Scenario2d};
use sarbox_planner::{PlannerConfig, PlannerKind};
use serde::{Deserialize, Serialize};

/// The paper's hyperparameter sweep: discount x alpha x belief, Shrinking POMCP, many seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SweepSpec {
    /// The map; its `belief` is replaced by each entry of `beliefs`.
    pub scenario: Scenario2d,
    /// Belief types (table column groups).
    pub beliefs: Vec<BeliefKind>,
    /// Discount factors (paper: 0.8, 0.9, 0.995).
    pub discounts: Vec<f64>,
    /// Token weights alpha (paper: 0, 1, 10).
    pub alphas: Vec<f64>,
    /// Planner settings other than discount and alpha (paper: Shrinking, 3000 iterations, c = sqrt 2).
    pub base: PlannerConfig,
    /// Seeds per cell (paper table: at least 30), their base and the shard this spec runs.
    pub seeds: Seeds,
}

impl Default for SweepSpec {
    fn default() -> Self {
        Self {
            scenario: Scenario2d::paper(BeliefKind::Uniform),
            beliefs: BeliefKind::ALL.to_vec(),
            discounts: vec![0.8, 0.9, 0.995],
            alphas: vec![0.0, 1.0, 10.0],
            base: paper_base(),
            seeds: Seeds::new(30),
        }
    }
}

/// The arm label of a sweep cell.
pub fn cell_label(discount: f64, alpha: f64) -> String {
    format!("γ = {discount}, α = {alpha}")
}

impl SweepSpec {
    /// The planner configuration of a cell (scenario facts aligned).
    pub fn config(&self, discount: f64, alpha: f64) -> PlannerConfig {
        let mut c = self.base.clone();
        c.pomcp.discount = discount;
        c.alpha = alpha;
        align(&mut c, &self.scenario);
        c
    }
    /// The cells in table order.
    pub fn cells(&self) -> Vec<(f64, f64)> {
        self.discounts.iter().flat_map(|&d| self.alphas.iter().map(move |&a| (d, a))).collect()
    }
    /// The sweep table of these records.
    pub fn table(&self, records: &[Run2dRecord]) -> SweepTable {
        let groups: Vec<String> = self.beliefs.iter().map(|b| b.label().to_string()).collect();
        let arms: Vec<String> = self.cells().iter().map(|(d, a)| cell_label(*d, *a)).collect();
        SweepTable {
            epoch_limit: self.scenario.epoch_limit,
            beliefs: self.beliefs.clone(),
            cells: self.cells(),
            planner: self.base.kind,
            table: Comparison::build(records, &groups, &arms, None, &super::grid2d::metrics_2d(self.scenario.epoch_limit)),
        }
    }
}

impl Spec for SweepSpec {
    fn seeds(&self) -> &Seeds {
        &self.seeds
    }
    fn seeds_mut(&mut self) -> &mut Seeds {
        &mut self.seeds
    }
}

impl Grid2dSpec for SweepSpec {
    fn job_list(&self) -> Vec<Job2d> {
        let mut out = Vec::new();
        for (d, a) in self.cells() {
            for &belief in &self.beliefs {
                for (seed_index, seed) in self.seeds.iter() {
                    out.push(Job2d { config: self.config(d, a), belief, arm: cell_label(d, a), seed_index, seed });
                }
            }
        }
        out
    }
    fn scenario(&self) -> &Scenario2d {
        &self.scenario
    }
    fn beliefs(&self) -> &[BeliefKind] {
        &self.beliefs
    }
    fn validate(&self) -> Result<(), ExperimentError> {
        self.seeds.validate()?;
        if self.discounts.is_empty() {
            return Err(ExperimentError::spec("discounts", "needs at least one value"));
        }
        if self.alphas.is_empty() {
            return Err(ExperimentError::spec("alphas", "needs at least one value"));
        }
        for (d, a) in self.cells() {
            self.config(d, a).validate().map_err(planner_err)?;
        }
        worlds(&self.scenario, &self.beliefs).map(|_| ())
    }
}

/// The sweep's table: the comparison of its cells plus the paper's layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepTable {
    /// The scenario's epoch limit.
    pub epoch_limit: u32,
    /// Belief types in column order.
    pub beliefs: Vec<BeliefKind>,
    /// (discount, alpha) cells in row order.
    pub cells: Vec<(f64, f64)>,
    /// The planner swept.
    pub planner: PlannerKind,
    /// Per belief and cell, every metric.
    pub table: Comparison,
}

impl SweepTable {
    /// The mean epochs (with its summary) of a cell on a belief.
    pub fn epochs(&self, discount: f64, alpha: f64, belief: BeliefKind) -> Option<crate::metrics::stats::Summary> {
        let row = self.table.row(belief.label(), &cell_label(discount, alpha))?;
        self.table.summary(row, "epochs")
    }
    /// The best cell of a belief type: lowest mean epochs (first in table order on ties).
    pub fn best(&self, belief: BeliefKind) -> Option<(f64, f64)> {
        let mut best: Option<((f64, f64), f64)> = None;
        for &(d, a) in &self.cells {
            if let Some(s) = self.epochs(d, a, belief)
                && best.is_none_or(|(_, m)| s.mean < m && !crate::metrics::stats::approx_eq(s.mean, m))
            {
                best = Some(((d, a), s.mean));
            }
        }
        best.map(|b| b.0)
    }
}
