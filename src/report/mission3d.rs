//! The 3D comparison's report: its heading (what was flown, and a warning when the planning
//! clock was measured), the comparison table, and with two or more perception models the
//! planner × perception decomposition.

use super::cells::{arm_display, fmt_paired, fmt_summary};
use sarbox_sim::experiments::Results;
use sarbox_sim::experiments::mission3d::{Compare3dSpec, PerceptionDecomposition, Run3dRecord};
use sarbox_sim::world::PerceptionProfile;
use std::fmt::Write as _;

/// `summary.md` of a 3D comparison: the heading, the table per world (and pooled), then the
/// planner × perception decomposition when the spec compares perception models.
pub fn markdown(r: &Results<Compare3dSpec, Run3dRecord>) -> String {
    let mut note = String::new();
    if r.spec.perceptions != [PerceptionProfile::World] {
        let names: Vec<&str> = r.spec.perceptions.iter().map(|p| p.name()).collect();
        note.push_str(&format!(" Perception: {}.", names.join(", ")));
    }
    if r.records.iter().any(|x| !x.deterministic) {
        note.push_str(" **Measured planning clock: these runs depend on the machine and will not repeat exactly.**");
    }
    let perception = r.spec.perception_decomposition(&r.records).map_or_else(String::new, |d| perception_markdown(&d));
    format!(
        "3D closed-loop comparison (sarbox {}, {} seed(s) per planner and group, seed {}..); latency counts a never-reported target at the time limit.{note}\n\n{}{perception}",
        r.version,
        r.spec.seeds.count,
        r.spec.seeds.base,
        super::table::markdown(&r.spec.table(&r.records), "Planner"),
    )
}

/// The planner × perception decomposition (worlds pooled, pairs = same world and seed): per
/// metric every planner's mean under each perception and the perception effect, the planner
/// effect under each perception, and the paper's comparison split into its planner part.
pub fn perception_markdown(d: &PerceptionDecomposition) -> String {
    let [pa, pb] = d.perceptions;
    let mut s = String::new();
    let _ = writeln!(s, "### Planner × perception (worlds pooled; pairs = same world and seed)\n");
    for m in &d.metrics {
        let _ = writeln!(s, "**{}**\n", m.label);
        let _ = writeln!(s, "| planner | {a} | {b} | Δ perception ({a} − {b}) |\n|---|---:|---:|---:|", a = pa.name(), b = pb.name());
        for p in &m.planners {
            let cell = |k: usize| fmt_summary(p.under[k].summary.as_ref(), m.precision, p.under[k].runs);
            let _ =
                writeln!(s, "| {} | {} | {} | {} |", p.planner.label(), cell(0), cell(1), fmt_paired(&p.perception_effect, m.precision));
        }
        for e in &m.effects {
            let _ = writeln!(
                s,
                "| Δ planner ({} − {}) | {} | {} | |",
                e.planner.label(),
                d.baseline.label(),
                fmt_paired(&e.under[0], m.precision),
                fmt_paired(&e.under[1], m.precision)
            );
        }
        s.push('\n');
        for e in &m.effects {
            let _ = write!(
                s,
                "- The paper's comparison, {} − {}: {}",
                arm_display(&e.paper_arms.0),
                arm_display(&e.paper_arms.1),
                fmt_paired(&e.paper, m.precision)
            );
            let _ = match e.planner_share() {
                Some((lo, hi)) => writeln!(
                    s,
                    "; the planner accounts for {:.0}% to {:.0}% of it (its effect under {} or under {} perception; the rest is perception and their interaction).",
                    100.0 * lo,
                    100.0 * hi,
                    pb.name(),
                    pa.name()
                ),
                None => writeln!(s, "; no confidence interval excludes 0 (or there is none), so no share is given."),
            };
        }
        s.push('\n');
    }
    s
}
