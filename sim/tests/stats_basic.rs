//! Statistics helpers against known values.

//! (How these numbers are printed is tested with the report layer, `src/report/cells.rs`.)

use sarbox_sim::metrics::stats::{
    Bounds, BoxStats, IntervalMethod, Proportion, REL_TOL, Summary, approx_eq, ci95, mean, median, paired, paired_bounded, quantile,
    sample_sd, std_error, t95,
};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn t_quantiles_match_the_table() {
    assert!(close(t95(1), 12.706, 1e-3));
    assert!(close(t95(10), 2.228, 1e-3));
    assert!(close(t95(30), 2.042, 1e-3));
    assert!(close(t95(4), 2.776445, 1e-6));
    assert_eq!(t95(0), f64::INFINITY);
}

#[test]
fn t_quantiles_beyond_the_table_follow_the_exact_values() {
    // t(0.975, df) by numerical integration of the t density.
    for (df, exact) in [(31, 2.039513), (40, 2.021075), (60, 2.000298), (120, 1.979930), (1000, 1.962339)] {
        assert!(close(t95(df), exact, 2e-5), "df {df}: {} vs {exact}", t95(df));
    }
    // Decreasing in df and above the normal quantile everywhere.
    let mut prev = f64::INFINITY;
    for df in 1..2000 {
        let t = t95(df);
        assert!(t < prev && t > 1.959963, "df {df}");
        prev = t;
    }
    // The expansion joins the table smoothly at df = 30.
    assert!(t95(30) - t95(31) < 0.003);
}

#[test]
fn summary_of_one_to_eight() {
    let xs = [3.0, 1.0, 8.0, 2.0, 7.0, 4.0, 6.0, 5.0];
    let s = Summary::of(&xs).unwrap();
    assert_eq!(s.n, 8);
    assert_eq!(s.skipped, 0);
    assert!(close(s.mean, 4.5, 1e-12));
    assert!(close(s.median, 4.5, 1e-12));
    assert!(close(s.q1, 2.75, 1e-12));
    assert!(close(s.q3, 6.25, 1e-12));
    assert_eq!((s.min, s.max), (1.0, 8.0));
    assert!(close(s.iqr(), 3.5, 1e-12));
    let sd = 6f64.sqrt();
    assert!(close(s.sd.unwrap(), sd, 1e-12));
    let se = sd / 8f64.sqrt();
    assert!(close(s.se.unwrap(), se, 1e-12));
    let ci = s.ci95.unwrap();
    assert!(close(ci.lo, 4.5 - 2.364624 * se, 1e-9));
    assert!(close(ci.hi, 4.5 + 2.364624 * se, 1e-9));
    assert!(close(ci.half_width(), 2.364624 * se, 1e-9));
    assert_eq!(ci.method, IntervalMethod::StudentT);
    // The free functions agree.
    assert_eq!(mean(&xs), Some(s.mean));
    assert_eq!(sample_sd(&xs), s.sd);
    assert_eq!(std_error(&xs), s.se);
    assert_eq!(ci95(&xs), Some((ci.lo, ci.hi)));
    assert_eq!(median(&xs), Some(4.5));
}

#[test]
fn summary_quartiles_of_an_odd_list() {
    let s = Summary::of(&[7.0, 1.0, 3.0, 9.0, 5.0]).unwrap();
    assert_eq!((s.min, s.q1, s.median, s.q3, s.max), (1.0, 3.0, 5.0, 7.0, 9.0));
    assert_eq!(quantile(&[7.0, 1.0, 3.0, 9.0, 5.0], 0.1), Some(1.8));
    assert_eq!(quantile(&[7.0, 1.0, 3.0, 9.0, 5.0], 2.0), Some(9.0)); // p clamped
    assert_eq!(quantile(&[1.0], f64::NAN), None);
}

