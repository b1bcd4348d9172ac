//! Figures of experiments: the sweep heatmap, grouped box plots of any metric (the 2D planner
//! comparison, the paper's COP figure) and the mean probability of success over time.

use super::*;
use sarbox_sim::experiments::Outcome;
use sarbox_sim::experiments::Results;
use sarbox_sim::experiments::grid2d::{METRICS_2D, SweepTable};
use sarbox_sim::experiments::mission3d::{Compare3dSpec, METRICS_3D, Run3dRecord, mean_success_curve};
use sarbox_sim::experiments::table::{ALL_GROUPS, Better, Comparable, MetricDef};
use sarbox_sim::metrics::stats::BoxStats;

// ------------------------------------------------------------------------------------------
// Sweep heatmap
// ------------------------------------------------------------------------------------------

fn draw_sweep<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, table: &SweepTable) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let keys = &table.cells;
    let (w, h) = root.dim_in_pixel();
    // Below the cells: one colour bar per column (its own scale), then the row legend.
    let (left, top, right, bottom) = (170_i32, 90_i32, w as i32 - 30, h as i32 - 100);
    let nc = table.beliefs.len().max(1) as i32;
    let nr = keys.len().max(1) as i32;
    let cw = (right - left) / nc;
    let ch = (bottom - top) / nr;
    root.draw(&Text::new(
        format!(
            "Decision epochs to find all targets (mean ± SE, {} seeds per cell; limit {})",
            table.table.rows.first().map_or(0, |r| r.runs),
            table.epoch_limit
        ),
        (w as i32 / 2, 25),
        centered(20),
    ))?;
    root.draw(&Text::new(
        "colour: mean epochs within the column (dark = fewer = better; the bar under a column is its scale); box = best",
        (w as i32 / 2, 52),
        centered(14),
    ))?;
    for (ci, b) in table.beliefs.iter().enumerate() {
        let col: Vec<f64> = keys.iter().filter_map(|(d, a)| table.epochs(*d, *a, *b)).map(|r| r.mean).collect();
        let lo = col.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = col.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let best = table.best(*b);
        let x0 = left + ci as i32 * cw;
        root.draw(&Text::new(b.label().to_string(), (x0 + cw / 2, top - 15), centered(16)))?;
        // The column's colour bar: the same map as the cells, from the column's lowest mean to its highest.
        if lo.is_finite() && hi.is_finite() {
            let (bx0, bx1, by) = (x0 + 20, x0 + cw - 20, bottom + 10);
            let steps = 60;
            for k in 0..steps {
                let xa = bx0 + (bx1 - bx0) * k / steps;
                let xb = bx0 + (bx1 - bx0) * (k + 1) / steps;
                let t = f64::from(k) / f64::from(steps - 1);
                root.draw(&Rectangle::new([(xa, by), (xb, by + 12)], viridis(0.15 + 0.8 * t).filled()))?;
            }
            root.draw(&Rectangle::new([(bx0, by), (bx1, by + 12)], BLACK.stroke_width(1)))?;
            root.draw(&Text::new(format!("{lo:.1}"), (bx0, by + 16), font(13).pos(Pos::new(HPos::Left, VPos::Top))))?;
            root.draw(&Text::new(format!("{hi:.1} epochs"), (bx1, by + 16), font(13).pos(Pos::new(HPos::Right, VPos::Top))))?;
        }
        for (ri, (d, a)) in keys.iter().enumerate() {
            let y0 = top + ri as i32 * ch;
            let Some(r) = table.epochs(*d, *a, *b) else { continue };
            let t = if hi > lo { (r.mean - lo) / (hi - lo) } else { 0.0 };
            let c = viridis(0.15 + 0.8 * t);
            root.draw(&Rectangle::new([(x0 + 2, y0 + 2), (x0 + cw - 2, y0 + ch - 2)], c.filled()))?;
            if best == Some((*d, *a)) {
                root.draw(&Rectangle::new([(x0 + 3, y0 + 3), (x0 + cw - 3, y0 + ch - 3)], BLACK.stroke_width(4)))?;
            }
            let txt_col = if t > 0.6 { BLACK } else { WHITE };
            root.draw(&Text::new(
                r.se.map_or_else(|| format!("{:.1} ± n/a", r.mean), |se| format!("{:.1} ± {se:.1}", r.mean)),
                (x0 + cw / 2, y0 + ch / 2),
                centered(16).color(&txt_col),
            ))?;
        }
    }
    for (ri, (d, a)) in keys.iter().enumerate() {
        let y = top + ri as i32 * ch + ch / 2;
        root.draw(&Text::new(format!("γ = {d}, α = {a}"), (left - 10, y), font(15).pos(Pos::new(HPos::Right, VPos::Center))))?;
    }
    root.draw(&Text::new("rows: discount γ and token weight α", (left, bottom + 62), font(14)))?;
    Ok(())
}

