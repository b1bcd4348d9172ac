//! A user's planner in the 3D mission loop (issue 12, item 12): a plan step outside the grid,
//! or a waypoint off the map, is refused with a clear reason (a fallback epoch naming the step),
//! never a panic or a silently aliased cell.

use sarbox_planner::{Cell, Observation, Plan, PlanStep, Planner, PlannerError, Point3, SimRng};
use sarbox_sim::mission::{MissionOptions, MissionSetup, PlanFailure};
use sarbox_sim::world::World;

/// Plans one step into `cell` with waypoint `wp`, every epoch.
struct Fixed {
    cell: Cell,
    wp: Point3,
}

impl Planner for Fixed {
    fn name(&self) -> &str {
        "fixed"
    }
    fn plan(&mut self, _obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        Ok(Plan { steps: vec![PlanStep { cell: self.cell, waypoint: self.wp }], ..Default::default() })
    }
}

fn small() -> World {
    World::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/small.ron")).unwrap()
}

#[test]
fn a_plan_step_outside_the_grid_or_off_the_map_is_refused_with_its_reason() {
    let w = small();
    let setup = MissionSetup::new(&w).unwrap();
    let n = w.map.grid_n;
    for (cell, wp, expect) in [
        (Cell::new(n, 0), Point3::new(50.0, 50.0, 10.0), "outside the 10 x 10 grid"),
        (Cell::new(3, u16::MAX), Point3::new(50.0, 50.0, 10.0), "outside the 10 x 10 grid"),
        (Cell::new(2, 2), Point3::new(-40.0, 50.0, 10.0), "not a point over the map"),
        (Cell::new(2, 2), Point3::new(f64::NAN, 50.0, 10.0), "not a point over the map"),
    ] {
        let mut p = Fixed { cell, wp };
        let r = setup.fly(&mut p, &MissionOptions { seed: 1, ..Default::default() }, &mut ()).expect("the mission flies on");
        assert!(!r.epochs.is_empty());
        for e in &r.epochs {
            let f = e.fallback.as_ref().expect("every epoch falls back");
            match &f.reason {
                PlanFailure::InvalidStep { step: 0, why } => assert!(why.contains(expect), "{why}"),
                other => panic!("{other:?}"),
            }
        }
        assert!(r.violations.is_empty(), "the fallback flew safely");
    }
}
