//! Plans one decision epoch of each planner on the paper's 20 x 20 map and prints the plans.
//!
//! `cargo run --release -p sarbox-planner --example epoch`

use rand::SeedableRng;
use sarbox_planner::*;

fn main() {
    let grid = Grid::new(20, 400.0);
    let mut raster = ObstacleRaster::free(400.0, 1.0);
    // A few buildings in the style of the paper's 2D map.
    for (x0, y0, x1, y1) in
        [(60.0, 60.0, 100.0, 140.0), (180.0, 200.0, 260.0, 230.0), (300.0, 40.0, 330.0, 120.0), (120.0, 300.0, 170.0, 350.0)]
    {
        raster.block_rect(x0, y0, x1, y1);
    }
    let air = RasterAirspace { raster, radius_m: 0.5 };
    for (name, shape) in
        [("uniform", BeliefShape::Uniform), ("one peak", BeliefShape::one_peak(&grid)), ("three peaks", BeliefShape::three_peaks(&grid))]
    {
        let belief = Belief::from_shape(&grid, &shape, 1.0).unwrap();
        let visited = vec![false; grid.len()];
        for kind in PlannerKind::ALL {
            let mut p = build_planner(&PlannerConfig::of(kind), &grid).unwrap();
            let mut rng = SimRng::seed_from_u64(7);
            let obs = Observation {
                time_s: 0.0,
                position: Point3::new(10.0, 10.0, 10.0),
                belief: &belief,
                visited: &visited,
                targets_remaining: 1,
                unreachable: &[],
                airspace: &air,
            };
            let mut times = vec![];
            let mut plan = Plan::default();
            for _ in 0..5 {
                plan = p.plan(&obs, &mut rng).unwrap();
                times.push(plan.stats.time_s * 1e3);
            }
            let cells: Vec<String> = plan.steps.iter().map(|s| format!("({},{})", s.cell.i, s.cell.j)).collect();
            println!(
                "{name:12} {:10} times ms {:?} nodes {} depth {} plan {}",
                kind.name(),
                times.iter().map(|t| (t * 10.0).round() / 10.0).collect::<Vec<_>>(),
                plan.stats.tree_nodes,
                plan.stats.max_depth,
                cells.join(" ")
            );
        }
    }
}
