//! Plug your own planner into the 3D mission loop through the `Planner` trait.
//!
//! `BeliefHopper` looks at the four neighbouring cells, prefers unvisited ones with the most
//! belief, and flies to the cell centre at the lowest free altitude. The mission loop calls it
//! at every decision epoch (waypoint reached or unreachable) exactly like the built-in planners.
//!
//! The example flies one mission with it, then enters it into the paired comparison next to
//! Shrinking POMCP and the lawnmower (same world, same seeds; the table's paired rows are
//! `planner − lawnmower`).
//!
//! `cargo run --release --example custom_planner`

use sarbox_planner::geom::AtHeight;
use sarbox_planner::{Cell, Move, Observation, Plan, PlanStats, PlanStep, Planner, PlannerError, PlannerKind, SimRng};
use sarbox_sim::experiments::engine::NoStore;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, UserPlanner, run_with};
use sarbox_sim::mission::{MissionOptions, run_mission};
use sarbox_sim::world::World;

struct BeliefHopper {
    /// Altitudes tried in order, metres.
    heights: Vec<f64>,
}

impl Planner for BeliefHopper {
    fn name(&self) -> &str {
        "belief_hopper"
    }

    fn plan(&mut self, obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        let grid = *obs.belief.grid();
        let here = grid.cell_of(obs.position.xy()).ok_or_else(|| PlannerError::param("position", "outside the map"))?;
        let mut best: Option<(f64, PlanStep)> = None;
        for m in [Move::West, Move::South, Move::East, Move::North] {
            let Some(c): Option<Cell> = grid.step(here, m) else { continue };
            if obs.unreachable.contains(&c) {
                continue;
            }
            let centre = grid.center(c);
            // The lowest altitude where a drone-sized ball at the cell centre is free right now.
            let Some(h) = self.heights.iter().copied().find(|h| obs.airspace.is_free(centre.at_height(*h), obs.time_s)) else { continue };
            let visited = obs.visited[grid.index(c)];
            let score = obs.belief.get(c) + if visited { 0.0 } else { 1.0 };
            if best.as_ref().is_none_or(|(s, _)| score > *s) {
                best = Some((score, PlanStep { cell: c, waypoint: centre.at_height(h) }));
            }
        }
        let step = best.map(|(_, s)| s).ok_or_else(|| PlannerError::param("airspace", "every neighbour is blocked"))?;
        Ok(Plan { steps: vec![step], stats: PlanStats::default() })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let world = World::load(concat!(env!("CARGO_MANIFEST_DIR"), "/worlds/small.ron"))?;
    let hp = world.height_params();
    let heights: Vec<f64> = (0..).map(|k| hp.h_init_m + k as f64 * hp.dh_m).take_while(|h| *h <= hp.h_max_m).collect();

    // 1. One mission, flown exactly like a built-in planner's.
    let mut planner = BeliefHopper { heights: heights.clone() };
    let report = run_mission(&world, &mut planner, &MissionOptions { seed: 7, ..MissionOptions::default() })?;
    print!("{}", sarbox::runfolder::summary_text(&report));
    let fallbacks = report.epochs.iter().filter(|e| e.fallback.is_some()).count();
    println!("epochs where the built-in fallback planned instead: {fallbacks}\n");

    // 2. The paired comparison: the hopper next to the built-in planners, same worlds and seeds.
    //    The spec names the user planner; the planner itself is built per mission by the closure.
    let mut spec = Compare3dSpec::new(vec![("small".into(), world)], 10);
    spec.planners = vec![PlannerKind::Shrinking, PlannerKind::Lawnmower];
    spec.user_planners = vec!["belief_hopper".into()];
    let hopper =
        UserPlanner::new("belief_hopper", move |_setup| Ok(Box::new(BeliefHopper { heights: heights.clone() }) as Box<dyn Planner + Send>));
    let records = run_with(&spec, &[hopper], &|_| {}, &NoStore)?;
    print!("{}", sarbox::report::comparison_markdown(&spec.table(&records), "Planner"));
    Ok(())
}
