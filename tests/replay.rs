//! Replay pages without a browser: `sarbox run` and `sarbox view` write the same bytes, bad
//! folders are refused with one line and exit 2, the embedded data matches the report, and a
//! 3D comparison gets its replays and index page. (tests/replay_browser.rs opens the pages.)

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn sarbox(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args).current_dir(dir).output().expect("the sarbox binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The JSON inside `<script type="application/json" id="data">`.
fn data_of(html: &str) -> Value {
    let open = "<script type=\"application/json\" id=\"data\">";
    let start = html.find(open).expect("a data block") + open.len();
    let end = start + html[start..].find("</script>").expect("the block ends");
    let raw = &html[start..end];
    assert!(!raw.contains('<'), "no `<` inside the data block");
    serde_json::from_str(raw).expect("the data block is JSON")
}

#[test]
fn run_writes_the_replay_and_view_rewrites_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(&["run", "small", "--seed", "2", "--no-figures", "--out", "a"], tmp.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let page = tmp.path().join("a/replay.html");
    let first = std::fs::read(&page).unwrap();

    // The same run again: the same page, byte for byte.
    let out = sarbox(&["run", "small", "--seed", "2", "--no-figures", "--out", "b"], tmp.path());
    assert!(out.status.success());
    assert_eq!(std::fs::read(tmp.path().join("b/replay.html")).unwrap(), first, "same run, same bytes");

    // `sarbox view` re-flies the run for its belief frames and writes the same page.
    std::fs::remove_file(&page).unwrap();
    let out = sarbox(&["view", "a"], tmp.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).trim_end().ends_with("replay.html"));
    assert!(out.stderr.is_empty(), "no note for a run that repeats: {}", text(&out.stderr));
    assert_eq!(std::fs::read(&page).unwrap(), first, "view writes what run wrote");

    // The data is the report's.
    let html = String::from_utf8(first).unwrap();
    assert!(html.contains("<div id=\"status\">loading</div>"), "the status starts as loading (a page whose script never ran says so)");
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("<script src"), "no network, no external script");
    let d = data_of(&html);
    let report: Value = serde_json::from_str(&std::fs::read_to_string(tmp.path().join("a/report.json")).unwrap()).unwrap();
    assert_eq!(d["v"], 1);
    assert_eq!(d["epochs"].as_array().unwrap().len(), report["epochs"].as_array().unwrap().len());
    assert_eq!(d["detections"].as_array().unwrap().len(), report["detections"].as_array().unwrap().len());
    assert_eq!(d["reports"].as_array().unwrap().len(), report["reports"].as_array().unwrap().len());
    assert_eq!(d["traj"]["t"].as_array().unwrap().len(), report["trajectory"].as_array().unwrap().len());
    assert_eq!(d["fov"].as_array().unwrap().len(), report["trajectory"].as_array().unwrap().len());
    let frames = d["belief"]["t"].as_array().unwrap().len();
    assert!(frames > report["belief_snapshots"].as_array().unwrap().len() * 5, "denser belief than the report's snapshots: {frames}");
    let n = d["map"]["n"].as_u64().unwrap() as usize;
    assert!(d["belief"]["q"].as_array().unwrap().iter().all(|q| q.as_str().unwrap().len() == (n * n).div_ceil(3) * 4));
    // Every epoch's first planned cell is the report's.
    for (e, r) in d["epochs"].as_array().unwrap().iter().zip(report["epochs"].as_array().unwrap()) {
        assert_eq!(e["cells"].as_array().unwrap().len(), r["cells"].as_array().unwrap().len());
        if let Some(c) = r["cells"].get(0) {
            assert_eq!(e["cells"][0], serde_json::json!([c["i"], c["j"]]));
        }
    }
}

