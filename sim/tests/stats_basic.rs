//! Statistics helpers against known values.

use sarbox_sim::metrics::stats::{Summary, ci95, mean, median, paired, quantile, sample_sd, std_error, t95};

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
    assert!(close(s.ci95_lo.unwrap(), 4.5 - 2.364624 * se, 1e-9));
    assert!(close(s.ci95_hi.unwrap(), 4.5 + 2.364624 * se, 1e-9));
    assert!(close(s.ci95_half_width().unwrap(), 2.364624 * se, 1e-9));
    // The free functions agree.
    assert_eq!(mean(&xs), Some(s.mean));
    assert_eq!(sample_sd(&xs), s.sd);
    assert_eq!(std_error(&xs), s.se);
    assert_eq!(ci95(&xs), Some((s.ci95_lo.unwrap(), s.ci95_hi.unwrap())));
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
    assert_eq!((one.sd, one.se, one.ci95_lo, one.ci95_hi), (None, None, None, None));
    let opt = Summary::of_options(&[Some(1.0), None, Some(3.0)]).unwrap();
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
    let (lo, hi) = p.ci95.unwrap();
    assert!(close(lo, 3.0 - h, 1e-9) && close(hi, 3.0 + h, 1e-9));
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
