//! Figures, rendered headless as PNG and SVG with the DejaVu Sans font kept in
//! `assets/fonts/` (no system fonts needed): the paper's path plot, belief maps at start and
//! end with the drone path, probability of success over time, the sweep table as a heatmap
//! and the planner comparison as box plots.
//!
//! Every `*_figure` function takes a base path without extension and writes `base.png`
//! and `base.svg`.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use sarbox_planner::{Grid, Point2, Vector2};
use sarbox_sim::experiments::grid2d::{CompareTable, RunRecord, SweepTable};
use sarbox_sim::experiments::mission3d::{ALL_WORLDS, Compare3dResult, Metric};
use sarbox_sim::mission::MissionReport;
use sarbox_sim::world::{BeliefSpec, NoFlyShape, NoFlyZone, World};
use sarbox_sim::worldmodel::ModelReport;
use std::error::Error;
use std::path::{Path, PathBuf};
use thiserror::Error as ThisError;

/// A figure could not be drawn or written.
#[derive(Debug, ThisError)]
pub enum PlotError {
    /// The bundled font did not load.
    #[error("the bundled font does not load")]
    Font,
    /// Drawing or writing failed.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The data has nothing to draw.
    #[error("nothing to draw: {0}")]
    Empty(&'static str),
}

type DrawResult = Result<(), Box<dyn Error>>;

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled DejaVu Sans as plotters' "sans-serif" (idempotent).
pub fn register_fonts() -> Result<(), PlotError> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
            && plotters::style::register_font(FONT, FontStyle::Bold, FONT_BYTES).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

fn centered(size: u32) -> TextStyle<'static> {
    font(size).pos(Pos::new(HPos::Center, VPos::Center))
}

/// Draws with `$f(&root, args..)` into `$base.png` and `$base.svg`; returns both paths.
macro_rules! render_both {
    ($base:expr, $size:expr, $f:ident ( $($arg:expr),* )) => {{
        register_fonts()?;
        let base: &Path = $base;
        let png = base.with_extension("png");
        let svg = base.with_extension("svg");
        let err = |p: &Path, e: Box<dyn Error>| PlotError::Draw { path: p.display().to_string(), message: e.to_string() };
        {
            let root = BitMapBackend::new(&png, $size).into_drawing_area();
            $f(&root, $($arg),*).map_err(|e| err(&png, e))?;
            root.present().map_err(|e| err(&png, Box::new(e)))?;
        }
        {
            let root = SVGBackend::new(&svg, $size).into_drawing_area();
            $f(&root, $($arg),*).map_err(|e| err(&svg, e))?;
            root.present().map_err(|e| err(&svg, Box::new(e)))?;
        }
        Ok::<Vec<PathBuf>, PlotError>(vec![png, svg])
    }};
}

// ------------------------------------------------------------------------------------------
// Colours and small geometry helpers
// ------------------------------------------------------------------------------------------

/// Viridis-like colour for `t` in [0, 1].
pub fn viridis(t: f64) -> RGBColor {
    const P: [(f64, f64, f64); 6] =
        [(68.0, 1.0, 84.0), (65.0, 68.0, 135.0), (42.0, 120.0, 142.0), (34.0, 168.0, 132.0), (122.0, 209.0, 81.0), (253.0, 231.0, 37.0)];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (P.len() - 1) as f64;
    let k = (x.floor() as usize).min(P.len() - 2);
    let f = x - k as f64;
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(mix(P[k].0, P[k + 1].0), mix(P[k].1, P[k + 1].1), mix(P[k].2, P[k + 1].2))
}

const BUILDING: RGBColor = RGBColor(150, 150, 150);
const TREE: RGBColor = RGBColor(34, 110, 34);
const NOFLY: RGBColor = RGBColor(220, 30, 30);
const ROI: RGBColor = RGBColor(60, 180, 75);
const PATH: RGBColor = RGBColor(255, 205, 0);
const PATH_EDGE: RGBColor = RGBColor(90, 70, 0);
const TARGET: RGBColor = RGBColor(200, 0, 160);
const DISTRACTOR: RGBColor = RGBColor(110, 110, 110);
const REPORT: RGBColor = RGBColor(20, 80, 200);
const START: RGBColor = RGBColor(0, 160, 0);

/// Planner colours (in `PlannerKind::ALL` order, then cycling).
pub const SERIES: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn circle_pts(c: Point2, r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            (c.x + r * a.cos(), c.y + r * a.sin())
        })
        .collect()
}

fn rect_pts(c: Point2, size: Vector2, yaw_deg: f64) -> Vec<(f64, f64)> {
    sarbox_sim::world::geometry::rect_corners(c, size, yaw_deg).iter().map(|p| (p.x, p.y)).collect()
}

fn nofly_pts(z: &NoFlyZone) -> Vec<(f64, f64)> {
    match &z.shape {
        NoFlyShape::Box { center, size, yaw_deg } => rect_pts(*center, *size, *yaw_deg),
        NoFlyShape::Cylinder { center, radius_m } => circle_pts(*center, *radius_m, 48),
        NoFlyShape::Polygon { points } => points.iter().map(|p| (p.x, p.y)).collect(),
    }
}

