//! RockSample(7,8) with the original POMCP settings: mean discounted return
//! +- standard error and simulations per CPU second, at one or more budgets.
//!
//! Usage: `rocksample_return [--episodes N] [--episodes-large M] [--sims A,B,..] [--seed S] [--rollout fast|generic]`
//! (defaults: 200 episodes, 50 at budgets above 4096 sims/step, sims 1024,16384,
//! seed 1, fast). `--rollout generic` makes every rollout step do the original C++ POMCP's
//! work (a legal-action list, and an observation drawn for each check), for a like-for-like
//! comparison with it; `fast` skips the observation draws a rollout throws away. Episode i uses env seed `S * 1_000_000 + i` and planner seed
//! `S * 1_000_000 + 500_000 + i`, the same as `planner/tests/rocksample.rs` for S = 1 (its first 200 episodes).

use rand::SeedableRng;
use sarbox_planner::SimRng;
use sarbox_planner::models::rocksample::{RockSample, run_episode};
use std::time::Instant;

/// CPU time of this (single-threaded) process in seconds, from /proc; None off Linux.
fn cpu_seconds() -> Option<f64> {
    // First field of /proc/self/schedstat: nanoseconds spent on the CPU by the main thread.
    let s = std::fs::read_to_string("/proc/self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn parse_args() -> Result<(usize, usize, Vec<u32>, u64, bool), String> {
    let mut generic = false;
    let mut episodes = 200usize;
    let mut episodes_large = 50usize;
    let mut sims = vec![1024u32, 16384];
    let mut seed = 1u64;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--episodes" => episodes = val()?.parse().map_err(|e| format!("--episodes: {e}"))?,
            "--episodes-large" => episodes_large = val()?.parse().map_err(|e| format!("--episodes-large: {e}"))?,
            "--seed" => seed = val()?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--rollout" => {
                generic = match val()?.as_str() {
                    "fast" => false,
                    "generic" => true,
                    other => return Err(format!("--rollout `{other}`: expected fast or generic")),
                }
            }
            "--sims" => {
                sims = val()?
                    .split(',')
                    .map(|s| s.trim().parse::<u32>().map_err(|e| format!("--sims `{s}`: {e}")))
                    .collect::<Result<_, _>>()?
            }
            "-h" | "--help" => {
                return Err(
                    "usage: rocksample_return [--episodes N] [--episodes-large M] [--sims A,B,..] [--seed S] [--rollout fast|generic]"
                        .into(),
                );
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    if episodes == 0 || episodes_large == 0 {
        return Err("--episodes and --episodes-large must be at least 1".into());
    }
    Ok((episodes, episodes_large, sims, seed, generic))
}

fn main() {
    let (episodes, episodes_large, sims_list, seed, generic) = match parse_args() {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let model = RockSample::standard_7_8().with_generic_rollout(generic);
    println!(
        "RockSample(7,8), c = 20, discount 0.95, horizon 90, legal-action random rollouts ({})",
        if generic { "generic: legal list + observation draws, the C++ code's work" } else { "fast: bit mask, no discarded draws" }
    );
    println!(
        "| sims/step | episodes | mean discounted return | SE | mean steps | refills/ep | sims per CPU-s | sims per planning-s (wall) |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &sims in &sims_list {
        let n = if sims > 4096 { episodes_large } else { episodes };
        let cfg = model.original_pomcp_config(sims);
        let cpu0 = cpu_seconds();
        let wall0 = Instant::now();
        let mut returns = Vec::with_capacity(n);
        let (mut total_sims, mut plan_s, mut steps, mut refills) = (0u64, 0.0, 0u64, 0u64);
        for i in 0..n as u64 {
            let mut env = SimRng::seed_from_u64(seed * 1_000_000 + i);
            let mut plan = SimRng::seed_from_u64(seed * 1_000_000 + 500_000 + i);
            let out = match run_episode(&model, &cfg, 90, &mut env, &mut plan) {
                Ok(o) => o,
                Err(e) => {
                    eprintln!("bad configuration: {e}");
                    std::process::exit(2);
                }
            };
            returns.push(out.discounted_return);
            total_sims += out.simulations;
            plan_s += out.planning_seconds;
            steps += u64::from(out.steps);
            refills += u64::from(out.rejection_refills);
        }
        let cpu = match (cpu0, cpu_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => wall0.elapsed().as_secs_f64(),
        };
        let nf = n as f64;
        let mean = returns.iter().sum::<f64>() / nf;
        let var = if n > 1 { returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (nf - 1.0) } else { 0.0 };
        let se = (var / nf).sqrt();
        println!(
            "| {sims} | {n} | {mean:.2} | {se:.2} | {:.1} | {:.2} | {:.0} | {:.0} |",
            steps as f64 / nf,
            refills as f64 / nf,
            total_sims as f64 / cpu,
            total_sims as f64 / plan_s
        );
    }
}
