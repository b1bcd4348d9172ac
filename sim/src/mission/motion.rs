//! The targets' motion of a mission: the world model's walk graph and the planner's kernel,
//! both built once per world from `mission.target_motion` (see [`crate::worldmodel::motion`]).

use crate::world::World;
use crate::worldmodel::motion::{CellGraph, TargetMotion, diffusion_kernel};
use sarbox_planner::TargetKernel;
use std::sync::Arc;

/// What a world's targets' motion model comes to in a mission.
#[derive(Clone, Debug, Default)]
pub(super) struct MissionMotion {
    /// The persistent walk's cell graph (None = diffusion, or static targets).
    pub(super) graph: Option<CellGraph>,
    /// Share of still targets in the walk.
    pub(super) stay_put: f64,
    /// The planner's transition kernel over one planning step (None = static targets).
    pub(super) kernel: Option<Arc<TargetKernel>>,
}

impl MissionMotion {
    /// The motion of `world`'s targets; static (all None) when `target_speed_mps` is 0. One
    /// planning step is the time to cross a cell at the quadrotor's top speed.
    pub(super) fn of_world(world: &World) -> Self {
        let v = world.mission.target_speed_mps;
        if !(v.is_finite() && v > 0.0) {
            return Self::default();
        }
        let grid = world.grid();
        let step_s = grid.cell_size() / world.quadrotor.max_speed_mps.max(1e-3);
        let motion = world.mission.target_motion.clone().unwrap_or(TargetMotion::Diffusion);
        let stay_put = motion.stay_put();
        let graph = CellGraph::of(&motion, world, &grid);
        let kernel = match &graph {
            Some(g) => g.kernel(v, step_s, stay_put),
            None => diffusion_kernel(&grid, v, step_s),
        };
        Self { graph, stay_put, kernel: Some(Arc::new(kernel)) }
    }
}
