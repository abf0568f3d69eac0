//! Tail estimators for integer-valued samples held in a [`Histogram`]: the power-law
//! exponent of return times and the exponential rate of slip heights and intervals;
//! and the exact return-time law of the simple random walk ([docs/MODEL.md section 7](crate::model)).

use crate::error::{Error, Result};
use crate::observables::{Estimate, Histogram};
use crate::stats::Reliability;

/// The range of values `min ..= max` a tail fit uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TailRange {
    /// The smallest value used (>= 1 for a power law).
    pub min: u64,
    /// The largest value used (`None`: no upper cut).
    pub max: Option<u64>,
}

/// A representative value for each non-empty bin with its count: the bin's value
/// itself where bins are one value wide, else its midpoint.
fn values(hist: &Histogram, range: TailRange) -> Vec<(f64, u64)> {
    hist.bins()
        .filter(|b| b.lower >= range.min && range.max.is_none_or(|m| b.upper <= m))
        .map(|b| (0.5 * (b.lower as f64 + b.upper as f64), b.count))
        .collect()
}

/// The exponent `gamma` of a power-law tail `P(X >= x) ~ x^(-gamma)`, by maximum
/// likelihood over the values in `range`, with its standard error.
///
/// # Model
///
/// The values in `[min, max]` are treated as samples of a continuous Pareto law
/// truncated to `[min - 1/2, max + 1/2]` (the half-unit continuity correction for
/// integers); the likelihood equation
/// `n / gamma + n r^gamma ln r / (1 - r^gamma) = sum ln(x / a)`, with `a = min - 1/2`
/// and `r = a / (max + 1/2)`, is solved by bisection, and the error is the inverse
/// Fisher information. Without an upper cut this is the Hill estimator
/// `gamma = n / sum ln(x / a)`, error `gamma / sqrt(n)`. The truncation matters for
/// return times, whose longest excursions a finite run cuts off.
///
/// # Example
///
/// ```
/// use arching::Histogram;
/// use arching::analysis::tails::{TailRange, power_law_tail};
///
/// // Values with P(X >= x) = 1 / x exactly (the quantiles of a Pareto law).
/// let mut h = Histogram::new();
/// for j in 1..=20_000u64 {
///     h.add((20_000.0 / j as f64).floor() as u64);
/// }
/// let g = power_law_tail(&h, TailRange { min: 10, max: Some(1000) })?;
/// assert!((g.value - 1.0).abs() < 4.0 * g.std_error);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Setting`] if `min` is 0 or `max < min`; [`Error::InsufficientData`] with
/// fewer than 10 samples in the range.
pub fn power_law_tail(hist: &Histogram, range: TailRange) -> Result<Estimate> {
    if range.min == 0 {
        return Err(Error::Setting {
            name: "tail range minimum",
            value: 0,
            allowed: ">= 1 for a power law",
        });
    }
    if let Some(m) = range.max
        && m < range.min
    {
        return Err(Error::Setting {
            name: "tail range maximum",
            value: m,
            allowed: ">= the range minimum",
        });
    }
    let vals = values(hist, range);
    let n: u64 = vals.iter().fold(0u64, |a, v| a.saturating_add(v.1));
    if n < 10 {
        return Err(Error::InsufficientData {
            estimator: "power-law tail",
            what: "samples in range",
            needed: 10,
            got: n as usize,
        });
    }
    let a = range.min as f64 - 0.5;
    let sum_log: f64 = vals.iter().map(|&(x, c)| c as f64 * (x / a).ln()).sum();
    let nf = n as f64;
    let Some(max) = range.max else {
        let g = nf / sum_log;
        return Ok(Estimate::new(g, g / nf.sqrt())
            .with_effective_samples(nf)
            .with_reliability(Reliability::of_mean(n, 1.0, 0.0)));
    };
    let ln_r = (a / (max as f64 + 0.5)).ln();
    // Score of the truncated Pareto likelihood, decreasing in gamma; written with
    // `expm1` so that it stays accurate near gamma = 0 (where the two terms cancel) and
    // valid for gamma < 0 (data that do not decay over the range).
    let score = |g: f64| nf / g + nf * ln_r / (-g * ln_r).exp_m1() - sum_log;
    // An asymmetric bracket, so that no midpoint lands on the singular gamma = 0.
    let (mut lo, mut hi) = (-49.9, 50.3);
    if score(hi) > 0.0 || score(lo) < 0.0 {
        return Err(Error::InsufficientData {
            estimator: "power-law tail",
            what: "samples spread over the range",
            needed: 10,
            got: n as usize,
        });
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if score(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let g = 0.5 * (lo + hi);
    // Fisher information n / g^2 - n ln(r)^2 / (4 sinh^2(g ln(r) / 2)).
    let sh = (0.5 * g * ln_r).sinh();
    let info = nf / (g * g) - nf * ln_r * ln_r / (4.0 * sh * sh);
    Ok(Estimate::new(g, (1.0 / info).sqrt())
        .with_effective_samples(nf)
        .with_reliability(Reliability::of_mean(n, 1.0, 0.0)))
}

/// The rate `lambda` of an exponential tail `P(X >= x) ~ exp(-lambda x)` of integer
/// values, by maximum likelihood over the values `>= range.min` (and `<= range.max`
/// when given, which then only filters), with its standard error.
///
/// # Model
///
/// Above `min` the values are taken as geometric: `P(X = min + j) ∝ exp(-lambda j)`.
/// With `m` the mean of `X - min`, the estimate is `lambda = ln(1 + 1/m)`, with error
/// `sqrt(v / n) / (m (m + 1))` (delta method), where `v` is the sample variance of
/// `X - min`: equal on average to the geometric `m (m + 1)` when the law is geometric,
/// and still right when it is not (the model's slip heights are overdispersed: the
/// geometric variance made the error three times too small, RESULTS.md "Are the error
/// bars right?"). The error treats the values as independent.
///
/// # Example
///
/// ```
/// use arching::Histogram;
/// use arching::analysis::tails::{TailRange, exponential_tail};
///
/// let mut h = Histogram::new();
/// for x in 0..=12u64 {
///     // 2^(12 - x) copies of each x: P(X >= x) ~ 2^-x, rate ln 2
///     for _ in 0..(1u64 << (12 - x)) { h.add(x); }
/// }
/// let r = exponential_tail(&h, TailRange { min: 0, max: None })?;
/// assert!((r.value - 2f64.ln()).abs() < 0.05);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InsufficientData`] with fewer than 10 samples in the range or all of them
/// at `min`.
pub fn exponential_tail(hist: &Histogram, range: TailRange) -> Result<Estimate> {
    let vals = values(hist, range);
    let n: u64 = vals.iter().fold(0u64, |a, v| a.saturating_add(v.1));
    let nf = n as f64;
    let m = vals
        .iter()
        .map(|&(x, c)| c as f64 * (x - range.min as f64))
        .sum::<f64>()
        / nf;
    if n < 10 || m.is_nan() || m <= 0.0 {
        return Err(Error::InsufficientData {
            estimator: "exponential tail",
            what: "samples in range above its minimum",
            needed: 10,
            got: n as usize,
        });
    }
    let (m2, m3) = vals.iter().fold((0.0, 0.0), |(m2, m3), &(x, c)| {
        let d = x - range.min as f64 - m;
        (m2 + c as f64 * d * d, m3 + c as f64 * d * d * d)
    });
    let var = m2 / (nf - 1.0);
    let skewness = nf.sqrt() * m3 / m2.powf(1.5);
    Ok(
        Estimate::new((1.0 / m).ln_1p(), (var / nf).sqrt() / (m * (m + 1.0)))
            .with_effective_samples(nf)
            .with_reliability(Reliability::of_mean(n, var, skewness)),
    )
}

/// `P(tau >= x)` for the return time of the symmetric simple random walk reflected at
/// 0, in units of up-steps ([docs/MODEL.md section 7](crate::model)): `P(tau > m) = C(2m, m) / 4^m`, so
/// `P(tau >= x) = C(2x - 2, x - 1) / 4^(x - 1)` for `x >= 1` (and 1 for `x = 0`);
/// asymptotically `(pi x)^(-1/2)`.
///
/// # Example
///
/// ```
/// use arching::analysis::tails::random_walk_survival;
///
/// assert_eq!(random_walk_survival(1), 1.0);
/// assert_eq!(random_walk_survival(2), 0.5);
/// assert_eq!(random_walk_survival(3), 0.375);
/// let x = 1_000_000u64;
/// assert!((random_walk_survival(x) * (std::f64::consts::PI * x as f64).sqrt() - 1.0).abs() < 1e-5);
/// ```
#[must_use]
pub fn random_walk_survival(x: u64) -> f64 {
    if x <= 1 {
        return 1.0;
    }
    let m = x - 1;
    if m <= 10_000 {
        // Product of (2j - 1) / (2j), j = 1..=m.
        (1..=m).fold(1.0, |s, j| s * (2 * j - 1) as f64 / (2 * j) as f64)
    } else {
        // Asymptotic series of C(2m, m) / 4^m.
        let mf = m as f64;
        (1.0 - 1.0 / (8.0 * mf) + 1.0 / (128.0 * mf * mf)) / (core::f64::consts::PI * mf).sqrt()
    }
}
