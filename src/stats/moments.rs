//! Streaming mean, variance and skewness.

// The statistics share one namespace, `stats`: each file reaches its siblings' items
// through it.
#[allow(unused_imports)]
use super::*;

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

saved_form! {
    /// The serialized form of [`Moments`], checked on the way in.
    struct MomentsRepr {
        count: u64,
        #[serde(with = "crate::serde_f64")]
        mean: f64,
        #[serde(with = "crate::serde_f64")]
        m2: f64,
        #[serde(default, with = "crate::serde_f64")]
        m3: f64,
    }
    => Moments, |r| {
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
