//! Observers of the stick-slip process and streaming accumulators ([docs/MODEL.md section 5](crate::model)).
//!
//! An [`Observer`] implements only the hooks it cares about; the others default to
//! doing nothing. Observers combine in one pass as tuples `(a, b, ...)` or through the
//! [`Observables`] bundle, which collects everything the paper measures. Accumulators
//! stream: their memory does not grow with the length of the run (histograms have a
//! bounded number of bins), except for [`ForceTrace`], the one that is asked to keep a
//! trace.

use core::fmt;

use crate::error::{Error, Result};
use crate::process::{Phase, Return, SlipEvent, Step};
use crate::stats::{BatchMeans, Reliability};

/// Hooks called by [`StickSlipProcess`](crate::StickSlipProcess) as it runs. Every hook
/// does nothing by default.
///
/// # Example
///
/// An observer that keeps the largest slip event, run together with the crate's own
/// accumulators in one pass (a tuple of observers is an observer):
///
/// ```
/// use arching::{Observer, Params, ReturnTimes, SlipEvent, StickSlipProcess};
///
/// #[derive(Default)]
/// struct LargestSlip(u64);
///
/// impl Observer for LargestSlip {
///     fn on_slip_event_end(&mut self, event: &SlipEvent) {
///         self.0 = self.0.max(event.height);
///     }
/// }
///
/// let params = Params::builder().with_half_width(8).with_alpha(0.5).build()?;
/// let mut process = StickSlipProcess::new(params, 11)?;
/// let (mut largest, mut returns) = (LargestSlip::default(), ReturnTimes::new());
/// process.run_until_time(2000, &mut (&mut largest, &mut returns))?;
/// assert!(largest.0 >= 1 && returns.count() >= 1);
/// # Ok::<(), arching::Error>(())
/// ```
pub trait Observer {
    /// After a stick step.
    fn on_stick(&mut self, _step: &Step) {}
    /// After a slip step.
    fn on_slip(&mut self, _step: &Step) {}
    /// When a slip event ends (by a stick, or by reaching zero force).
    fn on_slip_event_end(&mut self, _event: &SlipEvent) {}
    /// When the force comes back to exactly zero.
    fn on_return_to_zero(&mut self, _ret: &Return) {}
}

impl Observer for () {}

impl<O: Observer + ?Sized> Observer for &mut O {
    fn on_stick(&mut self, step: &Step) {
        (**self).on_stick(step);
    }
    fn on_slip(&mut self, step: &Step) {
        (**self).on_slip(step);
    }
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        (**self).on_slip_event_end(event);
    }
    fn on_return_to_zero(&mut self, ret: &Return) {
        (**self).on_return_to_zero(ret);
    }
}

macro_rules! tuple_observer {
    ($($name:ident $idx:tt),+) => {
        impl<$($name: Observer),+> Observer for ($($name,)+) {
            fn on_stick(&mut self, step: &Step) {
                $(self.$idx.on_stick(step);)+
            }
            fn on_slip(&mut self, step: &Step) {
                $(self.$idx.on_slip(step);)+
            }
            fn on_slip_event_end(&mut self, event: &SlipEvent) {
                $(self.$idx.on_slip_event_end(event);)+
            }
            fn on_return_to_zero(&mut self, ret: &Return) {
                $(self.$idx.on_return_to_zero(ret);)+
            }
        }
    };
}
tuple_observer!(A 0);
tuple_observer!(A 0, B 1);
tuple_observer!(A 0, B 1, C 2);
tuple_observer!(A 0, B 1, C 2, D 3);
tuple_observer!(A 0, B 1, C 2, D 3, E 4);
tuple_observer!(A 0, B 1, C 2, D 3, E 4, F 5);
tuple_observer!(A 0, B 1, C 2, D 3, E 4, F 5, G 6);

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
    /// [`MIN_SAMPLES`](crate::stats::MIN_SAMPLES) values, with some spread, and enough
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

