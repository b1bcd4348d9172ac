//! Planner choice and parameters, as written in world files and CLI configs.

use crate::PlannerError;
use crate::height::HeightParams;
use crate::pomcp::PomcpConfig;
use serde::{Deserialize, Serialize};

/// Which planner flies the mission.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum PlannerKind {
    /// The paper's Shrinking POMCP: an action sequence per epoch.
    Shrinking,
    /// Plain POMCP ("MCTS" in the paper): one action per epoch.
    Mcts,
    /// Boustrophedon sweep of the non-zero belief region.
    Lawnmower,
    /// Move to the adjacent cell of highest belief.
    Greedy,
}

impl PlannerKind {
    /// All planners, in the paper's order.
    pub const ALL: [PlannerKind; 4] = [PlannerKind::Shrinking, PlannerKind::Mcts, PlannerKind::Lawnmower, PlannerKind::Greedy];
    /// Lower-case name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Shrinking => "shrinking",
            PlannerKind::Mcts => "mcts",
            PlannerKind::Lawnmower => "lawnmower",
            PlannerKind::Greedy => "greedy",
        }
    }
    /// Human-readable name for figures and reports.
    pub fn label(self) -> &'static str {
        match self {
            PlannerKind::Shrinking => "Shrinking POMCP",
            PlannerKind::Mcts => "MCTS (POMCP)",
            PlannerKind::Lawnmower => "Lawnmower",
            PlannerKind::Greedy => "Greedy",
        }
    }
    /// Parses a lower-case name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s.to_ascii_lowercase())
    }
}

/// Leaf evaluation used by the POMCP planners.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum RolloutKind {
    /// A reading of the paper's A* rollout: shortest path length L on the fine raster to the
    /// nearest target cell this particle drew, valued f(L) = gamma^(L / cell size).
    AStar,
    /// The same A* value in expectation over the belief (the default reading):
    /// E[gamma^(L / cell size)] for the nearest remaining target, each target distributed as the
    /// belief outside the cells the simulation entered, instead of the one target cell the
    /// particle happens to hold. Same value as [`RolloutKind::AStar`] on average, without the
    /// particle's draw as noise.
    ExpectedAStar,
    /// Follow the highest-belief unvisited neighbour for `depth` steps, collecting real rewards.
    Greedy {
        /// Rollout length in moves.
        depth: usize,
    },
    /// Uniformly random legal moves to the search horizon (classic POMCP).
    Random,
    /// The paper's rollout text read literally: one uniformly random legal move, valued
    /// f(L) = gamma^(L / cell size) for the A* path from the current position to the next cell's
    /// valid position, then uniformly random moves until terminal (every target captured) or the
    /// search horizon, collecting the model's rewards (captures and alpha-weighted tokens).
    NextCell,
}

/// Which belief the first-visit token R_token and Shrinking's sparsity test P(b) <= P_eps read.
/// The paper leaves it open; both are readings of it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum BeliefReading {
    /// The belief of this decision epoch (after every look so far), normalised: sarbox's default.
    #[default]
    Current,
    /// The belief the planner saw at its first decision epoch, normalised once: a cell keeps the
    /// token and the sparsity it had at the start of the mission.
    Initial,
}

/// Everything that configures a planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Which planner.
    pub kind: PlannerKind,
    /// Search settings (Shrinking and MCTS).
    pub pomcp: PomcpConfig,
    /// Weight alpha of the first-visit belief token in R = R_target + alpha R_token.
    pub alpha: f64,
    /// Sparsity threshold P_eps on the normalised belief: a cell with P > P_eps is non-sparse.
    pub p_eps: f64,
    /// Longest action sequence Shrinking emits per epoch (the paper's max_level).
    pub max_level: usize,
    /// Leaf evaluation.
    pub rollout: RolloutKind,
    /// Which belief the token and the sparsity test read.
    pub token_belief: BeliefReading,
    /// Probability that entering a target's cell captures it, inside the search model.
    pub p_detect: f64,
    /// Pixel size of the fine obstacle raster used by the rollout, metres.
    pub raster_m: f64,
    /// Valid positions and height adjustment.
    pub height: HeightParams,
    /// Keep the search tree between decision epochs (standard POMCP): the next search starts
    /// from the subtree under the actions the drone flew and the observations that arrived,
    /// fresh where the tree holds no such branch (see [`crate::reuse`]). Off by default: on the
    /// bundled worlds it saved no latency (paired, 4 worlds x 10 seeds at 0.5 s per search:
    /// Shrinking +3.4 s [-4.7, +11.6], MCTS +1.2 s [-5.7, +8.1] with reuse; `tree_reuse` bench),
    /// because the camera updates the belief far beyond the cells the tree observes, so the
    /// kept statistics are stale.
    pub reuse_tree: bool,
    /// Move the search model's targets by the world's target motion kernel each simulated step
    /// ([`crate::motion`]), as the world model moves its belief; false = the targets of the
    /// search stand still where the root drew them (Shrinking and MCTS; the baselines read the
    /// world model's belief, which moves either way).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub target_motion_model: bool,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            kind: PlannerKind::Shrinking,
            pomcp: PomcpConfig::default(),
            alpha: 1.0,
            p_eps: 0.005,
            max_level: 10,
            rollout: RolloutKind::ExpectedAStar,
            token_belief: BeliefReading::Current,
            p_detect: 1.0,
            raster_m: 1.0,
            height: HeightParams::default(),
            reuse_tree: false,
            target_motion_model: false,
        }
    }
}

impl PlannerConfig {
    /// The most moves one plan of this planner holds: Shrinking's `max_level`, 1 for MCTS and the
    /// baselines (one action per epoch).
    pub fn max_sequence_len(&self) -> usize {
        if self.kind == PlannerKind::Shrinking { self.max_level } else { 1 }
    }
    /// The default configuration of one planner.
    pub fn of(kind: PlannerKind) -> Self {
        Self { kind, ..Self::default() }
    }
    /// Checks every parameter, naming the bad one.
    pub fn validate(&self) -> Result<(), PlannerError> {
        self.pomcp.validate()?;
        self.height.validate()?;
        if !(self.alpha.is_finite() && self.alpha >= 0.0) {
            return Err(PlannerError::param("alpha", format!("is {}; must be finite and >= 0", self.alpha)));
        }
        if !(0.0..=1.0).contains(&self.p_eps) {
            return Err(PlannerError::param("p_eps", format!("is {}; must be in [0, 1]", self.p_eps)));
        }
        if self.max_level == 0 {
            return Err(PlannerError::param("max_level", "must be at least 1"));
        }
        if !(self.p_detect > 0.0 && self.p_detect <= 1.0) {
            return Err(PlannerError::param("p_detect", format!("is {}; must be in (0, 1]", self.p_detect)));
        }
        if !(self.raster_m.is_finite() && self.raster_m >= 0.05) {
            return Err(PlannerError::param("raster_m", format!("is {}; must be at least 0.05 m", self.raster_m)));
        }
        if let RolloutKind::Greedy { depth: 0 } = self.rollout {
            return Err(PlannerError::param("rollout.depth", "must be at least 1"));
        }
        Ok(())
    }
}
