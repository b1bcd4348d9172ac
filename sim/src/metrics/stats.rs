//! Small, deterministic statistics for comparing runs: mean, sample standard deviation,
//! standard error, Student-t 95% confidence intervals, box-plot numbers and paired
//! comparisons on the same seeds.
//!
//! # Missing values and small samples (the policy of every function here)
//! - Non-finite inputs (NaN, +inf, -inf) are treated as *missing* and skipped; the number
//!   skipped is reported where a struct is returned ([`Summary::skipped`],
//!   [`Paired::skipped`]). A metric that is undefined for a run (e.g. COP accuracy with
//!   no reports) should be passed as NaN or filtered out beforehand; it is never read as 0.
//! - A quantity that is undefined for the sample size is `None`, never a made-up number:
//!   the mean, median, quartiles, min and max need n >= 1; the standard deviation, the
//!   standard error and the confidence interval need n >= 2.
//! - Nothing here panics, on any input.
//!
//! # Definitions
//! - Sample standard deviation: `sqrt(sum (x - mean)^2 / (n - 1))` (Bessel's correction).
//! - Standard error of the mean: `sd / sqrt(n)`.
//! - 95% confidence interval of the mean: `mean ± t95(n - 1) · se`, with [`t95`] the
//!   two-sided Student-t quantile t(0.975, df).
//! - Quantiles: linear interpolation between order statistics, `h = (n - 1) p`
//!   (Hyndman & Fan type 7, the default of R and NumPy). Box-plot numbers are the
//!   min, q1 = Q(0.25), median = Q(0.5), q3 = Q(0.75) and max.
//! - Paired comparison: differences `d_i = a_i - b_i` of the same seeds, the mean of
//!   `d` with its Student-t 95% CI (a paired t interval), and counts of `a_i > b_i`
//!   (wins), `a_i < b_i` (losses) and exact equality (ties).
//!
//! Sums are taken in input order, so a result is a pure function of the slice.

use serde::{Deserialize, Serialize};

/// t(0.975, df) for df = 1..=30, six decimals (checked by numerical integration of the t density).
const T975: [f64; 30] = [
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157, 2.228139, 2.200985, 2.178813, 2.160369,
    2.144787, 2.131450, 2.119905, 2.109816, 2.100922, 2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529,
    2.051831, 2.048407, 2.045230, 2.042272,
];

/// The standard normal quantile z(0.975).
pub const Z975: f64 = 1.959_963_984_540_054;

/// Two-sided 95% Student-t quantile t(0.975, df).
///
/// df = 0 gives `f64::INFINITY` (no interval is possible); df = 1..=30 comes from a table
/// (six decimals); df > 30 uses the Cornish–Fisher expansion of the t quantile around the
/// normal quantile (Abramowitz & Stegun 26.7.5, four terms), accurate to better than 1e-5
/// at df = 31 and converging to the normal 1.959964 as df grows.
pub fn t95(df: usize) -> f64 {
    match df {
        0 => f64::INFINITY,
        1..=30 => T975[df - 1],
        _ => {
            let x = Z975;
            let v = df as f64;
            let x2 = x * x;
            let x3 = x2 * x;
            let x5 = x3 * x2;
            let x7 = x5 * x2;
            let x9 = x7 * x2;
            let g1 = (x3 + x) / 4.0;
            let g2 = (5.0 * x5 + 16.0 * x3 + 3.0 * x) / 96.0;
            let g3 = (3.0 * x7 + 19.0 * x5 + 17.0 * x3 - 15.0 * x) / 384.0;
            let g4 = (79.0 * x9 + 776.0 * x7 + 1482.0 * x5 - 1920.0 * x3 - 945.0 * x) / 92160.0;
            x + g1 / v + g2 / (v * v) + g3 / (v * v * v) + g4 / (v * v * v * v)
        }
    }
}

/// The finite values of `xs`, in input order.
fn finite(xs: &[f64]) -> Vec<f64> {
    xs.iter().copied().filter(|x| x.is_finite()).collect()
}