fn nofly_label(z: &NoFlyZone) -> String {
    match (z.no_earlier_than_s, z.no_later_than_s) {
        (None, None) => z.name.clone(),
        (a, b) => format!(
            "{} ({}–{} s)",
            z.name,
            a.map_or("0".to_string(), |a| format!("{a:.0}")),
            b.map_or("end".to_string(), |b| format!("{b:.0}"))
        ),
    }
}

/// One reported target as the figures number it.
#[derive(Clone, Debug, PartialEq)]
pub struct NumberedReport {
    /// Time of the track's first report, seconds.
    pub first_time_s: f64,
    /// Number of versions (1 + corrections).
    pub versions: usize,
    /// The latest version.
    pub latest: ModelReport,
}

/// The COP reports as the figures number them: one entry per track, in the order the
/// tracks were first reported (number = index + 1), holding the latest version.
pub fn numbered_reports(report: &MissionReport) -> Vec<NumberedReport> {
    let mut out: Vec<NumberedReport> = Vec::new();
    for r in &report.reports {
        match out.iter_mut().find(|n| n.latest.track == r.track) {
            Some(n) => {
                n.latest = r.clone();
                n.versions += 1;
            }
            None => out.push(NumberedReport { first_time_s: r.time_s, versions: 1, latest: r.clone() }),
        }
    }
    out
}

