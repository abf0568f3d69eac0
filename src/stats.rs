//! Statistics with no model in them: when an error bar can be trusted, the integrated
//! autocorrelation time of a correlated series, streaming batch means whose batch
//! length and burn-in are chosen from the data, and the coverage of error bars.
//!
//! # Model
//!
//! A mean `m` of `n` correlated values `x_1 .. x_n` with variance `sigma^2` has
//! `Var(m) = 2 tau sigma^2 / n` for long series, with the **integrated autocorrelation
//! time** `tau = 1/2 + sum_{t >= 1} rho(t)` (`tau = 1/2` for independent values); the
//! **effective sample size** is `n / (2 tau)`. Two estimators of `tau` are here:
//!
//! - [`integrated_time`], on a stored series: Sokal's self-consistent window, the sum of
//!   the empirical `rho(t)` over `t <= W` for the smallest `W >= 6 tau(W)` (A. D. Sokal,
//!   *Monte Carlo methods in statistical mechanics*, 1996, section 3; N. Madras and
//!   A. D. Sokal, J. Stat. Phys. 50, 109 (1988)).
//! - [`BatchMeans`], streaming with bounded memory: the Flyvbjerg-Petersen blocking
//!   hierarchy (batches of `2^k` values for every `k`), with the batch length chosen
//!   self-consistently as the shortest `B >= 10 max(tau(B), tau(2B))`, where
//!   `tau(B) = B s_B^2 / (2 s_1^2)` is the estimate from batches of length `B` (looking
//!   one level up keeps the choice from favouring a length whose estimate happens to be
//!   low). For exponential correlations the batch-means variance falls short of the
//!   true one by about `tau / B`; the error is corrected by that factor, and by the
//!   Student factor `nu / (nu - 2)` of its `nu` = batches - 1 degrees of freedom, so
//!   that `(estimate - truth) / error` has unit variance. The estimate is reliable only
//!   with at least [`MIN_BATCHES`] such batches, and after a burn-in of at least
//!   [`BURN_IN_TAUS`] autocorrelation times, also chosen from the data (below).
//!
//! **Burn-in.** A series that starts away from its stationary law (a chain started from
//! a fresh configuration) is biased at first. [`BatchMeans`] keeps one blocking
//! hierarchy per dyadic segment `[2^(s-1), 2^s)` of the series, so that at the end it
//! can discard any number of leading segments; it discards the fewest for which the
//! discarded length is at least `20 tau`, with `tau` estimated from what is kept. The
//! burn-in is therefore between 20 and 40 autocorrelation times (or the whole first
//! segment), and it is reported ([`BatchMeans::burn_in`]).
//!
//! # Example
//!
//! ```
//! use arching::stats::BatchMeans;
//!
//! // A two-state Markov chain that keeps its state with probability 0.9.
//! let mut state = 0.0;
//! let mut u = 0x2545_f491_4f6c_dd1du64; // a small xorshift generator
//! let mut next = || { u ^= u << 13; u ^= u >> 7; u ^= u << 17; (u >> 11) as f64 / (1u64 << 53) as f64 };
//! let mut b = BatchMeans::new();
//! for _ in 0..200_000 {
//!     if next() < 0.1 { state = 1.0 - state; }
//!     b.add(state);
//! }
//! let e = b.estimate();
//! assert!(e.is_reliable());
//! // tau = (1 + 0.8) / (2 (1 - 0.8)) = 4.5 for the flip probability 0.1.
//! assert!((b.autocorrelation_time() - 4.5).abs() < 1.0);
//! assert!((e.value - 0.5).abs() < 4.0 * e.std_error);
//! ```

use core::fmt;

#[cfg(feature = "serde")]
use crate::error::{Error, Result};

pub mod regenerative;
pub use regenerative::Regenerative;

/// The fewest batches (of at least [`BATCH_TAUS`] autocorrelation times each) from which
/// a batch-means error is reported as reliable.
pub const MIN_BATCHES: u64 = 20;
/// The shortest batch, in autocorrelation times, whose batch means count as independent.
pub const BATCH_TAUS: f64 = 10.0;
/// The shortest burn-in, in autocorrelation times.
pub const BURN_IN_TAUS: f64 = 20.0;
/// The fewest independent samples from which a mean's error is reported as reliable.
pub const MIN_SAMPLES: u64 = 20;
/// A mean of samples with skewness `g1` needs at least `SKEW_SAMPLES g1^2` of them.
pub const SKEW_SAMPLES: f64 = 100.0;
/// The fewest samples of the rarer outcome from which a binomial (Wald) error is
/// reported as reliable.
pub const MIN_EVENTS: u64 = 10;
/// Sokal's window constant: the window `W` is the smallest with `W >= 6 tau(W)`.
pub const SOKAL_WINDOW: f64 = 6.0;

/// Whether an [`Estimate`]'s error bar can be trusted, and why not.
///
/// Every estimator of the crate sets it; [`Estimate`]'s `Display` prints the reason
/// instead of a misleading error bar.
///
/// A saved `Reliability` (`serde` feature) is checked on the way in as every estimator
/// makes it: a count short of what is `needed` (so below it, and `needed >= 1`), and at
/// least one unreliable input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ReliabilityRepr"))]
#[non_exhaustive]
pub enum Reliability {
    /// The error bar is a standard error that can be trusted.
    #[default]
    Reliable,
    /// A mean of independent samples from too few of them.
    TooFewSamples {
        /// The number of samples.
        samples: u64,
        /// The number needed ([`MIN_SAMPLES`]).
        needed: u64,
    },
    /// A binomial fraction with too few of the rarer outcome for the normal
    /// approximation.
    TooFewEvents {
        /// The count of the rarer outcome.
        events: u64,
        /// The count needed ([`MIN_EVENTS`]).
        needed: u64,
    },
    /// A correlated series too short for [`MIN_BATCHES`] batches of at least
    /// [`BATCH_TAUS`] autocorrelation times (after its burn-in).
    TooFewBatches {
        /// The number of batches long enough to be independent.
        batches: u64,
        /// The number needed ([`MIN_BATCHES`]).
        needed: u64,
    },
    /// Every sample had the same value: the data say nothing about the error.
    NoSpread,
    /// A quantity derived (by a fit) from estimates of which some are unreliable.
    UnreliableInputs {
        /// The number of unreliable inputs.
        count: u64,
    },
    /// The value or its error is not a finite number.
    Undefined,
}

/// The serialized form of [`Reliability`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
enum ReliabilityRepr {
    Reliable,
    TooFewSamples { samples: u64, needed: u64 },
    TooFewEvents { events: u64, needed: u64 },
    TooFewBatches { batches: u64, needed: u64 },
    NoSpread,
    UnreliableInputs { count: u64 },
    Undefined,
}

