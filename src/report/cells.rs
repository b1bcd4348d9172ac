//! One table cell: a summary, a success rate or a paired difference as a reader sees it, and
//! an arm's name as shown in tables.

use sarbox_sim::metrics::stats::{IntervalMethod, Paired, Proportion, Summary};

/// What every table says about its intervals.
pub const INTERVAL_NOTE: &str = "Intervals: Student-t 95% CI of the mean; † = clipped to the metric's range ([0, 1] for \
completeness, accuracy and shares, >= 0 for times, distances and counts; differences of [0, 1] metrics to [-1, 1]); success: \
Wilson score interval. No interval for fewer than 2 runs (n/a) or when every value is equal, and then no difference is \
marked significant.\n";

/// Decimals that show an interval of half-width `half` as an interval: `p`, or up to three
/// more when `p` would round it to zero width (`206 ± 0 [206, 206]` claims a certainty the
/// data does not have; `205.9 ± 0.1 [205.7, 206.1]` says what it has).
fn precision_for(half: f64, p: usize) -> usize {
    let mut q = p;
    while q < p + 3 && half.is_finite() && half > 0.0 && half < 0.5 * 10f64.powi(-(q as i32)) {
        q += 1;
    }
    q
}

/// `mean ± SE [lo, hi]`, or what the data supports: `n/a` for the spread of fewer than two
/// values, `(all equal)` for a sample without spread, `–` when undefined for every run.
pub fn fmt_summary(s: Option<&Summary>, p: usize, runs: usize) -> String {
    let Some(s) = s else { return "–".to_string() };
    let skipped = if s.n < runs { format!(" ({} of {runs} runs)", s.n) } else { String::new() };
    let body = match (s.se, s.ci95) {
        (Some(se), Some(ci)) => {
            let p = precision_for(se.min(ci.half_width()), p);
            let clip = if ci.method == IntervalMethod::ClippedStudentT { "†" } else { "" };
            format!("{:.p$} ± {se:.p$} [{:.p$}, {:.p$}]{clip}", s.mean, ci.lo, ci.hi)
        }
        _ if s.all_equal() => format!("{:.p$} (all equal)", s.mean),
        _ => format!("{:.p$} ± n/a", s.mean),
    };
    body + &skipped
}

/// `47% [30, 64]` (Wilson), `100% (n = 1)` below two runs, `–` without runs.
pub fn fmt_proportion(p: &Proportion) -> String {
    match (p.share, p.ci95) {
        (Some(x), Some(ci)) => format!("{:.0}% [{:.0}, {:.0}]", 100.0 * x, 100.0 * ci.lo, 100.0 * ci.hi),
        (Some(x), None) => format!("{:.0}% (n = {})", 100.0 * x, p.n),
        _ => "–".to_string(),
    }
}

/// `+0.36 [+0.28, +0.43] * (20/5/5)`; `(all pairs equal)` without spread, `n/a` below two pairs.
pub fn fmt_paired(d: &Paired, p: usize) -> String {
    let counts = format!("({}/{}/{})", d.wins, d.losses, d.ties);
    match (d.mean_diff, d.ci95) {
        (Some(m), Some(ci)) => {
            let p = precision_for(ci.half_width(), p);
            let star = if ci.excludes_zero() { " *" } else { "" };
            format!("{m:+.p$} [{:+.p$}, {:+.p$}]{star} {counts}", ci.lo, ci.hi)
        }
        (Some(m), None) if d.n >= 2 => format!("{m:+.p$} (all pairs equal) {counts}"),
        (Some(m), None) => format!("{m:+.p$} ± n/a {counts}"),
        _ => "–".to_string(),
    }
}

