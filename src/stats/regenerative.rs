//! The regenerative (ratio) estimator: a process that starts afresh at random times
//! falls into i.i.d. cycles, and a long-run rate over such cycles has an exact central
//! limit theorem, with no autocorrelation window or batch length to choose.
//!
//! # Model
//!
//! Cycle `i` brings a reward `Y_i` over a length `T_i > 0`; the pairs `(Y_i, T_i)` are
//! independent and identically distributed. The long-run rate `theta = E[Y] / E[T]` is
//! estimated by `theta^ = sum Y / sum T` over `n` complete cycles, and
//! `sqrt(n) (theta^ - theta) -> N(0, Var(Y - theta T) / E[T]^2)`, so its standard error
//! is `s_Z / (mean(T) sqrt(n))` with `s_Z` the sample standard deviation of
//! `Z_i = Y_i - theta^ T_i` (P. W. Glynn and D. L. Iglehart, *Simulation output
//! analysis using standardized time series*, and S. Asmussen and P. W. Glynn,
//! *Stochastic Simulation*, 2007, chapter IV.4). The error bar is reliable with
//! enough cycles for the normal approximation of a mean of the `Z_i`
//! ([`Reliability::of_mean`], which asks for more cycles when the `Z_i` are skewed).
//!
//! # Example
//!
//! ```
//! use arching::stats::Regenerative;
//!
//! // Cycles of length 1 or 3 with reward 0 or 2: the rate is (0 + 2) / (1 + 3) = 0.5.
//! let mut r = Regenerative::new();
//! for i in 0..1000 {
//!     if i % 2 == 0 { r.add(0.0, 1.0) } else { r.add(2.0, 3.0) }
//! }
//! let e = r.estimate();
//! assert!((e.value - 0.5).abs() < 1e-12);
//! assert!(e.is_reliable() && e.std_error > 0.0);
//! ```

use super::{Estimate, Reliability};

/// Streaming sums of i.i.d. cycles `(reward, length)` for the ratio estimator of the
/// [module docs](self): constant memory, any number of cycles.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Regenerative {
    cycles: u64,
    sum_y: f64,
    sum_t: f64,
    sum_yy: f64,
    sum_yt: f64,
    sum_tt: f64,
    /// Third-moment sums for the skewness of `Z = Y - theta T`.
    sum_yyy: f64,
    sum_yyt: f64,
    sum_ytt: f64,
    sum_ttt: f64,
}

impl Regenerative {
    /// No cycles yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// One complete cycle with reward `y` over length `t`.
    pub fn add(&mut self, y: f64, t: f64) {
        self.cycles += 1;
        self.sum_y += y;
        self.sum_t += t;
        self.sum_yy += y * y;
        self.sum_yt += y * t;
        self.sum_tt += t * t;
        self.sum_yyy += y * y * y;
        self.sum_yyt += y * y * t;
        self.sum_ytt += y * t * t;
        self.sum_ttt += t * t * t;
    }

    /// The number of complete cycles.
    #[must_use]
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// The total length of the complete cycles.
    #[must_use]
    pub fn length(&self) -> f64 {
        self.sum_t
    }

    /// `sum Y / sum T` with its regenerative standard error; `effective_samples` is the
    /// number of cycles. Not reliable with too few cycles for their skewness
    /// ([`Reliability::of_mean`] of the `Z_i`); [`Reliability::NoSpread`] when every
    /// `Z_i` is 0 (for instance every reward 0), where the value is exact but the data
    /// give no error.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        let n = self.cycles as f64;
        if self.cycles == 0 || self.sum_t <= 0.0 {
            return Estimate::new(f64::NAN, f64::NAN).with_reliability(
                Reliability::TooFewSamples {
                    samples: self.cycles,
                    needed: super::MIN_SAMPLES,
                },
            );
        }
        let theta = self.sum_y / self.sum_t;
        // sum Z^2 and sum Z with Z = Y - theta T (sum Z = 0 up to rounding).
        let szz = (self.sum_yy - 2.0 * theta * self.sum_yt + theta * theta * self.sum_tt).max(0.0);
        let var = if self.cycles > 1 {
            szz / (n - 1.0)
        } else {
            f64::NAN
        };
        let mean_t = self.sum_t / n;
        let std_error = (var / n).sqrt() / mean_t;
        // The third central moment of Z (its mean is 0).
        let szzz = self.sum_yyy - 3.0 * theta * self.sum_yyt + 3.0 * theta * theta * self.sum_ytt
            - theta * theta * theta * self.sum_ttt;
        let m2 = szz / n;
        let skewness = if m2 > 0.0 {
            (szzz / n) / m2.powf(1.5)
        } else {
            f64::NAN
        };
        let reliability = Reliability::of_mean(self.cycles, var, skewness);
        let mut e = Estimate::new(theta, std_error).with_reliability(reliability);
        e.effective_samples = n;
        e
    }

    /// Adds another run's cycles (the runs independent, of the same process).
    pub fn merge(&mut self, other: &Self) {
        self.cycles += other.cycles;
        self.sum_y += other.sum_y;
        self.sum_t += other.sum_t;
        self.sum_yy += other.sum_yy;
        self.sum_yt += other.sum_yt;
        self.sum_tt += other.sum_tt;
        self.sum_yyy += other.sum_yyy;
        self.sum_yyt += other.sum_yyt;
        self.sum_ytt += other.sum_ytt;
        self.sum_ttt += other.sum_ttt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Geometric cycles of a two-state chain: the error bars cover the exact rate.
    #[test]
    fn covers_the_exact_rate_of_a_renewal_reward_process() {
        // Cycle: S ~ Geometric on {0, 1, ...} with P(S = k) = (1 - a) a^k, reward S,
        // length S + 1: the rate is E[S] / (E[S] + 1) = a.
        let a = 0.6;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let (mut inside, runs) = (0, 400);
        for _ in 0..runs {
            let mut r = Regenerative::new();
            for _ in 0..2000 {
                let mut s = 0u32;
                while rng.random::<f64>() < a {
                    s += 1;
                }
                r.add(f64::from(s), f64::from(s) + 1.0);
            }
            let e = r.estimate();
            assert!(e.is_reliable(), "{e:?}");
            if (e.value - a).abs() <= e.std_error {
                inside += 1;
            }
        }
        // The one-sigma coverage 0.683 from 400 runs: binomial sigma sqrt(0.683 0.317 / 400)
        // = 0.023; 4 sigma either side.
        let f = f64::from(inside) / f64::from(runs);
        assert!((f - 0.683).abs() < 4.0 * 0.0233, "coverage {f}");
    }

    #[test]
    fn exact_and_degenerate_cases() {
        let mut r = Regenerative::new();
        assert!(!r.estimate().is_reliable());
        for _ in 0..100 {
            r.add(0.0, 1.0);
        }
        let e = r.estimate();
        assert_eq!(e.value, 0.0);
        assert_eq!(e.reliability, Reliability::NoSpread);
        let mut m = Regenerative::new();
        m.merge(&r);
        assert_eq!(m, r);
    }
}