#[test]
fn view_refuses_what_is_not_a_run_folder_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("empty")).unwrap();
    for (dir, names) in [("missing", "is not a folder"), ("empty", "no report.json")] {
        let out = sarbox(&["view", dir], tmp.path());
        assert_eq!(out.status.code(), Some(2), "{dir}: {}", text(&out.stderr));
        let se = text(&out.stderr);
        assert_eq!(se.lines().count(), 1, "one line: {se}");
        assert!(se.starts_with("error: ") && se.contains(dir) && se.contains(names), "{dir}: {se}");
        assert!(!se.contains("panicked"));
    }
    assert!(!tmp.path().join("empty/replay.html").exists(), "nothing written");

    // A run folder with a damaged report: refused, and the old page is left as it was.
    let out = sarbox(&["run", "small", "--no-figures", "--out", "r"], tmp.path());
    assert!(out.status.success());
    let before = std::fs::read(tmp.path().join("r/replay.html")).unwrap();
    std::fs::write(tmp.path().join("r/report.json"), "{\"world\": ").unwrap();
    let out = sarbox(&["view", "r"], tmp.path());
    assert_eq!(out.status.code(), Some(2));
    let se = text(&out.stderr);
    assert!(se.contains("report.json") && se.lines().count() == 1, "{se}");
    assert_eq!(std::fs::read(tmp.path().join("r/replay.html")).unwrap(), before);
    let stray: Vec<_> = std::fs::read_dir(tmp.path().join("r"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(stray.is_empty(), "no temporary file left: {stray:?}");
}

#[test]
fn view_says_when_the_run_does_not_repeat() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(&["run", "small", "--no-figures", "--out", "r"], tmp.path());
    assert!(out.status.success());
    // Another seed in the config: flying it again is another run; the page falls back to the
    // report's own belief snapshots and says so.
    let cfg = std::fs::read_to_string(tmp.path().join("r/config.ron")).unwrap();
    let changed = cfg.replacen("seed: 0,", "seed: 1,", 1);
    assert_ne!(cfg, changed);
    std::fs::write(tmp.path().join("r/config.ron"), changed).unwrap();
    let out = sarbox(&["view", "r"], tmp.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let se = text(&out.stderr);
    assert!(se.starts_with("note: ") && se.contains("does not repeat report.json"), "{se}");
    let d = data_of(&std::fs::read_to_string(tmp.path().join("r/replay.html")).unwrap());
    let report: Value = serde_json::from_str(&std::fs::read_to_string(tmp.path().join("r/report.json")).unwrap()).unwrap();
    assert_eq!(d["belief"]["t"].as_array().unwrap().len(), report["belief_snapshots"].as_array().unwrap().len());
    assert!(d["belief"]["every"].is_null());
}

#[test]
fn a_3d_comparison_gets_replays_side_by_side() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(
        &[
            "compare",
            "--sim",
            "3d",
            "--worlds",
            "small",
            "--planners",
            "shrinking,lawnmower",
            "--seeds",
            "2",
            "--replays",
            "1",
            "--no-figures",
            "--jobs",
            "2",
            "--out",
            "c",
        ],
        tmp.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let c = tmp.path().join("c");
    let index = std::fs::read_to_string(c.join("index.html")).unwrap();
    let records: Vec<Value> =
        std::fs::read_to_string(c.join("records.jsonl")).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    for planner in ["shrinking", "lawnmower"] {
        let href = format!("runs/small-{planner}-seed0/replay.html");
        assert!(index.contains(&href), "index links {href}");
        let d = data_of(&std::fs::read_to_string(c.join(&href)).unwrap());
        let rec = records.iter().find(|r| r["arm"] == planner && r["seed_index"] == 0).unwrap();
        assert_eq!(d["epochs"].as_array().unwrap().len() as u64, rec["epochs"].as_u64().unwrap(), "{planner}: the recorded run");
        assert_eq!(d["duration"].as_f64().unwrap(), (rec["duration_s"].as_f64().unwrap() * 100.0).round() / 100.0);
        assert!(!c.join(format!("runs/small-{planner}-seed1")).exists(), "only --replays 1 seed");
        // The re-flight records dense belief frames (a sink, so still the recorded run).
        let frames = d["belief"]["t"].as_array().unwrap().len();
        assert!(frames > 20, "{planner}: {frames} belief frames, more than the report's snapshots");
    }
    // Shrinking before Lawnmower in one row, as in the spec.
    assert!(index.find("small-shrinking-seed0").unwrap() < index.find("small-lawnmower-seed0").unwrap());

    // A shard flies no replays: its folder is for `merge`, which keeps records only.
    let out = sarbox(
        &[
            "compare",
            "--sim",
            "3d",
            "--worlds",
            "small",
            "--planners",
            "lawnmower",
            "--seeds",
            "2",
            "--shard",
            "0/2",
            "--no-figures",
            "--out",
            "s",
        ],
        tmp.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        tmp.path().join("s/records.jsonl").is_file() && !tmp.path().join("s/index.html").exists() && !tmp.path().join("s/runs").exists()
    );

    let out = sarbox(&["compare", "--sim", "2d", "--replays", "1", "--seeds", "1", "--out", "d"], tmp.path());
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("--replays only applies to `--sim 3d`"));
}

