//! The one statistics module of sarbox: mean, sample standard deviation, standard error,
//! 95% confidence intervals, box-plot numbers, proportions and paired comparisons on the
//! same seeds. Every table, CSV and figure takes its numbers from here.
//!
//! # Honest at small n (the policy of every function here)
//! - Non-finite inputs (NaN, +inf, -inf) are *missing* and skipped; the number skipped is
//!   reported ([`Summary::skipped`], [`Paired::skipped`]). A metric undefined for a run (COP
//!   accuracy with no reports) is passed as NaN / `None`; it is never read as 0.
//! - A quantity the data cannot support is `None`, never a made-up number: the mean, median,
//!   quartiles, min and max need n >= 1; the standard deviation and standard error n >= 2;
//!   a confidence interval n >= 2 *and* some spread (a sample whose values are all equal
//!   gives no interval: its t interval would have zero width and claim certainty it does not
//!   have).
//! - Bounded metrics stay in their range. Values known to lie in [0, 1] ([`Bounds::Unit`]:
//!   COP completeness, accuracy, found share) get the Student-t interval clipped to [0, 1]
//!   ([`IntervalMethod::ClippedStudentT`]; the clipped side then under-states nothing, it only
//!   drops impossible values); differences of such values are clipped to [-1, 1]. Times,
//!   distances and counts ([`Bounds::NonNegative`]) get their lower end clipped at 0. Proportions
//!   of runs (success rate) get the Wilson score interval ([`Proportion`]), which never leaves
//!   [0, 1] and is not degenerate at 0 % or 100 %.
//! - A paired difference is *significant* ([`Paired::excludes_zero`]) only when its interval
//!   exists and excludes 0; all-equal differences (zero variance) get no interval and no mark.
//! - "Equal" means equal within a relative [`REL_TOL`] (1e-9), everywhere: a sample whose
//!   values differ only by floating-point noise (1/3 computed two ways) is all equal, and the
//!   same noise between a pair's values is a tie, not a win. A difference above 1e-9 relative,
//!   however small, keeps its interval.
//! - Nothing here panics, on any input.
//!
//! # Definitions
//! - Sample standard deviation: `sqrt(sum (x - mean)^2 / (n - 1))` (Bessel's correction).
//! - Standard error of the mean: `sd / sqrt(n)`.
//! - 95% confidence interval of the mean: `mean ± t95(n - 1) · se`, with [`t95`] the
//!   two-sided Student-t quantile t(0.975, df).
//! - Wilson score interval of k successes in n: `(p + z²/2n ± z sqrt(p(1-p)/n + z²/4n²)) / (1 + z²/n)`
//!   with p = k/n, z = [`Z975`].
//! - Quantiles: linear interpolation between order statistics, `h = (n - 1) p`
//!   (Hyndman & Fan type 7, the default of R and NumPy). Box-plot numbers are the
//!   min, q1 = Q(0.25), median = Q(0.5), q3 = Q(0.75) and max; Tukey whiskers
//!   ([`BoxStats`]) reach the most extreme data within 1.5 IQR of the box.
//! - Paired comparison: differences `d_i = a_i - b_i` of the same seeds, the mean of
//!   `d` with its Student-t 95% CI (a paired t interval), and counts of `a_i > b_i`
//!   (wins), `a_i < b_i` (losses) and equality within [`REL_TOL`] (ties). The differences are
//!   all equal when they spread by at most [`REL_TOL`] times the largest |a_i|, |b_i|: the
//!   scale of the values they are differences of.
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

/// Relative tolerance of every equality decision here: `a` and `b` are equal when
/// `|a - b| <= REL_TOL * max(|a|, |b|)`. Floating-point noise of sums and ratios (about 1e-16
/// relative) is far below it; a difference a metric can really show is far above it.
pub const REL_TOL: f64 = 1e-9;

/// True when `a` and `b` are equal within the relative [`REL_TOL`] (exactly equal values,
/// zeros included, always are).
pub fn approx_eq(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= REL_TOL * a.abs().max(b.abs())
}

