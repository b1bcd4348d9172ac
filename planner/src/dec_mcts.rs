//! Dec-MCTS-style coordination (after Best, Cliff, Patten, Mettu and Fitch, IJRR 2019): each
//! drone publishes a distribution over its action sequences, and when it plans, every
//! simulation of its search samples one sequence of every other drone from what that drone last
//! published and treats the sampled cells as claimed (no belief token there: a visited cell).
//!
//! What a drone publishes ([`Intent`]): the Shrinking sequence behind each of its most visited
//! root actions (the action, then `argmax Q` down the tree by the paper's GetActionSequence
//! rule), with probability proportional to that root action's visit count. The most visited one
//! is, in a converged search, the plan the drone flies.
//!
//! Simplified relative to the paper: the distribution is read off the tree once per decision
//! epoch (no gradient update of the product distribution, no annealing), a drone publishes at
//! most [`PUBLISHED_SEQUENCES`] sequences truncated as Shrinking truncates its plan, the others'
//! distributions are the ones they published at their own last epoch (one round per decision:
//! no drone replans while another plans), and the search's UCT is the planner's own (no
//! discounted UCT for the others' changing distributions).

use crate::grid::Cell;
use rand::{Rng, RngExt};

/// Most sequences a drone publishes.
pub const PUBLISHED_SEQUENCES: usize = 3;

/// What a drone intends: a few cell sequences it may fly next, each with its probability.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Intent {
    /// `(cells in flight order, probability)`, the likeliest first; probabilities sum to 1.
    sequences: Vec<(Vec<Cell>, f64)>,
}

impl Intent {
    /// The distribution over `sequences` with probabilities proportional to their `weights`
    /// (visit counts); sequences of no weight or no cells are dropped, the rest ordered by
    /// weight (stable) and cut to [`PUBLISHED_SEQUENCES`]. Empty when nothing is left.
    pub fn from_weighted(sequences: impl IntoIterator<Item = (Vec<Cell>, f64)>) -> Self {
        let mut v: Vec<(Vec<Cell>, f64)> = sequences.into_iter().filter(|(s, w)| !s.is_empty() && w.is_finite() && *w > 0.0).collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        v.truncate(PUBLISHED_SEQUENCES);
        let total: f64 = v.iter().map(|x| x.1).sum();
        for x in &mut v {
            x.1 /= total;
        }
        Self { sequences: v }
    }

    /// The sequences and their probabilities, the likeliest first.
    pub fn sequences(&self) -> &[(Vec<Cell>, f64)] {
        &self.sequences
    }

    /// True when the drone published nothing (it has not planned with a search yet).
    pub fn is_empty(&self) -> bool {
        self.sequences.is_empty()
    }