/// The force trace `F(t)`: `(t, k)` after every `every`-th stick step.
///
/// This accumulator keeps what it records, so its memory grows with the run; it stops
/// recording at a capacity limit (by default 2^24 samples, 256 MiB) and says so in
/// [`is_truncated`](Self::is_truncated).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ForceTraceRepr"))]
pub struct ForceTrace {
    every: u64,
    limit: usize,
    samples: Vec<(u64, u64)>,
    truncated: bool,
}

/// The serialized form of a [`ForceTrace`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct ForceTraceRepr {
    every: u64,
    limit: usize,
    samples: Vec<(u64, u64)>,
    truncated: bool,
}

#[cfg(feature = "serde")]
impl TryFrom<ForceTraceRepr> for ForceTrace {
    type Error = Error;
    fn try_from(r: ForceTraceRepr) -> Result<Self> {
        let corrupt = |m: String| Error::corrupt("force trace", m);
        let mut trace = ForceTrace::new(r.every)?.with_limit(r.limit);
        if r.samples.len() > r.limit {
            return Err(corrupt(format!(
                "{} samples beyond its limit of {}",
                r.samples.len(),
                r.limit
            )));
        }
        if r.truncated && r.samples.len() < r.limit {
            return Err(corrupt(format!(
                "truncated with {} samples, below its limit of {}",
                r.samples.len(),
                r.limit
            )));
        }
        if let Some(&(t, k)) = r
            .samples
            .iter()
            .find(|&&(t, k)| k > t || t == 0 || !t.is_multiple_of(r.every))
        {
            return Err(corrupt(format!(
                "sample (t, k) = ({t}, {k}): every sample has 1 <= t, k <= t and t a multiple of {}",
                r.every
            )));
        }
        if let Some(w) = r.samples.windows(2).find(|w| w[1].0 <= w[0].0) {
            return Err(corrupt(format!(
                "sample times {} then {}: they increase",
                w[0].0, w[1].0
            )));
        }
        trace.samples = r.samples;
        trace.truncated = r.truncated;
        Ok(trace)
    }
}

impl ForceTrace {
    /// The default capacity limit, in samples.
    pub const DEFAULT_LIMIT: usize = 1 << 24;

    /// A trace recording after every `every`-th stick (`every = 1`: every stick).
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `every` is 0.
    pub fn new(every: u64) -> Result<Self> {
        if every == 0 {
            return Err(Error::Setting {
                name: "trace decimation",
                value: 0,
                allowed: ">= 1",
            });
        }
        Ok(Self {
            every,
            limit: Self::DEFAULT_LIMIT,
            samples: Vec::new(),
            truncated: false,
        })
    }

    /// Sets the capacity limit (default [`Self::DEFAULT_LIMIT`]).
    #[must_use]
    pub fn with_limit(mut self, limit: usize) -> Self {
        self.limit = limit;
        self
    }

    /// The samples `(t, k)`: time index and force index after the stick.
    #[must_use]
    pub fn samples(&self) -> &[(u64, u64)] {
        &self.samples
    }

    /// Whether samples were dropped at the capacity limit.
    #[must_use]
    pub fn is_truncated(&self) -> bool {
        self.truncated
    }
}

impl Observer for ForceTrace {
    fn on_stick(&mut self, step: &Step) {
        if step.t.is_multiple_of(self.every) {
            if self.samples.len() < self.limit {
                self.samples.push((step.t, step.k));
            } else {
                self.truncated = true;
            }
        }
    }
}

/// Return times `tau` of the force to zero: histogram, integrated histogram and mean.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ReturnTimesRepr"))]
pub struct ReturnTimes {
    histogram: Histogram,
    moments: Moments,
}

/// Checks that a histogram and the moments of the same values agree: the same count,
/// and the mean within the range of the histogram's bins.
#[cfg(feature = "serde")]
fn check_paired(hist: &Histogram, moments: &Moments, what: &'static str) -> Result<()> {
    if hist.total() != moments.count() {
        return Err(Error::corrupt(
            what,
            format!(
                "the histogram holds {} values but the moments {}",
                hist.total(),
                moments.count()
            ),
        ));
    }
    let (Some(first), Some(last)) = (hist.bins().next(), hist.bins().last()) else {
        return Ok(());
    };
    let mean = moments.mean();
    // The running mean may round a little outside the values' range.
    let slack = 1e-9 * (last.upper as f64).max(1.0);
    if !(mean >= first.lower as f64 - slack && mean <= last.upper as f64 + slack) {
        return Err(Error::corrupt(
            what,
            format!(
                "mean {mean} outside the range {}..={} of the values",
                first.lower, last.upper
            ),
        ));
    }
    Ok(())
}