#[cfg(feature = "serde")]
impl TryFrom<ReliabilityRepr> for Reliability {
    type Error = Error;
    fn try_from(r: ReliabilityRepr) -> Result<Self> {
        let short = |what: &str, n: u64, needed: u64| {
            if n < needed {
                Ok(())
            } else {
                Err(Error::corrupt(
                    "reliability",
                    format!("{n} {what} but {needed} needed (expected fewer than needed)"),
                ))
            }
        };
        Ok(match r {
            ReliabilityRepr::Reliable => Reliability::Reliable,
            ReliabilityRepr::TooFewSamples { samples, needed } => {
                short("samples", samples, needed)?;
                Reliability::TooFewSamples { samples, needed }
            }
            ReliabilityRepr::TooFewEvents { events, needed } => {
                short("events", events, needed)?;
                Reliability::TooFewEvents { events, needed }
            }
            ReliabilityRepr::TooFewBatches { batches, needed } => {
                short("batches", batches, needed)?;
                Reliability::TooFewBatches { batches, needed }
            }
            ReliabilityRepr::NoSpread => Reliability::NoSpread,
            ReliabilityRepr::UnreliableInputs { count: 0 } => {
                return Err(Error::corrupt(
                    "reliability",
                    "0 unreliable inputs (expected at least 1)",
                ));
            }
            ReliabilityRepr::UnreliableInputs { count } => Reliability::UnreliableInputs { count },
            ReliabilityRepr::Undefined => Reliability::Undefined,
        })
    }
}

impl Reliability {
    /// Whether the error bar can be trusted.
    #[must_use]
    pub fn is_reliable(&self) -> bool {
        *self == Reliability::Reliable
    }

    /// The reliability of a mean of `n` independent samples with sample variance `var`
    /// and skewness `skewness` (NaN or 0 if unknown): at least [`MIN_SAMPLES`], and at
    /// least `SKEW_SAMPLES g^2`, with `g = |g1| - 2 sqrt(6 / n)` the skewness beyond its
    /// scatter for normal data (the normal approximation of a mean of skewed samples is
    /// off by about `g1 / (2 sqrt n)` standard errors, about 0.05 then).
    #[must_use]
    pub fn of_mean(n: u64, var: f64, skewness: f64) -> Self {
        // The sample skewness of normal data scatters by sqrt(6 / n): only the part of
        // it beyond two of those counts.
        let excess = (skewness.abs() - 2.0 * (6.0 / n as f64).sqrt()).max(0.0);
        let needed = if excess.is_finite() {
            MIN_SAMPLES.max((SKEW_SAMPLES * excess * excess).ceil() as u64)
        } else {
            MIN_SAMPLES
        };
        if n < needed {
            Reliability::TooFewSamples { samples: n, needed }
        } else if var == 0.0 {
            Reliability::NoSpread
        } else if !var.is_finite() {
            Reliability::Undefined
        } else {
            Reliability::Reliable
        }
    }

    /// The reliability of a binomial fraction `hits / n`.
    #[must_use]
    pub fn of_fraction(hits: u64, n: u64) -> Self {
        let rarer = hits.min(n - hits.min(n));
        if n == 0 {
            Reliability::TooFewSamples {
                samples: 0,
                needed: MIN_SAMPLES,
            }
        } else if rarer == 0 {
            Reliability::NoSpread
        } else if rarer < MIN_EVENTS {
            Reliability::TooFewEvents {
                events: rarer,
                needed: MIN_EVENTS,
            }
        } else {
            Reliability::Reliable
        }
    }

    /// The reliability of a quantity computed from `inputs`: reliable when all are,
    /// otherwise [`UnreliableInputs`](Self::UnreliableInputs) with their number.
    #[must_use]
    pub fn of_inputs<'a>(inputs: impl IntoIterator<Item = &'a Estimate>) -> Self {
        let count = inputs.into_iter().filter(|e| !e.is_reliable()).count() as u64;
        if count == 0 {
            Reliability::Reliable
        } else {
            Reliability::UnreliableInputs { count }
        }
    }
}

impl fmt::Display for Reliability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Reliability::Reliable => write!(f, "reliable"),
            Reliability::TooFewSamples { samples, needed } => write!(
                f,
                "not enough samples: {samples} independent samples, {needed} needed"
            ),
            Reliability::TooFewEvents { events, needed } => write!(
                f,
                "not enough samples: {events} of the rarer outcome, {needed} needed"
            ),
            Reliability::TooFewBatches { batches, needed } => write!(
                f,
                "not enough samples: {batches} batches of >= {BATCH_TAUS} autocorrelation \
                 times after a burn-in of {BURN_IN_TAUS}, {needed} needed"
            ),
            Reliability::NoSpread => write!(f, "every sample equal: no error can be estimated"),
            Reliability::UnreliableInputs { count } => {
                write!(f, "{count} of its inputs have unreliable errors")
            }
            Reliability::Undefined => write!(f, "undefined"),
        }
    }
}

/// The fraction `hits / n` with its binomial (Wald) standard error
/// `sqrt(f (1 - f) / n)`, the effective sample size `n`, and its reliability
/// ([`Reliability::of_fraction`]: at least [`MIN_EVENTS`] of each outcome).
#[must_use]
pub fn binomial(hits: u64, n: u64) -> Estimate {
    let f = hits as f64 / n as f64;
    Estimate {
        value: f,
        std_error: (f * (1.0 - f) / n as f64).sqrt(),
        effective_samples: n as f64,
        reliability: Reliability::of_fraction(hits, n),
    }
}

/// The integrated autocorrelation time of a stored series with its window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutocorrelationTime {
    /// `tau = 1/2 + sum_{t=1}^{W} rho(t)`, in steps of the series.
    pub tau: f64,
    /// Sokal's self-consistent window `W`, the smallest with `W >= 6 tau(W)`.
    pub window: usize,
}