/// Splits a polyline into pieces without zero-length segments or sharp turns (> 60 degrees),
/// so thick strokes have no miter spikes.
fn polyline_pieces(pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut clean: Vec<(f64, f64)> = Vec::new();
    for p in pts {
        if clean.last().is_none_or(|q: &(f64, f64)| (p.0 - q.0).hypot(p.1 - q.1) > 0.05) {
            clean.push(*p);
        }
    }
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for p in clean {
        if cur.len() >= 2 {
            let a = cur[cur.len() - 2];
            let b = cur[cur.len() - 1];
            let (ux, uy) = (b.0 - a.0, b.1 - a.1);
            let (vx, vy) = (p.0 - b.0, p.1 - b.1);
            let cos = (ux * vx + uy * vy) / (ux.hypot(uy) * vx.hypot(vy));
            if cos < 0.5 {
                out.push(std::mem::replace(&mut cur, vec![b]));
            }
        }
        cur.push(p);
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

fn draw_path_line<DB: DrawingBackend, CT: CoordTranslate<From = (f64, f64)>>(
    chart: &mut ChartContext<'_, DB, CT>,
    pts: &[(f64, f64)],
    width: u32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let pieces = polyline_pieces(pts);
    chart.draw_series(pieces.iter().map(|p| PathElement::new(p.clone(), PATH_EDGE.stroke_width(width + 2))))?;
    chart.draw_series(pieces.iter().map(|p| PathElement::new(p.clone(), PATH.stroke_width(width))))?;
    Ok(())
}

fn normalized(values: &[f64]) -> Vec<f64> {
    let m = values.iter().cloned().fold(0.0_f64, f64::max);
    if m > 0.0 { values.iter().map(|v| v / m).collect() } else { vec![0.0; values.len()] }
}

fn cell_rect(grid: &Grid, idx: usize) -> [(f64, f64); 2] {
    let c = grid.cell(idx);
    let s = grid.cell_size();
    let (x0, y0) = (c.i as f64 * s, c.j as f64 * s);
    [(x0, y0), (x0 + s, y0 + s)]
}

// ------------------------------------------------------------------------------------------
// Legend drawn in pixel space beside a chart
// ------------------------------------------------------------------------------------------

/// How a legend entry is drawn.
#[derive(Clone, Copy, Debug)]
enum Mark {
    Fill(RGBColor, f64),
    Line(RGBColor),
    Hexagon(RGBColor, bool),
    Numbered(RGBColor),
    Triangle(RGBColor),
}

fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, entries: &[(Mark, String)]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let x = 10;
    let mut y = 40;
    area.draw(&Text::new(title.to_string(), (x, 14), font(18)))?;
    for (mark, label) in entries {
        let (cx, cy) = (x + 12, y);
        match *mark {
            Mark::Fill(c, a) => {
                area.draw(&Rectangle::new([(cx - 10, cy - 7), (cx + 10, cy + 7)], c.mix(a).filled()))?;
                area.draw(&Rectangle::new([(cx - 10, cy - 7), (cx + 10, cy + 7)], c.stroke_width(1)))?;
            }
            Mark::Line(c) => {
                area.draw(&PathElement::new(vec![(cx - 12, cy), (cx + 12, cy)], PATH_EDGE.stroke_width(6)))?;
                area.draw(&PathElement::new(vec![(cx - 12, cy), (cx + 12, cy)], c.stroke_width(4)))?;
            }
            Mark::Hexagon(c, filled) => {
                let pts: Vec<(i32, i32)> = (0..6)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / 6.0;
                        (cx + (8.0 * a.cos()).round() as i32, cy + (8.0 * a.sin()).round() as i32)
                    })
                    .collect();
                if filled {
                    area.draw(&Polygon::new(pts.clone(), c.filled()))?;
                }
                let mut closed = pts.clone();
                closed.push(pts[0]);
                area.draw(&PathElement::new(closed, c.stroke_width(2)))?;
            }
            Mark::Numbered(c) => {
                area.draw(&Circle::new((cx, cy), 9, WHITE.filled()))?;
                area.draw(&Circle::new((cx, cy), 9, c.stroke_width(2)))?;
                area.draw(&Text::new("1", (cx, cy), centered(11).color(&c)))?;
            }
            Mark::Triangle(c) => {
                area.draw(&Polygon::new(vec![(cx, cy - 8), (cx - 8, cy + 7), (cx + 8, cy + 7)], c.filled()))?;
            }
        }
        area.draw(&Text::new(label.clone(), (x + 32, cy - 8), font(15)))?;
        y += 28;
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------
// The path plot
// ------------------------------------------------------------------------------------------

fn draw_path_plot<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, world: &World, report: &MissionReport) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (map_area, legend_area) = root.split_horizontally(900);
    let l = world.map.size_m;
    let mut chart = ChartBuilder::on(&map_area)
        .caption(format!("{} — {} (seed {}), {:.0} s", world.name, report.planner, report.seed, report.duration_s), font(22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..l, 0.0..l)?;
    chart
        .configure_mesh()
        .x_desc("x east (m)")
        .y_desc("y north (m)")
        .label_style(font(14))
        .axis_desc_style(font(16))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(215, 215, 215))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;
    let mut legend: Vec<(Mark, String)> = Vec::new();

    // Regions of interest, or the prior belief as green shading.
    match &world.belief {
        BeliefSpec::Polygons(regions) => {
            for r in regions {
                let pts: Vec<(f64, f64)> = r.points.iter().map(|p| (p.x, p.y)).collect();
                chart.draw_series(std::iter::once(Polygon::new(pts.clone(), ROI.mix(0.25).filled())))?;
                let mut closed = pts.clone();
                closed.push(pts[0]);
                chart.draw_series(std::iter::once(PathElement::new(closed, ROI.stroke_width(2))))?;
            }
            legend.push((Mark::Fill(ROI, 0.25), "region of interest".into()));
        }
        _ => {
            let grid = world.grid();
            if let Some((_, b0)) = report.belief_snapshots.first() {
                let n = normalized(b0);
                chart.draw_series(
                    n.iter()
                        .enumerate()
                        .filter(|(_, v)| **v > 0.0)
                        .map(|(k, v)| Rectangle::new(cell_rect(&grid, k), ROI.mix(0.08 + 0.4 * v).filled())),
                )?;
                legend.push((Mark::Fill(ROI, 0.35), "prior belief (darker = likelier)".into()));
            }
        }
    }
    // No-fly zones.
    for z in &world.no_fly {
        let pts = nofly_pts(z);
        chart.draw_series(std::iter::once(Polygon::new(pts.clone(), NOFLY.mix(0.28).filled())))?;
        let mut closed = pts.clone();
        closed.push(pts[0]);
        chart.draw_series(std::iter::once(PathElement::new(closed, NOFLY.stroke_width(2))))?;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let c = (sx / pts.len() as f64, sy / pts.len() as f64);
        chart.draw_series(std::iter::once(Text::new(nofly_label(z), c, centered(12).color(&NOFLY))))?;
    }
    if !world.no_fly.is_empty() {
        legend.push((Mark::Fill(NOFLY, 0.28), "no-fly zone (active window)".into()));
    }
    // Buildings and trees.
    chart.draw_series(world.buildings.iter().map(|b| Polygon::new(rect_pts(b.center, b.size, b.yaw_deg), BUILDING.filled())))?;
    if !world.buildings.is_empty() {
        legend.push((Mark::Fill(BUILDING, 1.0), "building".into()));
    }
    chart.draw_series(
        world
            .trees
            .iter()
            .map(|t| Polygon::new(circle_pts(t.position, t.canopy_radius_m.max(t.trunk_radius_m), 20), TREE.mix(0.7).filled())),
    )?;
    if !world.trees.is_empty() {
        legend.push((Mark::Fill(TREE, 0.7), "tree".into()));
    }
    // Drone path.
    let path: Vec<(f64, f64)> = report.trajectory.iter().map(|s| (s.position.x, s.position.y)).collect();
    draw_path_line(&mut chart, &path, 3)?;
    legend.push((Mark::Line(PATH), format!("drone path ({:.0} m)", report.distance_m)));
    let s = world.start.position;
    chart.draw_series(std::iter::once(EmptyElement::at((s.x, s.y)) + Polygon::new(vec![(0, -10), (-9, 7), (9, 7)], START.filled())))?;
    legend.push((Mark::Triangle(START), "start".into()));
    // Vehicles: targets of interest filled hexagons, distractors outlined.
    let hex = (l / 70.0).max(1.5);
    for v in &world.vehicles {
        let pts = circle_pts(v.position, hex, 6);
        if world.is_target(v) {
            chart.draw_series(std::iter::once(Polygon::new(pts.clone(), TARGET.mix(0.85).filled())))?;
        } else {
            let mut closed = pts.clone();
            closed.push(pts[0]);
            chart.draw_series(std::iter::once(PathElement::new(closed, DISTRACTOR.stroke_width(2))))?;
        }
    }
    legend.push((Mark::Hexagon(TARGET, true), format!("target, ground truth ({})", world.targets().count())));
    if world.distractors().next().is_some() {
        legend.push((Mark::Hexagon(DISTRACTOR, false), "distractor vehicle".into()));
    }
    // Reports, numbered.
    let reps = numbered_reports(report);
    for (k, n) in reps.iter().enumerate() {
        let r = &n.latest;
        chart.draw_series(std::iter::once(
            EmptyElement::at((r.position.x, r.position.y))
                + Circle::new((0, 0), 10, WHITE.mix(0.9).filled())
                + Circle::new((0, 0), 10, REPORT.stroke_width(2))
                + Text::new(format!("{}", k + 1), (0, 0), centered(12).color(&REPORT)),
        ))?;
    }
    legend.push((Mark::Numbered(REPORT), format!("COP report, numbered ({})", reps.len())));
    draw_legend(&legend_area, "Legend", &legend)?;
    // Report list under the legend.
    let y0 = 60 + 28 * legend.len() as i32;
    for (k, n) in reps.iter().enumerate().take(24) {
        let r = &n.latest;
        let fix = if n.versions > 1 { format!(", corrected at {:.0} s", r.time_s) } else { String::new() };
        let txt = format!("{}: {:?} {:?}, reported at {:.0} s{fix}", k + 1, r.colour, r.class, n.first_time_s);
        legend_area.draw(&Text::new(txt, (14, y0 + 20 * k as i32), font(13)))?;
    }
    Ok(())
}

