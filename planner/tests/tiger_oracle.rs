//! Oracle test: POMCP's root value on the uniform-start Tiger against the exact
//! finite-horizon optimum computed here by brute-force expectimax over the
//! belief tree.
//!
//! Settings: discount 1 (undiscounted finite horizon), `max_depth = H`, c = 110
//! (= R_max - R_min = 10 - (-100), the original POMCP's convention; with
//! c <~ 60 UCT can lock onto an open door after one unlucky -100 rollout and
//! never recover within any budget), fixed seeds, Tiger's classic reset after
//! an open.
//!
//! **What is compared and the tolerance.** The root value `V^ = Q(root, a*)` is
//! the mean of the `n` returns of the simulations through the root's best
//! action. It differs from the optimum `V*` in two ways:
//!
//! 1. Exploration bias (one-sided, negative): inside the subtree UCT also
//!    tries suboptimal actions, and each new node is first valued by one
//!    uniformly random rollout. Both are averaged into `V^`. The bias is not
//!    noise, so the test does not hide it in the tolerance: it computes it
//!    exactly from the realised tree. By the performance-difference identity,
//!    `E[V^] = V* - R / n`, where `R` sums, over every tree node in the
//!    subtree (belief b, steps left h, depth d below the root action) the
//!    visits of each action times its exact gap `V*_h(b) - Q*_h(b, a)`, plus
//!    for the node's first visit (its rollout) the gap `V*_h(b) - V^rand_h(b)`,
//!    all discounted by gamma^d (gamma = 1 here). `V^rand` (uniform random policy)
//!    is computed exactly too.
//! 2. Sampling error of the mean: what remains, `V^ + R/n - V*`, is a mean of
//!    `n` martingale differences. Its standard error is bounded by
//!    `SE = sqrt(sd*^2 / n + K (110 H)^2 / (4 n^2))`, where `sd*` is the exact
//!    standard deviation of the optimal policy's return (sims that never
//!    deviate), and the `K` deviating simulations (suboptimal visits plus
//!    rollouts) are bounded by the variance of anything in a range of width
//!    110 H (Popoviciu).
//!
//! The test asserts that the root's best action is the exact optimal action,
//! that `|V^ + R/n - V*| <= 4 SE` (a 4-sigma band: a false alarm is rarer than
//! 1 in 10^4, and a wrong model — other rewards, accuracy, reset, discounting,
//! or a depth off by one — moves the value by far more), and, without any
//! correction, that `V* - R/n - 4 SE <= V^ <= V* + 4 SE`, so the raw root value
//! is checked as well. It prints all terms.

use rand::SeedableRng;
use sarbox_planner::models::tiger::{Tiger, TigerObs};
use sarbox_planner::{Pomcp, PomcpConfig, SimRng};

/// Exact optimal values at belief `b` = P(tiger left) with `h` steps to go.
#[derive(Clone, Copy, Debug)]
struct Exact {
    /// V*_h(b).
    v: f64,
    /// Q*_h(b, a) for listen, open left, open right.
    q: [f64; 3],
    /// E[G^2] of the optimal policy's return.
    second_moment: f64,
    /// Value of the uniformly random policy.
    v_rand: f64,
}

/// (probability, posterior) of each observation after `a` at belief `b`.
fn branches(t: &Tiger, b: f64, a: usize) -> Vec<(TigerObs, f64, f64)> {
    if a == Tiger::LISTEN {
        let p = t.listen_accuracy;
        let pl = b * p + (1.0 - b) * (1.0 - p);
        let pr = 1.0 - pl;
        vec![(TigerObs::HearLeft, pl, b * p / pl), (TigerObs::HearRight, pr, b * (1.0 - p) / pr)]
    } else {
        // The classic reset: the tiger is re-placed uniformly, nothing is heard.
        vec![(TigerObs::Nothing, 1.0, 0.5)]
    }
}

/// Expected immediate reward of `a` at belief `b`.
fn reward(t: &Tiger, b: f64, a: usize) -> f64 {
    match a {
        Tiger::LISTEN => t.listen_reward,
        Tiger::OPEN_LEFT => b * t.open_tiger_reward + (1.0 - b) * t.open_correct_reward,
        _ => (1.0 - b) * t.open_tiger_reward + b * t.open_correct_reward,
    }
}

