//! The latency-frontier figure: COP latency and completeness against the planning cost per
//! search, one line per arm with 95% CI bars, and the paired differences Shrinking − MCTS
//! with the break-even marked. On the anytime axis (budget per decision, log scale) one figure
//! per platform, whose fourth panel is every named platform's iterations per budget.

use super::*;
use sarbox_sim::clock::PLATFORMS;
use sarbox_sim::experiments::Results;
use sarbox_sim::experiments::anytime::{budget_for_iterations, iterations_in_budget};
use sarbox_sim::experiments::frontier::{
    BreakEven, FRONTIER_METRICS, FrontierArm, FrontierRecord, FrontierSeries, FrontierSpec, break_even,
};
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

/// The figure's x axis: seconds, linear (cost axis) or log10 (anytime axis); `lo..hi` in
/// plot coordinates.
struct XAxis {
    lo: f64,
    hi: f64,
    log: bool,
    desc: &'static str,
}

impl XAxis {
    /// The axis of a series: the cost axis from 0, the anytime axis log-scaled around its budgets.
    fn of(spec: &FrontierSpec, series: &FrontierSeries) -> Self {
        let xs = spec.xs(series);
        let last = xs.last().copied().unwrap_or(1.0).max(1e-3);
        if series.platform.is_some() {
            let first = xs.first().copied().unwrap_or(last).max(1e-6);
            Self { lo: first.log10() - 0.15, hi: last.log10() + 0.15, log: true, desc: "search budget per decision (s, log scale)" }
        } else {
            Self { lo: 0.0, hi: last * 1.02, log: false, desc: "planning cost per search (s of mission time)" }
        }
    }
    /// Seconds to plot coordinates.
    fn at(&self, x: f64) -> f64 {
        if self.log { x.max(1e-12).log10() } else { x }
    }
    /// Plot coordinates to a tick label.
    fn label(&self, v: f64) -> String {
        if self.log { significant(10f64.powf(v)) } else { format!("{v}") }
    }
}

/// `x` to two significant digits (log-axis ticks fall between round numbers: 0.16, 0.25, 2.5).
fn significant(x: f64) -> String {
    if !(x.is_finite() && x > 0.0) {
        return format!("{x}");
    }
    let digits = (1.0 - x.log10().floor()).max(0.0) as usize;
    let rounded = format!("{x:.digits$}").parse::<f64>().unwrap_or(x);
    if digits == 0 {
        let scale = 10f64.powf(x.log10().floor() - 1.0);
        format!("{:.0}", (x / scale).round() * scale)
    } else {
        format!("{rounded:.digits$}")
    }
}

/// The platform marks on the cost axis: (name, cost of one reference search there); on the
/// anytime axis: where the reference search fits in the budget on the flown platform.
fn platform_marks(spec: &FrontierSpec, series: &FrontierSeries, x: &XAxis) -> Vec<(String, f64)> {
    let it = spec.reference_iterations;
    let marks: Vec<(String, f64)> = match &series.platform {
        Some(p) => budget_for_iterations(p, it).map(|b| (format!("{it} iterations on {p}"), b)).into_iter().collect(),
        None => PLATFORMS.iter().map(|p| (p.name.to_string(), p.per_call_s + p.per_iteration_s * f64::from(it))).collect(),
    };
    marks.into_iter().filter(|(_, b)| (x.lo..=x.hi).contains(&x.at(*b))).collect()
}

fn ci_of(s: &Summary) -> (f64, f64) {
    s.ci95.map_or((s.mean, s.mean), |c| (c.lo, c.hi))
}

fn pci_of(p: &Paired) -> Option<(f64, f64, f64)> {
    let m = p.mean_diff?;
    Some(p.ci95.map_or((m, m, m), |c| (m, c.lo, c.hi)))
}