/// The paper's path plot of one run: `base.png` and `base.svg`.
pub fn path_figure(base: &Path, world: &World, report: &MissionReport) -> Result<Vec<PathBuf>, PlotError> {
    render_both!(base, (1240, 900), draw_path_plot(world, report))
}

// ------------------------------------------------------------------------------------------
// Belief maps
// ------------------------------------------------------------------------------------------

fn draw_belief_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    world: &World,
    report: &MissionReport,
    snapshot: &(f64, Vec<f64>),
    vmax: f64,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (chart_area, bar_area) = area.split_horizontally(area.dim_in_pixel().0 - 110);
    let l = world.map.size_m;
    let grid = world.grid();
    let mut chart = ChartBuilder::on(&chart_area)
        .caption(title, font(20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..l, 0.0..l)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_desc("x east (m)")
        .y_desc("y north (m)")
        .label_style(font(13))
        .axis_desc_style(font(15))
        .draw()?;
    let (t, values) = snapshot;
    chart.draw_series(values.iter().enumerate().map(|(k, v)| Rectangle::new(cell_rect(&grid, k), viridis(v / vmax).filled())))?;
    chart.draw_series(world.buildings.iter().map(|b| {
        let mut p = rect_pts(b.center, b.size, b.yaw_deg);
        p.push(p[0]);
        PathElement::new(p, WHITE.mix(0.7).stroke_width(1))
    }))?;
    for z in &world.no_fly {
        let mut p = nofly_pts(z);
        p.push(p[0]);
        chart.draw_series(std::iter::once(PathElement::new(p, NOFLY.stroke_width(2))))?;
    }
    let path: Vec<(f64, f64)> = report.trajectory.iter().filter(|s| s.t_s <= *t + 1e-9).map(|s| (s.position.x, s.position.y)).collect();
    draw_path_line(&mut chart, &path, 2)?;
    let s = world.start.position;
    chart.draw_series(std::iter::once(EmptyElement::at((s.x, s.y)) + Polygon::new(vec![(0, -9), (-8, 6), (8, 6)], START.filled())))?;
    for v in world.targets() {
        let mut p = circle_pts(v.position, (l / 80.0).max(1.2), 6);
        p.push(p[0]);
        chart.draw_series(std::iter::once(PathElement::new(p, TARGET.stroke_width(2))))?;
    }
    // Colour bar.
    let (_, h) = bar_area.dim_in_pixel();
    let (top, bottom) = (60_i32, h as i32 - 60);
    let steps = 100;
    for k in 0..steps {
        let y0 = bottom - (bottom - top) * (k + 1) / steps;
        let y1 = bottom - (bottom - top) * k / steps;
        bar_area.draw(&Rectangle::new([(15, y0), (40, y1)], viridis(k as f64 / (steps - 1) as f64).filled()))?;
    }
    bar_area.draw(&Rectangle::new([(15, top), (40, bottom)], BLACK.stroke_width(1)))?;
    for k in 0..=4 {
        let y = bottom - (bottom - top) * k / 4;
        bar_area.draw(&Text::new(format!("{:.3}", vmax * k as f64 / 4.0), (45, y - 7), font(12)))?;
    }
    bar_area.draw(&Text::new("P(target", (10, top - 40), font(13)))?;
    bar_area.draw(&Text::new("in cell)", (10, top - 24), font(13)))?;
    Ok(())
}

