//! `sarbox frontier` and the planning-clock flags of `run` and `compare`: files, figure,
//! repeatability from experiment.ron, shards that merge into the unsharded result, errors.

use sarbox::experiments::load_folder;
use sarbox_sim::experiments::Outcome;
use std::path::Path;
use std::process::{Command, Output};

fn sarbox(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args).current_dir(cwd).output().expect("the sarbox binary runs")
}

fn ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
}

fn bad(out: &Output, words: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(err.contains(words), "expected {words:?} in: {err}");
}

const TINY: [&str; 10] =
    ["frontier", "--worlds", "small", "--seeds", "2", "--costs", "0,2", "--arms", "shrinking,mcts,mcts+pwf,lawnmower", "--jobs"];

#[test]
fn frontier_writes_tables_and_figure_and_repeats_from_its_spec() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = TINY.to_vec();
    a.extend(["2", "--out", "f"]);
    let out = sarbox(tmp.path(), &a);
    ok(&out);
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("COP latency (s) against planning cost") && md.contains("Δ shrinking − mcts |"), "{md}");
    assert!(md.contains("- shrinking − mcts: ") && md.contains("- shrinking − mcts+pwf: "), "{md}");
    // The break-even with its bootstrap interval, pooled and per world.
    assert!(md.contains("Break-even in seconds per search") && md.contains("| pooled (stratified by world) |"), "{md}");
    assert!(md.lines().any(|l| l.starts_with("| small |") && l.contains(" [")), "{md}");
    let dir = tmp.path().join("f");
    for f in ["experiment.ron", "records.jsonl", "records.csv", "summary.md", "summary.csv", "paired.csv", "frontier.png", "frontier.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let Outcome::Frontier(r) = load_folder(&dir).unwrap() else { panic!("not a frontier folder") };
    // 3 searching arms x 2 costs x 2 seeds, and the lawnmower once per seed.
    assert_eq!(r.records.len(), 3 * 2 * 2 + 2);
    assert!(r.records.iter().filter(|x| x.arm == "lawnmower").all(|x| x.cost_s.is_none() && x.run.planning_charged_s == 0.0));
    // At 2 s per search the on-the-spot MCTS hovers for every charged second.
    let mcts2: Vec<_> = r.records.iter().filter(|x| x.arm == "mcts" && x.cost_s == Some(2.0)).collect();
    assert!(mcts2.iter().all(|x| x.run.planning_waited_s > 0.0 && (x.run.planning_waited_s - x.run.planning_charged_s).abs() < 1e-6));
    let pwf2: Vec<_> = r.records.iter().filter(|x| x.arm == "mcts+pwf" && x.cost_s == Some(2.0)).collect();
    assert!(pwf2.iter().all(|x| x.run.planning_waited_s < x.run.planning_charged_s), "planning while flying hides part of the charge");
    let csv = std::fs::read_to_string(dir.join("records.csv")).unwrap();
    assert!(csv.starts_with("arm,cost_s,platform,budget_s,iterations_run,job,world,planner,"), "{csv}");

    let again = sarbox(tmp.path(), &["frontier", "--spec", "f/experiment.ron", "--jobs", "1", "--out", "g", "--no-figures"]);
    ok(&again);
    let g = load_folder(&tmp.path().join("g")).unwrap();
    assert_eq!(g.without_timing(), Outcome::Frontier(r).without_timing(), "the same spec gives the same records on 1 thread");
}

#[test]
fn frontier_shards_merge_into_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let small =
        ["frontier", "--worlds", "small", "--seeds", "1", "--costs", "0,1", "--arms", "shrinking,mcts", "--jobs", "1", "--no-figures"];
    let run = |extra: &[&str]| {
        let mut a = small.to_vec();
        a.extend_from_slice(extra);
        ok(&sarbox(tmp.path(), &a));
    };
    run(&["--out", "all"]);
    run(&["--shard", "0/2", "--out", "s0"]);
    run(&["--shard", "1/2", "--out", "s1"]);
    ok(&sarbox(tmp.path(), &["merge", "s0", "s1", "--out", "m"]));
    let all = load_folder(&tmp.path().join("all")).unwrap();
    let merged = load_folder(&tmp.path().join("m")).unwrap();
    assert_eq!(merged.without_timing(), all.without_timing());
}