/// The integrated autocorrelation time of `xs` by Sokal's self-consistent window (see
/// the [module docs](self)), in steps of the series.
///
/// Returns `None` when the series is constant, has fewer than two values, or no window
/// up to its length satisfies `W >= 6 tau(W)` (the series is too short for its
/// correlations). The cost is `O(n W)`.
///
/// # Example
///
/// ```
/// use arching::stats::integrated_time;
///
/// // Independent values (a xorshift generator): tau = 1/2.
/// let mut u = 88172645463325252u64;
/// let xs: Vec<f64> = (0..10_000)
///     .map(|_| { u ^= u << 13; u ^= u >> 7; u ^= u << 17; (u >> 11) as f64 })
///     .collect();
/// let t = integrated_time(&xs).unwrap();
/// assert!((t.tau - 0.5).abs() < 0.1, "{t:?}");
/// ```
#[must_use]
pub fn integrated_time(xs: &[f64]) -> Option<AutocorrelationTime> {
    let n = xs.len();
    if n < 2 {
        return None;
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = xs.iter().map(|x| x - mean).collect();
    let c0 = d.iter().map(|x| x * x).sum::<f64>() / n as f64;
    if c0 <= 0.0 || !c0.is_finite() {
        return None;
    }
    let mut tau = 0.5;
    for t in 1..n {
        let ct = d[..n - t]
            .iter()
            .zip(&d[t..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / n as f64;
        tau += ct / c0;
        if t as f64 >= SOKAL_WINDOW * tau {
            return Some(AutocorrelationTime { tau, window: t });
        }
    }
    None
}

/// One dyadic segment's blocking hierarchy: `levels[k]` holds the means of its
/// consecutive blocks of `2^k` base batches; `pending[k]` the first block of a pair not
/// yet complete.
///
/// A saved `Segment` is checked on the way in: one pending entry per level, level
/// `k + 1` holding half (rounded down) of level `k`'s blocks, a pending block exactly
/// where a level holds an odd number, and no more base batches than values.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "SegmentRepr"))]
struct Segment {
    /// Every single value of the segment.
    values: Moments,
    levels: Vec<Moments>,
    #[cfg_attr(feature = "serde", serde(serialize_with = "serialize_pending"))]
    pending: Vec<Option<f64>>,
}

/// An `f64` saved through [`crate::serde_f64`] (NaN and infinities included).
#[cfg(feature = "serde")]
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
struct SavedF64(#[serde(with = "crate::serde_f64")] f64);

/// Writes the pending block means, `null` for none and every `f64` through
/// [`crate::serde_f64`].
#[cfg(feature = "serde")]
fn serialize_pending<S: serde::Serializer>(
    pending: &[Option<f64>],
    serializer: S,
) -> core::result::Result<S::Ok, S::Error> {
    serializer.collect_seq(pending.iter().map(|x| x.map(SavedF64)))
}

/// The serialized form of a `Segment`, checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct SegmentRepr {
    values: Moments,
    levels: Vec<Moments>,
    pending: Vec<Option<SavedF64>>,
}

#[cfg(feature = "serde")]
impl TryFrom<SegmentRepr> for Segment {
    type Error = Error;
    fn try_from(r: SegmentRepr) -> Result<Self> {
        let corrupt = |m: String| Error::corrupt("batch means segment", m);
        if r.pending.len() != r.levels.len() {
            return Err(corrupt(format!(
                "{} pending blocks for {} levels (expected one per level)",
                r.pending.len(),
                r.levels.len()
            )));
        }
        if let Some(k) = r.levels.iter().position(|l| l.count() == 0) {
            return Err(corrupt(format!("level {k} holds no blocks")));
        }
        for (k, (level, pending)) in r.levels.iter().zip(&r.pending).enumerate() {
            let n = level.count();
            if pending.is_some() != (n % 2 == 1) {
                return Err(corrupt(format!(
                    "level {k} holds {n} blocks but {} pending (expected one exactly \
                     when odd)",
                    if pending.is_some() { "one" } else { "none" }
                )));
            }
            if let Some(up) = r.levels.get(k + 1)
                && up.count() != n / 2
            {
                return Err(corrupt(format!(
                    "level {} holds {} blocks, level {k} {n} (expected {})",
                    k + 1,
                    up.count(),
                    n / 2
                )));
            }
        }
        if let Some(first) = r.levels.first()
            && first.count() > r.values.count()
        {
            return Err(corrupt(format!(
                "{} base batches of {} values",
                first.count(),
                r.values.count()
            )));
        }
        Ok(Segment {
            values: r.values,
            levels: r.levels,
            pending: r.pending.into_iter().map(|x| x.map(|v| v.0)).collect(),
        })
    }
}

impl Segment {
    fn add_batch(&mut self, mut mean: f64) {
        let mut k = 0;
        loop {
            if k == self.levels.len() {
                self.levels.push(Moments::new());
                self.pending.push(None);
            }
            self.levels[k].add(mean);
            match self.pending[k].take() {
                None => {
                    self.pending[k] = Some(mean);
                    return;
                }
                Some(first) => {
                    mean = 0.5 * (first + mean);
                    k += 1;
                }
            }
        }
    }
}

/// What one analysis of kept data found.
///
/// The standard error from batches of length `B` is
/// `sqrt(s_B^2 B / n * (1 + tau / B) * nu / (nu - 2))`, `nu` = batches - 1.
#[derive(Debug, Clone, Copy)]
struct Analysis {
    mean: f64,
    std_error: f64,
    /// In values.
    tau: f64,
    effective_samples: f64,
    batches: u64,
    batch_len: u64,
    reliability: Reliability,
}

/// The mean of a correlated series with a batch-means error that needs no tuning: the
/// batch length and the burn-in are chosen from the data (see the
/// [module docs](self)). Memory grows like `(log2 n)^2`, not with `n`.
///
/// A saved `BatchMeans` (`serde` feature) is checked on the way in against everything
/// [`with_base`](Self::with_base) and [`add`](Self::add) keep: a base of at least 1, a
/// partial batch shorter than the base, one segment per dyadic range of base batches
/// reached, each holding exactly its share of the values, batches and blocks, and sums
/// that are not NaN (or infinite) where the values they add up are finite.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "BatchMeansRepr"))]
pub struct BatchMeans {
    /// Values per base batch (the shortest batch considered).
    base: u64,
    count: u64,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    partial_sum: f64,
    partial_count: u64,
    /// Segment 0 holds base batch 0; segment `s >= 1` the base batches `[2^(s-1), 2^s)`.
    segments: Vec<Segment>,
}

/// The serialized form of [`BatchMeans`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct BatchMeansRepr {
    base: u64,
    count: u64,
    #[serde(with = "crate::serde_f64")]
    partial_sum: f64,
    partial_count: u64,
    segments: Vec<Segment>,
}

/// Whether the sums of a segment's values can be infinite or NaN although its moments
/// are finite: only when some value is within a factor `4 base` of `f64::MAX` (then
/// the moments bound no sum).
#[cfg(feature = "serde")]
fn sums_must_be_finite(values: &Moments, base: u64) -> bool {
    let n = values.count();
    let m2 = if n < 2 {
        0.0
    } else {
        values.variance() * (n - 1) as f64
    };
    // Every value lies within sqrt(m2) of the mean.
    let largest = values.mean().abs() + m2.sqrt();
    let cap = 4.0 * base as f64 * largest;
    n > 0 && cap.is_finite() && cap < f64::MAX
}

#[cfg(feature = "serde")]
impl TryFrom<BatchMeansRepr> for BatchMeans {
    type Error = Error;
    fn try_from(r: BatchMeansRepr) -> Result<Self> {
        let corrupt = |m: String| Error::corrupt("batch means", m);
        if r.base == 0 {
            return Err(corrupt("base 0 (expected >= 1)".to_string()));
        }
        if r.partial_count >= r.base {
            return Err(corrupt(format!(
                "partial batch of {} values with base {} (expected fewer than the base)",
                r.partial_count, r.base
            )));
        }
        let base = u128::from(r.base);
        let batches = u128::from(r.count / r.base);
        if u128::from(r.count) != batches * base + u128::from(r.partial_count) {
            return Err(corrupt(format!(
                "{} values with base {} but a partial batch of {} (expected {})",
                r.count,
                r.base,
                r.partial_count,
                r.count % r.base
            )));
        }
        if r.partial_count == 0 && r.partial_sum != 0.0 {
            return Err(corrupt(format!(
                "partial sum {} of no values (expected 0)",
                r.partial_sum
            )));
        }
        let expected = if r.count == 0 {
            0
        } else {
            Self::segment_of((r.count - 1) / r.base) + 1
        };
        if r.segments.len() != expected {
            return Err(corrupt(format!(
                "{} segments for {} values with base {} (expected {expected})",
                r.segments.len(),
                r.count,
                r.base
            )));
        }
        for (s, seg) in r.segments.iter().enumerate() {
            // Base batches [first, end) of segment s (at most 65 segments: u128 holds
            // 2^64 * base).
            let (first, end) = if s == 0 {
                (0u128, 1u128)
            } else {
                (1u128 << (s - 1), 1u128 << s)
            };
            let values = (u128::from(r.count).min(end * base) - first * base) as u64;
            if seg.values.count() != values {
                return Err(corrupt(format!(
                    "segment {s} holds {} values (expected {values})",
                    seg.values.count()
                )));
            }
            let complete = (batches.min(end) - first.min(batches)) as u64;
            let levels = (64 - complete.leading_zeros()) as usize;
            if seg.levels.len() != levels {
                return Err(corrupt(format!(
                    "segment {s} has {} levels for {complete} base batches (expected \
                     {levels})",
                    seg.levels.len()
                )));
            }
            // The segment's own check makes the other levels follow from level 0.
            if let Some(level) = seg.levels.first()
                && level.count() != complete
            {
                return Err(corrupt(format!(
                    "segment {s} holds {} base batches (expected {complete})",
                    level.count()
                )));
            }
            if sums_must_be_finite(&seg.values, r.base) {
                let bad = seg.levels.iter().any(|l| !l.mean().is_finite())
                    || seg.pending.iter().flatten().any(|x| !x.is_finite());
                if bad {
                    return Err(corrupt(format!(
                        "segment {s} has a batch mean that is not finite although its \
                         values are (mean {}, variance {})",
                        seg.values.mean(),
                        seg.values.variance()
                    )));
                }
            }
        }
        if r.partial_count > 0
            && let Some(last) = r.segments.last()
            && !r.partial_sum.is_finite()
            && (r.partial_sum.is_nan() && last.values.mean().is_finite()
                || sums_must_be_finite(&last.values, r.base))
        {
            return Err(corrupt(format!(
                "partial sum {} although the last segment's values are finite (mean {}, \
                 variance {})",
                r.partial_sum,
                last.values.mean(),
                last.values.variance()
            )));
        }
        Ok(BatchMeans {
            base: r.base,
            count: r.count,
            partial_sum: r.partial_sum,
            partial_count: r.partial_count,
            segments: r.segments,
        })
    }
}

impl Default for BatchMeans {
    fn default() -> Self {
        Self::new()
    }
}

impl BatchMeans {
    /// An accumulator considering every batch length `2^k` (fully automatic).
    #[must_use]
    pub fn new() -> Self {
        Self::with_base(1)
    }

    /// An accumulator whose batches are `base * 2^k` values long (`base` is raised to 1
    /// if 0). `base > 1` only saves work; it never changes which batch length is
    /// chosen by more than the rounding to a multiple of `base`.
    #[must_use]
    pub fn with_base(base: u64) -> Self {
        Self {
            base: base.max(1),
            count: 0,
            partial_sum: 0.0,
            partial_count: 0,
            segments: Vec::new(),
        }
    }

    /// The shortest batch length considered.
    #[must_use]
    pub fn base(&self) -> u64 {
        self.base
    }

    fn segment_of(batch: u64) -> usize {
        (64 - batch.leading_zeros()) as usize
    }

    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        let batch = self.count / self.base;
        let s = Self::segment_of(batch);
        if s >= self.segments.len() {
            self.segments.resize_with(s + 1, Segment::default);
        }
        self.count += 1;
        self.segments[s].values.add(x);
        self.partial_sum += x;
        self.partial_count += 1;
        if self.partial_count == self.base {
            let mean = self.partial_sum / self.base as f64;
            self.segments[s].add_batch(mean);
            self.partial_sum = 0.0;
            self.partial_count = 0;
        }
    }

    /// The number of values added.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The values discarded as burn-in by [`estimate`](Self::estimate).
    #[must_use]
    pub fn burn_in(&self) -> u64 {
        self.choose().0
    }

    /// The integrated autocorrelation time (in values) from the chosen batch length,
    /// `B s_B^2 / (2 s_1^2)`; NaN when it cannot be estimated.
    #[must_use]
    pub fn autocorrelation_time(&self) -> f64 {
        self.choose().1.tau
    }

    /// The number of batches of the chosen length after the burn-in.
    #[must_use]
    pub fn batches(&self) -> u64 {
        self.choose().1.batches
    }

    /// The chosen batch length, in values (0 when none could be chosen).
    #[must_use]
    pub fn batch_len(&self) -> u64 {
        self.choose().1.batch_len
    }

    /// The mean after the burn-in, its batch-means standard error, the effective sample
    /// size `n / (2 tau)` and whether it is reliable: [`Reliability::TooFewBatches`]
    /// when the series is too short for [`MIN_BATCHES`] batches of [`BATCH_TAUS`]
    /// autocorrelation times after a burn-in of [`BURN_IN_TAUS`]. An unreliable
    /// estimate carries the error from the longest batches available, a lower bound at
    /// best.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        let a = self.choose().1;
        Estimate {
            value: a.mean,
            std_error: a.std_error,
            effective_samples: a.effective_samples,
            reliability: a.reliability,
        }
    }

    /// Checks, for a saved accumulator, that the values it holds could all lie in
    /// `lo ..= hi`: every mean it keeps (of the values, of the batches and blocks, and
    /// the partial batch's sum) lies in that range, to a relative `1e-9` of rounding.
    /// Returns what lies outside.
    #[cfg(feature = "serde")]
    pub(crate) fn check_within(&self, lo: f64, hi: f64) -> core::result::Result<(), String> {
        let slack = 1e-9 * lo.abs().max(hi.abs()).max(1.0);
        let inside = |x: f64| x >= lo - slack && x <= hi + slack;
        for (s, seg) in self.segments.iter().enumerate() {
            let means = core::iter::once(&seg.values)
                .chain(&seg.levels)
                .map(Moments::mean)
                .chain(seg.pending.iter().flatten().copied());
            for x in means {
                if !inside(x) {
                    return Err(format!(
                        "segment {s} has a mean {x} outside the range {lo}..={hi} of the values"
                    ));
                }
            }
        }
        let n = self.partial_count as f64;
        if self.partial_count > 0
            && !(self.partial_sum >= n * (lo - slack) && self.partial_sum <= n * (hi + slack))
        {
            return Err(format!(
                "the partial batch of {} values adds up to {}, outside {}..={}",
                self.partial_count,
                self.partial_sum,
                n * lo,
                n * hi
            ));
        }
        Ok(())
    }

    /// The start (in values) of segment `s`.
    fn start_of(&self, s: usize) -> u64 {
        if s == 0 { 0 } else { self.base << (s - 1) }
    }

    /// The burn-in and the analysis of what follows it.
    fn choose(&self) -> (u64, Analysis) {
        let all = self.analyse(0);
        if !all.reliability.is_reliable() {
            return (0, all);
        }
        for s in 1..self.segments.len() {
            let burn = self.start_of(s);
            let a = self.analyse(s);
            if !a.reliability.is_reliable() {
                // Too little left after this burn-in; the shorter one was not enough.
                let batches = a.batches.min(MIN_BATCHES - 1);
                return (
                    burn,
                    Analysis {
                        reliability: Reliability::TooFewBatches {
                            batches,
                            needed: MIN_BATCHES,
                        },
                        ..a
                    },
                );
            }
            if burn as f64 >= BURN_IN_TAUS * a.tau {
                return (burn, a);
            }
        }
        // No burn-in was long enough and still left enough batches.
        (
            0,
            Analysis {
                reliability: Reliability::TooFewBatches {
                    batches: 0,
                    needed: MIN_BATCHES,
                },
                ..all
            },
        )
    }

    /// The analysis of the segments from `first` on.
    fn analyse(&self, first: usize) -> Analysis {
        let mut values = Moments::new();
        let mut levels: Vec<Moments> = Vec::new();
        for seg in self.segments.iter().skip(first) {
            values.merge(&seg.values);
            if levels.len() < seg.levels.len() {
                levels.resize(seg.levels.len(), Moments::new());
            }
            for (l, m) in levels.iter_mut().zip(&seg.levels) {
                l.merge(m);
            }
        }
        let n = values.count();
        let mean = values.mean();
        let var1 = values.variance();
        let undefined = |reliability| Analysis {
            mean,
            std_error: values.std_error(),
            tau: f64::NAN,
            effective_samples: n as f64,
            batches: 0,
            batch_len: 0,
            reliability,
        };
        if n < 2 {
            return undefined(Reliability::TooFewBatches {
                batches: 0,
                needed: MIN_BATCHES,
            });
        }
        if var1 == 0.0 {
            return Analysis {
                tau: 0.5,
                ..undefined(Reliability::NoSpread)
            };
        }
        if !var1.is_finite() {
            return undefined(Reliability::Undefined);
        }
        let tau_at = |k: usize| -> Option<f64> {
            let level = levels.get(k).filter(|l| l.count() >= 2)?;
            Some((self.base << k) as f64 * level.variance() / (2.0 * var1))
        };
        let mut fallback: Option<Analysis> = None;
        for (k, level) in levels.iter().enumerate() {
            let nk = level.count();
            if nk < 2 {
                break;
            }
            let len = self.base << k;
            let vk = level.variance();
            // The window criterion looks one level up as well: the estimate at `len`
            // alone is biased low, and choosing the first `len` where it happens to be
            // low would pick error bars that are too small.
            let tau = tau_at(k)
                .unwrap_or(f64::NAN)
                .max(tau_at(k + 1).unwrap_or(0.0));
            // First-order correction of the batch-means deficit `tau / len` (exact for
            // exponential correlations), and the Student factor `nu / (nu - 2)` of
            // `nu = nk - 1` degrees of freedom, so that the z-scores have unit variance.
            let nu = (nk - 1) as f64;
            let student = if nu > 2.0 { nu / (nu - 2.0) } else { f64::NAN };
            let var_mean = vk * len as f64 / n as f64 * (1.0 + tau / len as f64) * student;
            let std_error = var_mean.sqrt();
            let a = Analysis {
                mean,
                std_error,
                tau,
                effective_samples: var1 / (std_error * std_error),
                batches: nk,
                batch_len: len,
                reliability: Reliability::Reliable,
            };
            if len as f64 >= BATCH_TAUS * tau {
                if nk >= MIN_BATCHES {
                    return a;
                }
                return Analysis {
                    reliability: Reliability::TooFewBatches {
                        batches: nk,
                        needed: MIN_BATCHES,
                    },
                    ..a
                };
            }
            fallback = Some(a);
        }
        let a = fallback.unwrap_or_else(|| undefined(Reliability::Undefined));
        Analysis {
            batches: 0,
            reliability: Reliability::TooFewBatches {
                batches: 0,
                needed: MIN_BATCHES,
            },
            ..a
        }
    }
}

