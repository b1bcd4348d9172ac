//! The planning-cost clock in whole missions: what each clock charges, that plan-while-flying
//! hides the charge behind flight, that the anytime budget becomes iterations, and that the
//! clock can change the outcome it is meant to test (it charges MCTS's many calls more than
//! Shrinking's few).

use sarbox_planner::PlannerKind;
use sarbox_sim::clock::{PlanningClock, PlanningCost, platform};
use sarbox_sim::mission::{MissionOptions, MissionReport, MissionSetup};
use sarbox_sim::world::World;
use std::path::PathBuf;

fn world(name: &str) -> World {
    World::load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../worlds/{name}.ron"))).expect("bundled world")
}

/// A cheap search, so the tests stay fast (the clock prices iterations, whatever their number).
fn small() -> World {
    let mut w = world("small");
    w.planner.pomcp.iterations = 300;
    w
}

fn fly(setup: &MissionSetup, kind: PlannerKind, seed: u64, clock: Option<PlanningClock>) -> MissionReport {
    let mut p = setup.planner(Some(kind)).expect("planner");
    let opts = MissionOptions { seed, planning: clock, ..Default::default() };
    setup.fly(p.as_mut(), &opts, &mut ()).expect("mission")
}

fn modelled(per_iteration_s: f64, per_call_s: f64, pwf: bool) -> PlanningClock {
    PlanningClock::new(&PlanningCost::Modelled { per_iteration_s, per_call_s }, pwf, None).unwrap()
}

#[test]
fn a_free_clock_is_the_default_and_charges_nothing() {
    let setup = MissionSetup::new(&small()).unwrap();
    let a = fly(&setup, PlannerKind::Shrinking, 3, None);
    let b = fly(&setup, PlannerKind::Shrinking, 3, Some(PlanningClock::default()));
    assert_eq!(a.fingerprint(), b.fingerprint());
    assert_eq!(a.planning.charged_s, 0.0);
    assert!(a.planning.deterministic);
    assert!(a.epochs.iter().all(|e| e.charge_s == 0.0 && !e.while_flying));
}

#[test]
fn a_modelled_clock_charges_iterations_and_the_drone_hovers_for_it() {
    let setup = MissionSetup::new(&small()).unwrap();
    let clock = modelled(1e-3, 0.05, false);
    for kind in [PlannerKind::Mcts, PlannerKind::Lawnmower] {
        let r = fly(&setup, kind, 1, Some(clock.clone()));
        let mut expected = 0.0;
        for e in &r.epochs {
            let want = 0.05 + 1e-3 * f64::from(e.stats.iterations);
            assert!((e.charge_s - want).abs() < 1e-12, "{kind:?}: epoch at {} s charged {} s, expected {want}", e.t_s, e.charge_s);
            expected += want;
        }
        assert!((r.planning.charged_s - expected).abs() < 1e-9);
        // On the spot, every charged second is a second of hovering.
        assert!((r.planning.waited_s - r.planning.charged_s).abs() < 1e-9);
        if kind == PlannerKind::Lawnmower {
            assert!(r.epochs.iter().all(|e| e.stats.iterations == 0), "the lawnmower pays only the call");
        } else {
            assert!(r.epochs.iter().all(|e| e.stats.iterations == 300 || e.fallback.is_some()));
        }
        // The next epoch cannot start before the last one's charge has run out.
        for w in r.epochs.windows(2) {
            assert!(
                w[1].t_s + 1e-9 >= w[0].t_s + w[0].charge_s,
                "{kind:?}: epoch at {} s inside the charge of the one at {} s",
                w[1].t_s,
                w[0].t_s
            );
        }
    }
}

#[test]
fn the_clock_charges_mcts_many_calls_more_than_shrinkings_few() {
    // The property that lets the clock test the paper's claim: at the same cost per search,
    // MCTS (one move per call) pays more mission time than Shrinking (a sequence per call).
    let setup = MissionSetup::new(&small()).unwrap();
    let clock = modelled(2e-3, 0.0, false);
    let (mut mcts, mut shrinking) = (0.0, 0.0);
    for seed in 0..4 {
        mcts += fly(&setup, PlannerKind::Mcts, seed, Some(clock.clone())).planning.charged_s;
        shrinking += fly(&setup, PlannerKind::Shrinking, seed, Some(clock.clone())).planning.charged_s;
    }
    assert!(mcts > 1.5 * shrinking, "MCTS charged {mcts:.1} s, Shrinking {shrinking:.1} s over 4 seeds");
}

#[test]
fn a_slower_platform_makes_mcts_report_later() {
    // The clock changes the outcome: at 3 s per search MCTS spends most of the mission hovering.
    let setup = MissionSetup::new(&small()).unwrap();
    let slow = modelled(3.0 / 300.0, 0.0, false);
    let (mut free, mut charged) = (0.0, 0.0);
    for seed in 0..3 {
        free += fly(&setup, PlannerKind::Mcts, seed, None).cop.latency_mean_s.unwrap();
        charged += fly(&setup, PlannerKind::Mcts, seed, Some(slow.clone())).cop.latency_mean_s.unwrap();
    }
    assert!(charged > free + 30.0, "mean latency free {:.0} s, at 3 s per search {:.0} s", free / 3.0, charged / 3.0);
}