/// True when values spreading from `lo` to `hi` are all equal at the magnitude `scale`:
/// `hi - lo <= REL_TOL * scale`.
fn no_spread(lo: f64, hi: f64, scale: f64) -> bool {
    lo == hi || hi - lo <= REL_TOL * scale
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

/// Student-t 95% confidence interval (lo, hi) of the mean of the finite values (None when
/// fewer than 2, or when every value is equal).
pub fn ci95(xs: &[f64]) -> Option<(f64, f64)> {
    Summary::of(xs)?.ci95.map(|c| (c.lo, c.hi))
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

/// The range a metric's values are known to lie in; intervals never leave it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Bounds {
    /// Any real value.
    Unbounded,
    /// Values in [0, 1] (shares, completeness, accuracy); differences lie in [-1, 1].
    Unit,
    /// Values >= 0 (times, distances, counts); differences are unbounded.
    NonNegative,
    /// Values in [lo, hi] (decision epochs under an epoch cap); differences lie in
    /// [-(hi - lo), hi - lo].
    Range {
        /// Smallest possible value.
        lo: f64,
        /// Largest possible value.
        hi: f64,
    },
}

impl Bounds {
    fn clip(self, lo: f64, hi: f64, diff: bool) -> (f64, f64, bool) {
        match self {
            Bounds::Unbounded => (lo, hi, false),
            Bounds::NonNegative if diff => (lo, hi, false),
            Bounds::NonNegative => (lo.max(0.0), hi, lo < 0.0),
            Bounds::Unit => {
                let (a, b) = if diff { (-1.0, 1.0) } else { (0.0, 1.0) };
                let (l, h) = (lo.max(a), hi.min(b));
                (l, h, l != lo || h != hi)
            }
            Bounds::Range { lo: a, hi: b } => {
                let (a, b) = if diff { (-(b - a), b - a) } else { (a, b) };
                let (l, h) = (lo.max(a), hi.min(b));
                (l, h, l != lo || h != hi)
            }
        }
    }
}

/// How an interval was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum IntervalMethod {
    /// mean ± t95(n - 1) · se.
    StudentT,
    /// The Student-t interval, clipped to the metric's [`Bounds`].
    ClippedStudentT,
    /// The Wilson score interval of a proportion.
    Wilson,
}

/// A 95% confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// How it was computed.
    pub method: IntervalMethod,
}

impl Interval {
    /// True when the interval lies strictly above or strictly below 0.
    pub fn excludes_zero(&self) -> bool {
        self.lo > 0.0 || self.hi < 0.0
    }
    /// Half the width.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.hi - self.lo)
    }
}

/// The Student-t interval of a mean; None below two values or without spread (`equal`: the
/// values are all equal within [`REL_TOL`], so their tiny sd is noise, not a spread).
fn t_interval(mean: f64, sd: f64, n: usize, bounds: Bounds, diff: bool, equal: bool) -> Option<Interval> {
    if n < 2 || sd <= 0.0 || equal {
        return None;
    }
    let h = t95(n - 1) * (sd / (n as f64).sqrt());
    let (lo, hi, clipped) = bounds.clip(mean - h, mean + h, diff);
    Some(Interval { lo, hi, method: if clipped { IntervalMethod::ClippedStudentT } else { IntervalMethod::StudentT } })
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
    /// 95% CI of the mean (None when n < 2 or every value is equal within [`REL_TOL`]); clipped to the bounds.
    pub ci95: Option<Interval>,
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
    /// Summarises the finite values of an unbounded metric; None when there are none.
    pub fn of(xs: &[f64]) -> Option<Summary> {
        Self::of_bounded(xs, Bounds::Unbounded)
    }

    /// Summarises the finite values of a metric known to lie within `bounds`.
    pub fn of_bounded(xs: &[f64], bounds: Bounds) -> Option<Summary> {
        let f = finite(xs);
        let skipped = xs.len() - f.len();
        let n = f.len();
        let mean = mean_of(&f)?;
        let sd = sd_of(&f);
        let se = sd.map(|s| s / (n as f64).sqrt());
        let mut sorted = f;
        sorted.sort_by(f64::total_cmp);
        let (lo, hi) = (*sorted.first()?, *sorted.last()?);
        let equal = no_spread(lo, hi, lo.abs().max(hi.abs()));
        let ci95 = sd.and_then(|sd| t_interval(mean, sd, n, bounds, false, equal));
        Some(Summary {
            n,
            skipped,
            mean,
            sd,
            se,
            ci95,
            median: quantile_sorted(&sorted, 0.5)?,
            min: *sorted.first()?,
            max: *sorted.last()?,
            q1: quantile_sorted(&sorted, 0.25)?,
            q3: quantile_sorted(&sorted, 0.75)?,
        })
    }

    /// Summarises optional values (e.g. per-run COP accuracy), counting each `None` as skipped.
    pub fn of_options(xs: &[Option<f64>], bounds: Bounds) -> Option<Summary> {
        let v: Vec<f64> = xs.iter().map(|x| x.unwrap_or(f64::NAN)).collect();
        Summary::of_bounded(&v, bounds)
    }

    /// True when every value is the same within [`REL_TOL`] (n >= 2 and no spread beyond
    /// floating-point noise).
    pub fn all_equal(&self) -> bool {
        self.n >= 2 && no_spread(self.min, self.max, self.min.abs().max(self.max.abs()))
    }

    /// Interquartile range q3 - q1.
    pub fn iqr(&self) -> f64 {
        self.q3 - self.q1
    }
}