fn mean_of(xs: &[f64]) -> Option<f64> {
    if xs.is_empty() { None } else { Some(xs.iter().sum::<f64>() / xs.len() as f64) }
}

fn sd_of(xs: &[f64]) -> Option<f64> {
    if xs.len() < 2 {
        return None;
    }
    let m = mean_of(xs)?;
    let ss: f64 = xs.iter().map(|x| (x - m) * (x - m)).sum();
    Some((ss / (xs.len() - 1) as f64).sqrt())
}

/// Mean of the finite values (None when there are none).
pub fn mean(xs: &[f64]) -> Option<f64> {
    mean_of(&finite(xs))
}

/// Sample standard deviation (n - 1 denominator) of the finite values (None when fewer than 2).
pub fn sample_sd(xs: &[f64]) -> Option<f64> {
    sd_of(&finite(xs))
}

/// Standard error of the mean, sd / sqrt(n), of the finite values (None when fewer than 2).
pub fn std_error(xs: &[f64]) -> Option<f64> {
    let f = finite(xs);
    sd_of(&f).map(|sd| sd / (f.len() as f64).sqrt())
}

/// Student-t 95% confidence interval (lo, hi) of the mean of the finite values (None when fewer than 2).
pub fn ci95(xs: &[f64]) -> Option<(f64, f64)> {
    let f = finite(xs);
    let m = mean_of(&f)?;
    let sd = sd_of(&f)?;
    let h = t95(f.len() - 1) * (sd / (f.len() as f64).sqrt());
    Some((m - h, m + h))
}

/// Type-7 quantile of already sorted finite values; `p` is clamped to [0, 1].
fn quantile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() || p.is_nan() {
        return None;
    }
    let p = p.clamp(0.0, 1.0);
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    let frac = h - lo as f64;
    Some(sorted[lo] + frac * (sorted[hi] - sorted[lo]))
}

/// Type-7 (R/NumPy default) quantile at probability `p` (clamped to [0, 1]) of the finite values (None when there are none or `p` is NaN).
pub fn quantile(xs: &[f64], p: f64) -> Option<f64> {
    let mut f = finite(xs);
    f.sort_by(f64::total_cmp);
    quantile_sorted(&f, p)
}

/// Median (type-7 quantile at 0.5) of the finite values (None when there are none).
pub fn median(xs: &[f64]) -> Option<f64> {
    quantile(xs, 0.5)
}

/// Mean, spread, 95% CI and box-plot numbers of a sample's finite values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of finite values summarised (>= 1).
    pub n: usize,
    /// Number of non-finite input values skipped as missing.
    pub skipped: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation, n - 1 denominator (None when n < 2).
    pub sd: Option<f64>,
    /// Standard error of the mean, sd / sqrt(n) (None when n < 2).
    pub se: Option<f64>,
    /// Lower end of the Student-t 95% CI of the mean (None when n < 2).
    pub ci95_lo: Option<f64>,
    /// Upper end of the Student-t 95% CI of the mean (None when n < 2).
    pub ci95_hi: Option<f64>,
    /// Median (type-7 quantile 0.5).
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// First quartile (type-7 quantile 0.25).
    pub q1: f64,
    /// Third quartile (type-7 quantile 0.75).
    pub q3: f64,
}

impl Summary {
    /// Summarises the finite values of `xs`; None when there are none (empty or all NaN/inf).
    pub fn of(xs: &[f64]) -> Option<Summary> {
        let f = finite(xs);
        let skipped = xs.len() - f.len();
        let n = f.len();
        let mean = mean_of(&f)?;
        let sd = sd_of(&f);
        let se = sd.map(|s| s / (n as f64).sqrt());
        let half = se.map(|s| t95(n - 1) * s);
        let mut sorted = f;
        sorted.sort_by(f64::total_cmp);
        Some(Summary {
            n,
            skipped,
            mean,
            sd,
            se,
            ci95_lo: half.map(|h| mean - h),
            ci95_hi: half.map(|h| mean + h),
            median: quantile_sorted(&sorted, 0.5)?,
            min: *sorted.first()?,
            max: *sorted.last()?,
            q1: quantile_sorted(&sorted, 0.25)?,
            q3: quantile_sorted(&sorted, 0.75)?,
        })
    }