/// The serialized form of [`ReturnTimes`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct ReturnTimesRepr {
    histogram: Histogram,
    moments: Moments,
}

#[cfg(feature = "serde")]
impl TryFrom<ReturnTimesRepr> for ReturnTimes {
    type Error = Error;
    fn try_from(r: ReturnTimesRepr) -> Result<Self> {
        check_paired(&r.histogram, &r.moments, "return times")?;
        if r.histogram.count_at_least(1) != r.histogram.total() {
            return Err(Error::corrupt(
                "return times",
                "a return time of 0 (every return takes at least one step)",
            ));
        }
        Ok(ReturnTimes {
            histogram: r.histogram,
            moments: r.moments,
        })
    }
}

impl ReturnTimes {
    /// No returns yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of returns.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.moments.count()
    }

    /// `<tau>` with its standard error (return times of a renewal process are
    /// independent).
    #[must_use]
    pub fn mean(&self) -> Estimate {
        self.moments.estimate()
    }

    /// The histogram of `tau`.
    #[must_use]
    pub fn histogram(&self) -> &Histogram {
        &self.histogram
    }

    /// `P(tau >= x)` at the histogram's bin edges.
    #[must_use]
    pub fn survival(&self) -> Vec<(u64, f64)> {
        self.histogram.survival()
    }
}

impl Observer for ReturnTimes {
    fn on_return_to_zero(&mut self, ret: &Return) {
        self.histogram.add(ret.tau);
        self.moments.add(ret.tau as f64);
    }
}

/// The slope `s = F(t) / t` at the last step seen.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "SlopeRepr"))]
pub struct Slope {
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    force: f64,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    time: f64,
}

/// The serialized form of [`Slope`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct SlopeRepr {
    #[serde(with = "crate::serde_f64")]
    force: f64,
    #[serde(with = "crate::serde_f64")]
    time: f64,
}

#[cfg(feature = "serde")]
impl TryFrom<SlopeRepr> for Slope {
    type Error = Error;
    fn try_from(r: SlopeRepr) -> Result<Self> {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        if !(ok(r.force) && ok(r.time)) || (r.time == 0.0 && r.force != 0.0) {
            return Err(Error::corrupt(
                "slope",
                format!(
                    "force {} at time {}: both finite and >= 0, the force 0 at time 0",
                    r.force, r.time
                ),
            ));
        }
        Ok(Slope {
            force: r.force,
            time: r.time,
        })
    }
}

impl Slope {
    /// Nothing seen yet.
    #[must_use]
    pub fn new() -> Self {
        Self {
            force: 0.0,
            time: 0.0,
        }
    }

    /// `s = F / t` (NaN before the first stick).
    #[must_use]
    pub fn slope(&self) -> f64 {
        if self.time > 0.0 {
            self.force / self.time
        } else {
            f64::NAN
        }
    }
}

impl Default for Slope {
    fn default() -> Self {
        Self::new()
    }
}

impl Observer for Slope {
    fn on_stick(&mut self, step: &Step) {
        self.force = step.force;
        self.time = step.time;
    }
    fn on_slip(&mut self, step: &Step) {
        self.force = step.force;
        self.time = step.time;
    }
}

/// Slip events: heights (in `dF`) and the intervals of time between consecutive events.
///
/// Fed by one process, events come in time order; an event earlier than the last one
/// seen (from another process) records its height but no interval.
///
/// Consecutive events are correlated (a configuration that has stuck for long is
/// robust, and the next event's height depends on it), so the means' errors come from
/// [`BatchMeans`] over the sequence of events, not from the spread of single events:
/// in the model at L = 5 the independent-sample error was 25-35% too small
/// (RESULTS.md, "Are the error bars right?").
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "SlipStatsRepr"))]
pub struct SlipStats {
    heights: Histogram,
    height_series: BatchMeans,
    intervals: Histogram,
    interval_series: BatchMeans,
    last: Option<u64>,
}

