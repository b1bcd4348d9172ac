//! The sweep in the paper's layout: decision epochs per (discount, alpha) cell and belief,
//! best per belief in bold, then mean steps and flight distance.

use sarbox_sim::experiments::grid2d::{SweepTable, cell_label};
use sarbox_sim::metrics::stats::Summary;
use std::fmt::Write as _;

/// The paper's table as Markdown: DF, RA, then mean and SE of epochs per belief (best per
/// belief in bold; SE "n/a" below two seeds); then mean steps and flight distance.
pub fn markdown(t: &SweepTable) -> String {
    let n = t.table.rows.first().map_or(0, |r| r.runs);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Decision epochs to find all targets ({p}; limit {l}, runs that hit it count as {l}; {n} seeds per cell; bold = best mean per belief)\n",
        p = t.planner.name(),
        l = t.epoch_limit
    );
    s.push_str("| DF | RA |");
    for b in &t.beliefs {
        let _ = write!(s, " {} Mean | SE |", b.label());
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---:|---:|".repeat(t.beliefs.len()));
    s.push('\n');
    let se = |x: &Summary| x.se.map_or("n/a".to_string(), |v| format!("{v:.1}"));
    for &(d, a) in &t.cells {
        let _ = write!(s, "| {d} | {a} |");
        for b in &t.beliefs {
            match t.epochs(d, a, *b) {
                Some(r) if t.best(*b) == Some((d, a)) => {
                    let _ = write!(s, " **{:.1}** | **{}** |", r.mean, se(&r));
                }
                Some(r) => {
                    let _ = write!(s, " {:.1} | {} |", r.mean, se(&r));
                }
                None => s.push_str(" – | – |"),
            }
        }
        s.push('\n');
    }
    s.push_str("\nMean steps and flight distance (m)\n\n| DF | RA |");
    for b in &t.beliefs {
        let _ = write!(s, " {} steps | distance m |", b.label());
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---:|---:|".repeat(t.beliefs.len()));
    s.push('\n');
    for &(d, a) in &t.cells {
        let _ = write!(s, "| {d} | {a} |");
        for b in &t.beliefs {
            let row = t.table.row(b.label(), &cell_label(d, a));
            match row.and_then(|r| Some((t.table.summary(r, "steps")?, t.table.summary(r, "distance_m")?))) {
                Some((st, di)) => {
                    let _ = write!(s, " {:.1} | {:.0} |", st.mean, di.mean);
                }
                None => s.push_str(" – | – |"),
            }
        }
        s.push('\n');
    }
    s
}