#[test]
fn missing_and_tiny_samples_are_explicit() {
    assert_eq!(Summary::of(&[]), None);
    assert_eq!(Summary::of(&[f64::NAN, f64::INFINITY]), None);
    assert_eq!(mean(&[]), None);
    assert_eq!(sample_sd(&[1.0]), None);
    assert_eq!(ci95(&[1.0]), None);
    let one = Summary::of(&[3.0, f64::NAN]).unwrap();
    assert_eq!((one.n, one.skipped, one.mean, one.median, one.q1, one.q3), (1, 1, 3.0, 3.0, 3.0, 3.0));
    assert_eq!((one.sd, one.se, one.ci95), (None, None, None));
    let opt = Summary::of_options(&[Some(1.0), None, Some(3.0)], Bounds::Unbounded).unwrap();
    assert_eq!((opt.n, opt.skipped, opt.mean), (2, 1, 2.0));
    // NaN is skipped, not propagated.
    assert_eq!(mean(&[1.0, f64::NAN, 3.0]), Some(2.0));
}

#[test]
fn paired_difference_ci_on_constructed_data() {
    let b = [10.0, 20.0, 30.0, 40.0, 50.0];
    let d = [1.0, 2.0, 3.0, 4.0, 5.0];
    let a: Vec<f64> = b.iter().zip(d).map(|(x, y)| x + y).collect();
    let p = paired(&a, &b);
    assert_eq!((p.n, p.skipped, p.wins, p.losses, p.ties), (5, 0, 5, 0, 0));
    assert!(close(p.mean_diff.unwrap(), 3.0, 1e-12));
    let sd = 2.5f64.sqrt();
    assert!(close(p.sd_diff.unwrap(), sd, 1e-12));
    let h = 2.776445 * sd / 5f64.sqrt();
    let ci = p.ci95.unwrap();
    assert!(close(ci.lo, 3.0 - h, 1e-9) && close(ci.hi, 3.0 + h, 1e-9));
    assert!(p.a_greater() && p.excludes_zero() && !p.a_smaller());
    // Swapping the arguments mirrors everything.
    let q = paired(&b, &a);
    assert_eq!((q.wins, q.losses), (0, 5));
    assert!(close(q.mean_diff.unwrap(), -3.0, 1e-12));
    assert!(q.a_smaller());
}

#[test]
fn paired_counts_ties_losses_and_skips() {
    let a = [1.0, 2.0, 3.0, f64::NAN, 5.0, 9.0, 9.0];
    let b = [0.0, 3.0, 3.0, 1.0, 2.0];
    let p = paired(&a, &b);
    // Pairs: +1, -1, 0, (NaN skipped), +3; tail of 2 unmatched values skipped.
    assert_eq!((p.n, p.skipped, p.wins, p.losses, p.ties), (4, 3, 2, 1, 1));
    assert!(close(p.mean_diff.unwrap(), 0.75, 1e-12));
    assert!(!p.excludes_zero());
    let e = paired(&[], &[]);
    assert_eq!((e.n, e.mean_diff, e.ci95), (0, None, None));
    let one = paired(&[2.0], &[1.0]);
    assert_eq!((one.n, one.mean_diff, one.ci95, one.wins), (1, Some(1.0), None, 1));
    assert!(!one.excludes_zero());
}

#[test]
fn fewer_than_two_values_or_no_spread_give_no_interval_and_say_so() {
    // n = 1: a mean, and no spread, never "± 0.0 [48.0, 48.0]".
    let one = Summary::of(&[48.0]).unwrap();
    assert_eq!((one.se, one.ci95), (None, None));
    assert!(!one.all_equal(), "one value is not a sample without spread");
    // Thirty equal values: a mean without an interval (zero width would claim certainty).
    let same = Summary::of(&[48.0; 30]).unwrap();
    assert_eq!((same.sd, same.ci95), (Some(0.0), None));
    assert!(same.all_equal());
    // A tiny but real spread keeps its interval.
    let narrow = Summary::of(&[205.75, 206.25, 206.0, 205.9]).unwrap();
    assert!(narrow.ci95.is_some() && !narrow.all_equal());
    // Defined for only some of the runs: the rest are counted as skipped.
    let some = Summary::of_options(&[Some(1.0), None, Some(0.5)], Bounds::Unit).unwrap();
    assert_eq!((some.n, some.skipped), (2, 1));
}