/// The serialized form of [`SlipStats`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct SlipStatsRepr {
    heights: Histogram,
    height_series: BatchMeans,
    intervals: Histogram,
    interval_series: BatchMeans,
    last: Option<u64>,
}

#[cfg(feature = "serde")]
impl TryFrom<SlipStatsRepr> for SlipStats {
    type Error = Error;
    fn try_from(r: SlipStatsRepr) -> Result<Self> {
        let corrupt = |m: String| Error::corrupt("slip statistics", m);
        for (hist, series, what) in [
            (&r.heights, &r.height_series, "heights"),
            (&r.intervals, &r.interval_series, "intervals"),
        ] {
            if hist.total() != series.count() {
                return Err(corrupt(format!(
                    "the histogram of {what} holds {} values but their series {}",
                    hist.total(),
                    series.count()
                )));
            }
        }
        let events = r.height_series.count();
        if r.last.is_some() != (events > 0) {
            return Err(corrupt(format!(
                "{events} events but the last event's time is {:?}",
                r.last
            )));
        }
        if r.interval_series.count() > events.saturating_sub(1) {
            return Err(corrupt(format!(
                "{} intervals between {events} events",
                r.interval_series.count()
            )));
        }
        if r.heights.total() > 0 && r.heights.count_at_least(1) != r.heights.total() {
            return Err(corrupt("a slip event of height 0".to_string()));
        }
        // Each series holds the values its histogram counts: its means lie in their range.
        for (hist, series, what) in [
            (&r.heights, &r.height_series, "heights"),
            (&r.intervals, &r.interval_series, "intervals"),
        ] {
            if let (Some(first), Some(last)) = (hist.bins().next(), hist.bins().last()) {
                series
                    .check_within(first.lower as f64, last.upper as f64)
                    .map_err(|m| corrupt(format!("the series of {what}: {m}")))?;
            }
        }
        // The intervals add up to at most the time of the last event.
        let span: f64 = r
            .intervals
            .bins()
            .map(|b| b.lower as f64 * b.count as f64)
            .sum();
        if span > r.last.unwrap_or(0) as f64 * (1.0 + 1e-9) + 1.0 {
            return Err(corrupt(format!(
                "intervals adding up to at least {span}, beyond the last event's time {:?}",
                r.last
            )));
        }
        Ok(SlipStats {
            heights: r.heights,
            height_series: r.height_series,
            intervals: r.intervals,
            interval_series: r.interval_series,
            last: r.last,
        })
    }
}

impl SlipStats {
    /// No events yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of slip events.
    #[must_use]
    pub fn events(&self) -> u64 {
        self.height_series.count()
    }

    /// Histogram of slip heights.
    #[must_use]
    pub fn heights(&self) -> &Histogram {
        &self.heights
    }

    /// Mean slip height with its batch-means standard error over the sequence of
    /// events (after a burn-in chosen from the data; see [`BatchMeans`]).
    #[must_use]
    pub fn mean_height(&self) -> Estimate {
        self.height_series.estimate()
    }

    /// Histogram of intervals (in units of `t`) between consecutive slip events.
    #[must_use]
    pub fn intervals(&self) -> &Histogram {
        &self.intervals
    }

    /// Mean interval between slip events with its batch-means standard error over the
    /// sequence of intervals (after a burn-in chosen from the data).
    #[must_use]
    pub fn mean_interval(&self) -> Estimate {
        self.interval_series.estimate()
    }
}

impl Observer for SlipStats {
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        self.heights.add(event.height);
        self.height_series.add(event.height as f64);
        if let Some(dt) = self.last.and_then(|last| event.t.checked_sub(last)) {
            self.intervals.add(dt);
            self.interval_series.add(dt as f64);
        }
        self.last = Some(event.t);
    }
}

/// Counts of transitions between consecutive tested steps (both at positive force).
///
/// After a slip every number is redrawn, so the configuration tested next is fresh:
/// the fraction of slips after a slip estimates `p_s`. After a stick only a fraction
/// `p` is redrawn: the fraction of slips after a stick estimates `q_s(p)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "TransitionsRepr"))]
pub struct Transitions {
    /// `counts[from][to]`, index 0 = stick, 1 = slip.
    counts: [[u64; 2]; 2],
}

