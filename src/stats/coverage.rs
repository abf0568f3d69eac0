//! How often error bars cover a known truth.

// The statistics share one namespace, `stats`: each file reaches its siblings' items
// through it.
#[allow(unused_imports)]
use super::*;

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