/// The bundled courtyard world end to end: the run flies with zero violations, its `.plan` legs
/// pass the export's scene check, and the replay draws the polygon buildings with their rings.
#[test]
fn a_world_of_polygon_buildings_flies_exports_and_replays() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(&["run", "courtyard", "--seed", "1", "--no-figures", "--out", "c"], tmp.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report: Value = serde_json::from_str(&std::fs::read_to_string(tmp.path().join("c/report.json")).unwrap()).unwrap();
    assert_eq!(report["violations"].as_array().unwrap().len(), 0, "{}", report["violations"]);
    assert!(
        tmp.path().join("c/path.plan").is_file() && tmp.path().join("c/path.geojson").is_file(),
        "exports written (legs clear of the scene)"
    );
    let d = data_of(&std::fs::read_to_string(tmp.path().join("c/replay.html")).unwrap());
    let pb = d["pbuildings"].as_array().unwrap();
    assert_eq!(pb.len(), 4);
    assert_eq!(pb[0]["rings"].as_array().unwrap().len(), 2, "the L's outline and its courtyard");
    assert_eq!(pb[0]["rings"][0].as_array().unwrap().len(), 6);
    assert_eq!((pb[0]["h"].as_f64(), pb[0]["src"].as_str()), (Some(16.0), Some("sketch:l-block")));
    assert_eq!(pb[3]["min"].as_f64(), Some(6.0), "the footbridge");
}

/// A team run's page: every drone's path, footprints and epochs, the drones' detections and
/// reports merged, the team's COP, and the flight is the one `fly_team` flies.
#[test]
fn a_team_run_writes_the_replay_with_every_drone() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(&["run", "small", "--drones", "3", "--seed", "1", "--out", "t"], tmp.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let html = std::fs::read_to_string(tmp.path().join("t/replay.html")).unwrap();
    assert!(html.contains("3 drones, coordinated"), "the title names the team");
    let d = data_of(&html);
    let team: sarbox_sim::mission::TeamReport =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("t/team.json")).unwrap()).unwrap();
    assert_eq!(d["v"], 1);
    assert!(d.get("traj").is_none() && d.get("fov").is_none(), "a team page has `drones`, not one drone's track");
    let drones = d["drones"].as_array().unwrap();
    assert_eq!(drones.len(), 3);
    let mut starts = Vec::new();
    for (k, (dd, m)) in drones.iter().zip(&team.members).enumerate() {
        assert_eq!(dd["k"], k + 1);
        let t = dd["traj"]["t"].as_array().unwrap();
        assert!(t.len() <= m.trajectory.len() && t.len() >= m.trajectory.len().min(sarbox::replay::team::MIN_TEAM_TRAJECTORY));
        assert_eq!(dd["fov"].as_array().unwrap().len(), t.len(), "drone {}: one footprint per sample", k + 1);
        assert!(dd["fov"].as_array().unwrap().iter().any(|f| f.as_array().unwrap().len() == 32), "footprints of 16 points");
        assert_eq!(dd["epochs"].as_array().unwrap().len(), m.epochs.len(), "drone {}", k + 1);
        assert_eq!(dd["traj"]["x"][0].as_f64().unwrap(), (m.trajectory[0].position.x * 10.0).round() / 10.0);
        starts.push((dd["traj"]["x"][0].as_f64().unwrap(), dd["traj"]["y"][0].as_f64().unwrap()));
    }
    assert!(starts[0] != starts[1] && starts[1] != starts[2], "each drone its own path: {starts:?}");
    let dets = d["detections"].as_array().unwrap();
    assert_eq!(dets.len(), team.members.iter().map(|m| m.detections.len()).sum::<usize>());
    assert!(dets.windows(2).all(|w| w[0][0].as_f64() <= w[1][0].as_f64()), "merged in time order");
    assert!(dets.iter().all(|q| (1..=3).contains(&q[6].as_u64().unwrap())), "each detection names its drone");
    assert_eq!(d["reports"].as_array().unwrap().len(), team.members.iter().map(|m| m.reports.len()).sum::<usize>());
    assert_eq!(d["cop"]["completeness"].as_f64(), team.cop.completeness);
    assert_eq!(d["team"]["breaches"].as_array().unwrap().len(), team.separation_breaches.len());
    assert!(d["belief"]["t"].as_array().unwrap().len() > 20, "dense fused belief frames");

    // Recording the frames does not change the flight: it is the team `fly_team` flies.
    let world = sarbox::bundled::load_world("small").unwrap();
    let setup = sarbox_sim::mission::MissionSetup::new(&world).unwrap();
    let again = setup
        .fly_team(
            &sarbox_sim::mission::MissionOptions { seed: 1, ..Default::default() },
            &sarbox_sim::mission::TeamOptions { drones: 3, planner: sarbox_planner::TeamPlannerKind::Coordinated },
        )
        .unwrap();
    assert_eq!(again.fingerprint(), team.fingerprint());
}