/// An arm as a reader sees it: a built-in planner's name (`shrinking`, also before ` · `)
/// becomes its label (`Shrinking POMCP`); any other arm is shown as it is. Files (CSV, JSON)
/// keep the names, which the command line accepts.
pub fn arm_display(arm: &str) -> String {
    let (head, tail) = arm.split_once(" · ").map_or((arm, None), |(h, t)| (h, Some(t)));
    let head = sarbox_planner::PlannerKind::from_name(head).map_or(head, |k| k.label());
    match tail {
        Some(t) => format!("{head} · {t}"),
        None => head.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sarbox_sim::metrics::stats::{Bounds, paired, paired_bounded};

    #[test]
    fn fewer_than_two_values_or_no_spread_print_no_interval_and_say_so() {
        // n = 1: a mean, and "n/a" for its spread, never "± 0.0 [48.0, 48.0]".
        assert_eq!(fmt_summary(Summary::of(&[48.0]).as_ref(), 1, 1), "48.0 ± n/a");
        assert_eq!(fmt_summary(Summary::of(&[48.0; 30]).as_ref(), 1, 30), "48.0 (all equal)");
        // A tiny but real spread is shown with enough decimals to be seen, never as [206, 206].
        let text = fmt_summary(Summary::of(&[205.75, 206.25, 206.0, 205.9]).as_ref(), 0, 4);
        assert!(text.starts_with("206.0 ± 0.1 [205.") && !text.contains("[206, 206]"), "{text}");
        // Undefined for every run, and defined for only some of them.
        assert_eq!(fmt_summary(None, 1, 5), "–");
        let some = Summary::of_options(&[Some(1.0), None, Some(0.5)], Bounds::Unit);
        let text = fmt_summary(some.as_ref(), 2, 3);
        assert!(text.ends_with("(2 of 3 runs)"), "{text}");
        // Clipped intervals are marked.
        let s = Summary::of_bounded(&[1.0, 1.0, 1.0, 0.6, 1.0], Bounds::Unit);
        assert!(fmt_summary(s.as_ref(), 2, 5).contains('†'));
    }

    #[test]
    fn proportions_print_their_wilson_interval_or_the_count() {
        assert_eq!(fmt_proportion(&Proportion::new(1, 1)), "100% (n = 1)");
        assert_eq!(fmt_proportion(&Proportion::new(0, 0)), "–");
        assert_eq!(fmt_proportion(&Proportion::new(5, 20)), "25% [11, 47]");
    }

    #[test]
    fn zero_variance_differences_are_never_starred() {
        let b = [10.0, 20.0, 30.0, 40.0];
        assert_eq!(fmt_paired(&paired(&[11.0, 21.0, 31.0, 41.0], &b), 1), "+1.0 (all pairs equal) (4/0/0)");
        assert!(!fmt_paired(&paired(&b, &b), 1).contains('*'));
        let s = fmt_paired(&paired(&[12.0, 21.0, 33.0, 41.5], &b), 1);
        assert!(s.contains(" *"), "{s}");
    }

    /// 1/3 computed several ways: equal up to the last bit, which is noise.
    fn thirds() -> Vec<f64> {
        vec![(0.1 + 0.2) / 0.9, 1.0 / 3.0, 1.0 - 2.0 / 3.0, 0.1 / 0.3]
    }

    #[test]
    fn values_equal_up_to_noise_print_all_equal_and_are_not_starred() {
        let t = thirds();
        assert!(t.iter().any(|x| *x != t[1]), "the values must differ in their last bits");
        // Not `0.33333 ± 0.00000 [0.33333, 0.33333]`.
        assert_eq!(fmt_summary(Summary::of_bounded(&t, Bounds::Unit).as_ref(), 2, 4), "0.33 (all equal)");
        // Not `+0.33333 [+0.33333, +0.33333] *`.
        assert_eq!(fmt_paired(&paired_bounded(&t, &[0.0; 4], Bounds::Unit), 2), "+0.33 (all pairs equal) (4/0/0)");
        // Against 1/3 itself: every pair a tie.
        assert_eq!(fmt_paired(&paired_bounded(&t, &[1.0 / 3.0; 4], Bounds::Unit), 2).split(' ').next_back(), Some("(0/0/4)"));
    }

    #[test]
    fn a_real_tiny_difference_above_the_tolerance_still_gets_an_interval() {
        let xs = [1.0, 1.0 + 1e-8, 1.0, 1.0 + 2e-8];
        let text = fmt_summary(Summary::of(&xs).as_ref(), 2, 4);
        assert!(text.contains(" ± ") && text.contains('['), "{text}");
        let d = fmt_paired(&paired(&xs, &[1.0; 4]), 2);
        assert!(d.contains('[') && !d.contains("all pairs equal"), "{d}");
    }

    #[test]
    fn arms_show_the_planner_label() {
        assert_eq!(arm_display("shrinking"), "Shrinking POMCP");
        assert_eq!(arm_display("lawnmower · strong"), "Lawnmower · strong");
        assert_eq!(arm_display("my_planner"), "my_planner");
    }
}