fn draw_belief_maps<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, world: &World, report: &MissionReport) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let first = report.belief_snapshots.first().ok_or("no belief snapshot")?;
    let last = report.belief_snapshots.last().ok_or("no belief snapshot")?;
    let vmax = first.1.iter().chain(last.1.iter()).cloned().fold(0.0_f64, f64::max).max(1e-12);
    let panels = root.split_evenly((1, 2));
    draw_belief_panel(&panels[0], world, report, first, vmax, &format!("Belief at start (t = {:.0} s)", first.0))?;
    draw_belief_panel(&panels[1], world, report, last, vmax, &format!("Belief at end (t = {:.0} s) with the drone path", last.0))?;
    Ok(())
}

/// Belief maps at the start and the end of a run, with the path flown so far: `base.png/.svg`.
pub fn belief_figure(base: &Path, world: &World, report: &MissionReport) -> Result<Vec<PathBuf>, PlotError> {
    if report.belief_snapshots.is_empty() {
        return Err(PlotError::Empty("the report has no belief snapshots"));
    }
    render_both!(base, (1500, 700), draw_belief_maps(world, report))
}

// ------------------------------------------------------------------------------------------
// Probability of success over time
// ------------------------------------------------------------------------------------------

fn draw_success<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, report: &MissionReport) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let tmax = report.success_curve.iter().map(|p| p.0).fold(report.duration_s, f64::max).max(1.0);
    let mut chart = ChartBuilder::on(root)
        .caption(format!("Probability of success over time — {} on {}", report.planner, report.world), font(20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..tmax, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| format!("{v:.0}"))
        .x_desc("mission time (s)")
        .y_desc("probability of success")
        .label_style(font(14))
        .axis_desc_style(font(16))
        .draw()?;
    chart
        .draw_series(LineSeries::new(report.success_curve.iter().map(|p| (p.0, p.1.clamp(0.0, 1.0))), SERIES[0].stroke_width(3)))?
        .label("belief mass swept, weighted by detection probability")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], SERIES[0].stroke_width(3)));
    let reps = numbered_reports(report);
    let firsts: Vec<f64> = reps.iter().map(|n| n.first_time_s).collect();
    let pos_at = |t: f64| report.success_curve.iter().take_while(|p| p.0 <= t + 1e-9).last().map_or(0.0, |p| p.1);
    chart
        .draw_series(firsts.iter().enumerate().map(|(k, t)| {
            EmptyElement::at((*t, pos_at(*t).clamp(0.0, 1.0)))
                + Circle::new((0, 0), 9, WHITE.filled())
                + Circle::new((0, 0), 9, REPORT.stroke_width(2))
                + Text::new(format!("{}", k + 1), (0, 0), centered(11).color(&REPORT))
        }))?
        .label(format!("COP report, numbered as in the path plot ({})", reps.len()))
        .legend(|(x, y)| Circle::new((x + 10, y), 6, REPORT.stroke_width(2)));
    chart
        .configure_series_labels()
        .label_font(font(14))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    Ok(())
}

/// Probability of success over time of one run: `base.png/.svg`.
pub fn success_figure(base: &Path, report: &MissionReport) -> Result<Vec<PathBuf>, PlotError> {
    render_both!(base, (1000, 600), draw_success(report))
}

/// Every figure of a run folder (path, belief, success) into `dir`; returns the files written.
pub fn run_figures(dir: &Path, world: &World, report: &MissionReport) -> Result<Vec<PathBuf>, PlotError> {
    let mut out = path_figure(&dir.join("path"), world, report)?;
    out.extend(belief_figure(&dir.join("belief"), world, report)?);
    out.extend(success_figure(&dir.join("success"), report)?);
    Ok(out)
}

// ------------------------------------------------------------------------------------------
// Sweep heatmap
// ------------------------------------------------------------------------------------------

