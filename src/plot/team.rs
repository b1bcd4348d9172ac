//! The K-scaling figure of a team comparison (`sarbox compare --sim 3d --drones 1,2,4`): COP
//! latency and completeness against the team size K, one line per team planner with the 95%
//! CI of the mean at every K, one column per world.

use super::*;
use sarbox_sim::experiments::team::TeamRecord;
use sarbox_sim::metrics::stats::{Bounds, Summary};

/// A metric of the figure: label, value of a record, bounds.
type KMetric = (&'static str, fn(&TeamRecord) -> Option<f64>, Bounds);

const K_METRICS: [KMetric; 2] =
    [("COP latency (s)", |r| r.latency_s, Bounds::NonNegative), ("COP completeness", |r| r.completeness, Bounds::Unit)];

/// Values in first-seen order.
fn distinct<T: PartialEq + Clone>(it: impl Iterator<Item = T>) -> Vec<T> {
    let mut v = Vec::new();
    for x in it {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

/// The summary of `metric` over the seeds of every K of (`world`, `planner`), K ascending.
pub fn k_curve(
    records: &[TeamRecord],
    world: &str,
    planner: &str,
    metric: fn(&TeamRecord) -> Option<f64>,
    bounds: Bounds,
) -> Vec<(usize, Summary)> {
    let mut ks = distinct(records.iter().map(|r| r.drones));
    ks.sort_unstable();
    ks.into_iter()
        .filter_map(|k| {
            let v: Vec<Option<f64>> =
                records.iter().filter(|r| r.world == world && r.planner == planner && r.drones == k).map(metric).collect();
            Summary::of_options(&v, bounds).map(|s| (k, s))
        })
        .collect()
}

fn draw_k_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    records: &[TeamRecord],
    world: &str,
    m: &KMetric,
    legend: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let planners = distinct(records.iter().filter(|r| r.world == world).map(|r| r.planner.clone()));
    let curves: Vec<Vec<(usize, Summary)>> = planners.iter().map(|p| k_curve(records, world, p, m.1, m.2)).collect();
    let kmax = curves.iter().flatten().map(|(k, _)| *k).max().unwrap_or(1) as f64;
    let ci = |s: &Summary| s.ci95.map_or((s.mean, s.mean), |c| (c.lo, c.hi));
    let (mut lo, mut hi) =
        curves.iter().flatten().map(|(_, s)| ci(s)).fold((f64::INFINITY, f64::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)));
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.1).max(0.02);
    let (lo, hi) = match m.2 {
        Bounds::Unit => ((lo - pad).max(0.0), (hi + pad).min(1.02)),
        _ => ((lo - pad).max(0.0), hi + pad),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{world}: {}", m.0), font(17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(56)
        .build_cartesian_2d(0.5..kmax + 0.5, lo..hi)?;
    let ks = distinct(records.iter().map(|r| r.drones));
    let xfmt = |v: &f64| {
        let k = v.round();
        if (v - k).abs() < 1e-6 && ks.contains(&(k as usize)) { format!("{k}") } else { String::new() }
    };
    chart
        .configure_mesh()
        .x_labels((kmax as usize * 2 + 1).min(40))
        .x_label_formatter(&xfmt)
        .x_desc("drones K")
        .y_desc(m.0)
        .label_style(font(13))
        .axis_desc_style(font(14))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    // Planners side by side at each K, so their intervals do not hide each other.
    let spread = 0.05 * kmax.max(2.0) / 2.0;
    for (p, (name, curve)) in planners.iter().zip(&curves).enumerate() {
        let c = SERIES[p % SERIES.len()];
        let dx = (p as f64 - (planners.len() as f64 - 1.0) / 2.0) * spread;
        let pts: Vec<(f64, f64)> = curve.iter().map(|(k, s)| (*k as f64 + dx, s.mean)).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(3)))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        for ((_, s), &(x, y)) in curve.iter().zip(&pts) {
            let (a, b) = ci(s);
            // The interval as a bar with a cap at each end.
            let cap = |v: f64| vec![(x - spread * 0.4, v), (x + spread * 0.4, v)];
            let bar = [vec![(x, a), (x, b)], cap(a), cap(b)];
            chart.draw_series(bar.into_iter().map(|l| PathElement::new(l, c.stroke_width(2))))?;
            chart.draw_series(std::iter::once(Circle::new((x, y), 4, c.filled())))?;
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .label_font(font(13))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(if matches!(m.2, Bounds::Unit) { SeriesLabelPosition::LowerRight } else { SeriesLabelPosition::UpperRight })
            .draw()?;
    }
    Ok(())
}