/// The sweep table as a heatmap: `base.png/.svg`.
pub fn sweep_figure(base: &Path, table: &SweepTable) -> Result<Vec<PathBuf>, PlotError> {
    if table.table.rows.is_empty() {
        return Err(PlotError::Empty("the sweep has no rows"));
    }
    let h = 190 + 60 * table.cells.len() as u32;
    render_both!(base, (1100, h.max(390)), draw_sweep(table))
}

// ------------------------------------------------------------------------------------------
// Grouped box plots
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
    /// The largest value the metric can take (1 for a proportion): the axis is labelled no
    /// further, a line marks it, and the space above holds the legend.
    pub upper: Option<f64>,
    /// A cap the values are clipped to (the 100-epoch limit), drawn as a dashed line with its label.
    pub cap: Option<(f64, String)>,
}

fn draw_boxes<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &BoxPanel, legend: bool) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let data_max = p.series.iter().flat_map(|s| s.1.iter().flatten()).cloned().filter(|x| x.is_finite()).fold(0.0_f64, f64::max);
    let top = p.upper.or(p.cap.as_ref().map(|c| c.0)).map_or(data_max, |u| u.max(data_max));
    // Headroom above the data (or the bound) for the legend.
    let ymax = if top > 0.0 { top * 1.3 } else { 1.0 };
    let label_max = p.upper.unwrap_or(f64::INFINITY);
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
        .y_label_formatter(&move |v| {
            if *v > label_max + 1e-9 {
                String::new() // a proportion's axis stops at 1
            } else if ymax <= 5.0 {
                format!("{v:.2}")
            } else {
                format!("{v:.0}")
            }
        })
        .draw()?;
    if let Some(u) = p.upper {
        chart.draw_series(std::iter::once(PathElement::new(vec![(-0.5, u), (ng as f64 - 0.5, u)], BLACK.mix(0.5).stroke_width(1))))?;
    }
    if let Some((c, label)) = &p.cap {
        // A dashed line: 20 dashes per group, each half of its step.
        let step = 1.0 / 20.0;
        let dashes: Vec<PathElement<(f64, f64)>> = (0..ng * 20)
            .map(|k| {
                let x0 = -0.5 + k as f64 * step;
                PathElement::new(vec![(x0, *c), (x0 + step / 2.0, *c)], RED.mix(0.7).stroke_width(2))
            })
            .collect();
        chart.draw_series(dashes)?;
        chart.draw_series(std::iter::once(Text::new(
            label.clone(),
            (ng as f64 - 0.5 - 0.02 * ng as f64, *c),
            font(13).color(&RED).pos(Pos::new(HPos::Right, VPos::Bottom)),
        )))?;
    }
    let ns = p.series.len().max(1) as f64;
    let slot = 0.8 / ns;
    let half = slot * 0.35;
    for (si, (name, per_group)) in p.series.iter().enumerate() {
        let c = SERIES[si % SERIES.len()];
        let mut elems: Vec<PathElement<(f64, f64)>> = Vec::new();
        let mut fills: Vec<Rectangle<(f64, f64)>> = Vec::new();
        for (g, xs) in per_group.iter().enumerate() {
            let Some(BoxStats { lo, q1, median: med, q3, hi }) = BoxStats::of(xs) else { continue };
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

/// One box panel of metric `m`: per group one box per arm, from the records.
pub fn metric_panel<R: Comparable>(records: &[R], m: &MetricDef<R>, groups: &[(String, String)], arms: &[String]) -> BoxPanel {
    let better = match m.better {
        Better::Higher => " (higher is better)",
        Better::Lower => " (lower is better)",
        Better::Neither => "",
    };
    BoxPanel {
        upper: matches!(m.bounds, sarbox_sim::metrics::stats::Bounds::Unit).then_some(1.0),
        cap: None,
        title: format!("{}{better}", m.label),
        y_label: m.label.to_string(),
        groups: groups.iter().map(|g| g.1.clone()).collect(),
        series: arms
            .iter()
            .map(|a| {
                let per_group = groups
                    .iter()
                    .map(|(g, _)| {
                        records
                            .iter()
                            .filter(|r| r.arm() == a && (g == ALL_GROUPS || r.group() == g))
                            .filter_map(|r| (m.value)(r))
                            .collect()
                    })
                    .collect();
                (arm_label(a), per_group)
            })
            .collect(),
    }
}

/// A planner's human-readable name for legends (arm labels that are not planners stay as they are).
fn arm_label(arm: &str) -> String {
    let (planner, rest) = arm.split_once(" · ").map_or((arm, None), |(p, r)| (p, Some(r)));
    let name = sarbox_planner::PlannerKind::from_name(planner).map_or_else(|| planner.to_string(), |p| p.label().to_string());
    match rest {
        Some(r) => format!("{name} · {r}"),
        None => name,
    }
}

fn metric<'a, R>(defs: &'a [MetricDef<R>], name: &str) -> Option<&'a MetricDef<R>> {
    defs.iter().find(|m| m.name == name)
}

