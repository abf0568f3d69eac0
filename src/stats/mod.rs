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

#[cfg(feature = "serde")]
use crate::error::{Error, Result};

mod autocorrelation;
mod batch_means;
mod coverage;
mod estimate;
mod histogram;
mod moments;
pub mod regenerative;
mod reliability;

pub use autocorrelation::*;
pub use batch_means::*;
pub use coverage::*;
pub use estimate::*;
pub use histogram::*;
pub use moments::*;
pub use regenerative::Regenerative;
pub use reliability::*;

#[cfg(test)]
mod tests;
