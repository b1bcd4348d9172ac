//! The frontier's anytime axis: a search time per decision on a modelled platform.
//!
//! The cost axis of [`super::frontier`] fixes the search (3000 iterations) and varies what it
//! costs. A fielded planner does the opposite: it has a time per decision, and the search depth
//! follows from the platform's speed. On this axis a point is a (platform, budget) pair: every
//! searching planner gets the iterations that fit in the budget on that platform,
//! `floor((budget − per_call) / per_iteration)` (at least one; [`PlanningClock::search_budget`]),
//! and each decision is charged what those iterations cost there (the budget, up to one
//! iteration's rounding), plus the shortest-path fields the call computed, as on the cost axis.
//! Lawnmower and Greedy do no search: they fly once per seed, charged nothing, as flat references.

use super::ExperimentError;
use crate::clock::{PLATFORMS, PlanAheadStart, PlanningClock, PlanningCost, SearchBudget, platform};
use serde::{Deserialize, Serialize};

/// The anytime axis: platforms (each its own curve) and budgets (search seconds per decision).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnytimeAxis {
    /// Names of [`PLATFORMS`] profiles, each flown at every budget.
    pub platforms: Vec<String>,
    /// Search seconds per decision, ascending, > 0.
    pub budgets_s: Vec<f64>,
}

/// One point of the anytime axis.
#[derive(Clone, Debug, PartialEq)]
pub struct AnytimePoint {
    /// The platform's name.
    pub platform: String,
    /// Search seconds per decision.
    pub budget_s: f64,
}

impl AnytimeAxis {
    /// Every point, platform-major: `platforms[p]` at `budgets_s[b]` is point `p x budgets + b`.
    pub fn points(&self) -> Vec<AnytimePoint> {
        self.platforms.iter().flat_map(|p| self.budgets_s.iter().map(move |b| AnytimePoint { platform: p.clone(), budget_s: *b })).collect()
    }

    /// Checks the platform names and the budgets, naming the bad field.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        let err = |field: String, why: String| ExperimentError::spec(field, why);
        if self.platforms.is_empty() {
            return Err(err("anytime.platforms".into(), "needs at least one platform".into()));
        }
        for (i, p) in self.platforms.iter().enumerate() {
            if platform(p).is_none() {
                let known: Vec<&str> = PLATFORMS.iter().map(|p| p.name).collect();
                return Err(err(
                    format!("anytime.platforms[{i}]"),
                    format!("no platform named {p:?}; the platforms are {}", known.join(", ")),
                ));
            }
            if self.platforms[..i].contains(p) {
                return Err(err("anytime.platforms".into(), format!("{p} is listed twice")));
            }
        }
        if self.budgets_s.is_empty() {
            return Err(err("anytime.budgets_s".into(), "needs at least one budget".into()));
        }
        for (i, b) in self.budgets_s.iter().enumerate() {
            if !(b.is_finite() && *b > 0.0) {
                return Err(err(format!("anytime.budgets_s[{i}]"), format!("is {b}; must be finite and > 0 s")));
            }
            if i > 0 && *b <= self.budgets_s[i - 1] {
                return Err(err("anytime.budgets_s".into(), "must be strictly ascending".into()));
            }
        }
        Ok(())
    }
}

impl AnytimePoint {
    /// The clock of a searching arm at this point: the platform's profile with the budget.
    pub fn clock(&self, plan_while_flying: bool, start: PlanAheadStart) -> Result<PlanningClock, ExperimentError> {
        let bad = |e: crate::clock::ClockError| ExperimentError::spec("anytime", e.to_string());
        let clock =
            PlanningClock::new(&PlanningCost::Platform(self.platform.clone()), plan_while_flying, Some(self.budget_s)).map_err(bad)?;
        Ok(clock.with_plan_ahead_start(start))
    }

    /// Search iterations the budget buys per decision on the platform.
    pub fn iterations(&self) -> Result<u32, ExperimentError> {
        iterations_in_budget(&self.platform, self.budget_s)
    }
}

/// Search iterations that fit in `budget_s` on the platform named `name` (the clock's rule).
pub fn iterations_in_budget(name: &str, budget_s: f64) -> Result<u32, ExperimentError> {
    let point = AnytimePoint { platform: name.to_string(), budget_s };
    match point.clock(false, PlanAheadStart::default())?.search_budget() {
        Ok(Some(SearchBudget::Iterations(n))) => Ok(n),
        Ok(_) => Err(ExperimentError::spec("anytime", format!("platform {name} gives no iteration count"))),
        Err(e) => Err(ExperimentError::spec("anytime", e.to_string())),
    }
}

/// The budget in which `iterations` fit on the platform named `name` (for marking where the
/// paper's 3000 iterations fall on each platform).
pub fn budget_for_iterations(name: &str, iterations: u32) -> Option<f64> {
    platform(name).map(|p| p.per_call_s + p.per_iteration_s * f64::from(iterations))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bigger_budget_buys_more_iterations_and_a_slower_platform_fewer() {
        let budgets = [0.01, 0.05, 0.2, 1.0];
        for p in PLATFORMS {
            let n: Vec<u32> = budgets.iter().map(|b| iterations_in_budget(p.name, *b).unwrap()).collect();
            assert!(n.windows(2).all(|w| w[0] < w[1]), "{}: {n:?}", p.name);
        }
        // PLATFORMS is ordered fastest first.
        for b in budgets {
            let n: Vec<u32> = PLATFORMS.iter().map(|p| iterations_in_budget(p.name, b).unwrap()).collect();
            assert!(n.windows(2).all(|w| w[0] > w[1] || w[1] == 1), "at {b} s: {n:?}");
        }
        // The paper's 3000 iterations fit exactly in the budget computed for them.
        for p in PLATFORMS {
            let b = budget_for_iterations(p.name, 3000).unwrap();
            let n = iterations_in_budget(p.name, b * (1.0 + 1e-9)).unwrap();
            assert_eq!(n, 3000, "{}", p.name);
        }
    }

    #[test]
    fn points_are_platform_major_and_bad_axes_are_refused() {
        let a = AnytimeAxis { platforms: vec!["companion".into(), "python-paper".into()], budgets_s: vec![0.1, 1.0] };
        a.validate().unwrap();
        let pts = a.points();
        assert_eq!(pts.len(), 4);
        assert_eq!((pts[1].platform.as_str(), pts[1].budget_s), ("companion", 1.0));
        assert_eq!((pts[2].platform.as_str(), pts[2].budget_s), ("python-paper", 0.1));
        let bad = |a: AnytimeAxis, word: &str| {
            let e = a.validate().unwrap_err().to_string();
            assert!(e.contains(word), "{e}");
        };
        bad(AnytimeAxis { platforms: vec!["cray".into()], budgets_s: vec![1.0] }, "cray");
        bad(AnytimeAxis { platforms: vec![], budgets_s: vec![1.0] }, "platforms");
        bad(AnytimeAxis { platforms: vec!["companion".into()], budgets_s: vec![0.0] }, "budgets_s[0]");
        bad(AnytimeAxis { platforms: vec!["companion".into()], budgets_s: vec![1.0, 0.5] }, "ascending");
    }
}
