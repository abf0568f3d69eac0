//! Estimators built on the process and its observables: the critical point, fits,
//! tails, the mean-field picture, and reproducible parallel sweeps.
//!
//! Every estimator returns a value with its standard error ([`Estimate`]); every fit
//! reports its parameters' covariance. Sweeps over parameter points run in parallel
//! (with the default `parallel` feature) and give the same numbers on any number of
//! threads, because each point's seed depends only on the base seed and the point's
//! index ([`sweep::point_seed`]).
//!
//! - [`sweep`]: run independent points in parallel, deterministically seeded;
//! - [`fit`]: weighted and unweighted straight lines, roots with propagated errors,
//!   power laws;
//! - [`critical`]: `alpha_c` by the drift zero of the configuration chain, by
//!   `1/<tau>` and by `<s>`;
//! - [`tails`]: power-law and exponential tail estimators, the exact random-walk law;
//! - [`mean_field`]: `p_s`, `q_s(p)`, the two-state prediction, correlations.
//!
//! # Example
//!
//! ```
//! use arching::Params;
//! use arching::analysis::critical::{ChainRun, drift_zero_fit, stick_fraction};
//!
//! let base = Params::builder().with_half_width(6).with_noise(0.1).build()?;
//! let run = ChainRun { burn_in: 500, steps: 5000, batch: 500, stepping: None };
//! let points = [0.5, 0.9]
//!     .iter()
//!     .map(|&a| stick_fraction(&base.to_builder().with_alpha(a).build()?, &run, 9))
//!     .collect::<Result<Vec<_>, _>>()?;
//! let alpha_c = drift_zero_fit(&points)?.alpha_c; // a crude two-point estimate
//! println!("alpha_c = {alpha_c:.3}");
//! # Ok::<(), arching::Error>(())
//! ```
//!
//! [`Estimate`]: crate::Estimate

/// The most steps, samples or process time one analysis setting may ask for, `2^53`:
/// counts up to it are exact as `f64`, so every fraction and mean the estimators report
/// is computed from exact counts. Larger settings are refused with [`Error::Setting`]
/// (no run that long finishes anyway: 2^53 steps take centuries).
///
/// [`Error::Setting`]: crate::Error::Setting
pub const MAX_STEPS: u64 = 1 << 53;

/// Checks that `value <= MAX_STEPS`, naming the setting otherwise.
pub(crate) fn check_steps(name: &'static str, value: Option<u64>) -> crate::Result<u64> {
    match value {
        Some(v) if v <= MAX_STEPS => Ok(v),
        _ => Err(crate::Error::Setting {
            name,
            value: value.unwrap_or(u64::MAX),
            allowed: "<= 2^53 (analysis::MAX_STEPS)",
        }),
    }
}

pub mod alpha_c;
pub mod critical;
pub mod fit;
pub mod mean_field;
pub mod shard;
pub mod sweep;
pub mod tails;

pub use alpha_c::{AlphaC, AlphaCSearch, alpha_c, alpha_c_with};