/// How often error bars cover a known truth: z-scores `(value - truth) / std_error`
/// over independent replicas, their mean and standard deviation, and the fractions
/// within 1 and 2 standard errors.
///
/// Unreliable estimates are counted apart ([`unreliable`](Self::unreliable)) and left
/// out of the statistics: they claim no error bar.
///
/// # Example
///
/// ```
/// use arching::Estimate;
/// use arching::stats::Coverage;
///
/// let mut c = Coverage::new();
/// for z in [-1.5, -0.5, 0.2, 0.7, 2.5] {
///     c.add(&Estimate::new(1.0 + 0.1 * z, 0.1), 1.0);
/// }
/// assert_eq!(c.used(), 5);
/// assert_eq!(c.within(1.0), 0.6); // -0.5, 0.2 and 0.7
/// assert_eq!(c.within(2.0), 0.8);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Coverage {
    z: Moments,
    within_1: u64,
    within_2: u64,
    unreliable: u64,
    truth_error: f64,
    inverse_errors: f64,
}

/// The ideal 1-sigma coverage of a normal error bar, `erf(1 / sqrt 2)`.
pub const ONE_SIGMA: f64 = 0.682_689_492_137_086;
/// The ideal 2-sigma coverage of a normal error bar, `erf(sqrt 2)`.
pub const TWO_SIGMA: f64 = 0.954_499_736_103_642;