fn draw_sweep<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, table: &SweepTable) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let mut keys: Vec<(f64, f64)> = Vec::new();
    for r in &table.rows {
        if !keys.contains(&(r.discount, r.alpha)) {
            keys.push((r.discount, r.alpha));
        }
    }
    let (w, h) = root.dim_in_pixel();
    let (left, top, right, bottom) = (170_i32, 90_i32, w as i32 - 30, h as i32 - 70);
    let nc = table.beliefs.len().max(1) as i32;
    let nr = keys.len().max(1) as i32;
    let cw = (right - left) / nc;
    let ch = (bottom - top) / nr;
    root.draw(&Text::new(
        format!(
            "Decision epochs to find all targets (mean ± SE, {} seeds per cell; limit {})",
            table.rows.first().map_or(0, |r| r.epochs.n),
            table.epoch_limit
        ),
        (w as i32 / 2, 25),
        centered(20),
    ))?;
    root.draw(&Text::new("colour: mean epochs within the column (dark = fewer = better); box = best", (w as i32 / 2, 52), centered(14)))?;
    for (ci, b) in table.beliefs.iter().enumerate() {
        let col: Vec<f64> = keys.iter().filter_map(|(d, a)| table.row(*d, *a, *b)).map(|r| r.epochs.mean).collect();
        let lo = col.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = col.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let best = table.best(*b).map(|r| (r.discount, r.alpha));
        let x0 = left + ci as i32 * cw;
        root.draw(&Text::new(format!("{} belief", b.label()), (x0 + cw / 2, top - 15), centered(16)))?;
        for (ri, (d, a)) in keys.iter().enumerate() {
            let y0 = top + ri as i32 * ch;
            let Some(r) = table.row(*d, *a, *b) else { continue };
            let t = if hi > lo { (r.epochs.mean - lo) / (hi - lo) } else { 0.0 };
            let c = viridis(0.15 + 0.8 * t);
            root.draw(&Rectangle::new([(x0 + 2, y0 + 2), (x0 + cw - 2, y0 + ch - 2)], c.filled()))?;
            if best == Some((*d, *a)) {
                root.draw(&Rectangle::new([(x0 + 3, y0 + 3), (x0 + cw - 3, y0 + ch - 3)], BLACK.stroke_width(4)))?;
            }
            let txt_col = if t > 0.6 { BLACK } else { WHITE };
            root.draw(&Text::new(
                format!("{:.1} ± {:.1}", r.epochs.mean, r.epochs.se),
                (x0 + cw / 2, y0 + ch / 2),
                centered(16).color(&txt_col),
            ))?;
        }
    }
    for (ri, (d, a)) in keys.iter().enumerate() {
        let y = top + ri as i32 * ch + ch / 2;
        root.draw(&Text::new(format!("γ = {d}, α = {a}"), (left - 10, y), font(15).pos(Pos::new(HPos::Right, VPos::Center))))?;
    }
    root.draw(&Text::new("rows: discount γ and token weight α", (left, bottom + 35), font(14)))?;
    Ok(())
}

/// The sweep table as a heatmap: `base.png/.svg`.
pub fn sweep_figure(base: &Path, table: &SweepTable) -> Result<Vec<PathBuf>, PlotError> {
    if table.rows.is_empty() {
        return Err(PlotError::Empty("the sweep has no rows"));
    }
    let h = 160
        + 60 * table.rows.iter().map(|r| (r.discount.to_bits(), r.alpha.to_bits())).collect::<std::collections::BTreeSet<_>>().len() as u32;
    render_both!(base, (1100, h.max(360)), draw_sweep(table))
}

// ------------------------------------------------------------------------------------------
// Grouped box plots (2D planner comparison; reusable for COP metrics)
// ------------------------------------------------------------------------------------------

/// One panel of grouped box plots: per group (x axis) one box per series.
#[derive(Clone, Debug)]
pub struct BoxPanel {
    /// Panel title.
    pub title: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Group labels along the x axis.
    pub groups: Vec<String>,
    /// Series (legend entries): name and, per group, the sample.
    pub series: Vec<(String, Vec<Vec<f64>>)>,
}

/// Tukey box statistics: (whisker low, q1, median, q3, whisker high); whiskers reach the
/// most extreme data within 1.5 IQR of the box.
pub fn box_stats(xs: &[f64]) -> Option<[f64; 5]> {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let h = p * (v.len() - 1) as f64;
        let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
        v[lo] + (v[hi] - v[lo]) * (h - lo as f64)
    };
    let (q1, med, q3) = (q(0.25), q(0.5), q(0.75));
    let iqr = q3 - q1;
    let lo = v.iter().copied().find(|x| *x >= q1 - 1.5 * iqr).unwrap_or(q1);
    let hi = v.iter().rev().copied().find(|x| *x <= q3 + 1.5 * iqr).unwrap_or(q3);
    Some([lo.min(q1), q1, med, q3, hi.max(q3)])
}

