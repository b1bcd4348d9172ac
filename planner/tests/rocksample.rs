//! RockSample(7,8) played with the original POMCP settings (Silver & Veness
//! 2010): c = 20, discount 0.95, legal-action random rollouts, horizon 90 (the
//! search depth and the episode length), the tree rebuilt at every real step,
//! the next root belief = the particles stored in the matched child
//! (`keep_particles(true)`, `take_particles(child)`), refilled by rejection
//! from the previous root's particles when that child is empty (see
//! `sarbox_planner::models::rocksample::run_episode`). The initial belief is
//! uniform over the 2^8 rock states. 1024 simulations per step.

use rand::SeedableRng;
use sarbox_planner::SimRng;
use sarbox_planner::models::rocksample::{RockSample, run_episode};

/// The original C++ POMCP's figure at 1024 simulations per step: 9.1 +- 0.5 (mean, SE).
const REFERENCE_MEAN: f64 = 9.1;
const REFERENCE_SE: f64 = 0.5;

/// 200 episodes: about 4,300 searches of 1024 simulations, ~8 s in the dev
/// profile on one core here (~20 s on a loaded machine); the per-episode
/// standard deviation is about 9, so our SE is about 0.6, comparable to the
/// reference's 0.5.
const EPISODES: u64 = 200;

#[test]
fn rocksample_7_8_at_1024_simulations_matches_the_original_pomcp() {
    let model = RockSample::standard_7_8();
    let cfg = model.original_pomcp_config(1024);
    let mut returns = Vec::new();
    let (mut refills, mut failures, mut exits) = (0u32, 0u32, 0u32);
    for i in 0..EPISODES {
        // Same seeds as `bench/src/bin/rocksample_return.rs --seed 1`.
        let mut env = SimRng::seed_from_u64(1_000_000 + i);
        let mut plan = SimRng::seed_from_u64(1_500_000 + i);
        let out = run_episode(&model, &cfg, 90, &mut env, &mut plan).expect("valid settings");
        assert!(out.steps <= 90);
        assert_eq!(out.simulations, 1024 * u64::from(out.steps), "every real step runs the full budget");
        returns.push(out.discounted_return);
        refills += out.rejection_refills;
        failures += out.particle_failures;
        exits += u32::from(out.exited);
    }
    let n = returns.len() as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let sd = (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let se = sd / n.sqrt();
    println!(
        "RockSample(7,8) @1024: mean discounted return {mean:.2} +- {se:.2} (SE; sd {sd:.2}, {EPISODES} episodes, {exits} exits, {refills} rejection refills, {failures} particle failures)"
    );
    // The difference of two independent means has SE sqrt(se_ours^2 + se_ref^2);
    // we assert it is within 2 of those combined standard errors (a two-sided
    // ~95% agreement test; with 200 episodes the band is about +-1.6).
    let bound = 2.0 * (se * se + REFERENCE_SE * REFERENCE_SE).sqrt();
    assert!(
        (mean - REFERENCE_MEAN).abs() <= bound,
        "mean {mean:.2} +- {se:.2} is not within 2 combined SE ({bound:.2}) of the original POMCP's {REFERENCE_MEAN} +- {REFERENCE_SE}"
    );
    // A sane planner leaves through the east edge in the vast majority of
    // episodes (195 of these 200 at the time of writing).
    assert!(exits as u64 >= EPISODES * 9 / 10, "only {exits} of {EPISODES} episodes exited");
}