/// 1/3 computed two ways differs in the last bit; that is noise, not spread.
fn thirds() -> [f64; 4] {
    let t = [(0.1 + 0.2) / 0.9, 1.0 / 3.0, (1.0 - 2.0 / 3.0), 0.1 / 0.3];
    assert!(t.iter().any(|x| *x != t[1]), "the test needs values that differ in their last bits: {t:?}");
    t
}

#[test]
fn values_equal_up_to_floating_point_noise_are_all_equal() {
    let t = thirds();
    assert!(approx_eq(t[0], t[1]) && approx_eq(0.0, 0.0) && !approx_eq(1.0, 1.0 + 1e-8));
    let s = Summary::of_bounded(&t, Bounds::Unit).unwrap();
    assert!(s.sd.is_some_and(|sd| sd > 0.0), "the noise has a (tiny) sd: {s:?}");
    assert!(s.all_equal() && s.ci95.is_none(), "{s:?}");
    // Differences of noise-equal values: ties, no interval, not significant.
    let zeros = [0.0; 4];
    let ones = [1.0 / 3.0; 4];
    let d = paired_bounded(&t, &ones, Bounds::Unit);
    assert_eq!((d.wins, d.losses, d.ties, d.ci95), (0, 0, 4, None), "{d:?}");
    assert!(!d.excludes_zero());
    // Differences that are all 1/3 up to noise: one difference, no interval, no star.
    let d = paired_bounded(&t, &zeros, Bounds::Unit);
    assert!(d.mean_diff.is_some_and(|m| approx_eq(m, 1.0 / 3.0)) && d.ci95.is_none(), "{d:?}");
    assert!(!d.excludes_zero() && !d.a_greater());
    assert_eq!((d.wins, d.ties), (4, 0));
}

#[test]
fn a_real_difference_just_above_the_tolerance_keeps_its_interval() {
    // 1e-8 relative: ten times the tolerance, so a spread, however small.
    let xs = [1.0, 1.0 + 1e-8, 1.0, 1.0 + 2e-8];
    const { assert!(1e-8 > 5.0 * REL_TOL) };
    let s = Summary::of(&xs).unwrap();
    assert!(!s.all_equal() && s.ci95.is_some(), "{s:?}");
    let d = paired(&xs, &[1.0; 4]);
    assert!(d.ci95.is_some(), "{d:?}");
    assert_eq!((d.wins, d.ties), (2, 2));
    // Just below it: equal.
    let ys = [1.0, 1.0 + 1e-10, 1.0];
    assert!(Summary::of(&ys).unwrap().all_equal());
}

#[test]
fn bounded_means_keep_their_interval_inside_zero_one() {
    // Completeness values near 1: the t interval would pass 1.
    let xs = [1.0, 1.0, 1.0, 0.6, 1.0];
    let raw = ci95(&xs).unwrap();
    assert!(raw.1 > 1.0, "the unclipped interval leaves [0, 1]: {raw:?}");
    let s = Summary::of_bounded(&xs, Bounds::Unit).unwrap();
    let ci = s.ci95.unwrap();
    assert_eq!((ci.hi, ci.method), (1.0, IntervalMethod::ClippedStudentT));
    assert!(close(ci.lo, raw.0, 1e-12), "only the impossible side is clipped");
    // Near 0 likewise.
    let s = Summary::of_bounded(&[0.0, 0.0, 0.0, 0.3], Bounds::Unit).unwrap();
    assert_eq!(s.ci95.unwrap().lo, 0.0);
    // Differences of [0, 1] values stay within [-1, 1].
    let d = paired_bounded(&[1.0, 1.0, 1.0, 0.0], &[0.0, 0.0, 0.0, 0.0], Bounds::Unit);
    let ci = d.ci95.unwrap();
    assert!(ci.lo >= -1.0 && ci.hi <= 1.0 && ci.method == IntervalMethod::ClippedStudentT, "{ci:?}");
    // Unbounded metrics are not clipped.
    assert!(Summary::of(&[1.0, 1.0, 1.0, 0.6, 1.0]).unwrap().ci95.unwrap().hi > 1.0);
}

