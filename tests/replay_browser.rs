//! The replay page in a real browser: Debian's headless Chromium opens `replay.html` from a
//! `file://` URL, the page must say `ok` with no console output, two screenshots at two mission
//! times must differ where the drone moved, and damaged data must show its error on the page.
//!
//! Without `/usr/bin/chromium` (or `$SARBOX_CHROMIUM`) the tests print why and pass, unless
//! `SARBOX_BROWSER_TESTS=1` (set by `.ci/run`), which makes a missing browser a failure.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The browser, or None (with a message) when it is absent and not required.
fn chromium() -> Option<PathBuf> {
    let p = std::env::var_os("SARBOX_CHROMIUM").map_or_else(|| PathBuf::from("/usr/bin/chromium"), PathBuf::from);
    if p.is_file() {
        return Some(p);
    }
    if std::env::var("SARBOX_BROWSER_TESTS").is_ok_and(|v| v == "1") {
        panic!("SARBOX_BROWSER_TESTS=1 but there is no browser at {} (apt-get install -y chromium)", p.display());
    }
    eprintln!("skipped: no headless browser at {} (install Debian's `chromium`, or set SARBOX_CHROMIUM)", p.display());
    None
}

/// What one browser invocation gave: stdout, the console lines of stderr, the wall time.
struct Browsed {
    stdout: String,
    console: Vec<String>,
    wall_s: f64,
}

/// Runs headless Chromium on `url` with `extra` flags and a fresh profile folder.
fn browse(chrome: &Path, url: &str, extra: &[&str]) -> Browsed {
    let profile = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let out = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            // Containers often have a tiny /dev/shm, which crashes the renderer.
            "--disable-dev-shm-usage",
            "--force-device-scale-factor=1",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs");
    let wall_s = t0.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "chromium failed on {url}: {stderr}");
    let console = stderr.lines().filter(|l| l.contains(":CONSOLE")).map(str::to_string).collect();
    Browsed { stdout: String::from_utf8_lossy(&out.stdout).into_owned(), console, wall_s }
}

fn url(page: &Path, hash: &str) -> String {
    format!("file://{}{hash}", page.canonicalize().unwrap().display())
}

/// The page's `#status` element as the browser left it: (text, attributes).
fn status(dom: &str) -> (String, std::collections::BTreeMap<String, String>) {
    let start = dom.find("<div id=\"status\"").unwrap_or_else(|| panic!("no status element in the DOM:\n{dom}"));
    let rest = &dom[start..];
    let open_end = rest.find('>').unwrap();
    let mut attrs = std::collections::BTreeMap::new();
    let mut tag = &rest[..open_end];
    while let Some(eq) = tag.find("=\"") {
        let name = tag[..eq].rsplit(' ').next().unwrap().to_string();
        let v_end = tag[eq + 2..].find('"').unwrap();
        attrs.insert(name, tag[eq + 2..eq + 2 + v_end].to_string());
        tag = &tag[eq + 2 + v_end + 1..];
    }
    let text_end = rest.find("</div>").unwrap();
    (rest[open_end + 1..text_end].to_string(), attrs)
}

fn dump(chrome: &Path, page: &Path, hash: &str) -> (Browsed, String, std::collections::BTreeMap<String, String>) {
    let b = browse(chrome, &url(page, hash), &["--virtual-time-budget=5000", "--dump-dom"]);
    let (text, attrs) = status(&b.stdout);
    (b, text, attrs)
}

/// RGBA pixels of a PNG file.
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let ch = match info.color_type {
        png::ColorType::Rgba => 4,
        png::ColorType::Rgb => 3,
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    let px: Vec<u8> = buf[..info.buffer_size()].chunks(ch).flat_map(|c| [c[0], c[1], c[2], 255]).collect();
    (info.width, info.height, px)
}

/// Pixels that differ between two images in the square of half-side `r` around (x, y).
fn differing(a: &(u32, u32, Vec<u8>), b: &(u32, u32, Vec<u8>), x: f64, y: f64, r: i64) -> usize {
    let (w, h) = (a.0 as i64, a.1 as i64);
    let mut n = 0;
    for yy in (y as i64 - r).max(0)..(y as i64 + r).min(h) {
        for xx in (x as i64 - r).max(0)..(x as i64 + r).min(w) {
            let k = ((yy * w + xx) * 4) as usize;
            if a.2[k..k + 3] != b.2[k..k + 3] {
                n += 1;
            }
        }
    }
    n
}

