//! When an error bar can be trusted, and the thresholds behind that judgement.

use core::fmt;

// The statistics share one namespace, `stats`: each file reaches its siblings' items
// through it.
#[allow(unused_imports)]
use super::*;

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