#[test]
fn capped_epochs_keep_their_interval_under_the_cap() {
    // 2D runs that hit the 100-epoch cap count as 100: the README printed 99.8 ± 0.2 [99.3, 100.2].
    let xs = [100.0, 100.0, 100.0, 94.0, 100.0, 100.0];
    let cap = Bounds::Range { lo: 0.0, hi: 100.0 };
    assert!(ci95(&xs).unwrap().1 > 100.0, "the unclipped interval passes the cap");
    let ci = Summary::of_bounded(&xs, cap).unwrap().ci95.unwrap();
    assert_eq!((ci.hi, ci.method), (100.0, IntervalMethod::ClippedStudentT));
    // Differences of capped values lie within [-100, 100].
    let d = paired_bounded(&[100.0, 100.0, 100.0, 0.0], &[0.0, 0.0, 0.0, 0.0], cap).ci95.unwrap();
    assert!(d.lo >= -100.0 && d.hi <= 100.0, "{d:?}");
    // The 2D tables use it for epochs, with the scenario's own cap.
    let m = sarbox_sim::experiments::grid2d::metrics_2d(60);
    assert_eq!(m.iter().find(|d| d.name == "epochs").unwrap().bounds, Bounds::Range { lo: 0.0, hi: 60.0 });
    assert_eq!(m.iter().find(|d| d.name == "distance_m").unwrap().bounds, Bounds::NonNegative);
}

#[test]
fn proportions_get_wilson_intervals_inside_zero_one() {
    // Reference values: Wilson score interval, 95%.
    let p = Proportion::new(5, 20);
    let ci = p.ci95.unwrap();
    assert_eq!((p.share, ci.method), (Some(0.25), IntervalMethod::Wilson));
    assert!(close(ci.lo, 0.1119, 1e-4) && close(ci.hi, 0.4687, 1e-4), "{ci:?}");
    // 0 % and 100 % are not degenerate and never leave [0, 1].
    let none = Proportion::new(0, 30).ci95.unwrap();
    assert!(none.lo == 0.0 && close(none.hi, 0.1135, 1e-4), "{none:?}");
    let all = Proportion::new(30, 30).ci95.unwrap();
    assert!(close(all.lo, 0.8865, 1e-4) && all.hi == 1.0, "{all:?}");
    for n in 2..40 {
        for k in 0..=n {
            let ci = Proportion::new(k, n).ci95.unwrap();
            assert!(0.0 <= ci.lo && ci.lo <= k as f64 / n as f64 && k as f64 / n as f64 <= ci.hi && ci.hi <= 1.0, "{k}/{n}: {ci:?}");
        }
    }
    // One run: the share, no interval.
    assert_eq!(Proportion::new(1, 1).ci95, None);
    assert_eq!(Proportion::new(0, 0).share, None);
    assert_eq!(Proportion::of([true, false, true, true]).k, 3);
}

#[test]
fn zero_variance_differences_are_never_marked_significant() {
    // Every seed one epoch apart: the mean difference is 1 with no spread; no interval, no star.
    let a = [11.0, 21.0, 31.0, 41.0];
    let b = [10.0, 20.0, 30.0, 40.0];
    let d = paired(&a, &b);
    assert_eq!((d.mean_diff, d.sd_diff, d.ci95), (Some(1.0), Some(0.0), None));
    assert!(!d.excludes_zero() && !d.a_greater());
    assert_eq!((d.wins, d.losses, d.ties), (4, 0, 0));
    // All pairs tied.
    let t = paired(&b, &b);
    assert!(!t.excludes_zero());
    assert_eq!(t.ties, 4);
    // A real difference is significant.
    let s = paired(&[12.0, 21.0, 33.0, 41.5], &b);
    assert!(s.excludes_zero());
}

#[test]
fn box_stats_use_the_type_7_quartiles_and_tukey_whiskers() {
    let xs = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 100.0];
    let b = BoxStats::of(&xs).unwrap();
    let s = Summary::of(&xs).unwrap();
    assert_eq!((b.q1, b.median, b.q3), (s.q1, s.median, s.q3));
    // 100 lies beyond q3 + 1.5 IQR: the whisker stops at 8.
    assert_eq!((b.lo, b.hi), (1.0, 8.0));
    assert_eq!(BoxStats::of(&[f64::NAN]), None);
}