/// Flies the bundled neighbourhood world with `sarbox run` and returns its replay page.
fn neighbourhood_page(dir: &Path) -> PathBuf {
    let out = Command::new(env!("CARGO_BIN_EXE_sarbox"))
        .args(["run", "--no-figures", "--out"])
        .arg(dir.join("run"))
        .output()
        .expect("sarbox runs");
    assert!(out.status.success(), "sarbox run failed: {}", String::from_utf8_lossy(&out.stderr));
    dir.join("run/replay.html")
}

#[test]
fn the_neighbourhood_replay_renders_and_the_drone_moves() {
    let Some(chrome) = chromium() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let page = neighbourhood_page(tmp.path());
    let bytes = std::fs::metadata(&page).unwrap().len();
    assert!(bytes < 2_000_000, "the neighbourhood page is {bytes} bytes; it must stay under 2 MB");

    // Opened without a time the page plays; it must still say ok with no console output.
    let (b, text, attrs) = dump(&chrome, &page, "");
    assert_eq!(text, "ok", "status: {text}; attributes {attrs:?}");
    assert!(b.console.is_empty(), "console output from the page: {:?}", b.console);
    eprintln!(
        "neighbourhood replay.html: {bytes} bytes; headless chromium: {:.2} s wall to open and dump, page ready {} ms after navigation",
        b.wall_s,
        attrs.get("data-load-ms").map_or("?", String::as_str)
    );

    // Two mission times, paused by the URL hash: the drone is elsewhere, and the pixels there differ.
    let mut shots = Vec::new();
    for t in [30.0, 150.0] {
        let hash = format!("#t={t}");
        let (b, text, attrs) = dump(&chrome, &page, &hash);
        assert_eq!(text, "ok", "status at t = {t}: {text}");
        assert!(b.console.is_empty(), "console output at t = {t}: {:?}", b.console);
        assert_eq!(attrs["data-t"], format!("{t:.2}"), "the hash sets the time and pauses");
        let x: f64 = attrs["data-drone-x"].parse().unwrap();
        let y: f64 = attrs["data-drone-y"].parse().unwrap();
        let png = tmp.path().join(format!("t{t}.png"));
        let b = browse(
            &chrome,
            &url(&page, &hash),
            &["--virtual-time-budget=5000", "--window-size=1200,800", &format!("--screenshot={}", png.display())],
        );
        assert!(b.console.is_empty(), "console output while taking the screenshot: {:?}", b.console);
        shots.push((x, y, decode(&png)));
    }
    let (x0, y0, ref a) = shots[0];
    let (x1, y1, ref b) = shots[1];
    assert_eq!((a.0, a.1), (b.0, b.1));
    assert!(x0 > 0.0 && y0 > 0.0 && x0 < a.0 as f64 && y0 < a.1 as f64, "drone at t=30 inside the screenshot: ({x0}, {y0})");
    assert!(x1 > 0.0 && y1 > 0.0 && x1 < a.0 as f64 && y1 < a.1 as f64, "drone at t=150 inside the screenshot: ({x1}, {y1})");
    assert!((x1 - x0).hypot(y1 - y0) > 30.0, "the drone moved on the map: ({x0}, {y0}) -> ({x1}, {y1})");
    // The drone marker is about 18 px across; where it stood and where it went, the pictures differ.
    let (d0, d1) = (differing(a, b, x0, y0, 8), differing(a, b, x1, y1, 8));
    assert!(d0 > 40 && d1 > 40, "pixels differing around the drone: {d0} at its t=30 spot, {d1} at its t=150 spot");
    // The drone is red (#e4002b) at its own spot in each picture.
    let red = |img: &(u32, u32, Vec<u8>), x: f64, y: f64| {
        let mut n = 0;
        for yy in (y as i64 - 8)..(y as i64 + 8) {
            for xx in (x as i64 - 8)..(x as i64 + 8) {
                let k = ((yy * img.0 as i64 + xx) * 4) as usize;
                let p = &img.2[k..k + 3];
                if p[0] > 200 && p[1] < 40 && p[2] < 70 {
                    n += 1;
                }
            }
        }
        n
    };
    assert!(red(a, x0, y0) > 10 && red(b, x1, y1) > 10, "the red drone marker is drawn where the page says it is");
}

/// The page of a small run, its data as JSON and the page rebuilt around damaged data.
fn damaged(dir: &Path, name: &str, damage: impl FnOnce(&str) -> String) -> PathBuf {
    let good = std::fs::read_to_string(dir.join("run/replay.html")).unwrap();
    let open = "<script type=\"application/json\" id=\"data\">";
    let start = good.find(open).unwrap() + open.len();
    let end = start + good[start..].find("</script>").unwrap();
    let page = sarbox::replay::page_with_data("damaged", &damage(&good[start..end]));
    let p = dir.join(name);
    std::fs::write(&p, page).unwrap();
    p
}

