//! The `sarbox` binary end to end: check, worlds, run folders, repeat from config, plot, export.

use sarbox::export::{GeoFrame, thin_trajectory};
use sarbox_planner::geom::distance;
use sarbox_sim::mission::MissionReport;
use sarbox_sim::world::GeoOrigin;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sarbox(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sarbox")).args(args).current_dir(cwd).output().expect("the sarbox binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn world(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name).display().to_string()
}

/// report.json with the wall-clock measurements removed.
fn report_without_timing(dir: &Path) -> Value {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("timing");
    for e in v["epochs"].as_array_mut().unwrap() {
        e["stats"].as_object_mut().unwrap().remove("time_s");
    }
    v
}

#[test]
fn check_accepts_a_good_world() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(tmp.path(), &["check", &world("small.ron")]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    let so = text(&out.stdout);
    assert!(so.starts_with("ok: small:"), "stdout: {so}");
    assert!(out.stderr.is_empty(), "nothing on stderr for a good world");
}

#[test]
fn check_rejects_bad_worlds_with_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(world("small.ron")).unwrap();
    // A syntax/type error: an unknown field on line 5.
    let bad = good.replacen("map: (size_m: 100, grid_n: 10)", "map: (size_m: 100, grid_n: 10, colour: 3)", 1);
    assert_ne!(bad, good);
    std::fs::write(tmp.path().join("bad.ron"), &bad).unwrap();
    let out = sarbox(tmp.path(), &["check", "bad.ron"]);
    assert_eq!(out.status.code(), Some(2));
    let se = text(&out.stderr);
    assert!(se.contains("bad.ron:5:"), "file:line:column in: {se}");
    assert!(se.contains('^'), "caret under the spot: {se}");
    assert!(out.stdout.is_empty(), "errors never on stdout");

    // A semantic error: the start inside a building.
    let semantic = good.replacen("start: (position: (x: 5, y: 5)", "start: (position: (x: 30, y: 30)", 1);
    assert_ne!(semantic, good);
    std::fs::write(tmp.path().join("inside.ron"), &semantic).unwrap();
    let out = sarbox(tmp.path(), &["check", "inside.ron"]);
    assert_eq!(out.status.code(), Some(2));
    let se = text(&out.stderr);
    assert!(se.contains("inside.ron:6:"), "line:column of the start: {se}");
    assert!(se.contains("start"), "names the field: {se}");

    // A missing file is bad input too.
    let out = sarbox(tmp.path(), &["check", "no_such_world.ron"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn worlds_lists_every_bundled_world() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(tmp.path(), &["worlds"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    let so = text(&out.stdout);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "ron") {
            let file = p.file_name().unwrap().to_string_lossy().into_owned();
            assert!(so.contains(&file), "{file} listed in:\n{so}");
            n += 1;
        }
    }
    assert!(n >= 6);
    assert!(so.contains("Small 100 m test world"), "descriptions listed:\n{so}");
}

#[test]
fn bad_arguments_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(tmp.path(), &["run", &world("small.ron"), "--planner", "teleport"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("teleport"));
    let out = sarbox(tmp.path(), &["run", "nowhere.ron", "--out", "r"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!tmp.path().join("r").exists(), "no folder for a run that never started");
    let out = sarbox(tmp.path(), &["sweep", "--sim", "3d"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("not available: the paper's sweep is a 2D experiment"));
    let out = sarbox(tmp.path(), &["compare", "--sim", "3d", "--worlds", "nowhere", "--out", "c"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("no world file or bundled world named `nowhere`"));
    assert!(!tmp.path().join("c").exists());
    let out = sarbox(tmp.path(), &["sweep", "--shard", "3/3"]);
    assert_eq!(out.status.code(), Some(2));
}

const FIGURES: [&str; 6] = ["path.png", "path.svg", "belief.png", "belief.svg", "success.png", "success.svg"];

#[test]
fn run_writes_a_folder_that_repeats_and_redraws() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(tmp.path(), &["run", &world("small.ron"), "--seed", "1", "--out", "run1"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    let so = text(&out.stdout);
    for key in ["end:", "time:", "distance:", "epochs:", "reports:", "violations:"] {
        assert!(so.contains(key), "summary has {key}:\n{so}");
    }
    let dir = tmp.path().join("run1");
    for f in ["config.ron", "report.json", "trajectory.csv", "epochs.csv", "reports.csv", "success.csv", "summary.txt"]
        .iter()
        .chain(FIGURES.iter())
    {
        let p = dir.join(f);
        assert!(p.is_file() && std::fs::metadata(&p).unwrap().len() > 0, "{f} written");
    }
    // No temporary folders left next to the run folder.
    let leftovers: Vec<PathBuf> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // No geographic origin in small.ron: no exports, and the export command says why.
    assert!(!dir.join("path.plan").exists());
    let out = sarbox(tmp.path(), &["export", "run1", "--format", "plan"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("origin"), "{}", text(&out.stderr));

    let traj = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    assert!(traj.starts_with("t_s,x_m,y_m,z_m,yaw_deg\n"));
    assert!(traj.lines().count() > 10);
    let report: MissionReport = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(report.seed, 1);
    assert_eq!(report.world, "small");

    // Repeat from the config: the same report apart from wall-clock timing.
    let out = sarbox(tmp.path(), &["run", "--config", "run1/config.ron", "--out", "run2"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    assert_eq!(report_without_timing(&dir), report_without_timing(&tmp.path().join("run2")));
    // Running again into the same folder replaces it.
    let out = sarbox(tmp.path(), &["run", "--config", "run1/config.ron", "--out", "run2", "--no-figures"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    assert!(!tmp.path().join("run2/path.png").exists(), "the old folder was replaced as a whole");
    // A folder that is not a run folder is refused.
    std::fs::create_dir(tmp.path().join("precious")).unwrap();
    std::fs::write(tmp.path().join("precious/notes.txt"), "keep me").unwrap();
    let out = sarbox(tmp.path(), &["run", &world("small.ron"), "--out", "precious"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(tmp.path().join("precious/notes.txt")).unwrap(), "keep me");

    // Redraw from saved results.
    for f in FIGURES {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    let out = sarbox(tmp.path(), &["plot", "run1"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    for f in FIGURES {
        assert!(dir.join(f).is_file(), "{f} redrawn");
    }
    let png = std::fs::read(dir.join("path.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(dir.join("path.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("x east (m)"));
}

#[test]
fn exports_parse_back_and_round_trip_coordinates() {
    let tmp = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(world("small.ron")).unwrap();
    let geo =
        good.replacen("map: (size_m: 100, grid_n: 10)", "map: (size_m: 100, grid_n: 10, origin: (lat_deg: 47.3769, lon_deg: 8.5417))", 1);
    assert_ne!(geo, good);
    std::fs::write(tmp.path().join("geo.ron"), &geo).unwrap();
    let out = sarbox(tmp.path(), &["run", "geo.ron", "--seed", "2", "--out", "g", "--no-figures"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    let dir = tmp.path().join("g");
    let report: MissionReport = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let frame = GeoFrame::new(&GeoOrigin { lat_deg: 47.3769, lon_deg: 8.5417 }).unwrap();
    let thinned = thin_trajectory(&report.trajectory, 2.0, 20.0);
    assert!(thinned.len() >= 3 && thinned.len() < report.trajectory.len());

    // QGroundControl plan.
    let plan: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("path.plan")).unwrap()).unwrap();
    assert_eq!(plan["fileType"], "Plan");
    assert_eq!(plan["version"], 1);
    assert_eq!(plan["geoFence"]["polygons"].as_array().unwrap().len(), 0);
    assert_eq!(plan["rallyPoints"]["points"].as_array().unwrap().len(), 0);
    let items = plan["mission"]["items"].as_array().unwrap();
    assert_eq!(items[0]["command"], 22, "takeoff first");
    assert_eq!(items.len(), thinned.len() + 1);
    for (item, s) in items[1..].iter().zip(&thinned) {
        assert_eq!(item["command"], 16);
        assert_eq!(item["frame"], 3);
        let p = item["params"].as_array().unwrap();
        assert_eq!(p.len(), 7);
        assert!(p[3].is_null());
        let back = frame.to_map(p[4].as_f64().unwrap(), p[5].as_f64().unwrap());
        assert!((back.x - s.position.x).abs() < 0.03 && (back.y - s.position.y).abs() < 0.03, "{back:?} vs {:?}", s.position);
        assert!((p[6].as_f64().unwrap() - s.position.z).abs() < 0.01);
    }
    // GeoJSON, also through the export command.
    let out = sarbox(tmp.path(), &["export", "g", "--format", "geojson", "--output", "x.geojson"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    let gj: Value = serde_json::from_str(&std::fs::read_to_string(tmp.path().join("x.geojson")).unwrap()).unwrap();
    assert_eq!(gj, serde_json::from_str::<Value>(&std::fs::read_to_string(dir.join("path.geojson")).unwrap()).unwrap());
    assert_eq!(gj["type"], "FeatureCollection");
    let feats = gj["features"].as_array().unwrap();
    let line = &feats[0]["geometry"];
    assert_eq!(line["type"], "LineString");
    let coords = line["coordinates"].as_array().unwrap();
    assert_eq!(coords.len(), thinned.len());
    for (c, s) in coords.iter().zip(&thinned) {
        let back = frame.to_map(c[1].as_f64().unwrap(), c[0].as_f64().unwrap());
        assert!(distance(&back, &s.position.xy()) < 0.04, "{back:?} vs {:?}", s.position);
    }
    let points: Vec<&Value> = feats.iter().filter(|f| f["properties"]["kind"] == "report").collect();
    let tracks: std::collections::BTreeSet<usize> = report.reports.iter().map(|r| r.track).collect();
    assert_eq!(points.len(), tracks.len());
    for p in points {
        assert_eq!(p["geometry"]["type"], "Point");
    }
    // The planned waypoints as a plan.
    let out = sarbox(tmp.path(), &["export", "g", "--format", "plan", "--source", "planned", "--output", "-"]);
    assert_eq!(out.status.code(), Some(0));
    let planned: Value = serde_json::from_str(&text(&out.stdout)).unwrap();
    let n_wp: usize = report.epochs.iter().map(|e| e.waypoints.len()).sum();
    assert_eq!(planned["mission"]["items"].as_array().unwrap().len(), n_wp + 1);
}

#[test]
fn soak_flies_random_missions_and_reports_zero_violations() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sarbox(tmp.path(), &["soak", "--missions", "12", "--seed", "3", "--jobs", "2"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}\n{}", stdout, text(&out.stderr));
    assert!(stdout.contains("missions:          12"), "{stdout}");
    for line in ["collisions:        0", "no-fly incursions: 0", "panics:            0", "non-finite values: 0", "errors:            0"] {
        assert!(stdout.contains(line), "missing `{line}` in\n{stdout}");
    }
    let bad = sarbox(tmp.path(), &["soak", "--size", "huge"]);
    assert_eq!(bad.status.code(), Some(2));
}