fn draw_boxes<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &BoxPanel, legend: bool) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let ymax = p.series.iter().flat_map(|s| s.1.iter().flatten()).cloned().filter(|x| x.is_finite()).fold(0.0_f64, f64::max);
    let ymax = if ymax > 0.0 { ymax * 1.3 } else { 1.0 };
    let ng = p.groups.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, font(18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(65)
        .build_cartesian_2d(-0.5..(ng as f64 - 0.5), 0.0..ymax)?;
    let groups = p.groups.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(ng + 1)
        .y_desc(&p.y_label)
        .label_style(font(14))
        .axis_desc_style(font(15))
        .x_label_formatter(&move |v| {
            let k = v.round();
            if (v - k).abs() < 1e-6 && k >= 0.0 { groups.get(k as usize).cloned().unwrap_or_default() } else { String::new() }
        })
        .y_label_formatter(&move |v| if ymax <= 5.0 { format!("{v:.2}") } else { format!("{v:.0}") })
        .draw()?;
    let ns = p.series.len().max(1) as f64;
    let slot = 0.8 / ns;
    let half = slot * 0.35;
    for (si, (name, per_group)) in p.series.iter().enumerate() {
        let c = SERIES[si % SERIES.len()];
        let mut elems: Vec<PathElement<(f64, f64)>> = Vec::new();
        let mut fills: Vec<Rectangle<(f64, f64)>> = Vec::new();
        for (g, xs) in per_group.iter().enumerate() {
            let Some([lo, q1, med, q3, hi]) = box_stats(xs) else { continue };
            let x = g as f64 - 0.4 + slot * (si as f64 + 0.5);
            fills.push(Rectangle::new([(x - half, q1), (x + half, q3)], c.mix(0.25).filled()));
            let st = c.stroke_width(2);
            elems.push(PathElement::new(vec![(x - half, q1), (x + half, q1), (x + half, q3), (x - half, q3), (x - half, q1)], st));
            elems.push(PathElement::new(vec![(x - half, med), (x + half, med)], c.stroke_width(4)));
            elems.push(PathElement::new(vec![(x, q3), (x, hi)], st));
            elems.push(PathElement::new(vec![(x, q1), (x, lo)], st));
            elems.push(PathElement::new(vec![(x - half / 2.0, hi), (x + half / 2.0, hi)], st));
            elems.push(PathElement::new(vec![(x - half / 2.0, lo), (x + half / 2.0, lo)], st));
            // Outliers.
            for v in xs.iter().filter(|v| **v < lo || **v > hi) {
                elems.push(PathElement::new(vec![(x - half / 4.0, *v), (x + half / 4.0, *v)], c.stroke_width(3)));
            }
        }
        chart.draw_series(fills)?;
        chart
            .draw_series(elems)?
            .label(name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], c.mix(0.4).filled()));
    }
    if legend {
        chart
            .configure_series_labels()
            .label_font(font(14))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
    }
    Ok(())
}

fn draw_box_panels<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, panels: &[BoxPanel]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(title, font(22))?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (k, (a, p)) in areas.iter().zip(panels).enumerate() {
        draw_boxes(a, p, k == 0)?;
    }
    Ok(())
}

fn draw_box_rows<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, panels: &[BoxPanel]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(title, font(22))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (k, (a, p)) in areas.iter().zip(panels).enumerate() {
        draw_boxes(a, p, k == 0)?;
    }
    Ok(())
}

/// Grouped box plots side by side (box = quartiles, thick line = median, whiskers to the data within 1.5 IQR): `base.png/.svg`.
pub fn box_figure(base: &Path, title: &str, panels: &[BoxPanel]) -> Result<Vec<PathBuf>, PlotError> {
    if panels.is_empty() {
        return Err(PlotError::Empty("no panels"));
    }
    let w = (560 * panels.len() as u32).max(700);
    render_both!(base, (w, 620), draw_box_panels(title, panels))
}

fn record_panel(table: &CompareTable, title: &str, y_label: &str, f: impl Fn(&RunRecord) -> f64) -> BoxPanel {
    let mut beliefs = Vec::new();
    let mut planners = Vec::new();
    for r in &table.rows {
        if !beliefs.contains(&r.belief) {
            beliefs.push(r.belief);
        }
        if !planners.contains(&r.planner) {
            planners.push(r.planner);
        }
    }
    BoxPanel {
        title: title.to_string(),
        y_label: y_label.to_string(),
        groups: beliefs.iter().map(|b| format!("{} belief", b.label())).collect(),
        series: planners
            .iter()
            .map(|p| {
                (
                    p.name().to_string(),
                    beliefs.iter().map(|b| table.records.iter().filter(|r| r.planner == *p && r.belief == *b).map(&f).collect()).collect(),
                )
            })
            .collect(),
    }
}

/// The 2D planner comparison: box plots of decision epochs, steps and flight distance per
/// planner and belief: `base.png/.svg`.
pub fn compare_figure(base: &Path, table: &CompareTable) -> Result<Vec<PathBuf>, PlotError> {
    if table.records.is_empty() {
        return Err(PlotError::Empty("the comparison has no runs"));
    }
    let panels = [
        record_panel(table, "Decision epochs to find all targets", "decision epochs", |r| r.epochs_to_find_all as f64),
        record_panel(table, "Moves flown", "steps (cell moves)", |r| r.steps as f64),
        record_panel(table, "Flight distance", "distance (m)", |r| r.distance_m),
    ];
    box_figure(base, &format!("2D planner comparison ({} runs)", table.records.len()), &panels)
}

// ------------------------------------------------------------------------------------------
// 3D comparison: the paper's COP figure and probability of success over time
// ------------------------------------------------------------------------------------------

