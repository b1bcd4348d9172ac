//! The latency-frontier figure: COP latency and completeness against the planning cost per
//! search, one line per arm with 95% CI bars, and the paired differences Shrinking − MCTS
//! with the break-even marked.

use super::*;
use sarbox_sim::clock::PLATFORMS;
use sarbox_sim::experiments::Results;
use sarbox_sim::experiments::frontier::{BreakEven, FRONTIER_METRICS, FrontierArm, FrontierRecord, FrontierSpec, break_even};
use sarbox_sim::metrics::stats::{Paired, Summary};

fn range_of(vals: impl Iterator<Item = (f64, f64)>, floor: Option<f64>, ceil: Option<f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (a, b) in vals {
        lo = lo.min(a);
        hi = hi.max(b);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-6);
    let (mut lo, mut hi) = (lo - pad, hi + pad);
    if let Some(f) = floor {
        lo = lo.max(f);
    }
    if let Some(c) = ceil {
        hi = hi.min(c);
    }
    (lo, hi)
}

/// The platform profiles within the axis: (name, cost of one reference search there).
fn platform_marks(spec: &FrontierSpec, x_max: f64) -> Vec<(&'static str, f64)> {
    PLATFORMS
        .iter()
        .map(|p| (p.name, p.per_call_s + p.per_iteration_s * f64::from(spec.reference_iterations)))
        .filter(|(_, x)| *x <= x_max)
        .collect()
}

fn ci_of(s: &Summary) -> (f64, f64) {
    s.ci95.map_or((s.mean, s.mean), |c| (c.lo, c.hi))
}

fn pci_of(p: &Paired) -> Option<(f64, f64, f64)> {
    let m = p.mean_diff?;
    Some(p.ci95.map_or((m, m, m), |c| (m, c.lo, c.hi)))
}

#[allow(clippy::too_many_arguments)]
fn draw_arm_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    spec: &FrontierSpec,
    records: &[FrontierRecord],
    metric: &str,
    x_max: f64,
    legend: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let m = FRONTIER_METRICS.iter().find(|m| m.name == metric).ok_or("unknown metric")?;
    let arms: Vec<FrontierArm> = spec.arms.clone();
    let curves: Vec<Vec<(f64, Summary)>> = arms.iter().map(|a| spec.arm_curve(records, &a.label(), metric)).collect();
    let unit = matches!(m.bounds, sarbox_sim::metrics::stats::Bounds::Unit);
    let (lo, hi) = range_of(curves.iter().flatten().map(|(_, s)| ci_of(s)), Some(0.0), if unit { Some(1.0) } else { None });
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{} (mean, 95% CI; worlds pooled)", m.label), font(17))
        .margin(14)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("planning cost per search (s of mission time)")
        .y_desc(m.label)
        .label_style(font(13))
        .axis_desc_style(font(14))
        .draw()?;
    for (k, (arm, curve)) in arms.iter().zip(&curves).enumerate() {
        let c = SERIES[k % SERIES.len()];
        let style = c.stroke_width(if arm.plan_while_flying { 2 } else { 3 });
        let pts: Vec<(f64, f64)> = if arm.searches() {
            curve.iter().map(|(x, s)| (*x, s.mean)).collect()
        } else {
            // No search: the same runs stand for every cost point — a flat line.
            curve.first().map(|(_, s)| vec![(0.0, s.mean), (x_max, s.mean)]).unwrap_or_default()
        };
        let label = arm.display();
        if arm.plan_while_flying {
            chart
                .draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        } else {
            chart
                .draw_series(LineSeries::new(pts.clone(), style))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        }
        if arm.searches() {
            for (x, s) in curve {
                let (a, b) = ci_of(s);
                chart.draw_series(std::iter::once(PathElement::new(vec![(*x, a), (*x, b)], c.stroke_width(1))))?;
                chart.draw_series(std::iter::once(Circle::new((*x, s.mean), 3, c.filled())))?;
            }
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .label_font(font(13))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(if metric == "completeness" { SeriesLabelPosition::LowerLeft } else { SeriesLabelPosition::UpperLeft })
            .draw()?;
    }
    Ok(())
}