impl Coverage {
    /// No replicas yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// A truth that is itself an estimate (a long reference run) with standard error
    /// `sigma`: its error shifts every z-score alike, by `(truth error) / std_error`,
    /// which [`mean_z`](Self::mean_z) adds to its sampling error. 0 by default.
    #[must_use]
    pub fn with_truth_error(mut self, sigma: f64) -> Self {
        self.truth_error = sigma;
        self
    }

    /// Adds one replica's estimate of `truth`.
    pub fn add(&mut self, e: &Estimate, truth: f64) {
        if !e.is_reliable() {
            self.unreliable += 1;
            return;
        }
        self.inverse_errors += 1.0 / e.std_error;
        let z = (e.value - truth) / e.std_error;
        self.z.add(z);
        self.within_1 += u64::from(z.abs() <= 1.0);
        self.within_2 += u64::from(z.abs() <= 2.0);
    }

    /// Replicas seen, reliable or not.
    #[must_use]
    pub fn replicas(&self) -> u64 {
        self.z.count() + self.unreliable
    }

    /// Replicas whose estimate was reliable (the ones the statistics use).
    #[must_use]
    pub fn used(&self) -> u64 {
        self.z.count()
    }

    /// Replicas whose estimate said it was not reliable.
    #[must_use]
    pub fn unreliable(&self) -> u64 {
        self.unreliable
    }

    /// The mean z-score, with its sampling error `1 / sqrt(m)` (ideal 0); with a truth
    /// error `s` ([`with_truth_error`](Self::with_truth_error)),
    /// `sqrt(1 / m + (s <1 / std_error>)^2)`.
    #[must_use]
    pub fn mean_z(&self) -> Estimate {
        let m = self.used() as f64;
        let shift = self.truth_error * self.inverse_errors / m;
        Estimate::new(self.z.mean(), (1.0 / m + shift * shift).sqrt())
    }

    /// The standard deviation of the z-scores, with its sampling error
    /// `1 / sqrt(2 (m - 1))` for normal z-scores (ideal 1).
    #[must_use]
    pub fn sd_z(&self) -> Estimate {
        let m = self.used() as f64;
        Estimate::new(self.z.variance().sqrt(), 1.0 / (2.0 * (m - 1.0)).sqrt())
    }

    /// The fraction of z-scores with `|z| <= k`, for `k` = 1 or 2 (NaN otherwise).
    #[must_use]
    pub fn within(&self, k: f64) -> f64 {
        let hits = if k == 1.0 {
            self.within_1
        } else if k == 2.0 {
            self.within_2
        } else {
            return f64::NAN;
        };
        hits as f64 / self.used() as f64
    }

    /// The 1-sigma coverage with its binomial sampling error around the ideal
    /// [`ONE_SIGMA`].
    #[must_use]
    pub fn one_sigma(&self) -> Estimate {
        let m = self.used() as f64;
        Estimate::new(self.within(1.0), (ONE_SIGMA * (1.0 - ONE_SIGMA) / m).sqrt())
    }

