//! The replay page: one self-contained `replay.html` per run that shows what the drone did
//! and why, on a canvas, from the run's data embedded as JSON.
//!
//! No network and no third-party script: the page is this module's HTML shell, its own small
//! script (`replay.js`) and style sheet (`replay.css`), compiled in with `include_str!`, and a
//! `<script type="application/json" id="data">` block built by [`page`]. The same run gives the
//! same bytes (no wall-clock value is embedded).
//!
//! What the data holds (coordinates rounded to 0.1 m, times to 0.01 s):
//! - the world: buildings with their heights, trees, no-fly zones with altitude bands and
//!   time windows, regions of interest (a polygon prior), the start;
//! - the trajectory (subsampled above [`MAX_TRAJECTORY`] samples) with the camera's ground
//!   footprint at each sample, from the world's camera model ([`footprint`]);
//! - belief frames, quantised to one byte per cell relative to the frame's maximum: the
//!   report's snapshots, plus denser frames when the run was flown with a [`BeliefFrames`]
//!   sink (`sarbox run`, or `sarbox view` re-flying a deterministic run);
//! - every decision epoch's planned cells and waypoints, detections, COP reports, the ground
//!   truth (vehicles, targets of interest, moving ones sampled every 2 s), the probability of
//!   success and the running COP completeness over time, and the final COP metrics.

use crate::runfolder::{RunConfig, RunFolderError, RunFolderWriter, SavedRun};
use sarbox_planner::{Point2, Point3};
use sarbox_sim::experiments::Outcome;
use sarbox_sim::experiments::mission3d::Compare3dSpec;
use sarbox_sim::metrics::cop::{CopMetrics, targets_of_interest};
use sarbox_sim::mission::{
    EndReason, Mission, MissionError, MissionOptions, MissionReport, MissionSetup, MissionSink, Progress, ProgressSink, TrajectorySample,
};
use sarbox_sim::sensing::camera::Camera;
use sarbox_sim::sensing::perception::Detection;
use sarbox_sim::world::{BeliefSpec, NoFlyShape, World};
use sarbox_sim::worldmodel::ModelReport;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

pub mod team;

/// The page's script, embedded in every page.
const SCRIPT: &str = include_str!("replay.js");
/// The page's style sheet, embedded in every page.
const STYLE: &str = include_str!("replay.css");

/// Version of the embedded data layout (the script refuses others).
pub const DATA_VERSION: u32 = 1;
/// Trajectory samples kept at most (longer trajectories are thinned evenly, the last kept).
pub const MAX_TRAJECTORY: usize = 2400;
/// Belief bytes (frames x cells) kept at most, which bounds the page size on big grids.
pub const MAX_BELIEF_BYTES: usize = 600_000;
/// Belief frames aimed for over the time limit (at most one a second).
pub const BELIEF_FRAMES: usize = 300;