fn draw_arm_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    spec: &FrontierSpec,
    records: &[FrontierRecord],
    metric: &str,
    series: &FrontierSeries,
    legend: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let m = FRONTIER_METRICS.iter().find(|m| m.name == metric).ok_or("unknown metric")?;
    let x = XAxis::of(spec, series);
    let arms: Vec<FrontierArm> = spec.arms.clone();
    let curves: Vec<Vec<(f64, Summary)>> = arms.iter().map(|a| spec.arm_curve(records, &a.label(), metric, series)).collect();
    let unit = matches!(m.bounds, sarbox_sim::metrics::stats::Bounds::Unit);
    let (lo, hi) = range_of(curves.iter().flatten().map(|(_, s)| ci_of(s)), Some(0.0), if unit { Some(1.0) } else { None });
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{} (mean, 95% CI; worlds pooled)", m.label), font(17))
        .margin(14)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x.lo..x.hi, lo..hi)?;
    let xfmt = |v: &f64| x.label(*v);
    chart
        .configure_mesh()
        .x_desc(x.desc)
        .x_label_formatter(&xfmt)
        .y_desc(m.label)
        .label_style(font(13))
        .axis_desc_style(font(14))
        .draw()?;
    for (k, (arm, curve)) in arms.iter().zip(&curves).enumerate() {
        let c = SERIES[k % SERIES.len()];
        let style = c.stroke_width(if arm.plan_while_flying { 2 } else { 3 });
        let pts: Vec<(f64, f64)> = if arm.searches() {
            curve.iter().map(|(c, s)| (x.at(*c), s.mean)).collect()
        } else {
            // No search: the same runs stand for every point — a flat line.
            curve.first().map(|(_, s)| vec![(x.lo, s.mean), (x.hi, s.mean)]).unwrap_or_default()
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
            for (cx, s) in curve {
                let (a, b) = ci_of(s);
                let px = x.at(*cx);
                chart.draw_series(std::iter::once(PathElement::new(vec![(px, a), (px, b)], c.stroke_width(1))))?;
                chart.draw_series(std::iter::once(Circle::new((px, s.mean), 3, c.filled())))?;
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
    series: &FrontierSeries,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let m = FRONTIER_METRICS.iter().find(|m| m.name == metric).ok_or("unknown metric")?;
    let x = XAxis::of(spec, series);
    let unit = if series.platform.is_some() { "s per decision" } else { "s" };
    let pairs = spec.headline_pairs();
    let curves: Vec<Vec<(f64, Paired)>> = pairs.iter().map(|(a, b)| spec.paired_curve(records, a, b, metric, series)).collect();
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
        .build_cartesian_2d(x.lo..x.hi, lo..hi)?;
    let xfmt = |v: &f64| x.label(*v);
    chart
        .configure_mesh()
        .x_desc(x.desc)
        .x_label_formatter(&xfmt)
        .y_desc(format!("Δ {}", m.label))
        .label_style(font(13))
        .axis_desc_style(font(14))
        .draw()?;
    chart.draw_series(std::iter::once(PathElement::new(vec![(x.lo, 0.0), (x.hi, 0.0)], BLACK.stroke_width(1))))?;
    for (k, ((a, b), curve)) in pairs.iter().zip(&curves).enumerate() {
        let c = SERIES[(k + 3) % SERIES.len()];
        let band: Vec<(f64, f64, f64, f64)> =
            curve.iter().filter_map(|(c, p)| pci_of(p).map(|(m, lo, hi)| (x.at(*c), m, lo, hi))).collect();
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
            // The crossing is interpolated in seconds; on a log axis it is drawn where it falls.
            let px = x.at(cost_s);
            chart.draw_series(DashedLineSeries::new(vec![(px, lo), (px, hi)], 6, 4, c.stroke_width(2)))?;
            let text = match significant_from {
                Some(_) => format!("break-even ≈ {cost_s:.2} {unit}"),
                None => format!("crossing ≈ {cost_s:.2} {unit} (never significant)"),
            };
            chart.draw_series(std::iter::once(Text::new(text, (px, hi), font(13).color(&c))))?;
        }
    }
    // The platform profiles on the axis: where one reference search of each would sit.
    for (k, (name, b)) in platform_marks(spec, series, &x).into_iter().enumerate() {
        let px = x.at(b);
        chart.draw_series(DashedLineSeries::new(vec![(px, lo), (px, hi)], 2, 6, RGBColor(120, 120, 120).stroke_width(1)))?;
        let y = hi - (0.06 + 0.05 * k as f64) * (hi - lo);
        chart.draw_series(std::iter::once(Text::new(format!(" {name}"), (px, y), font(11).color(&RGBColor(90, 90, 90)))))?;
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

/// Every named platform's search iterations per decision against the budget (log-log), the
/// flown platform's budgets marked, and the reference search (the paper's 3000) as a line.
fn draw_iterations_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, spec: &FrontierSpec, series: &FrontierSeries) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let x = XAxis::of(spec, series);
    let steps = 60;
    let curve = |name: &str| -> Vec<(f64, f64)> {
        (0..=steps)
            .filter_map(|i| {
                let v = x.lo + (x.hi - x.lo) * f64::from(i) / f64::from(steps);
                iterations_in_budget(name, 10f64.powf(v)).ok().map(|n| (v, f64::from(n).log10()))
            })
            .collect()
    };
    let curves: Vec<(&str, Vec<(f64, f64)>)> = PLATFORMS.iter().map(|p| (p.name, curve(p.name))).collect();
    let reference = f64::from(spec.reference_iterations).log10();
    let (lo, hi) = range_of(
        curves.iter().flat_map(|(_, c)| c.iter().map(|p| (p.1, p.1))).chain(std::iter::once((reference, reference))),
        Some(0.0),
        None,
    );
    let mut chart = ChartBuilder::on(area)
        .caption("Search iterations per decision on each platform (log-log)", font(17))
        .margin(14)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x.lo..x.hi, lo..hi)?;
    let xfmt = |v: &f64| x.label(*v);
    let yfmt = |v: &f64| significant(10f64.powf(*v));
    chart
        .configure_mesh()
        .x_desc(x.desc)
        .x_label_formatter(&xfmt)
        .y_desc("iterations per decision")
        .y_label_formatter(&yfmt)
        .label_style(font(13))
        .axis_desc_style(font(14))
        .draw()?;
    let grey = RGBColor(90, 90, 90);
    chart.draw_series(DashedLineSeries::new(vec![(x.lo, reference), (x.hi, reference)], 6, 4, grey.stroke_width(1)))?;
    let label_at = x.hi - 0.3 * (x.hi - x.lo);
    chart.draw_series(std::iter::once(Text::new(
        format!("{} iterations", spec.reference_iterations),
        (label_at, reference),
        font(12).color(&grey),
    )))?;
    for (k, (name, c)) in curves.iter().enumerate() {
        let col = SERIES[(k + 3) % SERIES.len()];
        let flown = series.platform.as_deref() == Some(*name);
        chart
            .draw_series(LineSeries::new(c.clone(), col.stroke_width(if flown { 3 } else { 2 })))?
            .label(if flown { format!("{name} (flown)") } else { name.to_string() })
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(3)));
        // Where the reference search fits on this platform.
        if let Some(b) = budget_for_iterations(name, spec.reference_iterations) {
            let px = x.at(b);
            if (x.lo..=x.hi).contains(&px) {
                chart.draw_series(std::iter::once(Circle::new((px, reference), 5, col.filled())))?;
            }
        }
        if flown {
            for b in spec.xs(series) {
                if let Ok(n) = iterations_in_budget(name, b) {
                    chart.draw_series(std::iter::once(Cross::new((x.at(b), f64::from(n).log10()), 6, col.stroke_width(2))))?;
                }
            }
        }
    }
    chart
        .configure_series_labels()
        .label_font(font(13))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    Ok(())
}

