//! The targets' motion in the planner's generative model: a sparse cell transition kernel,
//! built by the simulator from its world model's motion model and handed to the planner
//! ([`crate::Planner::set_target_motion`]). Each simulated step of the search POMDP moves
//! every uncaptured target of a particle by one draw from its cell's row.

use rand::{Rng, RngExt};

/// Per cell (row-major), its successors with their probabilities over one planning step.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetKernel {
    /// Per cell: (successor cell index, cumulative probability), the last at 1.
    rows: Vec<Vec<(u32, f64)>>,
}

impl TargetKernel {
    /// A kernel from per-cell rows of (successor cell index, probability); each row is
    /// normalised to sum to 1 (an empty row or one without mass keeps the target where it is).
    pub fn new(rows: Vec<Vec<(u32, f64)>>) -> Self {
        let rows = rows
            .into_iter()
            .enumerate()
            .map(|(k, row)| {
                let total: f64 = row.iter().map(|r| r.1.max(0.0)).filter(|p| p.is_finite()).sum();
                if !(total > 0.0) {
                    return vec![(k as u32, 1.0)];
                }
                let mut acc = 0.0;
                let mut out: Vec<(u32, f64)> = row
                    .into_iter()
                    .filter(|r| r.1.is_finite() && r.1 > 0.0)
                    .map(|(c, p)| {
                        acc += p / total;
                        (c, acc)
                    })
                    .collect();
                if let Some(last) = out.last_mut() {
                    last.1 = 1.0;
                }
                out
            })
            .collect();
        Self { rows }
    }

    /// Number of cells the kernel covers.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when the kernel covers no cell.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Probability of moving from cell `from` to cell `to` in one step.
    pub fn probability(&self, from: usize, to: usize) -> f64 {
        let Some(row) = self.rows.get(from) else { return 0.0 };
        let mut prev = 0.0;
        let mut p = 0.0;
        for &(c, cum) in row {
            if c as usize == to {
                p += cum - prev;
            }
            prev = cum;
        }
        p
    }

    /// Where a target in cell `from` is after one step (one uniform draw; a cell outside the
    /// kernel stays and draws nothing; a row with one successor draws nothing either).
    pub fn step<R: Rng + ?Sized>(&self, from: u32, rng: &mut R) -> u32 {
        match self.rows.get(from as usize) {
            None => from,
            Some(row) if row.len() == 1 => row[0].0,
            Some(row) => {
                let u: f64 = rng.random();
                row.iter().find(|r| u < r.1).map_or(row[row.len() - 1].0, |r| r.0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn rows_are_normalised_and_draws_follow_them() {
        let k = TargetKernel::new(vec![vec![(0, 2.0), (1, 2.0)], vec![], vec![(2, 0.0)]]);
        assert!((k.probability(0, 1) - 0.5).abs() < 1e-12);
        assert_eq!(k.probability(1, 1), 1.0, "an empty row stays");
        assert_eq!(k.probability(2, 2), 1.0, "a row without mass stays");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let n = 20_000;
        let ones = (0..n).filter(|_| k.step(0, &mut rng) == 1).count() as f64 / n as f64;
        assert!((ones - 0.5).abs() < 0.02, "{ones}");
        assert_eq!(k.step(7, &mut rng), 7, "outside the kernel: stays");
    }
}
