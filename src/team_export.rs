//! A team mission's files: one `.plan` per drone (`path-1.plan`, `path-2.plan`, ...) and one
//! GeoJSON with every drone's path (each feature tagged with its `drone`, counted from 1).

use crate::export::{ExportError, Format, MissionEnd, PathSource, export_text};
use sarbox_sim::mission::TeamReport;
use sarbox_sim::world::World;
use serde_json::{Value, json};

/// The `(file name, text)` of every team export of `report` in `world` (which needs a
/// `map.origin`): `path-K.plan` per drone and `paths.geojson`.
pub fn team_exports(world: &World, report: &TeamReport) -> Result<Vec<(String, String)>, ExportError> {
    let mut out = Vec::new();
    let mut features = Vec::new();
    let mut head = None;
    for (k, m) in report.members.iter().enumerate() {
        let n = k + 1;
        out.push((format!("path-{n}.plan"), export_text(world, m, Format::Plan, PathSource::Flown, MissionEnd::default())?));
        let text = export_text(world, m, Format::GeoJson, PathSource::Flown, MissionEnd::default())?;
        let mut v: Value = serde_json::from_str(&text).unwrap_or(Value::Null);
        if let Some(fs) = v.get_mut("features").and_then(Value::as_array_mut) {
            for mut f in fs.drain(..) {
                if let Some(p) = f.get_mut("properties").and_then(Value::as_object_mut) {
                    p.insert("drone".into(), json!(n));
                }
                features.push(f);
            }
        }
        head.get_or_insert(v);
    }
    let mut all = head.unwrap_or_else(|| json!({ "type": "FeatureCollection" }));
    all["features"] = Value::Array(features);
    all["drones"] = json!(report.members.len());
    out.push(("paths.geojson".into(), serde_json::to_string_pretty(&all).unwrap_or_default() + "\n"));
    Ok(out)
}

/// A few lines saying how the team did: the team COP, each drone's distance and planning time,
/// the separation breaches and the duplicated coverage.
pub fn team_summary(report: &TeamReport) -> String {
    let o = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |x| format!("{x:.p$}"));
    let mut s = format!(
        "world:       {}\nteam:        {} drones, {}\nseed:        {}\nend:         {:?} at {:.1} s\nCOP:         completeness {}, accuracy {}, latency {} s, all found by {} s\n",
        report.world,
        report.drones,
        report.planner,
        report.seed,
        report.end,
        report.duration_s,
        o(report.cop.completeness, 2),
        o(report.cop.accuracy, 2),
        o(report.cop.latency_mean_s, 1),
        o(report.cop.time_to_find_all_s, 0),
    );
    for (k, m) in report.members.iter().enumerate() {
        s += &format!(
            "drone {}:     {:.0} m flown, {} epochs, planning {:.3} s, {} violation(s)\n",
            k + 1,
            m.distance_m,
            m.epochs.len(),
            m.planner_time_s(),
            m.violations.len()
        );
    }
    s += &format!(
        "separation:  {} m, {} breach(es)\ncoverage:    {} cells seen, {:.0}% of them by more than one drone\n",
        report.separation_m,
        report.separation_breaches.len(),
        report.seen_cells,
        100.0 * report.duplicated_coverage
    );
    s
}
