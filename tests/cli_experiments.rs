//! `sarbox sweep`, `sarbox compare` and `sarbox merge` on the 2D simulator: tables, figures,
//! and shards that merge into exactly the unsharded result.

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

const CMP: [&str; 9] =
    ["compare", "--planners", "shrinking,lawnmower,greedy", "--beliefs", "one_peak", "--seeds", "3", "--iterations", "60"];

#[test]
fn three_compare_shards_merge_into_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let mut whole = CMP.to_vec();
    whole.extend(["--jobs", "2", "--out", "whole"]);
    let out = sarbox(tmp.path(), &whole);
    ok(&out);
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("| Shrinking POMCP |") && md.contains("Paired on the same seeds (Planner − Lawnmower)"), "{md}");
    for f in ["experiment.ron", "records.jsonl", "records.csv", "summary.md", "summary.csv", "paired.csv", "compare.png", "compare.svg"] {
        assert!(tmp.path().join("whole").join(f).is_file(), "{f}");
    }
    for k in 0..3 {
        let mut a = CMP.to_vec();
        let shard = format!("{k}/3");
        let dir = format!("s{k}");
        a.extend(["--jobs", "1", "--shard", &shard, "--out", &dir]);
        ok(&sarbox(tmp.path(), &a));
    }
    let out = sarbox(tmp.path(), &["merge", "s0", "s1", "s2", "--out", "merged"]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stderr).is_empty() || !String::from_utf8_lossy(&out.stderr).contains("missing"));
    let a = load_folder(&tmp.path().join("whole")).unwrap();
    let b = load_folder(&tmp.path().join("merged")).unwrap();
    assert_eq!(a.len(), 9);
    assert_eq!(a.without_timing(), b.without_timing());
    assert!(tmp.path().join("merged/compare.png").is_file());

    // Two shards only: refused, unless --partial, then merged with a warning.
    let out = sarbox(tmp.path(), &["merge", "s0", "s2", "--out", "partial"]);
    assert_eq!(out.status.code(), Some(2));
    let out = sarbox(tmp.path(), &["merge", "s0", "s2", "--out", "partial", "--partial"]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("none of the folders"));
    // Folders of different experiments do not merge.
    let out = sarbox(
        tmp.path(),
        &["sweep", "--beliefs", "one_peak", "--discounts", "0.9", "--alphas", "1", "--seeds", "1", "--iterations", "40", "--out", "sw"],
    );
    ok(&out);
    let out = sarbox(tmp.path(), &["merge", "s0", "sw", "--out", "bad"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn sweep_writes_table_and_heatmap_and_redraws() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(
        tmp.path(),
        &[
            "sweep",
            "--beliefs",
            "one_peak,three_peaks",
            "--discounts",
            "0.9,0.995",
            "--alphas",
            "0,10",
            "--seeds",
            "2",
            "--iterations",
            "60",
            "--out",
            "sw",
        ],
    );
    ok(&out);
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("| DF | RA |"), "{md}");
    let dir = tmp.path().join("sw");
    let Outcome::Sweep(r) = load_folder(&dir).unwrap() else { panic!("not a sweep folder") };
    assert_eq!(r.records.len(), 16);
    assert_eq!(r.spec.table(&r.records).table.rows.len(), 8 + 4, "8 cells x beliefs, plus 4 pooled over the two beliefs");
    std::fs::remove_file(dir.join("sweep.png")).unwrap();
    ok(&sarbox(tmp.path(), &["plot", "sw"]));
    assert!(dir.join("sweep.png").is_file() && dir.join("sweep.svg").is_file());
    // Each column (belief) has a colour bar labelled with its own range.
    let svg = std::fs::read_to_string(dir.join("sweep.svg")).unwrap();
    let ends: Vec<&str> = svg.lines().map(str::trim).filter(|l| l.ends_with(" epochs") && l.parse::<f64>().is_err()).collect();
    assert_eq!(ends.len(), 2, "one colour bar end label per belief: {ends:?}");
    let tab = r.spec.table(&r.records);
    for (b, end) in r.spec.beliefs.iter().zip(&ends) {
        let hi = r.spec.cells().iter().filter_map(|(d, a)| tab.epochs(*d, *a, *b)).map(|x| x.mean).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(*end, format!("{hi:.1} epochs"), "the bar of {b:?} ends at the column's highest mean");
    }
}