/// The 2D planner comparison: box plots of decision epochs, steps and flight distance per
/// planner and belief: `base.png/.svg`.
pub fn compare2d_figure(
    base: &Path,
    r: &Results<sarbox_sim::experiments::grid2d::Compare2dSpec, sarbox_sim::experiments::grid2d::Run2dRecord>,
) -> Result<Vec<PathBuf>, PlotError> {
    if r.records.is_empty() {
        return Err(PlotError::Empty("the comparison has no runs"));
    }
    let groups: Vec<(String, String)> = r.spec.beliefs.iter().map(|b| (b.label().to_string(), b.label().to_string())).collect();
    let arms: Vec<String> = r.spec.planners.iter().map(|p| p.name().to_string()).collect();
    let limit = r.spec.scenario.epoch_limit;
    let panels: Vec<BoxPanel> = ["epochs", "steps", "distance_m"]
        .iter()
        .filter_map(|n| metric(&METRICS_2D, n))
        .map(|m| {
            let mut p = metric_panel(&r.records, m, &groups, &arms);
            if m.name == "epochs" {
                p.upper = Some(f64::from(limit));
                p.cap = Some((f64::from(limit), format!("limit: {limit} epochs (runs that hit it count as {limit})")));
            }
            p
        })
        .collect();
    box_figure(base, &format!("2D planner comparison ({} runs)", r.records.len()), &panels)
}

// ------------------------------------------------------------------------------------------
// 3D comparison: the paper's COP figure and probability of success over time
// ------------------------------------------------------------------------------------------

/// The COP metrics of the paper's figure.
const COP_METRICS: [&str; 3] = ["completeness", "accuracy", "latency_mean_s"];

fn cop_panels(r: &Results<Compare3dSpec, Run3dRecord>, groups: &[(String, String)]) -> Vec<BoxPanel> {
    let arms = r.spec.arm_labels();
    COP_METRICS.iter().filter_map(|n| metric(&METRICS_3D, n)).map(|m| metric_panel(&r.records, m, groups, &arms)).collect()
}

fn draw_success_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    result: &Results<Compare3dSpec, Run3dRecord>,
    cols: usize,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root =
        root.titled(&format!("Mean probability of success over time ({} seeds per planner and world)", result.spec.seeds.count), font(20))?;
    let n = result.spec.worlds.len().max(1);
    let rows = n.div_ceil(cols);
    // The legend gets its own strip above the panels, so it can never cover a curve.
    let (strip, panels) = root.split_vertically(40);
    let arms: Vec<(String, RGBColor)> = result
        .spec
        .planners
        .iter()
        .flat_map(|&p| result.spec.perceptions.iter().map(move |&q| (p, q)))
        .enumerate()
        .map(|(si, (p, q))| {
            let name = if result.spec.perceptions.len() > 1 { format!("{} · {}", p.label(), q.name()) } else { p.label().to_string() };
            (name, SERIES[si % SERIES.len()])
        })
        .collect();
    let slot = (strip.dim_in_pixel().0 as i32 - 40) / arms.len().max(1) as i32;
    for (k, (name, c)) in arms.iter().enumerate() {
        let x = 20 + k as i32 * slot + slot / 4;
        strip.draw(&PathElement::new(vec![(x, 20), (x + 30, 20)], c.stroke_width(3)))?;
        strip.draw(&Text::new(name.clone(), (x + 38, 20), font(15).pos(Pos::new(HPos::Left, VPos::Center))))?;
    }
    let areas = panels.split_evenly((rows, cols));
    for ((label, world), area) in result.spec.worlds.iter().zip(areas.iter()) {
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
        let pairs = result.spec.planners.iter().flat_map(|&p| result.spec.perceptions.iter().map(move |&q| (p, q)));
        for (si, (p, q)) in pairs.enumerate() {
            let c = arms[si].1;
            let arm = result.spec.arm_label(p, q);
            let runs: Vec<&Run3dRecord> = result.records.iter().filter(|r| r.arm == arm && r.world == *label).collect();
            let curve = mean_success_curve(&runs, tmax);
            if curve.is_empty() {
                continue;
            }
            chart.draw_series(LineSeries::new(curve.into_iter().map(|(t, v)| (t, v.clamp(0.0, 1.0))), c.stroke_width(3)))?;
        }
    }
    Ok(())
}