/// Errors of building or writing a replay.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// The path is not a folder.
    #[error("{path} is not a folder (give a run folder written by `sarbox run`)")]
    NotAFolder {
        /// The path.
        path: String,
    },
    /// The folder is not a run folder.
    #[error("{path} is not a sarbox run folder (no {missing})")]
    NotARun {
        /// The folder.
        path: String,
        /// The file that is missing.
        missing: &'static str,
    },
    /// Reading or writing the run folder failed.
    #[error(transparent)]
    Folder(#[from] RunFolderError),
    /// The world cannot be set up (camera, scene) for the replay.
    #[error("the world cannot be set up for the replay: {0}")]
    Mission(#[from] MissionError),
    /// An experiment job could not be flown again.
    #[error("replay of job {job}: {message}")]
    Job {
        /// Job index.
        job: usize,
        /// What went wrong.
        message: String,
    },
    /// Writing a file failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}

/// One belief frame, quantised: cell k holds `q[k] / 255 * max`.
#[derive(Clone, Debug, PartialEq)]
pub struct BeliefFrame {
    /// Mission time, seconds.
    pub t_s: f64,
    /// The largest cell value of the frame.
    pub max: f64,
    /// One byte per cell, row-major (j * N + i).
    pub q: Vec<u8>,
}

impl BeliefFrame {
    /// Quantises a belief map (non-finite and negative values count as 0).
    pub fn quantise(t_s: f64, values: &[f64]) -> Self {
        let clean = |v: f64| if v.is_finite() && v > 0.0 { v } else { 0.0 };
        let max = values.iter().copied().map(clean).fold(0.0, f64::max);
        let q = values.iter().map(|&v| if max > 0.0 { (clean(v) / max * 255.0).round() as u8 } else { 0 }).collect();
        Self { t_s, max, q }
    }
}

/// A mission sink that keeps belief frames every `every_s` of mission time (and at the end).
#[derive(Debug)]
pub struct BeliefFrames {
    every_s: f64,
    next_s: f64,
    /// The frames, in time order.
    pub frames: Vec<BeliefFrame>,
}

impl BeliefFrames {
    /// A recorder for `world`: about [`BELIEF_FRAMES`] frames over the time limit, at most one
    /// a second, fewer on big grids so frames x cells stays under [`MAX_BELIEF_BYTES`].
    pub fn for_world(world: &World) -> Self {
        let limit = world.mission.time_limit_s.max(1.0);
        let cells = (world.map.grid_n as usize).pow(2).max(1);
        let cap = (MAX_BELIEF_BYTES / cells).clamp(2, BELIEF_FRAMES);
        let every_s = (limit / BELIEF_FRAMES as f64).max(1.0).max(limit / cap as f64);
        Self { every_s, next_s: every_s, frames: Vec::new() }
    }
    /// Seconds between frames.
    pub fn every_s(&self) -> f64 {
        self.every_s
    }
}

impl BeliefFrames {
    /// A flight step ended at mission time `t_s` with `belief`: a frame when one is due.
    pub fn step_at(&mut self, t_s: f64, belief: &[f64]) {
        if t_s + 1e-9 >= self.next_s {
            self.frames.push(BeliefFrame::quantise(t_s, belief));
            while self.next_s <= t_s + 1e-9 {
                self.next_s += self.every_s;
            }
        }
    }
    /// The mission ended at `t_s` with `belief`: the last frame.
    pub fn end_at(&mut self, t_s: f64, belief: &[f64]) {
        self.frames.push(BeliefFrame::quantise(t_s, belief));
    }
}

impl MissionSink for BeliefFrames {
    fn step(&mut self, m: &Mission<'_>) {
        self.step_at(m.time_s(), m.belief().values());
    }
    fn end(&mut self, m: &Mission<'_>, _end: EndReason) {
        self.end_at(m.time_s(), m.belief().values());
    }
}

/// Flies `world` with its own planner like [`sarbox_sim::mission::run_world_with`], also
/// recording dense belief frames for the replay.
pub fn fly_with_frames(
    world: &World,
    opts: &MissionOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(MissionReport, BeliefFrames), MissionError> {
    fly_setup_with_frames(&MissionSetup::new(world)?, opts, progress)
}

/// [`fly_with_frames`] on a world already set up (`sarbox run` sets it up once, for its checks).
pub fn fly_setup_with_frames(
    setup: &MissionSetup,
    opts: &MissionOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(MissionReport, BeliefFrames), MissionError> {
    let mut planner = setup.planner(None)?;
    let mut frames = BeliefFrames::for_world(setup.world());
    let report = setup.fly(planner.as_mut(), opts, &mut (ProgressSink(progress), &mut frames))?;
    Ok((report, frames))
}

/// Flies a saved run again to collect its dense belief frames. Returns the frames when the
/// re-flight is the same run (equal [`MissionReport::fingerprint`]), else None with the reason:
/// a measured planning clock, or a report another sarbox version wrote.
pub fn refly(config: &RunConfig, report: &MissionReport) -> Result<Result<BeliefFrames, String>, ReplayError> {
    if !report.planning.deterministic {
        return Ok(Err("the run used a measured planning clock and cannot be flown again exactly".into()));
    }
    let (again, frames) = fly_with_frames(&config.world, &config.options(), &mut |_| {})?;
    if again.fingerprint() != report.fingerprint() {
        return Ok(Err(format!(
            "flying config.ron again does not repeat report.json (fingerprint {:016x} vs {:016x}; written by sarbox {}?)",
            again.fingerprint(),
            report.fingerprint(),
            if report.sarbox_version.is_empty() { "an older version" } else { &report.sarbox_version }
        )));
    }
    Ok(Ok(frames))
}

/// The replay page of a saved run folder: re-flies the run for dense belief frames when it
/// repeats exactly, else uses the report's snapshots (the note on stderr says why).
pub fn page_for_folder(dir: &Path) -> Result<(String, Option<String>), ReplayError> {
    if !dir.is_dir() {
        return Err(ReplayError::NotAFolder { path: dir.display().to_string() });
    }
    for missing in ["report.json", "config.ron"] {
        if !dir.join(missing).is_file() {
            return Err(ReplayError::NotARun { path: dir.display().to_string(), missing });
        }
    }
    let run = SavedRun::load(dir)?;
    let (frames, note) = match refly(&run.config, &run.report)? {
        Ok(f) => (Some(f), None),
        Err(why) => (None, Some(why)),
    };
    Ok((page(&run.config.world, &run.report, frames.as_ref())?, note))
}

/// Writes `replay.html` into a run folder (atomically) and returns its path and the note.
pub fn write_for_folder(dir: &Path) -> Result<(PathBuf, Option<String>), ReplayError> {
    let (html, note) = page_for_folder(dir)?;
    let path = dir.join("replay.html");
    crate::write_atomic(&path, html.as_bytes()).map_err(|source| ReplayError::Write { path: path.display().to_string(), source })?;
    Ok((path, note))
}

/// Rounds to 0.1 (metres).
pub(crate) fn r1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}
/// Rounds to 0.01 (seconds, probabilities).
pub(crate) fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}
pub(crate) fn xy(p: Point2) -> Value {
    json!([r1(p.x), r1(p.y)])
}

/// The camera's ground footprint at a pose: the frustum's trace on the ground (z = 0) clipped
/// to the camera range, as a polygon of 16 points; empty when the ground is out of range.
/// Occlusion is ignored (the page draws where the camera looks, not every cell it saw).
pub fn footprint(cam: &mut Camera, position: Point3, yaw_rad: f64) -> Vec<Point2> {
    cam.set_pose(position, yaw_rad);
    let (r, h) = (cam.range_m(), position.z);
    if !(h < r && h.is_finite()) {
        return Vec::new();
    }
    let reach = (r * r - h.max(0.0) * h.max(0.0)).sqrt();
    // The image border, counter-clockwise from the bottom-left corner, 4 points per edge.
    let s = [-1.0, -0.5, 0.0, 0.5];
    let border = s
        .iter()
        .map(|&u| (u, -1.0))
        .chain(s.iter().map(|&v| (1.0, v)))
        .chain(s.iter().map(|&u| (-u, 1.0)))
        .chain(s.iter().map(|&v| (-1.0, -v)));
    border
        .map(|(u, v)| {
            let d = cam.image_ray(u, v);
            if d.z < -1e-12 {
                let t = -h / d.z;
                let q = position + d * t;
                if (q - position).norm() <= r {
                    return Point2::new(q.x, q.y);
                }
            }
            // Beyond range (or above the horizon): where the range sphere meets the ground
            // in the ray's azimuth.
            let hz = (d.x * d.x + d.y * d.y).sqrt().max(1e-12);
            Point2::new(position.x + d.x / hz * reach, position.y + d.y / hz * reach)
        })
        .collect()
}

fn nofly_points(shape: &NoFlyShape) -> (&'static str, Vec<Value>) {
    match shape {
        NoFlyShape::Box { center, size, yaw_deg } => {
            ("box", sarbox_sim::world::geometry::rect_corners(*center, *size, *yaw_deg).into_iter().map(xy).collect())
        }
        NoFlyShape::Cylinder { center, radius_m } => ("cylinder", vec![xy(*center), json!(r1(*radius_m))]),
        NoFlyShape::Polygon { points } => ("polygon", points.iter().copied().map(xy).collect()),
    }
}

/// Standard base64 (the page decodes it with `atob`).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A trajectory for the page, thinned evenly to `cap` samples (the last one kept), and the
/// camera's ground footprint at each kept sample: `({"t", "x", "y", "z", "yaw"}, [footprint])`.
pub(crate) fn track(cam: &mut Camera, tr: &[TrajectorySample], cap: usize) -> (Value, Value) {
    let stride = tr.len().div_ceil(cap.max(1)).max(1);
    let keep: Vec<usize> =
        (0..tr.len()).step_by(stride).chain((!tr.is_empty() && !(tr.len() - 1).is_multiple_of(stride)).then(|| tr.len() - 1)).collect();
    let mut traj = [Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let mut fov = Vec::with_capacity(keep.len());
    for &k in &keep {
        let s = &tr[k];
        traj[0].push(json!(r2(s.t_s)));
        traj[1].push(json!(r1(s.position.x)));
        traj[2].push(json!(r1(s.position.y)));
        traj[3].push(json!(r1(s.position.z)));
        traj[4].push(json!((s.yaw_rad.to_degrees()).round()));
        let flat: Vec<Value> = footprint(cam, s.position, s.yaw_rad).into_iter().flat_map(|p| [json!(r1(p.x)), json!(r1(p.y))]).collect();
        fov.push(Value::Array(flat));
    }
    let [t, x, y, z, yaw] = traj;
    (json!({"t": t, "x": x, "y": y, "z": z, "yaw": yaw}), Value::Array(fov))
}

/// Every decision epoch of a report: time, position, planned cells and waypoints, iterations,
/// fallback reason, planned while flying.
pub(crate) fn epochs_json(report: &MissionReport) -> Vec<Value> {
    report
        .epochs
        .iter()
        .map(|e| {
            json!({"t": r2(e.t_s), "p": [r1(e.position.x), r1(e.position.y), r1(e.position.z)],
                   "cells": e.cells.iter().map(|c| json!([c.i, c.j])).collect::<Vec<_>>(),
                   "wp": e.waypoints.iter().map(|w| json!([r1(w.x), r1(w.y), r1(w.z)])).collect::<Vec<_>>(),
                   "it": e.stats.iterations, "fb": e.fallback.as_ref().map(|f| f.to_string()), "pwf": e.while_flying})
        })
        .collect()
}

/// One detection: `[t, x, y, class, colour, true vehicle]`.
pub(crate) fn detection_json(d: &Detection) -> Value {
    json!([
        r2(d.time_s),
        r1(d.position_estimate.x),
        r1(d.position_estimate.y),
        format!("{:?}", d.class),
        format!("{:?}", d.colour),
        d.true_vehicle
    ])
}

/// One COP report: time, track, class, colour, position, confidence.
pub(crate) fn report_json(r: &ModelReport) -> Value {
    json!({"t": r2(r.time_s), "track": r.track, "class": format!("{:?}", r.class), "colour": format!("{:?}", r.colour),
                "p": xy(r.position), "conf": r2(r.confidence)})
}

/// The running COP completeness, one value a second (null before the first target is in scope).
pub(crate) fn completeness_json(c: &CopMetrics) -> Vec<Value> {
    c.completeness_series.iter().map(|c| json!(c.map(|v| (v * 1000.0).round() / 1000.0))).collect()
}

/// The final COP metrics the page shows.
pub(crate) fn cop_json(c: &CopMetrics) -> Value {
    json!({"completeness": c.completeness, "accuracy": c.accuracy, "latency": c.latency_mean_s, "found": c.found,
           "targets": c.targets, "reports": c.reports, "correct": c.reports_correct, "all_found": c.time_to_find_all_s})
}

/// Why a mission ended, in the page's words.
pub(crate) fn end_text(end: EndReason) -> &'static str {
    match end {
        EndReason::AllReported => "all targets reported",
        EndReason::TimeLimit => "time limit",
    }
}

/// The page's data: everything the script draws, as one JSON value.
pub fn data(world: &World, report: &MissionReport, frames: Option<&BeliefFrames>) -> Result<Value, ReplayError> {
    let n = world.map.grid_n as usize;
    let limit = world.mission.time_limit_s;
    let buildings: Vec<Value> = world
        .buildings
        .iter()
        .map(|b| json!([r1(b.center.x), r1(b.center.y), r1(b.size.x), r1(b.size.y), r1(b.yaw_deg), r1(b.height_m)]))
        .collect();
    // Polygon buildings: rings (the outline, then the holes, drawn even-odd), roof and bottom.
    let pbuildings: Vec<Value> = world
        .polygon_buildings
        .iter()
        .map(|b| {
            let rings: Vec<Vec<Value>> = std::iter::once(&b.outline).chain(&b.holes).map(|r| r.iter().copied().map(xy).collect()).collect();
            json!({"rings": rings, "h": r1(b.height_m), "min": r1(b.min_height_m), "src": b.source})
        })
        .collect();
    let trees: Vec<Value> = world
        .trees
        .iter()
        .map(|t| {
            json!([
                r1(t.position.x),
                r1(t.position.y),
                r1(t.canopy_radius_m.max(t.trunk_radius_m)),
                r1(t.trunk_height_m + t.canopy_height_m)
            ])
        })
        .collect();
    let nofly: Vec<Value> = world
        .no_fly
        .iter()
        .map(|z| {
            let (kind, pts) = nofly_points(&z.shape);
            json!({"name": z.name, "kind": kind, "pts": pts, "z": [r1(z.z_min_m), r1(z.z_max_m)],
                   "from": z.no_earlier_than_s.map(r2), "to": z.no_later_than_s.map(r2)})
        })
        .collect();
    let rois: Vec<Value> = match &world.belief {
        BeliefSpec::Polygons(p) => {
            p.iter().map(|r| json!({"pts": r.points.iter().copied().map(xy).collect::<Vec<_>>(), "w": r.weight})).collect()
        }
        _ => Vec::new(),
    };

    let mut cam = Camera::new(&world.camera).map_err(|e| ReplayError::Mission(MissionError::from(e)))?;
    let (traj, fov) = track(&mut cam, &report.trajectory, MAX_TRAJECTORY);

    // Belief frames: the report's snapshots, and the recorder's where it has one at the same time.
    let mut bf: Vec<BeliefFrame> = report.belief_snapshots.iter().map(|(t, v)| BeliefFrame::quantise(*t, v)).collect();
    if let Some(f) = frames {
        bf.retain(|a| !f.frames.iter().any(|b| (a.t_s - b.t_s).abs() < 1e-9));
        bf.extend(f.frames.iter().cloned());
    }
    bf.retain(|f| f.q.len() == n * n);
    bf.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let belief = json!({
        "t": bf.iter().map(|f| r2(f.t_s)).collect::<Vec<_>>(),
        "max": bf.iter().map(|f| f.max).collect::<Vec<_>>(),
        "q": bf.iter().map(|f| base64(&f.q)).collect::<Vec<_>>(),
        "every": frames.map(|f| f.every_s()),
    });

    let epochs = epochs_json(report);
    let detections: Vec<Value> = report.detections.iter().map(detection_json).collect();
    let reports: Vec<Value> = report.reports.iter().map(report_json).collect();
    let targets = targets_of_interest(&world.vehicles, &world.interest);
    let truth: Vec<Value> = world
        .vehicles
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let target = targets.iter().any(|t| t.vehicle == Some(i));
            let path: Vec<Value> = if v.is_moving() {
                let mut p = Vec::new();
                let mut s = 0.0;
                while s <= report.duration_s + 2.0 {
                    let q = v.position_at(s);
                    p.push(json!([r2(s), r1(q.x), r1(q.y)]));
                    s += 2.0;
                }
                p
            } else {
                vec![json!([0.0, r1(v.position.x), r1(v.position.y)])]
            };
            json!({"class": format!("{:?}", v.class), "colour": format!("{:?}", v.colour), "target": target, "from": r2(v.appears_at_s), "p": path})
        })
        .collect();
    let success: Vec<Value> = report.success_curve.iter().map(|(t, p)| json!([r2(*t), (p * 1000.0).round() / 1000.0])).collect();
    let completeness = completeness_json(&report.cop);
    let end = end_text(report.end);
    Ok(json!({
        "v": DATA_VERSION,
        "sarbox": report.sarbox_version,
        "world": report.world, "planner": report.planner, "seed": report.seed,
        "end": end, "duration": r2(report.duration_s), "limit": r2(limit), "distance": r1(report.distance_m),
        "expected": report.expected_targets,
        "map": {"size": world.map.size_m, "n": n},
        "start": xy(world.start.position),
        "interest": world.interest.iter().map(|e| format!("{:?} {:?}", e.colour, e.class)).collect::<Vec<_>>(),
        "buildings": buildings, "pbuildings": pbuildings, "trees": trees, "nofly": nofly, "rois": rois,
        "traj": traj, "fov": fov,
        "belief": belief, "epochs": epochs, "detections": detections, "reports": reports, "truth": truth,
        "success": success, "completeness": completeness,
        "cop": cop_json(&report.cop),
        "violations": report.violations.len(),
    }))
}