fn draw_diff_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    spec: &FrontierSpec,
    records: &[FrontierRecord],
    metric: &str,
    x_max: f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let m = FRONTIER_METRICS.iter().find(|m| m.name == metric).ok_or("unknown metric")?;
    let pairs = spec.headline_pairs();
    let curves: Vec<Vec<(f64, Paired)>> = pairs.iter().map(|(a, b)| spec.paired_curve(records, a, b, metric)).collect();
    let (lo, hi) = range_of(
        curves.iter().flatten().filter_map(|(_, p)| pci_of(p).map(|(_, a, b)| (a, b))).chain(std::iter::once((0.0, 0.0))),
        None,
        None,
    );
    let better = match m.better {
        sarbox_sim::experiments::table::Better::Lower => "below 0: the first arm is faster",
        _ => "above 0: the first arm finds more",
    };
    let mut chart = ChartBuilder::on(area)
        .caption(format!("Δ {} (paired, 95% CI; {better})", m.label), font(17))
        .margin(14)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("planning cost per search (s of mission time)")
        .y_desc(format!("Δ {}", m.label))
        .label_style(font(13))
        .axis_desc_style(font(14))
        .draw()?;
    chart.draw_series(std::iter::once(PathElement::new(vec![(0.0, 0.0), (x_max, 0.0)], BLACK.stroke_width(1))))?;
    for (k, ((a, b), curve)) in pairs.iter().zip(&curves).enumerate() {
        let c = SERIES[(k + 3) % SERIES.len()];
        let band: Vec<(f64, f64, f64, f64)> = curve.iter().filter_map(|(x, p)| pci_of(p).map(|(m, lo, hi)| (*x, m, lo, hi))).collect();
        if band.len() >= 2 {
            let mut poly: Vec<(f64, f64)> = band.iter().map(|p| (p.0, p.3)).collect();
            poly.extend(band.iter().rev().map(|p| (p.0, p.2)));
            chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.15).filled())))?;
        }
        chart
            .draw_series(LineSeries::new(band.iter().map(|p| (p.0, p.1)), c.stroke_width(3)))?
            .label(format!("{a} − {b}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        if let BreakEven::At { cost_s, significant_from, .. } = break_even(curve, m.better) {
            chart.draw_series(DashedLineSeries::new(vec![(cost_s, lo), (cost_s, hi)], 6, 4, c.stroke_width(2)))?;
            let text = match significant_from {
                Some(_) => format!("break-even ≈ {cost_s:.2} s"),
                None => format!("crossing ≈ {cost_s:.2} s (never significant)"),
            };
            chart.draw_series(std::iter::once(Text::new(text, (cost_s, hi), font(13).color(&c))))?;
        }
    }
    // The platform profiles on the axis: where one reference search of each would sit.
    for (k, (name, x)) in platform_marks(spec, x_max).into_iter().enumerate() {
        chart.draw_series(DashedLineSeries::new(vec![(x, lo), (x, hi)], 2, 6, RGBColor(120, 120, 120).stroke_width(1)))?;
        let y = hi - (0.06 + 0.05 * k as f64) * (hi - lo);
        chart.draw_series(std::iter::once(Text::new(format!(" {name}"), (x, y), font(11).color(&RGBColor(90, 90, 90)))))?;
    }
    chart
        .configure_series_labels()
        .label_font(font(13))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    Ok(())
}

fn draw_frontier<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, result: &Results<FrontierSpec, FrontierRecord>) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let spec = &result.spec;
    let root = root.titled(
        &format!(
            "Latency frontier: {} world(s), {} seeds per world, arm and cost; the drone hovers while it plans (modelled clock)",
            spec.worlds.len(),
            spec.seeds.count
        ),
        font(20),
    )?;
    let x_max = spec.costs_s.last().copied().unwrap_or(1.0).max(1e-3) * 1.02;
    let areas = root.split_evenly((2, 2));
    draw_arm_panel(&areas[0], spec, &result.records, "latency_mean_s", x_max, true)?;
    draw_arm_panel(&areas[1], spec, &result.records, "completeness", x_max, false)?;
    draw_diff_panel(&areas[2], spec, &result.records, "latency_mean_s", x_max)?;
    draw_diff_panel(&areas[3], spec, &result.records, "completeness", x_max)?;
    Ok(())
}

/// The frontier figure: `base.png/.svg`.
pub fn frontier_figure(base: &Path, result: &Results<FrontierSpec, FrontierRecord>) -> Result<Vec<PathBuf>, PlotError> {
    if result.records.is_empty() {
        return Err(PlotError::Empty("the frontier has no runs"));
    }
    render_both!(base, (1500, 1100), draw_frontier(result))
}