/// The COP metrics of the paper's figure.
const COP_METRICS: [(Metric, &str); 3] =
    [(Metric::Completeness, "COP completeness"), (Metric::Accuracy, "COP accuracy"), (Metric::LatencyMean, "COP reporting latency")];

fn cop_panels(result: &Compare3dResult, groups: &[(&str, String)]) -> Vec<BoxPanel> {
    let planners = &result.spec.planners;
    COP_METRICS
        .iter()
        .map(|(m, title)| {
            let better = if m.higher_is_better() { "higher is better" } else { "lower is better" };
            BoxPanel {
                title: format!("{title} ({better})"),
                y_label: m.label().to_string(),
                groups: groups.iter().map(|g| g.1.clone()).collect(),
                series: planners
                    .iter()
                    .map(|p| (p.name().to_string(), groups.iter().map(|(w, _)| result.values(w, *p, *m)).collect()))
                    .collect(),
            }
        })
        .collect()
}

fn draw_success_panels<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, result: &Compare3dResult, cols: usize) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root =
        root.titled(&format!("Mean probability of success over time ({} seeds per planner and world)", result.spec.seeds), font(20))?;
    let n = result.spec.worlds.len().max(1);
    let rows = n.div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (k, ((label, world), area)) in result.spec.worlds.iter().zip(areas.iter()).enumerate() {
        let tmax = world.mission.time_limit_s.max(1.0);
        let mut chart = ChartBuilder::on(area)
            .caption(label, font(18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..tmax, 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.1}"))
            .x_desc("mission time (s)")
            .y_desc("probability of success")
            .label_style(font(13))
            .axis_desc_style(font(14))
            .draw()?;
        for (si, p) in result.spec.planners.iter().enumerate() {
            let c = SERIES[si % SERIES.len()];
            let curve = result.mean_success_curve(label, *p);
            if curve.is_empty() {
                continue;
            }
            chart
                .draw_series(LineSeries::new(curve.into_iter().map(|(t, v)| (t, v.clamp(0.0, 1.0))), c.stroke_width(3)))?
                .label(p.name())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        }
        if k == 0 {
            chart
                .configure_series_labels()
                .label_font(font(14))
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .position(SeriesLabelPosition::LowerRight)
                .draw()?;
        }
    }
    Ok(())
}

/// Mean probability of success over time per planner, one panel per world: `base.png/.svg`.
/// Needs the per-run curves (`keep_curves`).
pub fn success3d_figure(base: &Path, result: &Compare3dResult) -> Result<Vec<PathBuf>, PlotError> {
    if !result.runs.iter().any(|r| r.curves.is_some()) {
        return Err(PlotError::Empty("the comparison kept no curves (keep_curves is off)"));
    }
    let n = result.spec.worlds.len().max(1);
    let cols = n.min(2);
    let rows = n.div_ceil(cols) as u32;
    render_both!(base, ((700 * cols as u32).max(1000), 80 + 470 * rows), draw_success_panels(result, cols))
}

/// The figures of a 3D comparison into `dir`: `cop` (the paper's COP box plots, pooled over
/// worlds), `cop_by_world` (per world, with more than one world) and `success` (mean
/// probability of success over time, when the runs kept curves). Returns the files written.
pub fn compare3d_figures(dir: &Path, result: &Compare3dResult) -> Result<Vec<PathBuf>, PlotError> {
    if result.runs.is_empty() {
        return Err(PlotError::Empty("the comparison has no runs"));
    }
    let worlds: Vec<&str> =
        result.spec.worlds.iter().map(|(l, _)| l.as_str()).filter(|l| result.runs.iter().any(|r| r.world == *l)).collect();
    let per = |w: &str| result.spec.planners.iter().map(|p| result.runs_of(w, *p).len()).max().unwrap_or(0);
    let pooled = if worlds.len() > 1 {
        (ALL_WORLDS, format!("{} worlds pooled ({} runs per planner)", worlds.len(), per(ALL_WORLDS)))
    } else {
        let w = worlds.first().copied().unwrap_or(ALL_WORLDS);
        (w, format!("{w} ({} runs per planner)", per(w)))
    };
    let title = format!(
        "3D closed-loop comparison: COP metrics per planner ({} seeds; latency counts a never-reported target at the time limit)",
        result.spec.seeds
    );
    let mut out = box_figure(&dir.join("cop"), &title, &cop_panels(result, &[pooled]))?;
    if worlds.len() > 1 {
        let groups: Vec<(&str, String)> = worlds.iter().map(|w| (*w, w.to_string())).collect();
        let panels = cop_panels(result, &groups);
        let w = (110 * groups.len() as u32 * result.spec.planners.len().max(1) as u32 + 200).clamp(1000, 3000);
        let h = 60 + 450 * panels.len() as u32;
        out.extend(render_both!(&dir.join("cop_by_world"), (w, h), draw_box_rows(&format!("{title}, per world"), &panels))?);
    }
    if result.runs.iter().any(|r| r.curves.is_some()) {
        out.extend(success3d_figure(&dir.join("success"), result)?);
    }
    Ok(out)
}