fn phase_index(p: Phase) -> usize {
    match p {
        Phase::Stick => 0,
        Phase::Slip => 1,
    }
}

/// The serialized form of [`Transitions`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct TransitionsRepr {
    counts: [[u64; 2]; 2],
}

#[cfg(feature = "serde")]
impl TryFrom<TransitionsRepr> for Transitions {
    type Error = Error;
    fn try_from(r: TransitionsRepr) -> Result<Self> {
        // One transition per step: they add up to at most the time index, a u64.
        if r.counts
            .iter()
            .flatten()
            .try_fold(0u64, |a, &c| a.checked_add(c))
            .is_none()
        {
            return Err(Error::corrupt(
                "transitions",
                format!("counts {:?} add up to more than u64::MAX", r.counts),
            ));
        }
        Ok(Transitions { counts: r.counts })
    }
}

impl Transitions {
    /// No transitions yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of `from -> to` transitions seen.
    #[must_use]
    pub fn count(&self, from: Phase, to: Phase) -> u64 {
        self.counts[phase_index(from)][phase_index(to)]
    }

    fn fraction_of_slips_after(&self, from: Phase) -> Estimate {
        let row = self.counts[phase_index(from)];
        crate::stats::binomial(row[1], row[0] + row[1])
    }

    /// Empirical `q_s`: the fraction of stick -> slip among transitions from a stick,
    /// with its binomial standard error.
    #[must_use]
    pub fn q_s(&self) -> Estimate {
        self.fraction_of_slips_after(Phase::Stick)
    }

    /// Empirical `p_s`: the fraction of slip -> slip among transitions from a slip, with
    /// its binomial standard error.
    #[must_use]
    pub fn p_s(&self) -> Estimate {
        self.fraction_of_slips_after(Phase::Slip)
    }
}

impl Observer for Transitions {
    fn on_stick(&mut self, step: &Step) {
        if let Some(prev) = step.previous {
            let c = &mut self.counts[phase_index(prev)][0];
            *c = c.saturating_add(1);
        }
    }
    fn on_slip(&mut self, step: &Step) {
        if let Some(prev) = step.previous {
            let c = &mut self.counts[phase_index(prev)][1];
            *c = c.saturating_add(1);
        }
    }
}

/// The stick fraction `pi_J` over tested steps, with a batch-means standard error whose
/// batch length and burn-in are chosen from the data ([`BatchMeans`]).
///
/// The steps of the process are correlated (a stuck configuration is only partly
/// redrawn, and near the critical point the memory is long), and a chain started from a
/// fresh configuration is not yet typical. So the estimate discards a burn-in of 20 to
/// 40 integrated autocorrelation times `tau`, takes batches of at least `10 tau`, and
/// says it is not reliable ([`Reliability::TooFewBatches`], "not enough samples") with
/// fewer than 20 such batches; `tau`, the burn-in and the effective sample size are all
/// reported.
///
/// A saved `StickFraction` is checked on the way in: its shortest batch is its series'
/// base, and the series holds only stick indicators (every mean in `0..=1`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "StickFractionRepr"))]
pub struct StickFraction {
    batch: u64,
    series: BatchMeans,
}

/// The serialized form of [`StickFraction`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct StickFractionRepr {
    batch: u64,
    series: BatchMeans,
}

#[cfg(feature = "serde")]
impl TryFrom<StickFractionRepr> for StickFraction {
    type Error = Error;
    fn try_from(r: StickFractionRepr) -> Result<Self> {
        let corrupt = |m: String| Error::corrupt("stick fraction", m);
        if r.batch != r.series.base() {
            return Err(corrupt(format!(
                "batch {} but its series' base {} (expected equal, >= 1)",
                r.batch,
                r.series.base()
            )));
        }
        r.series
            .check_within(0.0, 1.0)
            .map_err(|m| corrupt(format!("stick indicators (0 or 1): {m}")))?;
        Ok(StickFraction {
            batch: r.batch,
            series: r.series,
        })
    }
}