fn draw_k_scaling<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, records: &[TeamRecord]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let worlds = distinct(records.iter().map(|r| r.world.clone()));
    let seeds = distinct(records.iter().map(|r| r.seed)).len();
    let title = format!("Against team size K (mean, 95% CI; {seeds} paired seeds)");
    let (top, body) = root.split_vertically(40);
    top.draw(&Text::new(title, (root.dim_in_pixel().0 as i32 / 2, 20), centered(19)))?;
    let rows = body.split_evenly((K_METRICS.len(), worlds.len()));
    for (r, m) in K_METRICS.iter().enumerate() {
        for (w, world) in worlds.iter().enumerate() {
            draw_k_panel(&rows[r * worlds.len() + w], records, world, m, r == 0 && w == 0)?;
        }
    }
    Ok(())
}

/// Draws the K-scaling figure of a team comparison's records into `base.png` and `base.svg`.
pub fn k_scaling_figure(base: &Path, records: &[TeamRecord]) -> Result<Vec<PathBuf>, PlotError> {
    if records.is_empty() {
        return Err(PlotError::Empty("a team comparison without records"));
    }
    let worlds = distinct(records.iter().map(|r| r.world.clone())).len() as u32;
    render_both!(base, ((40 + 430 * worlds).max(520), 760), draw_k_scaling(records))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(world: &str, planner: &str, drones: usize, seed: u64, latency: f64) -> TeamRecord {
        TeamRecord {
            world: world.into(),
            planner: planner.into(),
            drones,
            seed_index: seed as u32,
            seed,
            completeness: Some(1.0),
            accuracy: Some(1.0),
            latency_s: Some(latency),
            time_to_find_all_s: None,
            duration_s: 100.0,
            violations: 0,
            separation_breaches: 0,
            duplicated_coverage: 0.0,
            distance_per_drone_m: vec![0.0; drones],
            planning_s_per_drone: vec![0.0; drones],
            fingerprint: 0,
        }
    }

    #[test]
    fn the_curve_summarises_each_k_over_its_seeds_in_k_order() {
        let mut r = Vec::new();
        for (k, base) in [(4, 10.0), (1, 40.0), (2, 20.0)] {
            for s in 0..3 {
                r.push(rec("small", "coordinated", k, s, base + s as f64));
                r.push(rec("small", "independent", k, s, 2.0 * base));
            }
        }
        let c = k_curve(&r, "small", "coordinated", |r| r.latency_s, Bounds::NonNegative);
        assert_eq!(c.iter().map(|(k, _)| *k).collect::<Vec<_>>(), vec![1, 2, 4]);
        assert_eq!(c.iter().map(|(_, s)| s.mean).collect::<Vec<_>>(), vec![41.0, 21.0, 11.0]);
        assert!(c.iter().all(|(_, s)| s.n == 3 && s.ci95.is_some()));
        let tmp = tempfile::tempdir().unwrap();
        let files = k_scaling_figure(&tmp.path().join("k_scaling"), &r).unwrap();
        assert!(files.iter().all(|f| std::fs::metadata(f).unwrap().len() > 1000));
        assert!(matches!(k_scaling_figure(&tmp.path().join("none"), &[]), Err(PlotError::Empty(_))));
    }
}