#[test]
fn planning_while_flying_hides_the_charge_behind_the_leg() {
    let setup = MissionSetup::new(&small()).unwrap();
    // 1 s per search: shorter than a 10 m leg at the default speed, so almost nothing is waited.
    let on_spot = fly(&setup, PlannerKind::Mcts, 2, Some(modelled(1.0 / 300.0, 0.0, false)));
    let flying = fly(&setup, PlannerKind::Mcts, 2, Some(modelled(1.0 / 300.0, 0.0, true)));
    assert!(flying.epochs.iter().skip(1).any(|e| e.while_flying), "later epochs are planned while flying");
    assert!(!flying.epochs[0].while_flying, "the first epoch has no leg to overlap");
    assert!(
        flying.planning.waited_s < 0.25 * flying.planning.charged_s,
        "waited {} of {} s",
        flying.planning.waited_s,
        flying.planning.charged_s
    );
    assert!((on_spot.planning.waited_s - on_spot.planning.charged_s).abs() < 1e-9);
    // A search planned while flying starts from where the leg ends: the previous plan's last waypoint.
    for w in flying.epochs.windows(2) {
        if w[1].while_flying
            && let Some(last) = w[0].waypoints.last()
        {
            assert!((w[1].position - last).norm() < 1e-9, "planned from {:?}, the leg ends at {last:?}", w[1].position);
        }
    }
    // Deterministic like everything else.
    assert_eq!(flying.fingerprint(), fly(&setup, PlannerKind::Mcts, 2, Some(modelled(1.0 / 300.0, 0.0, true))).fingerprint());
}

#[test]
fn an_anytime_budget_under_a_modelled_clock_is_an_iteration_count() {
    let mut w = small();
    w.mission.planning_cost = PlanningCost::Modelled { per_iteration_s: 1e-3, per_call_s: 0.02 };
    w.mission.planning_budget_s = Some(0.2);
    assert_eq!(w.planner_config().pomcp.iterations, 180);
    let setup = MissionSetup::new(&w).unwrap();
    let r = fly(&setup, PlannerKind::Shrinking, 0, None);
    assert!(r.epochs.iter().filter(|e| e.fallback.is_none()).all(|e| e.stats.iterations == 180));
    assert!(r.epochs.iter().filter(|e| e.fallback.is_none()).all(|e| (e.charge_s - 0.2).abs() < 1e-12));
    assert_eq!(r.planning.clock.budget_s, Some(0.2));
}

#[test]
fn a_measured_clock_is_flagged_as_not_deterministic() {
    let setup = MissionSetup::new(&small()).unwrap();
    let r =
        fly(&setup, PlannerKind::Shrinking, 0, Some(PlanningClock::new(&PlanningCost::Measured { scale: 100.0 }, false, None).unwrap()));
    assert!(!r.planning.deterministic);
    let wall: f64 = r.epochs.iter().map(|e| e.stats.time_s).sum();
    // The charge is the measured decision time (a little more than the planner's own stats) x 100.
    assert!(r.planning.charged_s >= 100.0 * wall * 0.99, "charged {} s for {wall} s of planning", r.planning.charged_s);
}

#[test]
fn platform_profiles_and_the_old_flat_latency_come_from_the_world_file() {
    let mut w = small();
    w.mission.planning_cost = PlanningCost::Platform("python-paper".into());
    let setup = MissionSetup::new(&w).unwrap();
    let p = platform("python-paper").unwrap();
    assert_eq!(setup.planning_clock().cost, PlanningCost::Modelled { per_iteration_s: p.per_iteration_s, per_call_s: p.per_call_s });
    let mut old = small();
    old.mission.planning_latency_s = Some(0.4);
    let r = fly(&MissionSetup::new(&old).unwrap(), PlannerKind::Lawnmower, 0, None);
    assert!(r.epochs.iter().all(|e| e.charge_s == 0.4), "the old field is a flat charge per call");
}

#[test]
fn bad_clock_settings_are_located_errors() {
    let base = std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../worlds/small.ron")).unwrap();
    let with = |fields: &str| base.replacen("mission: (", &format!("mission: ({fields} "), 1);
    assert!(base.contains("mission: ("), "the test edits the mission section");
    let cases = [
        ("planning_cost: Platform(\"cray\"),", "mission.planning_cost", "companion"),
        ("planning_cost: Modelled(per_iteration_s: -1, per_call_s: 0),", "mission.planning_cost", "per_iteration_s"),
        ("planning_budget_s: 1.0,", "mission.planning_budget_s", "anytime budget"),
        ("planning_cost: Flat(0.1), planning_latency_s: 0.2,", "mission.planning_latency_s", "old spelling"),
    ];
    for (fields, path, words) in cases {
        let text = with(fields);
        let e = World::from_str(&text, "w.ron").expect_err(fields).to_string();
        assert!(e.contains(path) && e.contains(words), "{fields}: {e}");
        assert!(e.contains("w.ron:"), "located: {e}");
    }
    assert!(World::from_str(&with("planning_cost: Platform(\"companion\"), plan_while_flying: true,"), "w.ron").is_ok());
}