    /// Summarises optional values (e.g. per-run COP accuracy), counting each `None` as skipped.
    pub fn of_options(xs: &[Option<f64>]) -> Option<Summary> {
        let v: Vec<f64> = xs.iter().map(|x| x.unwrap_or(f64::NAN)).collect();
        Summary::of(&v)
    }

    /// Half-width of the 95% CI (None when n < 2).
    pub fn ci95_half_width(&self) -> Option<f64> {
        Some(0.5 * (self.ci95_hi? - self.ci95_lo?))
    }

    /// Interquartile range q3 - q1.
    pub fn iqr(&self) -> f64 {
        self.q3 - self.q1
    }
}

/// A paired comparison of two conditions on the same seeds: differences d_i = a_i - b_i.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Paired {
    /// Number of pairs used (both values finite).
    pub n: usize,
    /// Pairs skipped because a value was NaN or infinite, plus the unmatched tail when the slices differ in length.
    pub skipped: usize,
    /// Mean difference mean(a_i - b_i) (None when n = 0).
    pub mean_diff: Option<f64>,
    /// Sample standard deviation of the differences (None when n < 2).
    pub sd_diff: Option<f64>,
    /// Paired Student-t 95% CI (lo, hi) of the mean difference (None when n < 2).
    pub ci95: Option<(f64, f64)>,
    /// Pairs with a_i > b_i (for a lower-is-better metric such as latency these are a's losses).
    pub wins: usize,
    /// Pairs with a_i < b_i.
    pub losses: usize,
    /// Pairs with a_i == b_i exactly.
    pub ties: usize,
}

impl Paired {
    /// True when the 95% CI lies strictly above 0: a is significantly larger than b.
    pub fn a_greater(&self) -> bool {
        self.ci95.is_some_and(|(lo, _)| lo > 0.0)
    }
    /// True when the 95% CI lies strictly below 0: a is significantly smaller than b.
    pub fn a_smaller(&self) -> bool {
        self.ci95.is_some_and(|(_, hi)| hi < 0.0)
    }
    /// True when the 95% CI excludes 0 (a significant difference either way).
    pub fn excludes_zero(&self) -> bool {
        self.a_greater() || self.a_smaller()
    }
}

/// Paired comparison of `a` and `b` index by index (index = seed); see the module doc for missing values.
///
/// Pairs are formed for the common prefix `0..min(a.len(), b.len())`; the unmatched tail
/// and every pair with a non-finite member are counted in [`Paired::skipped`].
pub fn paired(a: &[f64], b: &[f64]) -> Paired {
    let common = a.len().min(b.len());
    let tail = a.len().max(b.len()) - common;
    let mut d = Vec::with_capacity(common);
    let (mut wins, mut losses, mut ties, mut bad) = (0, 0, 0, 0);
    for (&x, &y) in a.iter().zip(b.iter()) {
        if !(x.is_finite() && y.is_finite()) {
            bad += 1;
            continue;
        }
        if x > y {
            wins += 1;
        } else if x < y {
            losses += 1;
        } else {
            ties += 1;
        }
        d.push(x - y);
    }
    let n = d.len();
    let mean_diff = mean_of(&d);
    let sd_diff = sd_of(&d);
    let ci95 = match (mean_diff, sd_diff) {
        (Some(m), Some(sd)) => {
            let h = t95(n - 1) * (sd / (n as f64).sqrt());
            Some((m - h, m + h))
        }
        _ => None,
    };
    Paired { n, skipped: bad + tail, mean_diff, sd_diff, ci95, wins, losses, ties }
}
