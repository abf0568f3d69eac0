//! A value with its standard error, and the binomial fraction.

use core::fmt;

// The statistics share one namespace, `stats`: each file reaches its siblings' items
// through it.
#[allow(unused_imports)]
use super::*;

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