/// Brute-force expectimax over the belief tree (no memoisation: 6^h leaves).
fn exact(t: &Tiger, b: f64, h: usize, g: f64) -> Exact {
    if h == 0 {
        return Exact { v: 0.0, q: [0.0; 3], second_moment: 0.0, v_rand: 0.0 };
    }
    let mut q = [0.0; 3];
    let mut m2 = [0.0; 3];
    let mut v_rand = 0.0;
    for a in 0..3 {
        let r = reward(t, b, a);
        // E[(r + g G')^2] needs the reward's own distribution: the open rewards are random given b.
        let (r_vals, r_probs): (Vec<f64>, Vec<f64>) = match a {
            Tiger::LISTEN => (vec![t.listen_reward], vec![1.0]),
            Tiger::OPEN_LEFT => (vec![t.open_tiger_reward, t.open_correct_reward], vec![b, 1.0 - b]),
            _ => (vec![t.open_tiger_reward, t.open_correct_reward], vec![1.0 - b, b]),
        };
        let mut cont = 0.0;
        let mut cont2 = 0.0;
        for (_, p, b2) in branches(t, b, a) {
            let e = exact(t, b2, h - 1, g);
            cont += p * e.v;
            cont2 += p * e.second_moment;
            v_rand += p * (r + g * e.v_rand) / 3.0;
        }
        q[a] = r + g * cont;
        // For an open the reward and the continuation are independent (the reset forgets);
        // for a listen the reward is constant.
        let er2: f64 = r_vals.iter().zip(&r_probs).map(|(x, p)| p * x * x).sum();
        m2[a] = er2 + 2.0 * g * r * cont + g * g * cont2;
    }
    let best = (0..3).fold(0, |bi, a| if q[a] > q[bi] { a } else { bi });
    Exact { v: q[best], q, second_moment: m2[best], v_rand }
}

/// Regret terms of the subtree under node `v` (belief `b`, `h` steps left, weight gamma^d).
/// Returns (regret R, deviating simulations K).
fn subtree_regret(t: &Tiger, p: &Pomcp<Tiger>, v: u32, b: f64, h: usize, g: f64, w: f64) -> (f64, u64) {
    let visits = p.visits(v);
    if h == 0 || visits == 0 {
        return (0.0, 0);
    }
    let e = exact(t, b, h, g);
    // First visit: expansion plus one uniformly random rollout.
    let mut regret = w * (e.v - e.v_rand);
    let mut deviating = 1u64;
    for a in 0..3 {
        let Some((n, _)) = p.action_stats(v, a) else { continue };
        let gap = e.v - e.q[a];
        if gap > 1e-9 {
            regret += w * n as f64 * gap;
            deviating += u64::from(n);
        }
        for (obs, child, _) in p.children(v, a) {
            let b2 = branches(t, b, a).into_iter().find(|(o, _, _)| *o == obs).map(|x| x.2).unwrap_or(0.5);
            let (r, k) = subtree_regret(t, p, child, b2, h - 1, g, w * g);
            regret += r;
            deviating += k;
        }
    }
    (regret, deviating)
}

