//! Figures, rendered headless as PNG and SVG with the DejaVu Sans font kept in
//! `assets/fonts/` (no system fonts needed): [`run`] draws one mission (the paper's path plot,
//! belief maps at start and end with the drone path, probability of success over time);
//! [`experiment`] draws experiments (the sweep table as a heatmap, box plots of any metric
//! per group and arm, the paper's COP figure, mean probability of success over time).
//! This module holds what both share: fonts, colours, the legend and the PNG + SVG renderer.
//!
//! Every `*_figure` function takes a base path without extension and writes `base.png`
//! and `base.svg`.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use sarbox_planner::{Grid, Point2, Vector2};
use sarbox_sim::world::{NoFlyShape, NoFlyZone};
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
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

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

pub mod experiment;
pub mod frontier;
pub mod run;
pub mod team;

pub use experiment::*;
pub use frontier::*;
pub use run::*;
pub use team::*;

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
    Square(RGBColor),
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
            Mark::Square(c) => {
                area.draw(&Rectangle::new([(cx - 7, cy - 7), (cx + 7, cy + 7)], c.filled()))?;
                area.draw(&Rectangle::new([(cx - 7, cy - 7), (cx + 7, cy + 7)], BLACK.stroke_width(1)))?;
            }
        }
        area.draw(&Text::new(label.clone(), (x + 32, cy - 8), font(15)))?;
        y += 28;
    }
    Ok(())
}