fn draw_frontier<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    result: &Results<FrontierSpec, FrontierRecord>,
    series: &FrontierSeries,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let spec = &result.spec;
    let title = match &series.platform {
        Some(p) => format!(
            "Anytime frontier on {p}: {} world(s), {} seeds per world, arm and budget; the drone hovers while it plans",
            spec.worlds.len(),
            spec.seeds.count
        ),
        None => format!(
            "Latency frontier: {} world(s), {} seeds per world, arm and cost; the drone hovers while it plans (modelled clock)",
            spec.worlds.len(),
            spec.seeds.count
        ),
    };
    let root = root.titled(&title, font(20))?;
    let areas = root.split_evenly((2, 2));
    draw_arm_panel(&areas[0], spec, &result.records, "latency_mean_s", series, true)?;
    draw_arm_panel(&areas[1], spec, &result.records, "completeness", series, false)?;
    draw_diff_panel(&areas[2], spec, &result.records, "latency_mean_s", series)?;
    if series.platform.is_some() {
        draw_iterations_panel(&areas[3], spec, series)?;
    } else {
        draw_diff_panel(&areas[3], spec, &result.records, "completeness", series)?;
    }
    Ok(())
}

/// The frontier figure: `base.png/.svg`; on the anytime axis with several platforms one
/// figure per platform, `base-<platform>.png/.svg`.
pub fn frontier_figure(base: &Path, result: &Results<FrontierSpec, FrontierRecord>) -> Result<Vec<PathBuf>, PlotError> {
    if result.records.is_empty() {
        return Err(PlotError::Empty("the frontier has no runs"));
    }
    let all = result.spec.series();
    let mut out = Vec::new();
    for series in &all {
        let path = match &series.platform {
            Some(p) if all.len() > 1 => {
                let name = base.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
                base.with_file_name(format!("{name}-{p}"))
            }
            _ => base.to_path_buf(),
        };
        out.extend(render_both!(&path, (1500, 1100), draw_frontier(result, series))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn log_ticks_read_to_two_significant_digits() {
        assert_eq!(significant(0.158_489), "0.16");
        assert_eq!(significant(2.511_886), "2.5");
        assert_eq!(significant(0.05), "0.050");
        assert_eq!(significant(316_227.8), "320000");
        assert_eq!(significant(31.62), "32");
    }
}