#[test]
fn damaged_data_shows_its_error_on_the_page() {
    let Some(chrome) = chromium() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sarbox"))
        .args(["run", "small", "--no-figures", "--out"])
        .arg(tmp.path().join("run"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (_, text, _) = dump(&chrome, &tmp.path().join("run/replay.html"), "#t=5");
    assert_eq!(text, "ok");

    let cases: Vec<(&str, PathBuf, &str)> = vec![
        ("truncated", damaged(tmp.path(), "truncated.html", |d| d[..d.len() / 2].to_string()), "replay data is not valid JSON"),
        (
            "short trajectory",
            damaged(tmp.path(), "short.html", |d| {
                let mut v: Value = serde_json::from_str(d).unwrap();
                v["traj"]["x"].as_array_mut().unwrap().pop();
                sarbox::replay::script_json(&v)
            }),
            "trajectory.x has another length than trajectory.t",
        ),
        (
            "bad belief bytes",
            damaged(tmp.path(), "belief.html", |d| {
                let mut v: Value = serde_json::from_str(d).unwrap();
                v["belief"]["q"][0] = Value::from("not base64 at all!");
                sarbox::replay::script_json(&v)
            }),
            // atob's own exception: the page shows whatever the browser threw.
            "",
        ),
        (
            "a bug while drawing",
            damaged(tmp.path(), "draw.html", |d| {
                let mut v: Value = serde_json::from_str(d).unwrap();
                v["fov"][0] = Value::Null;
                sarbox::replay::script_json(&v)
            }),
            "",
        ),
    ];
    for (what, page, message) in cases {
        let (b, text, _) = dump(&chrome, &page, "#t=0");
        assert!(text.starts_with("error: "), "{what}: the status says the error: {text}");
        assert!(text.contains(message), "{what}: status {text:?} names {message:?}");
        let shown = &text["error: ".len()..];
        let errors =
            b.stdout.find("<pre id=\"errors\">").map(|k| &b.stdout[k..]).unwrap_or_else(|| panic!("{what}: no visible error block"));
        assert!(errors.contains("The replay could not be shown") && errors.contains(shown), "{what}: the body shows the message {shown:?}");
    }
}

/// A team run's page: it says ok, reports one marker per drone, and each drone's marker is drawn
/// in its own colour where the page says it is.
#[test]
fn a_team_replay_renders_every_drone_in_its_colour() {
    let Some(chrome) = chromium() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sarbox"))
        .args(["run", "small", "--drones", "3", "--seed", "1", "--out"])
        .arg(tmp.path().join("team"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let page = tmp.path().join("team/replay.html");
    let hash = "#t=25";
    let (b, text, attrs) = dump(&chrome, &page, hash);
    assert_eq!(text, "ok", "status: {text}; attributes {attrs:?}");
    assert!(b.console.is_empty(), "console output from the team page: {:?}", b.console);
    assert_eq!(attrs["data-drones"], "3");
    let png = tmp.path().join("team.png");
    let b = browse(
        &chrome,
        &url(&page, hash),
        &["--virtual-time-budget=5000", "--window-size=1200,800", &format!("--screenshot={}", png.display())],
    );
    assert!(b.console.is_empty(), "console output while taking the screenshot: {:?}", b.console);
    let img = decode(&png);
    // The page's palette: drone 1 #1f77b4, drone 2 #ff7f0e, drone 3 #2ca02c.
    let palette = [[31u8, 119, 180], [255, 127, 14], [44, 160, 44]];
    for (k, c) in palette.iter().enumerate() {
        let x: f64 = attrs[&format!("data-drone-{}-x", k + 1)].parse().unwrap();
        let y: f64 = attrs[&format!("data-drone-{}-y", k + 1)].parse().unwrap();
        let mut n = 0;
        for yy in (y as i64 - 8).max(0)..(y as i64 + 8).min(img.1 as i64) {
            for xx in (x as i64 - 8).max(0)..(x as i64 + 8).min(img.0 as i64) {
                let q = ((yy * img.0 as i64 + xx) * 4) as usize;
                if img.2[q..q + 3].iter().zip(c).all(|(a, b)| a.abs_diff(*b) <= 6) {
                    n += 1;
                }
            }
        }
        assert!(n > 10, "drone {}'s marker in its colour at ({x}, {y}): {n} pixels", k + 1);
    }
}