    /// The 2-sigma coverage with its binomial sampling error around the ideal
    /// [`TWO_SIGMA`].
    #[must_use]
    pub fn two_sigma(&self) -> Estimate {
        let m = self.used() as f64;
        Estimate::new(self.within(2.0), (TWO_SIGMA * (1.0 - TWO_SIGMA) / m).sqrt())
    }

    /// The largest deviation from the ideal (mean z 0, sd 1, coverages [`ONE_SIGMA`] and
    /// [`TWO_SIGMA`]) among the four statistics, in units of its sampling error.
    #[must_use]
    pub fn worst_deviation(&self) -> f64 {
        let dev = |e: Estimate, ideal: f64| ((e.value - ideal) / e.std_error).abs();
        dev(self.mean_z(), 0.0)
            .max(dev(self.sd_z(), 1.0))
            .max(dev(self.one_sigma(), ONE_SIGMA))
            .max(dev(self.two_sigma(), TWO_SIGMA))
    }
}

/// A value with its standard error, the effective number of independent samples behind
/// it, and whether the error bar can be trusted.
///
/// `Display` prints `value +- std_error` for a reliable estimate (with `{:#}`, also the
/// effective sample size), and otherwise the value with the reason there is no error bar
/// (for example `0.5945 (no error bar: not enough samples: 2 batches ...)`), never a
/// small number that only looks like one.
///
/// # Example
///
/// ```
/// use arching::Estimate;
/// use arching::stats::Reliability;
///
/// let e = Estimate::new(0.25, 0.01).with_effective_samples(1875.0);
/// assert_eq!(format!("{e:.2}"), "0.25 +- 0.01");
/// assert_eq!(format!("{e:#.2}"), "0.25 +- 0.01 (n_eff = 1875)");
/// let short = e.with_reliability(Reliability::TooFewBatches { batches: 2, needed: 20 });
/// assert!(format!("{short:.2}").starts_with("0.25 (no error bar: not enough samples"));
/// ```
///
/// Two estimates are equal (`==`) when they are the same numbers bit for bit, NaN
/// included, and equally reliable: the same seed gives equal estimates even where the
/// effective sample size or the error is undefined (NaN).
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimate {
    /// The estimate.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub value: f64,
    /// Its standard error (NaN when it cannot be estimated from the data; when
    /// [`reliability`](Self::reliability) is not reliable, a lower bound at best).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub std_error: f64,
    /// The effective number of independent samples behind the estimate,
    /// `variance of one sample / std_error^2` (the number of samples for independent
    /// ones, `n / (2 tau)` for a correlated series); NaN where it has no meaning (a
    /// fitted root, a propagated quantity).
    #[cfg_attr(feature = "serde", serde(default = "nan", with = "crate::serde_f64"))]
    pub effective_samples: f64,
    /// Whether the error bar can be trusted, and why not.
    #[cfg_attr(feature = "serde", serde(default))]
    pub reliability: Reliability,
}

#[cfg(feature = "serde")]
fn nan() -> f64 {
    f64::NAN
}

impl Estimate {
    /// `value +- std_error`, reliable when both are finite ([`Reliability::Undefined`]
    /// otherwise), with no effective sample size (NaN).
    #[must_use]
    pub fn new(value: f64, std_error: f64) -> Self {
        let reliability = if value.is_finite() && std_error.is_finite() {
            Reliability::Reliable
        } else {
            Reliability::Undefined
        };
        Self {
            value,
            std_error,
            effective_samples: f64::NAN,
            reliability,
        }
    }

    /// With the effective sample size `n`.
    #[must_use]
    pub fn with_effective_samples(mut self, n: f64) -> Self {
        self.effective_samples = n;
        self
    }

    /// With the reliability `r`.
    #[must_use]
    pub fn with_reliability(mut self, r: Reliability) -> Self {
        self.reliability = r;
        self
    }

    /// Whether the error bar can be trusted.
    #[must_use]
    pub fn is_reliable(&self) -> bool {
        self.reliability.is_reliable()
    }

    /// `a + b x` of the estimate `x`: the error scaled by `|b|`, the effective sample
    /// size and the reliability kept.
    #[must_use]
    pub fn affine(self, a: f64, b: f64) -> Self {
        Self {
            value: a + b * self.value,
            std_error: b.abs() * self.std_error,
            ..self
        }
    }
}

impl PartialEq for Estimate {
    fn eq(&self, other: &Self) -> bool {
        self.value.to_bits() == other.value.to_bits()
            && self.std_error.to_bits() == other.std_error.to_bits()
            && self.effective_samples.to_bits() == other.effective_samples.to_bits()
            && self.reliability == other.reliability
    }
}

impl fmt::Display for Estimate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let value = |f: &mut fmt::Formatter<'_>, x: f64| match f.precision() {
            Some(p) => write!(f, "{x:.p$}"),
            None => write!(f, "{x}"),
        };
        if self.value.is_nan() {
            return match self.reliability {
                Reliability::Reliable | Reliability::Undefined => write!(f, "undefined (NaN)"),
                r => write!(f, "undefined ({r})"),
            };
        }
        value(f, self.value)?;
        match self.reliability {
            Reliability::Reliable => {
                write!(f, " +- ")?;
                value(f, self.std_error)?;
                if f.alternate() && self.effective_samples.is_finite() {
                    write!(f, " (n_eff = {:.0})", self.effective_samples)?;
                }
                Ok(())
            }
            Reliability::NoSpread => write!(f, " (no error bar: {})", self.reliability),
            r => write!(f, " (no error bar: {r})"),
        }
    }
}

/// Streaming mean, variance and skewness (Welford's algorithm, with Pebay's update of
/// the third moment).
///
/// A saved `Moments` is checked on the way in: no values means mean, `m2` and `m3` are
/// 0, and `m2` (the sum of squared deviations) is not negative.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "MomentsRepr"))]
pub struct Moments {
    count: u64,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    mean: f64,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    m2: f64,
    /// The sum of cubed deviations (absent in files written before it existed: 0).
    #[cfg_attr(feature = "serde", serde(default, with = "crate::serde_f64"))]
    m3: f64,
}

/// The serialized form of [`Moments`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct MomentsRepr {
    count: u64,
    #[serde(with = "crate::serde_f64")]
    mean: f64,
    #[serde(with = "crate::serde_f64")]
    m2: f64,
    #[serde(default, with = "crate::serde_f64")]
    m3: f64,
}

#[cfg(feature = "serde")]
impl TryFrom<MomentsRepr> for Moments {
    type Error = Error;
    fn try_from(r: MomentsRepr) -> Result<Self> {
        if r.count == 0 && (r.mean != 0.0 || r.m2 != 0.0 || r.m3 != 0.0) {
            return Err(Error::corrupt(
                "moments",
                format!("no values but mean {}, m2 {} and m3 {}", r.mean, r.m2, r.m3),
            ));
        }
        // Only an overflowing mean (values near f64::MAX) makes `add` leave m2 < 0.
        if r.m2 < 0.0 && r.mean.is_finite() {
            return Err(Error::corrupt(
                "moments",
                format!("negative sum of squared deviations m2 = {}", r.m2),
            ));
        }
        Ok(Moments {
            count: r.count,
            mean: r.mean,
            m2: r.m2,
            m3: r.m3,
        })
    }
}