/// The anytime axis: each searching arm runs what fits in the budget on the platform, the
/// records say which budget and how many iterations ran, and each decision is charged it.
#[test]
fn the_anytime_axis_buys_iterations_by_budget_and_platform() {
    use sarbox_sim::experiments::anytime::iterations_in_budget;
    let tmp = tempfile::tempdir().unwrap();
    let args = [
        "frontier",
        "--worlds",
        "small",
        "--seeds",
        "1",
        "--budgets",
        "0.02,0.06",
        "--platforms",
        "companion,python-paper",
        "--arms",
        "shrinking,mcts+pwf,lawnmower",
        "--jobs",
        "2",
        "--out",
        "a",
    ];
    let out = sarbox(tmp.path(), &args);
    ok(&out);
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(
        md.contains("Anytime frontier") && md.contains("## Platform python-paper") && md.contains("| Budget per decision (s) |"),
        "{md}"
    );
    assert!(md.contains("Break-even in seconds per decision"), "{md}");
    let dir = tmp.path().join("a");
    for f in ["frontier-companion.png", "frontier-python-paper.svg", "records.csv"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let Outcome::Frontier(r) = load_folder(&dir).unwrap() else { panic!("not a frontier folder") };
    assert_eq!(r.records.len(), 2 * 2 * 2 + 1);
    let per_search = |arm: &str, platform: &str, budget: f64| {
        let x = r.records.iter().find(|x| x.arm == arm && x.platform.as_deref() == Some(platform) && x.budget_s == Some(budget)).unwrap();
        assert!(x.cost_s.is_none() && x.run.searches > 0);
        let n = iterations_in_budget(platform, budget).unwrap();
        // Every search ran exactly what the budget buys, and each was charged at least that.
        assert_eq!(x.iterations_run, x.run.searches as u64 * u64::from(n), "{arm} on {platform} at {budget} s");
        let p = sarbox_sim::clock::platform(platform).unwrap();
        let bought_s = p.per_call_s + p.per_iteration_s * f64::from(n);
        assert!(bought_s <= budget + 1e-12 && x.run.planning_charged_s >= x.run.searches as f64 * bought_s - 1e-9);
        x.iterations_run / x.run.searches as u64
    };
    for arm in ["shrinking", "mcts+pwf"] {
        for p in ["companion", "python-paper"] {
            assert!(per_search(arm, p, 0.06) > per_search(arm, p, 0.02), "a bigger budget runs more iterations");
        }
        for b in [0.02, 0.06] {
            assert!(per_search(arm, "python-paper", b) < per_search(arm, "companion", b), "a slower platform runs fewer");
        }
    }
    let lawn: Vec<_> = r.records.iter().filter(|x| x.arm == "lawnmower").collect();
    assert!(lawn.len() == 1 && lawn[0].budget_s.is_none() && lawn[0].run.planning_charged_s == 0.0);
    let csv = std::fs::read_to_string(dir.join("records.csv")).unwrap();
    assert!(csv.lines().any(|l| l.starts_with("shrinking,,python-paper,0.060000,")), "{csv}");

    bad(&sarbox(tmp.path(), &["frontier", "--worlds", "small", "--budgets", "0.1", "--platforms", "cray", "--out", "x"]), "cray");
    bad(&sarbox(tmp.path(), &["frontier", "--worlds", "small", "--platforms", "companion", "--out", "x"]), "--budgets");
}

#[test]
fn frontier_refuses_bad_arms_and_costs() {
    let tmp = tempfile::tempdir().unwrap();
    bad(&sarbox(tmp.path(), &["frontier", "--arms", "shrinking,teleport"]), "unknown arm `teleport`");
    bad(&sarbox(tmp.path(), &["frontier", "--worlds", "small", "--costs", "1,0.5", "--out", "x"]), "strictly ascending");
    bad(&sarbox(tmp.path(), &["frontier", "--worlds", "small", "--costs", "-1", "--out", "x"]), "costs_s[0]");
    assert!(!tmp.path().join("x").exists(), "nothing written for a refused spec");
}

#[test]
fn run_takes_the_clock_flags_and_records_them() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(
        tmp.path(),
        &[
            "run",
            "small",
            "--planner",
            "mcts",
            "--iterations",
            "200",
            "--planning-cost",
            "python-paper",
            "--plan-while-flying",
            "--out",
            "r",
            "--no-figures",
        ],
    );
    ok(&out);
    let summary = std::fs::read_to_string(tmp.path().join("r/summary.txt")).unwrap();
    assert!(summary.contains("planning:    modelled:0.0002,0.01, plan while flying:"), "{summary}");
    let config = std::fs::read_to_string(tmp.path().join("r/config.ron")).unwrap();
    assert!(config.contains("plan_while_flying: true") && config.contains("Platform(\"python-paper\")"), "{config}");
    let epochs = std::fs::read_to_string(tmp.path().join("r/epochs.csv")).unwrap();
    assert!(epochs.lines().next().unwrap().contains(",charge_s,while_flying,"));
    assert!(epochs.lines().skip(2).any(|l| l.contains(",true,")), "later epochs planned while flying:\n{epochs}");

    bad(&sarbox(tmp.path(), &["run", "small", "--planning-cost", "warp", "--out", "x"]), "not a planning cost");
    let both = sarbox(tmp.path(), &["run", "small", "--iterations", "10", "--planning-budget", "1", "--out", "x"]);
    assert_eq!(both.status.code(), Some(2), "clap refuses --iterations with --planning-budget");
    bad(&sarbox(tmp.path(), &["run", "small", "--planning-budget", "1", "--out", "x"]), "anytime budget needs a clock");
    bad(&sarbox(tmp.path(), &["compare", "--sim", "2d", "--planning-cost", "companion"]), "only apply to `--sim 3d`");
}