#[test]
fn pomcp_root_value_matches_exact_expectimax_for_horizons_1_to_4() {
    let t = Tiger::classic();
    let g = 1.0;
    // Known exact values of the undiscounted finite-horizon Tiger (hand-checkable for H <= 3).
    let known = [-1.0, -2.0, 2.72];
    let budgets = [20_000u32, 200_000, 1_000_000, 2_000_000];
    for h in 1..=4 {
        let ex = exact(&t, 0.5, h, g);
        if h <= 3 {
            assert!((ex.v - known[h - 1]).abs() < 0.005, "expectimax H={h}: {}", ex.v);
        }
        let a_star = (0..3).fold(0, |bi, a| if ex.q[a] > ex.q[bi] { a } else { bi });
        let cfg = PomcpConfig {
            c: 110.0,
            discount: g,
            max_depth: h,
            iterations: budgets[h - 1],
            max_time_ms: None,
            max_nodes: sarbox_planner::pomcp::MAX_NODES_LIMIT,
        };
        let mut pomcp = Pomcp::new(&t, cfg);
        let mut rng = SimRng::seed_from_u64(1000 + h as u64);
        pomcp.search(&t, |r: &mut SimRng| t.sample_initial(r), &mut rng);
        let root = Pomcp::<Tiger>::ROOT;
        let best = pomcp.best_action(root).expect("the root was searched");
        assert_eq!(best, a_star, "H={h}: POMCP's best root action differs from the exact optimum");
        let (n, v_hat) = pomcp.action_stats(root, best).expect("best action has stats");
        assert_eq!(Some(v_hat), pomcp.root_value());
        // Regret below the root action: children at depth 1, weight gamma.
        let mut regret = 0.0;
        let mut deviating = 0u64;
        for (obs, child, _) in pomcp.children(root, best) {
            let b2 = branches(&t, 0.5, best).into_iter().find(|(o, _, _)| *o == obs).map(|x| x.2).unwrap_or(0.5);
            let (r, k) = subtree_regret(&t, &pomcp, child, b2, h - 1, g, g);
            regret += r;
            deviating += k;
        }
        let n_f = n as f64;
        let bias = regret / n_f;
        let sd_opt = (ex.second_moment - ex.v * ex.v).max(0.0).sqrt();
        let range = 110.0 * h as f64;
        let se = (sd_opt * sd_opt / n_f + deviating as f64 * range * range / (4.0 * n_f * n_f)).sqrt();
        let corrected = v_hat + bias;
        println!(
            "H={h}: V*={:.4} V^={v_hat:.4} (n={n}) bias R/n={bias:.4} corrected={corrected:.4} err={:+.4} SE={se:.4} sd*={sd_opt:.3} K={deviating}",
            ex.v,
            corrected - ex.v
        );
        let tol = 4.0 * se + 1e-9;
        assert!((corrected - ex.v).abs() <= tol, "H={h}: |V^ + R/n - V*| = {} > 4 SE = {tol}", (corrected - ex.v).abs());
        assert!(v_hat <= ex.v + tol && v_hat >= ex.v - bias - tol, "H={h}: raw V^ = {v_hat} outside [V* - R/n - 4SE, V* + 4SE]");
    }
}

/// Exact dynamic programming over the reachable beliefs of the reset Tiger:
/// from the uniform start a belief is fixed by k = #HearLeft - #HearRight since
/// the last open, b_k = 1 / (1 + (0.15/0.85)^k); an open returns to k = 0.
/// States |k| > `kmax` are clamped to `kmax` (listening from there keeps the
/// belief at 1 - 1e-70: no effect at the printed precision).
fn k_dp(t: &Tiger, g: f64, steps: usize, kmax: i64) -> f64 {
    let p = t.listen_accuracy;
    let idx = |k: i64| (k.clamp(-kmax, kmax) + kmax) as usize;
    let bel = |k: i64| 1.0 / (1.0 + ((1.0 - p) / p).powi(k as i32));
    let mut v = vec![0.0; (2 * kmax + 1) as usize];
    for _ in 0..steps {
        let mut nv = v.clone();
        for k in -kmax..=kmax {
            let b = bel(k);
            let pl = b * p + (1.0 - b) * (1.0 - p);
            let listen = t.listen_reward + g * (pl * v[idx(k + 1)] + (1.0 - pl) * v[idx(k - 1)]);
            let reset = v[idx(0)];
            let ol = reward(t, b, Tiger::OPEN_LEFT) + g * reset;
            let or = reward(t, b, Tiger::OPEN_RIGHT) + g * reset;
            nv[idx(k)] = listen.max(ol).max(or);
        }
        v = nv;
    }
    v[idx(0)]
}

#[test]
fn exact_values_reproduce_the_known_tiger_figures() {
    let t = Tiger::classic();
    // The k-indexed DP and the belief-tree expectimax agree on short horizons.
    for g in [1.0, 0.95] {
        for h in 1..=5 {
            let a = k_dp(&t, g, h, 10);
            let b = exact(&t, 0.5, h, g).v;
            assert!((a - b).abs() < 1e-9, "g={g} H={h}: k-DP {a} vs expectimax {b}");
        }
    }
    // Discount 0.95: 90 steps (kmax = 90, nothing is clamped: exact) and the infinite horizon
    // (value iteration to 2000 steps; the tail is below 110 * 0.95^2000 / 0.05 ~ 1e-41).
    let v90 = k_dp(&t, 0.95, 90, 90);
    let v_inf = k_dp(&t, 0.95, 2000, 100);
    println!("Tiger discount 0.95: V_90 = {v90:.4}, V_inf = {v_inf:.4}");
    assert!((v90 - 19.16).abs() < 0.005, "90-step value {v90}");
    assert!((v_inf - 19.37).abs() < 0.005, "infinite-horizon value {v_inf}");
}
