//! Bounded resources and graceful degradation: a tiny tree cap still plans, a failing
//! planner falls back to the lawnmower and the run records it.

use sarbox_planner::{Observation, Plan, Planner, PlannerError, PlannerKind, SimRng, build_planner};
use sarbox_sim::grid2d::{BeliefKind, EndReason, Scenario2d, run_2d};
use sarbox_sim::mission::{Fallback, FallbackAction, MissionOptions, PlanFailure, run_mission, run_world};
use sarbox_sim::world::World;

const SMALL: &str = include_str!("../../worlds/small.ron");

fn small() -> World {
    World::from_str(SMALL, "small.ron").unwrap()
}

#[test]
fn tiny_node_cap_still_returns_a_plan_3d() {
    for kind in [PlannerKind::Shrinking, PlannerKind::Mcts] {
        for cap in [1u32, 3, 20] {
            let mut w = small();
            w.mission.time_limit_s = 40.0;
            w.planner.pomcp.max_nodes = cap;
            w.planner.pomcp.iterations = 300;
            let r = run_world(&w, Some(kind), &MissionOptions { seed: 5, ..MissionOptions::default() }).unwrap();
            assert!(r.epochs.len() >= 2, "{kind:?} cap {cap}: {} epochs", r.epochs.len());
            for e in &r.epochs {
                assert_eq!(e.fallback, None, "{kind:?} cap {cap}: the capped search must not fail");
                assert!(!e.cells.is_empty());
                assert!(e.stats.tree_nodes <= cap, "{kind:?} cap {cap}: {} nodes", e.stats.tree_nodes);
                // The search kept running at the cap (it degrades, it does not stop).
                assert_eq!(e.stats.iterations, 300);
            }
            assert!(r.distance_m > 10.0);
            assert!(r.violations.is_empty());
        }
    }
}

#[test]
fn tiny_node_cap_still_finds_the_target_2d() {
    for kind in [PlannerKind::Shrinking, PlannerKind::Mcts] {
        let mut cfg = sarbox_planner::PlannerConfig::of(kind);
        cfg.pomcp.max_nodes = 1;
        cfg.pomcp.iterations = 200;
        let sc = Scenario2d::paper(BeliefKind::OnePeak);
        let mut p = build_planner(&cfg, &sc.grid).unwrap();
        let run = run_2d(&sc, p.as_mut(), 3).unwrap();
        assert!(!matches!(run.end, EndReason::PlannerFailed(_) | EndReason::EmptyPlan), "{kind:?}: {:?}", run.end);
        assert!(run.steps > 0 && run.violations.is_empty());
    }
}

/// A planner that fails on every `every`-th call and otherwise delegates.
struct Flaky {
    inner: Box<dyn Planner>,
    calls: usize,
    every: usize,
}

impl Planner for Flaky {
    fn name(&self) -> &str {
        "flaky"
    }
    fn plan(&mut self, obs: &Observation<'_>, rng: &mut SimRng) -> Result<Plan, PlannerError> {
        self.calls += 1;
        if self.calls.is_multiple_of(self.every) {
            return Err(PlannerError::param("flaky", format!("injected failure at call {}", self.calls)));
        }
        if self.calls % self.every == 1 && self.calls > 1 {
            return Ok(Plan::default()); // an empty plan is a failure too
        }
        self.inner.plan(obs, rng)
    }
}

#[test]
fn failing_planner_falls_back_and_is_recorded() {
    let w = small();
    for kind in PlannerKind::ALL {
        let mut cfg = w.planner_config();
        cfg.kind = kind;
        let inner = build_planner(&cfg, &w.grid()).unwrap();
        let mut p = Flaky { inner, calls: 0, every: 3 };
        let r = run_mission(&w, &mut p, &MissionOptions { seed: 11, ..MissionOptions::default() }).unwrap();
        let failed: Vec<_> = r.epochs.iter().filter(|e| e.fallback.is_some()).collect();
        assert!(failed.len() >= 2, "{kind:?}: {} fallbacks in {} epochs", failed.len(), r.epochs.len());
        for (k, e) in r.epochs.iter().enumerate() {
            let call = k + 1;
            let why = e.fallback.as_ref();
            match call % 3 {
                0 => assert!(
                    why.is_some_and(|f| matches!(&f.reason, PlanFailure::Planner(e) if e.to_string().contains("injected failure"))
                        && f.action == FallbackAction::Lawnmower),
                    "{kind:?} epoch {call}: {why:?}"
                ),
                1 if call > 1 => assert_eq!(
                    why,
                    Some(&Fallback { reason: PlanFailure::EmptyPlan, action: FallbackAction::Lawnmower }),
                    "{kind:?} epoch {call}"
                ),
                _ => assert_eq!(why, None, "{kind:?} epoch {call}"),
            }
            // The fallback (lawnmower) planned something to fly.
            assert!(!e.cells.is_empty(), "{kind:?} epoch {call}: nothing planned");
        }
        // The mission went on after the failures.
        let last_fail = failed.last().unwrap().t_s;
        assert!(r.epochs.iter().any(|e| e.t_s > last_fail) || r.duration_s >= w.mission.time_limit_s - 1.0);
        assert!(r.violations.is_empty(), "{kind:?}: {:?}", r.violations);
    }
}

#[test]
fn always_failing_planner_flies_the_lawnmower() {
    struct Broken;
    impl Planner for Broken {
        fn name(&self) -> &str {
            "broken"
        }
        fn plan(&mut self, _: &Observation<'_>, _: &mut SimRng) -> Result<Plan, PlannerError> {
            Err(PlannerError::param("broken", "always fails"))
        }
    }
    let w = small();
    let r = run_mission(&w, &mut Broken, &MissionOptions { seed: 1, ..MissionOptions::default() }).unwrap();
    assert!(r.epochs.len() > 3);
    let broken = PlanFailure::Planner(PlannerError::param("broken", "always fails"));
    assert!(r.epochs.iter().all(|e| e.fallback.as_ref().is_some_and(|f| f.reason == broken)));
    assert!(r.distance_m > 50.0, "the fallback flew {} m", r.distance_m);
    assert!(r.violations.is_empty());
}