impl StickFraction {
    /// An accumulator whose batches are `batch * 2^k` tested steps long, `k` chosen
    /// from the data. `batch = 1` lets the data choose any length; a longer shortest
    /// batch only saves a little work, and costs reliability for short runs (at least
    /// 20 batches are needed).
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `batch` is 0.
    pub fn new(batch: u64) -> Result<Self> {
        if batch == 0 {
            return Err(Error::Setting {
                name: "batch size",
                value: 0,
                allowed: ">= 1",
            });
        }
        Ok(Self {
            batch,
            series: BatchMeans::with_base(batch),
        })
    }

    /// Records one tested step (for [`ConfigurationChain`](crate::ConfigurationChain)).
    pub fn record(&mut self, phase: Phase) {
        self.series.add(f64::from(u8::from(phase == Phase::Stick)));
    }

    /// The number of tested steps.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.series.count()
    }

    /// The number of batches of the chosen length after the burn-in.
    #[must_use]
    pub fn batches(&self) -> u64 {
        self.series.batches()
    }

    /// The tested steps discarded as burn-in, chosen from the data.
    #[must_use]
    pub fn burn_in(&self) -> u64 {
        self.series.burn_in()
    }

    /// The integrated autocorrelation time of the stick indicator, in tested steps.
    #[must_use]
    pub fn autocorrelation_time(&self) -> f64 {
        self.series.autocorrelation_time()
    }

    /// `pi_J` over the recorded steps after the burn-in, with its batch-means standard
    /// error, the effective sample size and whether it is reliable.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        self.series.estimate()
    }

    /// The drift `2 pi_J - 1` of the unreflected force, with its standard error.
    #[must_use]
    pub fn drift(&self) -> Estimate {
        self.estimate().affine(-1.0, 2.0)
    }
}

impl Observer for StickFraction {
    fn on_stick(&mut self, step: &Step) {
        if step.tested {
            self.record(Phase::Stick);
        }
    }
    fn on_slip(&mut self, step: &Step) {
        if step.tested {
            self.record(Phase::Slip);
        }
    }
}

/// Everything the paper measures, collected in one pass.
///
/// # Example
///
/// ```
/// use arching::{Observables, Params, StickSlipProcess};
///
/// let params = Params::builder().with_half_width(8).with_alpha(0.3).build()?;
/// let mut obs = Observables::new().with_trace(10)?; // every 10th stick
/// let mut process = StickSlipProcess::new(params, 1)?;
/// process.run_until_time(500, &mut obs)?;
/// assert_eq!(obs.trace.as_ref().unwrap().samples().len(), 50);
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Observables {
    /// The force trace, if asked for ([`with_trace`](Self::with_trace)).
    pub trace: Option<ForceTrace>,
    /// Return times to zero force.
    pub returns: ReturnTimes,
    /// The slope `F / t`.
    pub slope: Slope,
    /// Slip heights and intervals.
    pub slips: SlipStats,
    /// Transition counts (`q_s`, `p_s`).
    pub transitions: Transitions,
    /// The stick fraction `pi_J` of tested steps.
    pub stick_fraction: StickFraction,
}

impl Observables {
    /// The default shortest batch of [`StickFraction`] in the bundle: 1 tested step, so
    /// that the data choose the batch length.
    pub const DEFAULT_BATCH: u64 = 1;

    /// All accumulators, no trace. Nothing is allocated up front; the histograms grow
    /// to at most a few thousand bins.
    #[must_use]
    pub fn new() -> Self {
        Self {
            trace: None,
            returns: ReturnTimes::new(),
            slope: Slope::new(),
            slips: SlipStats::new(),
            transitions: Transitions::new(),
            stick_fraction: StickFraction::new(Self::DEFAULT_BATCH)
                .expect("the default batch size is positive"),
        }
    }

    /// Also records the force trace, after every `every`-th stick.
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `every` is 0.
    pub fn with_trace(mut self, every: u64) -> Result<Self> {
        self.trace = Some(ForceTrace::new(every)?);
        Ok(self)
    }

