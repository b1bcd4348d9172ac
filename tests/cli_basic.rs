//! The `sarbox` binary end to end: check, worlds, run folders, repeat from config, plot, export.

use sarbox::export::{GeoFrame, PathSource, path_points, thin_trajectory};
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
    // Running again into the same folder replaces it, with --force.
    let out = sarbox(tmp.path(), &["run", "--config", "run1/config.ron", "--out", "run2", "--no-figures", "--force"]);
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
    let frame = GeoFrame::new(&GeoOrigin { lat_deg: 47.3769, lon_deg: 8.5417, alt_m: 0.0 }).unwrap();
    let world = sarbox_sim::world::World::load(tmp.path().join("geo.ron")).unwrap();
    let thinned = thin_trajectory(&report.trajectory, 2.0, 20.0);
    assert!(thinned.len() >= 3 && thinned.len() < report.trajectory.len());
    // What the exporter keeps: the thinned path, refined where a leg would not be clear.
    let flown = path_points(&world, &report, PathSource::Flown).unwrap();
    assert!(flown.len() >= thinned.len() && flown.len() < report.trajectory.len());
    let over_home = distance(&flown[0].xy(), &world.start.position) < 0.5;
    let waypoints = if over_home { &flown[1..] } else { &flown[..] };

    // QGroundControl plan: take-off, the waypoints, return to launch.
    let plan: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("path.plan")).unwrap()).unwrap();
    assert_eq!(plan["fileType"], "Plan");
    assert_eq!(plan["version"], 1);
    assert_eq!(
        plan["geoFence"]["polygons"].as_array().unwrap().len() + plan["geoFence"]["circles"].as_array().unwrap().len(),
        1,
        "small's mast"
    );
    assert_eq!(plan["rallyPoints"]["points"].as_array().unwrap().len(), 0);
    let items = plan["mission"]["items"].as_array().unwrap();
    assert_eq!(items[0]["command"], 22, "takeoff first");
    assert_eq!(items[items.len() - 1]["command"], 20, "return to launch last");
    assert_eq!(items.len(), waypoints.len() + 2);
    for (item, s) in items[1..items.len() - 1].iter().zip(waypoints) {
        assert_eq!(item["command"], 16);
        assert_eq!(item["frame"], 3);
        let p = item["params"].as_array().unwrap();
        assert_eq!(p.len(), 7);
        assert!(p[3].is_null());
        let back = frame.to_map(p[4].as_f64().unwrap(), p[5].as_f64().unwrap());
        assert!((back.x - s.x).abs() < 0.03 && (back.y - s.y).abs() < 0.03, "{back:?} vs {s:?}");
        assert!((p[6].as_f64().unwrap() - s.z).abs() < 0.01);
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
    assert_eq!(coords.len(), flown.len());
    for (c, s) in coords.iter().zip(&flown) {
        let back = frame.to_map(c[1].as_f64().unwrap(), c[0].as_f64().unwrap());
        assert!(distance(&back, &s.xy()) < 0.04, "{back:?} vs {s:?}");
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
    let routed = path_points(&world, &report, PathSource::Planned).unwrap();
    let n_wp: usize = report.epochs.iter().map(|e| e.waypoints.len()).sum();
    let items = planned["mission"]["items"].as_array().unwrap().len();
    assert!(items >= 3 && routed.len() >= n_wp / 2, "{items} items for {n_wp} planned waypoints, {} routed points", routed.len());
    assert!(items == routed.len() + 2 || items == routed.len() + 1, "take-off + routed points (the first may be the take-off spot) + RTL");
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

/// The bundled worlds are compiled in. A copy of the binary, run from a folder
/// with no `worlds/` and no source tree next to it, lists, checks and flies them by name, and
/// `worlds --export` writes the same files as the repository's.
#[test]
fn a_copied_binary_runs_the_bundled_worlds_and_exports_them() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("sarbox-copy");
    std::fs::copy(env!("CARGO_BIN_EXE_sarbox"), &bin).unwrap();
    let here = tmp.path().join("elsewhere");
    std::fs::create_dir(&here).unwrap();
    // Another test thread may fork while the copy's write descriptor is still open; until that
    // child execs (the descriptor is close-on-exec), running the copy fails with "text file
    // busy" (ETXTBSY). That window is microseconds: try again briefly instead of failing.
    let run = |args: &[&str]| {
        let mut tries = 0;
        loop {
            match Command::new(&bin).args(args).current_dir(&here).output() {
                Err(e) if e.kind() == std::io::ErrorKind::ExecutableFileBusy && tries < 100 => {
                    tries += 1;
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
                r => break r.unwrap(),
            }
        }
    };
    let out = run(&["check", "small", "two_peaks"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let out = run(&["run", "small", "--no-figures", "--out", "r"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(here.join("r/report.json").is_file());
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let out = run(&["worlds", "--export", "w"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let mut files = 0;
    for e in std::fs::read_dir(&repo).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "ron") {
            let name = p.file_name().unwrap();
            assert_eq!(
                std::fs::read(&p).unwrap(),
                std::fs::read(here.join("w").join(name)).unwrap(),
                "{name:?} exported as in the repository"
            );
            files += 1;
        }
    }
    assert_eq!(std::fs::read_dir(here.join("w")).unwrap().count(), files, "every bundled world and only those");
    let again = run(&["worlds", "--export", "w"]);
    assert_eq!(again.status.code(), Some(2), "an existing file is not overwritten without --force");
    assert!(text(&again.stderr).contains("use --force"), "{}", text(&again.stderr));
    assert_eq!(run(&["worlds", "--export", "w", "--force"]).status.code(), Some(0));
    let json = run(&["worlds", "--json"]);
    let lines: Vec<Value> = text(&json.stdout).lines().map(|l| serde_json::from_str(l).expect("one JSON object per line")).collect();
    assert_eq!(lines.len(), files);
    assert!(lines.iter().all(|v| v["ok"] == true && v["file"].as_str().is_some_and(|f| f.ends_with(".ron"))));
    // A misspelt name lists the bundled ones.
    let out = run(&["run", "smal", "--out", "x"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("no world file or bundled world named `smal`") && text(&out.stderr).contains("small"));
}

/// A reader that goes away (`sarbox worlds | head -1`) ends sarbox quietly, not
/// with a broken-pipe panic (exit 101).
#[test]
fn a_closed_pipe_ends_output_quietly() {
    for _ in 0..5 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sarbox"))
            .arg("worlds")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader is gone before sarbox writes
        let out = child.wait_with_output().unwrap();
        let err = text(&out.stderr);
        assert!(!err.contains("panicked") && out.status.code() != Some(101), "status {:?}, stderr {err}", out.status);
    }
}

/// An earlier run is never replaced without `--force`; an output folder that
/// cannot be written is named as the user gave it (not the hidden temporary folder) and is bad
/// input (exit 2); an I/O error's text appears once.
#[test]
fn output_folders_are_protected_and_their_errors_name_the_users_path_once() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| sarbox(tmp.path(), &[&["run", "small", "--no-figures"], extra].concat());
    assert_eq!(run(&["--out", "r"]).status.code(), Some(0));
    let first = std::fs::read(tmp.path().join("r/report.json")).unwrap();
    let again = run(&["--out", "r", "--seed", "5"]);
    assert_eq!(again.status.code(), Some(2));
    assert!(text(&again.stderr).contains("pass --force"), "{}", text(&again.stderr));
    assert_eq!(std::fs::read(tmp.path().join("r/report.json")).unwrap(), first, "the earlier run is untouched");
    assert_eq!(run(&["--out", "r", "--seed", "5", "--force"]).status.code(), Some(0));
    assert_ne!(std::fs::read(tmp.path().join("r/report.json")).unwrap(), first, "--force replaced it");
    // The same for an experiment folder.
    let cmp = |extra: &[&str]| {
        sarbox(
            tmp.path(),
            &[&["compare", "--seeds", "1", "--beliefs", "one_peak", "--planners", "lawnmower", "--out", "c"], extra].concat(),
        )
    };
    assert_eq!(cmp(&[]).status.code(), Some(0));
    assert_eq!(cmp(&[]).status.code(), Some(2));
    assert_eq!(cmp(&["--force"]).status.code(), Some(0));
    // An --out below a regular file cannot be written.
    std::fs::write(tmp.path().join("afile"), "x").unwrap();
    let bad = run(&["--out", "afile/r"]);
    let err = text(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(err.contains("cannot write the output folder afile/r") && !err.contains(".tmp-"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    // The OS error is quoted once, not once per wrapper.
    let missing = sarbox(tmp.path(), &["run", "--config", "nowhere/config.ron"]);
    let err = text(&missing.stderr);
    assert_eq!(missing.status.code(), Some(2));
    let os = "No such file or directory";
    assert_eq!(err.matches(os).count(), 1, "{err}");
    assert!(
        std::fs::read_dir(tmp.path()).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().contains(".tmp-")),
        "no temporary folder left"
    );
}

/// The small rough edges get plain errors.
#[test]
fn rough_edges_get_plain_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let small = std::fs::read_to_string(world("small.ron")).unwrap();
    // A negative seed: what a seed is, not clap's "use -- -1" tip.
    let out = sarbox(tmp.path(), &["run", "small", "--seed", "-1", "--out", "x"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("a seed is a whole number from 0") && !err.contains("-- -1"), "{err}");
    // soak --jobs 0 is refused like compare --jobs 0.
    let out = sarbox(tmp.path(), &["soak", "--jobs", "0", "--missions", "1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--jobs must be at least 1"));
    // `sweep --help` does not offer --sim (the sweep is 2D only); --sim 3d still explains why.
    let help = text(&sarbox(tmp.path(), &["sweep", "--help"]).stdout);
    assert!(!help.contains("--sim <SIM>") && !help.contains("possible values: 2d, 3d"), "{help}");
    // A grid size that overflows its type names the field and its range.
    std::fs::write(tmp.path().join("big.ron"), small.replace("grid_n: 10)", "grid_n: 1000000)")).unwrap();
    let err = text(&sarbox(tmp.path(), &["check", "big.ron"]).stderr);
    assert!(err.contains("big.ron:5:32") && err.contains("`grid_n`") && err.contains("1 to 1000"), "{err}");
    // A vehicle on a building's wall: the hint asks for a real move, never "0.0 m".
    std::fs::write(tmp.path().join("edge.ron"), small.replace("position: (x: 50, y: 30)", "position: (x: 37, y: 30)")).unwrap();
    let err = text(&sarbox(tmp.path(), &["check", "edge.ron"]).stderr);
    assert!(err.contains("is inside buildings[0]; move it at least 0.1 m"), "{err}");
}

/// A start the drone cannot leave (boxed in by towers above h_max) is an error in
/// `check` and in `run` (exit 2, no run folder), instead of a mission that hovers to its limit.
#[test]
fn a_boxed_in_start_is_refused_by_check_and_run() {
    let tmp = tempfile::tempdir().unwrap();
    let small = std::fs::read_to_string(world("small.ron")).unwrap();
    let boxed = small.replacen(
        "    buildings: [\n",
        "    buildings: [\n        (center: (x: 15, y: 5), size: (x: 10, y: 10), height_m: 50),\n        (center: (x: 5, y: 15), size: (x: 10, y: 10), height_m: 50),\n",
        1,
    );
    std::fs::write(tmp.path().join("boxed.ron"), boxed).unwrap();
    let out = sarbox(tmp.path(), &["check", "boxed.ron"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("`start.position`: the drone cannot leave its start"), "{err}");
    let out = sarbox(tmp.path(), &["run", "boxed.ron", "--out", "r"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("cannot leave its start"));
    assert!(!tmp.path().join("r").exists());
}

/// `check`, `run` and `compare` judge the start with the same code: a flight restriction over
/// the take-off that opens 25 s in is no wall at t = 0 (all three fly it, with no incursion),
/// and a start walled in inside its own cell is refused by all three.
#[test]
fn check_run_and_compare_agree_on_the_start() {
    let tmp = tempfile::tempdir().unwrap();
    let small = std::fs::read_to_string(world("small.ron")).unwrap();
    let tfr = small.replacen(
        "    no_fly: [\n",
        "    no_fly: [\n        (name: \"tfr\", shape: Box(center: (x: 10, y: 10), size: (x: 30, y: 30)), no_earlier_than_s: 25),\n",
        1,
    );
    std::fs::write(tmp.path().join("tfr.ron"), tfr).unwrap();
    let out = sarbox(tmp.path(), &["check", "tfr.ron"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let so = text(&out.stdout);
    assert!(so.contains("reachable: 100 of 100 cells") && so.contains("leaves no-fly zone `tfr` (opens at 25 s)"), "{so}");
    let out = sarbox(tmp.path(), &["run", "tfr.ron", "--no-figures", "--out", "r"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report: Value = serde_json::from_str(&std::fs::read_to_string(tmp.path().join("r/report.json")).unwrap()).unwrap();
    assert_eq!(report["violations"].as_array().unwrap().len(), 0);
    let out = sarbox(
        tmp.path(),
        &[
            "compare",
            "--sim",
            "3d",
            "--worlds",
            "tfr.ron",
            "--seeds",
            "2",
            "--planners",
            "shrinking,lawnmower",
            "--replays",
            "0",
            "--no-figures",
            "--out",
            "c",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(tmp.path().join("c/records.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = head.iter().position(|h| *h == "violations").unwrap();
    assert!(csv.lines().skip(1).all(|l| l.split(',').nth(col) == Some("0")), "{csv}");

    // Four 50 m walls 7 m apart around a start near its cell's edge (sized for the bare drone
    // radius: no safety clearance).
    let walled = small
        .replace("start: (position: (x: 5, y: 5)", "start: (position: (x: 9.5, y: 5)")
        .replace("mission: (time_limit_s: 120)", "mission: (time_limit_s: 120, clearance_m: 0)")
        .replacen(
        "    buildings: [\n",
        "    buildings: [\n        (center: (x: 9.5, y: 8.5), size: (x: 7.5, y: 0.5), height_m: 50),\n        (center: (x: 9.5, y: 1.5), size: (x: 7.5, y: 0.5), height_m: 50),\n        (center: (x: 6, y: 5), size: (x: 0.5, y: 7.5), height_m: 50),\n        (center: (x: 13, y: 5), size: (x: 0.5, y: 7.5), height_m: 50),\n",
        1,
    );
    std::fs::write(tmp.path().join("walled.ron"), walled).unwrap();
    for args in [
        vec!["check", "walled.ron"],
        vec!["run", "walled.ron", "--out", "w"],
        vec!["compare", "--sim", "3d", "--worlds", "walled.ron", "--seeds", "1", "--out", "wc"],
    ] {
        let out = sarbox(tmp.path(), &args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out.stderr));
        let err = text(&out.stderr);
        assert!(err.contains("`start.position`: the drone cannot leave its start in cell (0, 0): it is walled in"), "{args:?}: {err}");
    }
    assert!(!tmp.path().join("w").exists() && !tmp.path().join("wc").exists(), "no output folder for a refused world");
}

/// Machine-readable output for `check` and `soak`, a version in report.json, and
/// plain progress lines when stderr is not a terminal (as in this test).
#[test]
fn machine_readable_outputs_and_plain_progress_off_a_terminal() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("bad.ron"), "World(name: \"x\", map: (size_m: -5))").unwrap();
    let out = sarbox(tmp.path(), &["check", "small", "bad.ron", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let lines: Vec<Value> = text(&out.stdout).lines().map(|l| serde_json::from_str(l).expect("JSON per line")).collect();
    assert_eq!(lines.len(), 2);
    assert_eq!((lines[0]["world"].as_str(), lines[0]["ok"].as_bool()), (Some("small"), Some(true)));
    assert!(lines[0]["summary"].as_str().unwrap().starts_with("small:"));
    assert_eq!(lines[1]["ok"], false);
    assert!(lines[1]["error"].as_str().unwrap().contains("bad.ron"));
    let out = sarbox(tmp.path(), &["soak", "--missions", "3", "--jobs", "2", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let soak: Value = serde_json::from_str(text(&out.stdout).trim()).expect("one JSON object");
    assert_eq!(soak["missions"], 3);
    assert_eq!(soak["collisions"], 0);
    // report.json says which sarbox wrote it.
    assert_eq!(sarbox(tmp.path(), &["run", "small", "--no-figures", "--out", "r"]).status.code(), Some(0));
    let report: Value = serde_json::from_str(&std::fs::read_to_string(tmp.path().join("r/report.json")).unwrap()).unwrap();
    assert_eq!(report["sarbox_version"], env!("CARGO_PKG_VERSION"));
    // An experiment in a pipe prints plain progress lines (the last one at the end).
    let out = sarbox(tmp.path(), &["compare", "--seeds", "2", "--beliefs", "one_peak", "--planners", "lawnmower,greedy", "--out", "c"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(text(&out.stderr).contains("compare2d: 4/4 runs,"), "{}", text(&out.stderr));
}