/// Escapes text for HTML element content and attribute values.
pub(crate) fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Serialises the data for a `<script type="application/json">` block: every `<` (only ever
/// inside JSON strings) becomes `\u003c`, so no `</script>` or `<!--` can end the block early.
pub fn script_json(v: &Value) -> String {
    v.to_string().replace('<', "\\u003c")
}

/// The whole replay page of a run.
pub fn page(world: &World, report: &MissionReport, frames: Option<&BeliefFrames>) -> Result<String, ReplayError> {
    let d = data(world, report, frames)?;
    Ok(page_with_data(&format!("{} · {} · seed {}", report.world, report.planner, report.seed), &script_json(&d)))
}

/// The page shell around already-serialised data (tests damage the data through this).
pub fn page_with_data(title: &str, data_json: &str) -> String {
    let title = html_escape(title);
    let mut s = String::with_capacity(data_json.len() + SCRIPT.len() + STYLE.len() + 4096);
    let _ = write!(
        s,
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>sarbox replay: {title}</title>
<style>
{STYLE}</style>
</head>
<body>
<header><h1>sarbox replay: <span id="title">{title}</span></h1><div id="status">loading</div></header>
<pre id="errors" hidden></pre>
<noscript><p class="error">This replay is drawn by JavaScript, which is turned off.</p></noscript>
<main id="app">
<div id="mapwrap"><canvas id="map" width="720" height="720"></canvas><div id="tip" hidden></div></div>
<aside>
<div id="controls">
<button id="play" type="button" title="play / pause (space)">Play</button>
<button id="prev" type="button" title="previous decision epoch (left arrow)">&#9664; epoch</button>
<button id="next" type="button" title="next decision epoch (right arrow)">epoch &#9654;</button>
<label>speed <select id="speed"><option value="1">1x</option><option value="5">5x</option><option value="10" selected>10x</option><option value="30">30x</option><option value="60">60x</option></select></label>
<input id="time" type="range" min="0" max="1" step="0.1" value="0" aria-label="mission time">
<div id="clock"></div>
<div id="layers">
<label><input type="checkbox" id="show-belief" checked> belief</label>
<label><input type="checkbox" id="show-plan" checked> plan</label>
<label><input type="checkbox" id="show-fov" checked> camera</label>
<label><input type="checkbox" id="show-det" checked> detections</label>
<label><input type="checkbox" id="show-truth" checked> ground truth</label>
</div>
</div>
<canvas id="chart" width="380" height="170"></canvas>
<div id="info"></div>
<div id="legend"></div>
</aside>
</main>
<script type="application/json" id="data">{data_json}</script>
<script>
{SCRIPT}</script>
</body>
</html>
"#
    );
    s
}

/// The folder name of a compare run's replay: `<world>-<arm>-seed<k>` with unsafe characters as `_`.
pub fn compare_run_name(world: &str, arm: &str, seed: u64) -> String {
    let safe = |s: &str| -> String { s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect() };
    format!("{}-{}-seed{seed}", safe(world), safe(arm))
}

/// Writes the replays of a 3D comparison into an experiment folder being written: the first
/// `seeds` seeds of every (world, arm) flown again with [`Compare3dSpec::prepare`] and
/// `Compare3dRun::fly`, each checked against its record's fingerprint (the same run, exactly),
/// as `runs/<world>-<arm>-seed<k>/replay.html`, and `index.html` that puts the arms of one
/// world and seed side by side. Runs under a measured clock are left out (they would not be
/// the recorded run). Returns the number of replays written.
pub fn write_compare_replays(w: &RunFolderWriter, outcome: &Outcome, seeds: u32) -> Result<usize, ReplayError> {
    use rayon::prelude::*;
    let Outcome::Compare3d(res) = outcome else { return Ok(0) };
    if seeds == 0 || res.records.is_empty() {
        return Ok(0);
    }
    let spec: &Compare3dSpec = &res.spec;
    let jobs = spec.job_list();
    let chosen: Vec<_> = res.records.iter().filter(|r| r.seed_index < seeds && r.deterministic && r.job < jobs.len()).collect();
    let skipped = res.records.iter().filter(|r| r.seed_index < seeds && !r.deterministic).count();
    let run = spec.prepare().map_err(|e| ReplayError::Job { job: 0, message: e.to_string() })?;
    let pages: Vec<(String, String)> = chosen
        .par_iter()
        .map(|rec| {
            let job = &jobs[rec.job];
            let world = &spec.worlds[job.world].1;
            // A sink only observes: the flight (and its fingerprint) is the recorded one.
            let mut frames = BeliefFrames::for_world(world);
            let report = run.fly_with(rec.job, job, &mut frames).map_err(|e| ReplayError::Job { job: rec.job, message: e.to_string() })?;
            if report.fingerprint() != rec.fingerprint {
                return Err(ReplayError::Job {
                    job: rec.job,
                    message: format!(
                        "{} on {} seed {} did not repeat its record (fingerprint {:016x} vs {:016x})",
                        rec.arm,
                        rec.world,
                        rec.seed,
                        report.fingerprint(),
                        rec.fingerprint
                    ),
                });
            }
            let html = page(world, &report, Some(&frames))?;
            let html =
                html.replacen("<h1>sarbox replay: ", "<h1><a href=\"../../index.html\" target=\"_top\">compare</a> / sarbox replay: ", 1);
            Ok((compare_run_name(&rec.world, &rec.arm, rec.seed), html))
        })
        .collect::<Result<_, _>>()?;
    let runs = w.dir().join("runs");
    std::fs::create_dir_all(&runs).map_err(|source| ReplayError::Write { path: runs.display().to_string(), source })?;
    for (name, html) in &pages {
        let d = runs.join(name);
        std::fs::create_dir_all(&d).map_err(|source| ReplayError::Write { path: d.display().to_string(), source })?;
        let p = d.join("replay.html");
        std::fs::write(&p, html).map_err(|source| ReplayError::Write { path: p.display().to_string(), source })?;
    }

    // index.html: one row per (world, seed), one column per arm in the spec's order.
    let arms = spec.arm_labels();
    let mut rows = String::new();
    let mut keys: Vec<(&str, u64, u32)> = chosen.iter().map(|r| (r.world.as_str(), r.seed, r.seed_index)).collect();
    keys.sort_by_key(|k| (spec.worlds.iter().position(|w| w.0 == k.0), k.2));
    keys.dedup();
    for (world, seed, _) in keys {
        let _ = write!(rows, "<section><h2>{} · seed {seed}</h2><div class=\"side\">", html_escape(world));
        for arm in &arms {
            let Some(rec) = chosen.iter().find(|r| r.world == world && r.seed == seed && &r.arm == arm) else { continue };
            let href = format!("runs/{}/replay.html", compare_run_name(world, arm, seed));
            let f = |x: Option<f64>, d: usize| x.map_or("n/a".to_string(), |v| format!("{v:.d$}"));
            let _ = write!(
                rows,
                "<figure><figcaption><a href=\"{href}\">{}</a>: completeness {}, accuracy {}, latency {} s, {} epochs</figcaption><div class=\"frame\"><iframe src=\"{href}#t=0\" loading=\"lazy\" title=\"{}\"></iframe></div></figure>",
                html_escape(arm),
                f(rec.completeness, 2),
                f(rec.accuracy, 2),
                f(rec.latency_mean_s, 0),
                rec.epochs,
                html_escape(arm)
            );
        }
        rows.push_str("</div></section>\n");
    }
    let note = if skipped > 0 {
        format!(
            "<p>{skipped} run(s) under a measured planning clock are left out: flying them again would not repeat the recorded run.</p>"
        )
    } else {
        String::new()
    };
    let index = format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>sarbox compare: replays</title>
<style>
body {{ font: 14px system-ui, sans-serif; margin: 1em; background: #f7f7f5; color: #222; }}
.side {{ display: flex; gap: 12px; flex-wrap: wrap; }}
figure {{ margin: 0; }}
/* The replay page is laid out at 1140 x 790 px; shown here at half size. */
.frame {{ width: 570px; height: 395px; overflow: hidden; border: 1px solid #bbb; background: #fff; }}
iframe {{ width: 1140px; height: 790px; border: 0; transform: scale(0.5); transform-origin: 0 0; }}
</style></head><body>
<h1>sarbox compare: replays</h1>
<p>Each run below was flown again from experiment.ron and checked against its record's fingerprint: it is the recorded run, exactly. The planners of one world and seed stand side by side; summary.md has the tables. Belief frames: at most one a second of mission time (fewer on large grids).</p>
{note}{rows}</body></html>
"#,
    );
    w.write("index.html", index.as_bytes())?;
    Ok(pages.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_standard_alphabet() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(&[0, 255, 128, 7]), "AP+ABw==");
    }

    #[test]
    fn script_json_cannot_close_the_script_tag() {
        let v = json!({"name": "</script><!-- x"});
        let s = script_json(&v);
        assert!(!s.contains('<'), "{s}");
        let back: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn the_embedded_script_and_style_cannot_end_their_blocks() {
        for text in [SCRIPT, STYLE] {
            let low = text.to_ascii_lowercase();
            assert!(!low.contains("</script") && !low.contains("</style") && !low.contains("<!--"));
        }
    }

    #[test]
    fn quantise_scales_to_the_frame_maximum() {
        let f = BeliefFrame::quantise(1.0, &[0.0, 0.5, 1.0, f64::NAN, -1.0]);
        assert_eq!(f.max, 1.0);
        assert_eq!(f.q, vec![0, 128, 255, 0, 0]);
        assert_eq!(BeliefFrame::quantise(0.0, &[0.0, 0.0]).q, vec![0, 0]);
    }

    #[test]
    fn footprint_lies_ahead_of_the_drone_and_within_range() {
        let spec = sarbox_sim::world::CameraSpec::default();
        let mut cam = Camera::new(&spec).unwrap();
        let p = Point3::new(100.0, 100.0, 20.0);
        let poly = footprint(&mut cam, p, 0.0); // looking east
        assert_eq!(poly.len(), 16);
        let reach = (spec.range_m.powi(2) - 400.0).sqrt();
        for q in &poly {
            assert!(q.x > p.x, "ahead (east) of the drone: {q:?}");
            assert!(((q.x - p.x).powi(2) + (q.y - p.y).powi(2)).sqrt() <= reach + 1e-6);
        }
        // Above the range the camera sees no ground.
        assert!(footprint(&mut cam, Point3::new(0.0, 0.0, 80.0), 0.0).is_empty());
    }
}