    /// Considers only batches of `batch * 2^k` tested steps for the stick fraction's
    /// error (see [`StickFraction::new`]).
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `batch` is 0.
    pub fn with_batch(mut self, batch: u64) -> Result<Self> {
        self.stick_fraction = StickFraction::new(batch)?;
        Ok(self)
    }
}

impl Default for Observables {
    fn default() -> Self {
        Self::new()
    }
}

impl Observer for Observables {
    fn on_stick(&mut self, step: &Step) {
        if let Some(t) = self.trace.as_mut() {
            t.on_stick(step);
        }
        self.slope.on_stick(step);
        self.transitions.on_stick(step);
        self.stick_fraction.on_stick(step);
    }
    fn on_slip(&mut self, step: &Step) {
        self.slope.on_slip(step);
        self.transitions.on_slip(step);
        self.stick_fraction.on_slip(step);
    }
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        self.slips.on_slip_event_end(event);
    }
    fn on_return_to_zero(&mut self, ret: &Return) {
        self.returns.on_return_to_zero(ret);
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

    #[test]
    fn survival_is_exact_at_edges() {
        let mut h = Histogram::new();
        for v in [1, 1, 2, 5, 5000, 5001] {
            h.add(v);
        }
        let s = h.survival();
        assert_eq!(s[0], (1, 1.0));
        assert_eq!(s[1], (2, 4.0 / 6.0));
        assert_eq!(h.count_at_least(5), 3);
        assert_eq!(h.count_at_least(6), 2);
        assert_eq!(h.count_at_least(0), 6);
    }

    #[test]
    fn moments_match_two_pass() {
        let xs = [1.0, 4.0, 2.5, 8.0, -3.0];
        let mut m = Moments::new();
        xs.iter().for_each(|&x| m.add(x));
        let mean = xs.iter().sum::<f64>() / 5.0;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 4.0;
        assert!((m.mean() - mean).abs() < 1e-14);
        assert!((m.variance() - var).abs() < 1e-12);
    }

    #[test]
    fn stick_fraction_counts_and_rejects_zero_batches() {
        let mut s = StickFraction::new(2).unwrap();
        for p in [
            Phase::Stick,
            Phase::Slip,
            Phase::Stick,
            Phase::Stick,
            Phase::Slip,
        ] {
            s.record(p);
        }
        assert_eq!(s.steps(), 5);
        assert_eq!(s.estimate().value, 0.6);
        // Five steps cannot give 20 batches: no error bar.
        assert!(!s.estimate().is_reliable());
        assert!(StickFraction::new(0).is_err());
    }

    #[test]
    fn moments_merge_as_one() {
        let xs = [1.0, 4.0, 2.5, 8.0, -3.0, 0.5, 7.0];
        let (mut a, mut b, mut all) = (Moments::new(), Moments::new(), Moments::new());
        xs[..3].iter().for_each(|&x| a.add(x));
        xs[3..].iter().for_each(|&x| b.add(x));
        xs.iter().for_each(|&x| all.add(x));
        a.merge(&b);
        assert_eq!(a.count(), all.count());
        assert!((a.mean() - all.mean()).abs() < 1e-14);
        assert!((a.variance() - all.variance()).abs() < 1e-12);
        assert!((a.skewness() - all.skewness()).abs() < 1e-12);
        // Two-pass skewness.
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let m2: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
        let m3: f64 = xs.iter().map(|x| (x - mean).powi(3)).sum();
        assert!((all.skewness() - n.sqrt() * m3 / m2.powf(1.5)).abs() < 1e-12);
    }

    #[test]
    fn estimates_display_why_they_have_no_error_bar() {
        assert_eq!(
            Moments::new().estimate().to_string().as_str(),
            "undefined (not enough samples: 0 independent samples, 20 needed)"
        );
        let mut m = Moments::new();
        (0..30).for_each(|j| m.add(f64::from(j)));
        assert_eq!(format!("{:.1}", m.estimate()), "14.5 +- 1.6");
        assert_eq!(format!("{:#.1}", m.estimate()), "14.5 +- 1.6 (n_eff = 30)");
        assert_eq!(
            Estimate::new(f64::NAN, f64::NAN).to_string(),
            "undefined (NaN)"
        );
    }
}