    /// One sequence drawn by its probability (empty for an empty intent).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> &[Cell] {
        match self.sequences.len() {
            0 => &[],
            1 => &self.sequences[0].0,
            _ => {
                let u: f64 = rng.random_range(0.0..1.0);
                let mut acc = 0.0;
                for (s, p) in &self.sequences {
                    acc += p;
                    if u < acc {
                        return s;
                    }
                }
                // Rounding left the sum a hair under 1.
                &self.sequences[self.sequences.len() - 1].0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn seq(i: u16) -> Vec<Cell> {
        vec![Cell::new(i, 0), Cell::new(i, 1)]
    }

    #[test]
    fn weights_become_probabilities_of_the_top_sequences() {
        let intent = Intent::from_weighted([(seq(0), 10.0), (seq(1), 30.0), (vec![], 50.0), (seq(2), 0.0), (seq(3), 60.0), (seq(4), 5.0)]);
        let p: Vec<(u16, f64)> = intent.sequences().iter().map(|(s, p)| (s[0].i, *p)).collect();
        assert_eq!(p.iter().map(|x| x.0).collect::<Vec<_>>(), vec![3, 1, 0], "empty and weightless dropped, top 3 by weight");
        assert!((p[0].1 - 0.6).abs() < 1e-12 && (p[1].1 - 0.3).abs() < 1e-12 && (p[2].1 - 0.1).abs() < 1e-12, "{p:?}");
        assert!(Intent::from_weighted([(seq(0), 0.0)]).is_empty());
        assert!(Intent::default().sample(&mut crate::SimRng::seed_from_u64(1)).is_empty());
    }

    #[test]
    fn samples_follow_the_probabilities_and_repeat_with_the_seed() {
        let intent = Intent::from_weighted([(seq(0), 1.0), (seq(1), 3.0)]);
        let draw = |seed| {
            let mut rng = crate::SimRng::seed_from_u64(seed);
            (0..4000).map(|_| intent.sample(&mut rng)[0].i).collect::<Vec<_>>()
        };
        let d = draw(9);
        assert_eq!(d, draw(9));
        let share = d.iter().filter(|i| **i == 1).count() as f64 / d.len() as f64;
        // 4000 draws of p = 0.75: standard error 0.0068; five of them.
        assert!((share - 0.75).abs() < 0.035, "{share}");
    }

    use crate::*;

    /// A 10 x 10 grid of 20 m cells in open air with two equal peaks mirrored about the
    /// drone's column (cells (1, 4) and (7, 4); the drone in (4, 4)).
    fn mirrored() -> (Grid, RasterAirspace, Belief) {
        let grid = Grid::new(10, 200.0);
        let air = RasterAirspace { raster: ObstacleRaster::free(grid.size_m, 1.0), radius_m: 0.5 };
        let peak = |c| Peak { center: grid.center(c), sigma_m: 25.0, weight: 1.0 };
        let shape = BeliefShape::Peaks(vec![peak(Cell::new(1, 4)), peak(Cell::new(7, 4))]);
        (grid, air, Belief::from_shape(&grid, &shape, 1.0).unwrap())
    }

    fn plan_with(others: Option<&[Intent]>, seed: u64) -> (Plan, Option<Intent>) {
        let (grid, air, belief) = mirrored();
        let mut cfg = PlannerConfig::of(PlannerKind::Shrinking);
        cfg.pomcp.iterations = 1500;
        let mut p = ShrinkingPomcp::new(cfg).unwrap();
        if let Some(o) = others {
            p.set_team_intents(o);
        }
        let mut visited = vec![false; grid.len()];
        let here = Cell::new(4, 4);
        visited[grid.index(here)] = true;
        let obs = Observation {
            time_s: 0.0,
            position: grid.center(here).at_height(10.0),
            belief: &belief,
            visited: &visited,
            targets_remaining: 1,
            unreachable: &[],
            airspace: &air,
        };
        let plan = p.plan(&obs, &mut SimRng::seed_from_u64(seed)).unwrap();
        (plan, p.intent().cloned())
    }

    /// Every cell west (or east) of the drone's column, as one sequence another drone flies for sure.
    fn half(west: bool) -> Intent {
        let cells = (0..10u16).flat_map(|j| (0..10u16).map(move |i| Cell::new(i, j))).filter(|c| if west { c.i < 4 } else { c.i > 4 });
        Intent::from_weighted([(cells.collect(), 1.0)])
    }

    #[test]
    fn a_drone_sampling_the_others_intent_leaves_their_side_to_them() {
        for seed in [1, 2, 3] {
            for west in [true, false] {
                let (plan, _) = plan_with(Some(&[half(west)]), seed);
                let first = plan.steps[0].cell;
                let last = plan.steps.last().unwrap().cell;
                // The claimed side pays no token: the drone heads for the other peak.
                if west {
                    assert!(first.i == 5 && last.i > 4, "seed {seed}: claimed west, flew {:?}", plan.steps);
                } else {
                    assert!(first.i == 3 && last.i < 4, "seed {seed}: claimed east, flew {:?}", plan.steps);
                }
            }
        }
    }

    #[test]
    fn a_coordinating_planner_publishes_its_plan_among_its_sequences() {
        let (plan, intent) = plan_with(Some(&[]), 4);
        let intent = intent.expect("a planner told the team's intents publishes its own");
        let cells: Vec<Cell> = plan.steps.iter().map(|s| s.cell).collect();
        assert!(intent.sequences().iter().any(|(s, _)| *s == cells), "{cells:?} not in {intent:?}");
        let total: f64 = intent.sequences().iter().map(|x| x.1).sum();
        assert!((total - 1.0).abs() < 1e-12 && intent.sequences().len() <= PUBLISHED_SEQUENCES);
        assert!(intent.sequences().iter().all(|(s, _)| !s.is_empty() && s.len() <= PlannerConfig::default().max_level));
        // Each starts with a different move out of the drone's cell.
        let firsts: std::collections::BTreeSet<Cell> = intent.sequences().iter().map(|(s, _)| s[0]).collect();
        assert_eq!(firsts.len(), intent.sequences().len());
        // A planner never told publishes nothing, and plans as before (same stream, same plan).
        let (alone, none) = plan_with(None, 4);
        assert!(none.is_none());
        assert_eq!(alone.steps, plan_with(None, 4).0.steps);
    }
}