/// Tukey box-plot numbers: whiskers at the most extreme data within 1.5 IQR of the box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxStats {
    /// Lower whisker.
    pub lo: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Upper whisker.
    pub hi: f64,
}

impl BoxStats {
    /// The box of the finite values of `xs` (None when there are none).
    pub fn of(xs: &[f64]) -> Option<BoxStats> {
        let s = Summary::of(xs)?;
        let mut v = finite(xs);
        v.sort_by(f64::total_cmp);
        let reach = 1.5 * s.iqr();
        let lo = v.iter().copied().find(|x| *x >= s.q1 - reach).unwrap_or(s.q1);
        let hi = v.iter().rev().copied().find(|x| *x <= s.q3 + reach).unwrap_or(s.q3);
        Some(BoxStats { lo: lo.min(s.q1), q1: s.q1, median: s.median, q3: s.q3, hi: hi.max(s.q3) })
    }
}

/// A proportion of runs (e.g. runs that found every target) with its Wilson 95% interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Proportion {
    /// Runs with the property.
    pub k: usize,
    /// Runs.
    pub n: usize,
    /// k / n (None when n = 0).
    pub share: Option<f64>,
    /// Wilson score 95% interval (None when n < 2).
    pub ci95: Option<Interval>,
}

impl Proportion {
    /// k of n.
    pub fn new(k: usize, n: usize) -> Self {
        let k = k.min(n);
        let share = (n > 0).then(|| k as f64 / n as f64);
        let ci95 = (n >= 2).then(|| {
            let (p, nf, z) = (k as f64 / n as f64, n as f64, Z975);
            let z2 = z * z;
            let centre = (p + z2 / (2.0 * nf)) / (1.0 + z2 / nf);
            let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt() / (1.0 + z2 / nf);
            // At 0 % and 100 % the interval ends at 0 and 1 exactly (rounding would leave 1 - 1e-16).
            let lo = if k == 0 { 0.0 } else { (centre - half).max(0.0) };
            let hi = if k == n { 1.0 } else { (centre + half).min(1.0) };
            Interval { lo, hi, method: IntervalMethod::Wilson }
        });
        Self { k, n, share, ci95 }
    }
    /// The proportion of `true` values.
    pub fn of(flags: impl IntoIterator<Item = bool>) -> Self {
        let (mut k, mut n) = (0, 0);
        for f in flags {
            n += 1;
            k += usize::from(f);
        }
        Self::new(k, n)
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
    /// Paired 95% CI of the mean difference (None when n < 2 or every difference is equal
    /// within [`REL_TOL`] of the paired values).
    pub ci95: Option<Interval>,
    /// Pairs with a_i > b_i (for a lower-is-better metric such as latency these are a's losses).
    pub wins: usize,
    /// Pairs with a_i < b_i.
    pub losses: usize,
    /// Pairs with a_i == b_i within [`REL_TOL`].
    pub ties: usize,
}

impl Paired {
    /// True when the 95% CI lies strictly above 0: a is significantly larger than b.
    pub fn a_greater(&self) -> bool {
        self.ci95.is_some_and(|c| c.lo > 0.0)
    }
    /// True when the 95% CI lies strictly below 0: a is significantly smaller than b.
    pub fn a_smaller(&self) -> bool {
        self.ci95.is_some_and(|c| c.hi < 0.0)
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
    paired_bounded(a, b, Bounds::Unbounded)
}

/// [`paired`] for a metric within `bounds` (the interval of the difference stays within the
/// range a difference can take, [-1, 1] for [`Bounds::Unit`]).
pub fn paired_bounded(a: &[f64], b: &[f64], bounds: Bounds) -> Paired {
    let common = a.len().min(b.len());
    let tail = a.len().max(b.len()) - common;
    let mut d = Vec::with_capacity(common);
    let (mut wins, mut losses, mut ties, mut bad) = (0, 0, 0, 0);
    // The magnitude of the values compared: the differences' noise is relative to it.
    let mut scale = 0.0_f64;
    for (&x, &y) in a.iter().zip(b.iter()) {
        if !(x.is_finite() && y.is_finite()) {
            bad += 1;
            continue;
        }
        if approx_eq(x, y) {
            ties += 1;
        } else if x > y {
            wins += 1;
        } else {
            losses += 1;
        }
        scale = scale.max(x.abs()).max(y.abs());
        d.push(x - y);
    }
    let n = d.len();
    let mean_diff = mean_of(&d);
    let sd_diff = sd_of(&d);
    let (lo, hi) = d.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    let equal = n > 0 && no_spread(lo, hi, scale);
    let ci95 = match (mean_diff, sd_diff) {
        (Some(m), Some(sd)) => t_interval(m, sd, n, bounds, true, equal),
        _ => None,
    };
    Paired { n, skipped: bad + tail, mean_diff, sd_diff, ci95, wins, losses, ties }
}
