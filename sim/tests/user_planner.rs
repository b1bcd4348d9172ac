//! A user's planner in the 3D mission loop: a plan step outside the grid,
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
                PlanFailure::InvalidStep { step: 0, why } => assert!(why.to_string().contains(expect), "{why}"),
                other => panic!("{other:?}"),
            }
        }
        assert!(r.violations.is_empty(), "the fallback flew safely");
    }
}

// ---------------------------------------------------------------------------------------------
// A user's planner in the paired 3D comparison, next to the built-in ones.
// ---------------------------------------------------------------------------------------------

use sarbox_planner::{Lawnmower, PlannerConfig, PlannerKind};
use sarbox_sim::experiments::engine::NoStore;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PlannerOverride, Run3dRecord, UserPlanner, run_with};

/// The built-in lawnmower under a user's name.
fn my_lawnmower(name: &str) -> UserPlanner {
    UserPlanner::new(name, |setup| {
        let cfg = PlannerConfig { kind: PlannerKind::Lawnmower, ..setup.world().planner_config() };
        Ok(Box::new(Lawnmower::new(cfg)) as Box<dyn Planner + Send>)
    })
}

/// Always fails: every epoch must fall back to the built-in lawnmower, nothing crashes.
struct Broken;
impl Planner for Broken {
    fn name(&self) -> &str {
        "broken"
    }
    fn plan(&mut self, _obs: &Observation<'_>, _rng: &mut SimRng) -> Result<Plan, PlannerError> {
        Err(PlannerError::param("broken", "this planner always fails"))
    }
}

fn spec_with_users(users: &[&str]) -> Compare3dSpec {
    let mut spec = Compare3dSpec::new(vec![("small".into(), small())], 3);
    spec.planners = vec![PlannerKind::Shrinking, PlannerKind::Lawnmower];
    spec.overrides = vec![PlannerOverride { iterations: Some(200), ..Default::default() }];
    spec.seeds.base = 11;
    spec.user_planners = users.iter().map(|s| s.to_string()).collect();
    spec
}

#[test]
fn a_user_planner_enters_the_paired_comparison_next_to_the_built_in_ones() {
    let spec = spec_with_users(&["my_lawnmower", "broken"]);
    let users = [my_lawnmower("my_lawnmower"), UserPlanner::new("broken", |_| Ok(Box::new(Broken) as Box<dyn Planner + Send>))];
    let recs = run_with(&spec, &users, &|_| {}, &NoStore).expect("the comparison runs");
    assert_eq!(recs.len(), 4 * 3, "four arms x three seeds");
    let arm = |a: &str| recs.iter().filter(|r| r.arm == a).collect::<Vec<&Run3dRecord>>();
    let (lm, mine, broken) = (arm("lawnmower"), arm("my_lawnmower"), arm("broken"));
    assert_eq!(mine.len(), 3);
    for (a, b) in lm.iter().zip(&mine) {
        assert_eq!(a.seed, b.seed, "paired on the same seeds");
        assert_eq!(a.fingerprint, b.fingerprint, "the same planner on the same seed flies the same mission");
        assert_eq!((b.planner, b.user_planner.as_deref(), b.planner_name()), (None, Some("my_lawnmower"), "my_lawnmower"));
    }
    for r in &broken {
        assert_eq!(r.fallback_epochs, r.epochs, "every epoch of a failing planner falls back");
        assert!(r.epochs > 0 && r.violations == 0);
    }
    // The comparison table pairs the user arms against the baseline like any planner.
    let table = spec.table(&recs);
    let p = table.paired_row("small", "my_lawnmower").expect("a paired row for the user planner");
    assert_eq!(p.pairs, 3);
    assert!(table.rows.iter().any(|r| r.arm == "my_lawnmower"));
    // Records keep the user planner's name through JSON (journals, merge).
    let back: Run3dRecord = serde_json::from_str(&serde_json::to_string(mine[0]).unwrap()).unwrap();
    assert_eq!(&back, mine[0]);
    // The same on two threads, bit for bit.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let again = pool.install(|| run_with(&spec, &users, &|_| {}, &NoStore)).unwrap();
    let strip = |v: &[Run3dRecord]| v.iter().map(|r| (r.arm.clone(), r.seed, r.fingerprint)).collect::<Vec<_>>();
    assert_eq!(strip(&again), strip(&recs));
}

#[test]
fn user_planner_names_are_checked_against_the_spec() {
    let err = |spec: &Compare3dSpec, users: &[UserPlanner]| run_with(spec, users, &|_| {}, &NoStore).unwrap_err().to_string();
    let e = err(&spec_with_users(&["mine"]), &[]);
    assert!(e.contains("user_planners[0]") && e.contains("no planner called \"mine\""), "{e}");
    let e = err(&spec_with_users(&[]), &[my_lawnmower("mine")]);
    assert!(e.contains("was given but the spec does not list it"), "{e}");
    let e = err(&spec_with_users(&["lawnmower"]), &[my_lawnmower("lawnmower")]);
    assert!(e.contains("built-in planner"), "{e}");
    let e = err(&spec_with_users(&["mine", "mine"]), &[my_lawnmower("mine")]);
    assert!(e.contains("listed twice"), "{e}");
    // A spec without user planners still runs through plain `prepare`.
    assert!(spec_with_users(&[]).prepare().is_ok());
    assert!(spec_with_users(&["mine"]).prepare().is_err(), "prepare without the planner refuses the spec");
}