impl Moments {
    /// No data yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one value. (The count saturates at `u64::MAX`, which no run reaches.)
    pub fn add(&mut self, x: f64) {
        self.count = self.count.saturating_add(1);
        let delta = x - self.mean;
        let n = self.count as f64;
        let delta_n = delta / n;
        self.m3 += delta * delta_n * delta_n * (n - 1.0) * (n - 2.0) - 3.0 * delta_n * self.m2;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (x - self.mean);
    }

    /// The number of values.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The mean (NaN with no data).
    #[must_use]
    pub fn mean(&self) -> f64 {
        if self.count == 0 { f64::NAN } else { self.mean }
    }

    /// The unbiased sample variance (NaN with fewer than two values).
    #[must_use]
    pub fn variance(&self) -> f64 {
        if self.count < 2 {
            f64::NAN
        } else {
            self.m2 / (self.count - 1) as f64
        }
    }

    /// The sample skewness `g1 = sqrt(n) m3 / m2^(3/2)` (NaN with fewer than three
    /// values or no spread).
    #[must_use]
    pub fn skewness(&self) -> f64 {
        if self.count < 3 || self.m2 <= 0.0 {
            f64::NAN
        } else {
            (self.count as f64).sqrt() * self.m3 / self.m2.powf(1.5)
        }
    }

    /// The standard error of the mean, `sqrt(variance / count)`, for independent values.
    #[must_use]
    pub fn std_error(&self) -> f64 {
        (self.variance() / self.count as f64).sqrt()
    }

    /// Adds every value `other` holds (Chan's parallel formula): the result is as if
    /// the values of both had been added to one.
    pub fn merge(&mut self, other: &Moments) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        let d = other.mean - self.mean;
        self.m3 += other.m3
            + d * d * d * na * nb * (na - nb) / (n * n)
            + 3.0 * d * (na * other.m2 - nb * self.m2) / n;
        self.mean += d * nb / n;
        self.m2 += other.m2 + d * d * na * nb / n;
        self.count += other.count;
    }

    /// The mean with its standard error for independent values, the effective sample
    /// size `count`, and its reliability ([`Reliability::of_mean`]: at least
    /// [`MIN_SAMPLES`] values, with some spread, and enough
    /// of them for their skewness).
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        Estimate {
            value: self.mean(),
            std_error: self.std_error(),
            effective_samples: self.count as f64,
            reliability: Reliability::of_mean(self.count, self.variance(), self.skewness()),
        }
    }
}

/// Values below this are counted exactly, one bin each.
const LINEAR_BINS: u64 = 1024;
/// Above [`LINEAR_BINS`], each octave `[2^o, 2^(o+1))` is split into this many bins.
const SUB_BINS: u64 = 64;
const LINEAR_OCTAVE: u32 = 10; // 2^10 = LINEAR_BINS
const SUB_BITS: u32 = 6; // 2^6 = SUB_BINS

/// A histogram of non-negative integers (return times, slip heights, intervals) with
/// bounded memory.
///
/// Values below 1024 have a bin each; above, each octave `[2^o, 2^(o+1))` has 64
/// equal bins (a relative resolution better than 1/64). At most 4,480 bins exist
/// whatever the data, and [`survival`](Self::survival) is exact at every bin's lower
/// edge.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "HistogramRepr"))]
pub struct Histogram {
    counts: Vec<u64>,
    total: u64,
}

/// One bin of a [`Histogram`]: the values `lower ..= upper` and how many fell in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Bin {
    /// The smallest value in the bin.
    pub lower: u64,
    /// The largest value in the bin.
    pub upper: u64,
    /// The number of values in the bin.
    pub count: u64,
}

/// The serialized form of a [`Histogram`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct HistogramRepr {
    counts: Vec<u64>,
    total: u64,
}

#[cfg(feature = "serde")]
impl TryFrom<HistogramRepr> for Histogram {
    type Error = Error;
    fn try_from(r: HistogramRepr) -> Result<Self> {
        let max = Histogram::bin_of(u64::MAX) + 1;
        if r.counts.len() > max {
            return Err(Error::corrupt(
                "histogram",
                format!("{} bins: at most {max}", r.counts.len()),
            ));
        }
        let sum = r.counts.iter().try_fold(0u64, |a, &c| a.checked_add(c));
        if sum != Some(r.total) {
            return Err(Error::corrupt(
                "histogram",
                format!(
                    "total {} is not the sum of the bin counts ({})",
                    r.total,
                    sum.map_or_else(|| "over u64::MAX".to_string(), |s| s.to_string())
                ),
            ));
        }
        if r.counts.last() == Some(&0) {
            return Err(Error::corrupt(
                "histogram",
                "the last bin is empty (bins are kept only up to the last value added)",
            ));
        }
        Ok(Histogram {
            counts: r.counts,
            total: r.total,
        })
    }
}