/// Mean probability of success over time per planner, one panel per world: `base.png/.svg`.
/// Needs the per-run curves (`keep_curves`).
pub fn success3d_figure(base: &Path, result: &Results<Compare3dSpec, Run3dRecord>) -> Result<Vec<PathBuf>, PlotError> {
    if !result.records.iter().any(|r| r.curves.is_some()) {
        return Err(PlotError::Empty("the comparison kept no curves (keep_curves is off)"));
    }
    let n = result.spec.worlds.len().max(1);
    let cols = n.min(2);
    let rows = n.div_ceil(cols) as u32;
    render_both!(base, ((700 * cols as u32).max(1000), 120 + 470 * rows), draw_success_panels(result, cols))
}

/// The figures of a 3D comparison into `dir`: `cop` (the paper's COP box plots, pooled over
/// worlds), `cop_by_world` (per world, with more than one world) and `success` (mean
/// probability of success over time, when the runs kept curves). Returns the files written.
pub fn compare3d_figures(dir: &Path, result: &Results<Compare3dSpec, Run3dRecord>) -> Result<Vec<PathBuf>, PlotError> {
    if result.records.is_empty() {
        return Err(PlotError::Empty("the comparison has no runs"));
    }
    let worlds: Vec<&str> =
        result.spec.worlds.iter().map(|(l, _)| l.as_str()).filter(|l| result.records.iter().any(|r| r.world == *l)).collect();
    let per = |w: &str| {
        result
            .spec
            .arm_labels()
            .iter()
            .map(|a| result.records.iter().filter(|r| r.arm == *a && (w == ALL_GROUPS || r.world == w)).count())
            .max()
            .unwrap_or(0)
    };
    let pooled = if worlds.len() > 1 {
        (ALL_GROUPS.to_string(), format!("{} worlds pooled ({} runs per planner)", worlds.len(), per(ALL_GROUPS)))
    } else {
        let w = worlds.first().copied().unwrap_or(ALL_GROUPS);
        (w.to_string(), format!("{w} ({} runs per planner)", per(w)))
    };
    let title = format!(
        "3D closed-loop comparison: COP metrics per planner ({} seeds; latency counts a never-reported target at the time limit)",
        result.spec.seeds.count
    );
    let mut out = box_figure(&dir.join("cop"), &title, &cop_panels(result, &[pooled]))?;
    if worlds.len() > 1 {
        let groups: Vec<(String, String)> = worlds.iter().map(|w| (w.to_string(), w.to_string())).collect();
        let panels = cop_panels(result, &groups);
        let w = (110 * groups.len() as u32 * result.spec.arm_labels().len().max(1) as u32 + 200).clamp(1000, 3000);
        let h = 60 + 450 * panels.len() as u32;
        out.extend(render_both!(&dir.join("cop_by_world"), (w, h), draw_box_rows(&format!("{title}, per world"), &panels))?);
    }
    if result.records.iter().any(|r| r.curves.is_some()) {
        out.extend(success3d_figure(&dir.join("success"), result)?);
    }
    Ok(out)
}

/// Every figure of an experiment into `dir`; returns the files written.
pub fn experiment_figures(dir: &Path, outcome: &Outcome) -> Result<Vec<PathBuf>, PlotError> {
    match outcome {
        Outcome::Sweep(r) => sweep_figure(&dir.join("sweep"), &r.spec.table(&r.records)),
        Outcome::Compare2d(r) => compare2d_figure(&dir.join("compare"), r),
        Outcome::Compare3d(r) => compare3d_figures(dir, r),
        Outcome::Frontier(r) => super::frontier_figure(&dir.join("frontier"), r),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A proportion's axis stops at 1 (the bound is drawn, labels end there) and
    /// the 2D epochs panel marks the epoch cap; unbounded metrics keep a free axis.
    #[test]
    fn proportions_are_bounded_at_one_and_times_are_not() {
        let groups = vec![("g".to_string(), "g".to_string())];
        let arms = vec!["shrinking".to_string()];
        let m = |name: &str| METRICS_3D.iter().find(|m| m.name == name).unwrap();
        let p = metric_panel::<Run3dRecord>(&[], m("completeness"), &groups, &arms);
        assert_eq!(p.upper, Some(1.0));
        assert_eq!(p.series[0].0, "Shrinking POMCP", "legends use the planners' names");
        assert_eq!(metric_panel::<Run3dRecord>(&[], m("latency_mean_s"), &groups, &arms).upper, None);
    }
}
