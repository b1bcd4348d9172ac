//! `sarbox compare --sim 3d`, `sarbox merge` of 3D shards and `sarbox plot` of a 3D folder:
//! files, figures, shards that merge into the unsharded result, and the errors.

use sarbox::experiments::load_folder;
use sarbox_planner::PlannerKind;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, Run3dRecord};
use sarbox_sim::experiments::{Outcome, Results};
use std::path::Path;
use std::process::{Command, Output};

fn sarbox(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args).current_dir(cwd).output().expect("the sarbox binary runs")
}

fn ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
}

const CMP3: [&str; 10] = ["compare", "--sim", "3d", "--worlds", "small", "--seeds", "2", "--planners", "shrinking,lawnmower", "--jobs"];

fn result_json(dir: &Path) -> Results<Compare3dSpec, Run3dRecord> {
    match load_folder(dir).unwrap() {
        Outcome::Compare3d(r) => r,
        other => panic!("not a 3D folder: {:?}", other.spec().kind()),
    }
}

#[test]
fn compare_3d_writes_tables_files_and_figures_and_plot_redraws() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = CMP3.to_vec();
    a.extend(["2", "--curves", "--out", "c3d"]);
    let out = sarbox(tmp.path(), &a);
    ok(&out);
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("### small") && md.contains("| Shrinking POMCP | 2 |") && md.contains("| Lawnmower | 2 |"), "{md}");
    assert!(md.contains("Paired on the same seeds (Planner − Lawnmower)"), "{md}");
    let dir = tmp.path().join("c3d");
    for f in [
        "experiment.ron",
        "records.jsonl",
        "records.csv",
        "summary.csv",
        "paired.csv",
        "summary.md",
        "curves.csv",
        "cop.png",
        "cop.svg",
        "success.png",
        "success.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    // One world: no per-world figure (cop.png is that world).
    assert!(!dir.join("cop_by_world.png").exists());
    let r = result_json(&dir);
    assert_eq!(r.records.len(), 4);
    assert!(r.records.iter().all(|x| x.curves.is_some()), "the records keep their curves for the success figure");
    assert_eq!(std::fs::read_to_string(dir.join("records.jsonl")).unwrap().lines().count(), 4, "one record per line");
    assert_eq!(std::fs::read_to_string(dir.join("records.csv")).unwrap().lines().count(), 5);
    assert!(std::fs::read_to_string(dir.join("curves.csv")).unwrap().lines().count() > 4 * 100);
    let ron = std::fs::read_to_string(dir.join("experiment.ron")).unwrap();
    assert!(ron.contains("Compare3d(") && ron.contains("sarbox_version"), "{ron}");

    // plot DIR redraws the 3D figures from the records.
    for f in ["cop.png", "cop.svg", "success.png", "success.svg"] {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    let out = sarbox(tmp.path(), &["plot", "c3d"]);
    ok(&out);
    let listed = String::from_utf8_lossy(&out.stdout);
    for f in ["cop.png", "cop.svg", "success.png", "success.svg"] {
        assert!(dir.join(f).is_file(), "{f} not redrawn");
        assert!(listed.contains(f), "{listed}");
    }
    assert!(!std::fs::read_dir(&dir).unwrap().any(|e| e.unwrap().file_name().to_string_lossy().starts_with(".plot-tmp")));
    // The success figure's legend sits in its own strip above every panel, so it
    // cannot cover a curve: each planner's legend text is higher up than the panel's caption.
    let svg = std::fs::read_to_string(dir.join("success.svg")).unwrap();
    let text_y = |label: &str| -> Vec<f64> {
        let lines: Vec<&str> = svg.lines().collect();
        (1..lines.len())
            .filter(|&i| lines[i].trim() == label)
            .filter_map(|i| lines[i - 1].split(" y=\"").nth(1)?.split('"').next()?.parse().ok())
            .collect()
    };
    let caption = text_y("small");
    assert_eq!(caption.len(), 1, "one panel caption");
    for name in ["Shrinking POMCP", "Lawnmower"] {
        let y = text_y(name);
        assert_eq!(y.len(), 1, "{name} appears once, in the legend");
        assert!(y[0] < caption[0], "{name}'s legend (y {}) is above the panel (caption y {})", y[0], caption[0]);
    }

    // The folder's experiment.ron repeats the run exactly (timing aside).
    let out =
        sarbox(tmp.path(), &["compare", "--sim", "3d", "--spec", "c3d/experiment.ron", "--jobs", "1", "--no-figures", "--out", "again"]);
    ok(&out);
    let strip = |r: &Results<Compare3dSpec, Run3dRecord>| Outcome::Compare3d(r.clone()).without_timing();
    assert_eq!(strip(&result_json(&tmp.path().join("again"))), strip(&r));
    assert!(!tmp.path().join("again/cop.png").exists());
}

#[test]
fn two_3d_shards_merge_into_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let mut whole = CMP3.to_vec();
    whole.extend(["2", "--out", "whole"]);
    ok(&sarbox(tmp.path(), &whole));
    for k in 0..2 {
        let mut a = CMP3.to_vec();
        let shard = format!("{k}/2");
        let dir = format!("s{k}");
        a.extend(["1", "--shard", &shard, "--out", &dir]);
        ok(&sarbox(tmp.path(), &a));
        assert_eq!(result_json(&tmp.path().join(&dir)).records.len(), 2);
    }
    let out = sarbox(tmp.path(), &["merge", "s0", "s1", "--out", "merged"]);
    ok(&out);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("none of the folders"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("### small"));
    let a = load_folder(&tmp.path().join("whole")).unwrap();
    let b = load_folder(&tmp.path().join("merged")).unwrap();
    assert_eq!(a.len(), 4);
    assert_eq!(a.without_timing(), b.without_timing(), "records (curves included) merge into the unsharded ones");
    // The merged folder's tables are those of its records (planner CPU times are measurements).
    let md = std::fs::read_to_string(tmp.path().join("merged/summary.md")).unwrap();
    assert_eq!(md, sarbox::report::summary_markdown(&b));
    assert_eq!(a.without_timing().table(), b.without_timing().table());
    for f in ["cop.png", "success.png", "records.csv", "summary.csv", "paired.csv"] {
        assert!(tmp.path().join("merged").join(f).is_file(), "{f}");
    }
    // One shard alone: refused, unless --partial, then merged with a warning.
    let out = sarbox(tmp.path(), &["merge", "s0", "--out", "partial"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("pass --partial"));
    assert_eq!(sarbox(tmp.path(), &["merge", "s0", "s0", "--out", "twice"]).status.code(), Some(2), "the same shard twice");
    let out = sarbox(tmp.path(), &["merge", "s0", "--out", "partial", "--partial"]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("none of the folders"));
    // A different 3D spec does not merge; neither does a 2D folder with a 3D one.
    let out = sarbox(
        tmp.path(),
        &["compare", "--sim", "3d", "--worlds", "small", "--seeds", "1", "--planners", "lawnmower", "--shard", "1/2", "--out", "other"],
    );
    ok(&out);
    let out = sarbox(tmp.path(), &["merge", "s0", "other", "--out", "bad"]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let out = sarbox(
        tmp.path(),
        &["compare", "--planners", "lawnmower", "--beliefs", "one_peak", "--seeds", "1", "--iterations", "40", "--out", "two_d"],
    );
    ok(&out);
    let out = sarbox(tmp.path(), &["merge", "s0", "two_d", "--out", "bad"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("part 1 comes from a different spec"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn sweep_3d_is_refused_and_3d_compare_rejects_2d_only_options() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(tmp.path(), &["sweep", "--sim", "3d"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not available: the paper's sweep is a 2D experiment; use `sarbox compare --sim 3d`"), "{err}");
    let out = sarbox(tmp.path(), &["compare", "--sim", "3d", "--beliefs", "one_peak", "--out", "x"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--worlds"));
    let out = sarbox(tmp.path(), &["compare", "--worlds", "small", "--out", "x"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("only apply to `--sim 3d`"));
    let out = sarbox(tmp.path(), &["compare", "--sim", "3d", "--worlds", "no_such_world", "--out", "x"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!tmp.path().join("x").exists());
    // The help names the defaults.
    let out = sarbox(tmp.path(), &["compare", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(
        help.contains("default 10") && help.contains("uses 30") && help.contains("one_peak,three_peaks,uniform,neighborhood"),
        "{help}"
    );
}

#[test]
fn spec_file_with_world_names() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("s.ron"),
        "(worlds: [\"small\"], planners: [Greedy, Lawnmower], seeds: 1, overrides: [(planner: Greedy, max_depth: 5)])\n",
    )
    .unwrap();
    let out = sarbox(tmp.path(), &["compare", "--sim", "3d", "--spec", "s.ron", "--seeds", "2", "--no-figures", "--out", "sp"]);
    ok(&out);
    let r = result_json(&tmp.path().join("sp"));
    assert_eq!(r.spec.seeds.count, 2);
    assert_eq!(r.records.len(), 4);
    assert_eq!(r.spec.overrides.len(), 1);
    std::fs::write(tmp.path().join("bad.ron"), "(worlds: [\"small\"], seedz: 1)\n").unwrap();
    let out = sarbox(tmp.path(), &["compare", "--sim", "3d", "--spec", "bad.ron", "--out", "sp2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.ron:1:"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn perceptions_flag_runs_the_planner_by_perception_grid() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(
        tmp.path(),
        &[
            "compare",
            "--sim",
            "3d",
            "--worlds",
            "small",
            "--seeds",
            "2",
            "--planners",
            "shrinking,lawnmower",
            "--perceptions",
            "strong,open-vocabulary",
            "--no-figures",
            "--out",
            "p",
            "--jobs",
            "2",
        ],
    );
    ok(&out);
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("| Shrinking POMCP · open-vocabulary | 2 |") && md.contains("### Planner × perception"), "{md}");
    assert_eq!(result_json(&tmp.path().join("p")).records.len(), 8);
    let bad = sarbox(tmp.path(), &["compare", "--sim", "3d", "--perceptions", "yolo"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown perception `yolo`"));
    // `run --perception` writes the profile's numbers into the resolved world.
    ok(&sarbox(tmp.path(), &["run", "small", "--perception", "open-vocabulary", "--no-figures", "--out", "r"]));
    let config = std::fs::read_to_string(tmp.path().join("r/config.ron")).unwrap();
    assert!(config.contains("class_confusion: 0.2") && config.contains("false_positives_per_frame: 0.1"), "{config}");
}

/// `compare --sim 3d` with the planning-cost clock: a modelled platform charges the search
/// planners and not the lawnmower, plan-while-flying hides part of the charge, and a measured
/// clock is flagged non-deterministic in the records and the tables.
#[test]
fn compare_3d_charges_planning_by_the_clock_it_is_given() {
    let tmp = tempfile::tempdir().unwrap();
    let base =
        ["compare", "--sim", "3d", "--worlds", "small", "--seeds", "2", "--planners", "shrinking,lawnmower", "--no-figures", "--jobs", "2"];
    let fly = |out: &str, extra: &[&str]| {
        let args: Vec<&str> = base.iter().copied().chain(["--out", out]).chain(extra.iter().copied()).collect();
        let o = sarbox(tmp.path(), &args);
        ok(&o);
        (result_json(&tmp.path().join(out)).records, String::from_utf8_lossy(&o.stdout).into_owned())
    };
    let (spot, _) = fly("spot", &["--planning-cost", "modelled:0.001"]);
    let (pwf, _) = fly("pwf", &["--planning-cost", "modelled:0.001", "--plan-while-flying"]);
    for r in &spot {
        assert!(r.deterministic);
        match r.planner {
            Some(PlannerKind::Shrinking) => assert!(r.planning_charged_s > 1.0 && r.planning_waited_s == r.planning_charged_s, "{r:?}"),
            _ => assert_eq!(r.planning_charged_s, 0.0, "the lawnmower does no search"),
        }
    }
    let waited =
        |rs: &[Run3dRecord]| rs.iter().filter(|r| r.planner == Some(PlannerKind::Shrinking)).map(|r| r.planning_waited_s).sum::<f64>();
    let charged =
        |rs: &[Run3dRecord]| rs.iter().filter(|r| r.planner == Some(PlannerKind::Shrinking)).map(|r| r.planning_charged_s).sum::<f64>();
    assert!(waited(&pwf) < charged(&pwf), "planning while flying hides part of the charge: waited {} of {}", waited(&pwf), charged(&pwf));
    let (measured, md) = fly("measured", &["--planning-cost", "measured:1"]);
    assert!(measured.iter().all(|r| !r.deterministic), "a measured clock is never deterministic");
    assert!(md.to_lowercase().contains("measured"), "the tables say the clock was measured: {md}");
}