impl Histogram {
    /// An empty histogram.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    fn bin_of(v: u64) -> usize {
        if v < LINEAR_BINS {
            v as usize
        } else {
            let o = 63 - v.leading_zeros(); // >= 10
            let sub = (v >> (o - SUB_BITS)) & (SUB_BINS - 1);
            (LINEAR_BINS + u64::from(o - LINEAR_OCTAVE) * SUB_BINS + sub) as usize
        }
    }

    fn lower_of(bin: usize) -> u64 {
        let b = bin as u64;
        if b < LINEAR_BINS {
            b
        } else {
            let o = (b - LINEAR_BINS) / SUB_BINS + u64::from(LINEAR_OCTAVE);
            let sub = (b - LINEAR_BINS) % SUB_BINS;
            (1u64 << o) + (sub << (o - u64::from(SUB_BITS)))
        }
    }

    fn upper_of(bin: usize) -> u64 {
        let b = bin as u64;
        if b < LINEAR_BINS {
            b
        } else {
            let o = (b - LINEAR_BINS) / SUB_BINS + u64::from(LINEAR_OCTAVE);
            // width - 1 first: the last bin ends exactly at u64::MAX.
            Self::lower_of(bin) + ((1u64 << (o - u64::from(SUB_BITS))) - 1)
        }
    }

    /// Adds one value. (A histogram holding `u64::MAX` values, which no run reaches,
    /// takes no more.)
    pub fn add(&mut self, v: u64) {
        if self.total == u64::MAX {
            return;
        }
        let b = Self::bin_of(v);
        if b >= self.counts.len() {
            self.counts.resize(b + 1, 0);
        }
        self.counts[b] += 1;
        self.total += 1;
    }

    /// The number of values added.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The non-empty bins, in increasing order.
    pub fn bins(&self) -> impl Iterator<Item = Bin> + '_ {
        self.counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(b, &count)| Bin {
                lower: Self::lower_of(b),
                upper: Self::upper_of(b),
                count,
            })
    }

    /// The number of values `>= x`: exact when `x` is the lower edge of a bin (every
    /// `x < 1024` is); otherwise the values of `x`'s own bin are left out, a lower bound
    /// off by at most that bin's count.
    #[must_use]
    pub fn count_at_least(&self, x: u64) -> u64 {
        // Bins entirely at or above x, plus the part of x's own bin that is exact.
        let b = Self::bin_of(x);
        let above: u64 = self.counts.iter().skip(b + 1).sum();
        let own = self.counts.get(b).copied().unwrap_or(0);
        if Self::lower_of(b) == x {
            above + own
        } else {
            above
        }
    }

    /// The integrated histogram `P(X >= x)` at the lower edge `x` of every non-empty
    /// bin, in increasing `x` (exact there).
    #[must_use]
    pub fn survival(&self) -> Vec<(u64, f64)> {
        let mut remaining = self.total;
        let n = self.total as f64;
        let mut out = Vec::new();
        for (b, &c) in self.counts.iter().enumerate() {
            if c > 0 {
                out.push((Self::lower_of(b), remaining as f64 / n));
                remaining -= c;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_bins_cover_every_value_once() {
        let mut prev_upper = None;
        for b in 0..4000usize {
            let (lo, hi) = (Histogram::lower_of(b), Histogram::upper_of(b));
            assert!(lo <= hi);
            if let Some(u) = prev_upper {
                assert_eq!(lo, u + 1, "bin {b}");
            }
            assert_eq!(Histogram::bin_of(lo), b);
            assert_eq!(Histogram::bin_of(hi), b);
            prev_upper = Some(hi);
        }
        assert!(Histogram::bin_of(u64::MAX) < 4480);
    }

    fn xorshift(mut u: u64) -> impl FnMut() -> f64 {
        move || {
            u ^= u << 13;
            u ^= u >> 7;
            u ^= u << 17;
            (u >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn sokal_window_finds_the_markov_time() {
        // Flip with probability 0.05: rho(t) = 0.9^t, tau = (1 + 0.9) / (2 * 0.1) = 9.5.
        let mut next = xorshift(7);
        let mut s = 0.0;
        let xs: Vec<f64> = (0..400_000)
            .map(|_| {
                if next() < 0.05 {
                    s = 1.0 - s;
                }
                s
            })
            .collect();
        let t = integrated_time(&xs).unwrap();
        // Sokal's relative error sqrt(2 (2W + 1) / n) = 1.5% here; 5 sigma = 7.5%.
        assert!((t.tau - 9.5).abs() < 0.075 * 9.5, "{t:?}");
        let mut b = BatchMeans::new();
        xs.iter().for_each(|&x| b.add(x));
        let tau = b.autocorrelation_time();
        // Blocking at B >= 10 tau falls short by about tau / B <= 10%; its own relative
        // error sqrt(2 / batches) is about 3% with the ~1600 batches here.
        assert!(tau < 9.5 * 1.1 && tau > 9.5 * 0.8, "{tau}");
        assert!(b.estimate().is_reliable());
        assert!(b.burn_in() as f64 >= 20.0 * tau && (b.burn_in() as f64) < 40.0 * tau);
    }

    #[test]
    fn short_series_say_so() {
        let mut next = xorshift(9);
        let mut s = 0.0;
        let mut b = BatchMeans::new();
        // tau = 9.5 needs 20 batches of >= 95 values, about 2,500 values and a burn-in.
        for _ in 0..1000 {
            if next() < 0.05 {
                s = 1.0 - s;
            }
            b.add(s);
        }
        let e = b.estimate();
        assert!(
            matches!(e.reliability, Reliability::TooFewBatches { .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("not enough samples"), "{e}");
    }

    #[test]
    fn constant_and_empty_series() {
        let mut b = BatchMeans::new();
        assert!(b.estimate().value.is_nan());
        assert!(!b.estimate().is_reliable());
        for _ in 0..100 {
            b.add(1.0);
        }
        let e = b.estimate();
        assert_eq!(e.value, 1.0);
        assert_eq!(e.reliability, Reliability::NoSpread);
    }

    #[test]
    fn base_batches_agree_with_single_values() {
        let mut next = xorshift(3);
        let (mut a, mut b) = (BatchMeans::new(), BatchMeans::with_base(4));
        let mut s = 0.0;
        for _ in 0..100_000 {
            if next() < 0.1 {
                s = 1.0 - s;
            }
            a.add(s);
            b.add(s);
        }
        assert_eq!(a.count(), b.count());
        // Same batch lengths from 4 on, so the same choice and the same numbers.
        assert_eq!(a.batch_len(), b.batch_len());
        assert!((a.estimate().std_error - b.estimate().std_error).abs() < 1e-12);
    }

    #[test]
    fn fractions_and_means_say_when_too_few() {
        assert!(Reliability::of_fraction(50, 100).is_reliable());
        assert_eq!(
            Reliability::of_fraction(3, 100),
            Reliability::TooFewEvents {
                events: 3,
                needed: 10
            }
        );
        assert_eq!(Reliability::of_fraction(100, 100), Reliability::NoSpread);
        assert!(!Reliability::of_fraction(0, 0).is_reliable());
        assert!(!Reliability::of_mean(5, 1.0, 0.0).is_reliable());
        assert!(Reliability::of_mean(20, 1.0, 0.0).is_reliable());
        // Skewness 2 (exponential samples) needs about 300: 100 (2 - 2 sqrt(6 / n))^2.
        assert!(!Reliability::of_mean(250, 1.0, 2.0).is_reliable());
        assert!(Reliability::of_mean(320, 1.0, 2.0).is_reliable());
    }

    #[test]
    fn coverage_of_exact_normal_z() {
        // z-scores at the quantiles of a normal law: coverage as ideal to O(1/m).
        let mut c = Coverage::new();
        let m = 2000;
        for j in 0..m {
            let p = (j as f64 + 0.5) / m as f64;
            // Inverse normal CDF by bisection on erf (Abramowitz-Stegun 7.1.26 is too
            // coarse for a test of itself): 60 halvings of [-10, 10].
            let (mut lo, mut hi) = (-10.0f64, 10.0f64);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if normal_cdf(mid) < p {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            c.add(&Estimate::new(0.5 * (lo + hi), 1.0), 0.0);
        }
        assert!(c.worst_deviation() < 0.5, "{c:?}");
        let mut bad = Coverage::new();
        for j in 0..m {
            // Error bars half the true spread: coverage far below ideal.
            let z = ((j % 7) as f64 - 3.0) / 2.0;
            bad.add(&Estimate::new(z, 0.5), 0.0);
        }
        assert!(bad.worst_deviation() > 10.0);
    }

    #[test]
    fn truth_error_widens_the_mean_z_only() {
        let mut exact = Coverage::new();
        let mut rough = Coverage::new().with_truth_error(0.5);
        for z in [-1.0, 0.0, 1.0, 0.5] {
            exact.add(&Estimate::new(z, 1.0), 0.0);
            rough.add(&Estimate::new(z, 1.0), 0.0);
        }
        // 1/m = 0.25 and (0.5 * 1)^2 = 0.25: sqrt(0.5).
        assert!((exact.mean_z().std_error - 0.5).abs() < 1e-15);
        assert!((rough.mean_z().std_error - 0.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(exact.sd_z().value, rough.sd_z().value);
        assert_eq!(exact.sd_z().std_error, rough.sd_z().std_error);
    }

    /// The normal CDF via a series of erf (enough for the test above).
    fn normal_cdf(x: f64) -> f64 {
        // erf by its Taylor series for |x| <= 3, else by the asymptotic tail.
        let y = x / core::f64::consts::SQRT_2;
        let erf = if y.abs() < 3.0 {
            let (mut term, mut sum) = (y, y);
            for n in 1..200 {
                term *= -y * y / n as f64;
                sum += term / (2 * n + 1) as f64;
            }
            sum * 2.0 / core::f64::consts::PI.sqrt()
        } else {
            y.signum()
        };
        0.5 * (1.0 + erf)
    }
}
