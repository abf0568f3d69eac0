//! The mean-field two-state picture ([docs/MODEL.md section 5](crate::model)): `p_s`, `q_s(p)`, the two-state
//! prediction of `alpha_c`, and the temporal correlation of the stick/slip sequence.
//!
//! # Model
//!
//! `p_s` is the probability that a fresh random configuration slips. `q_s(p)` is the
//! probability that a *stuck* configuration slips after a fraction `p` of its numbers
//! is redrawn. In the two-state (mean-field) picture the stick/slip sequence is a Markov
//! chain with these two transition probabilities; its stationary stick fraction is
//! `(1 - p_s) / (1 - p_s + q_s)`, which is 1/2 when `q_s = 1 - p_s`: the two-state
//! prediction of `alpha_c`.
//!
//! Which stuck configuration? Here [`q_s_fresh`] takes a *freshly drawn* configuration
//! that happens to stick (the one the chain is in right after a slip-to-stick
//! transition). The real chain also visits configurations that have stuck for a long
//! time and are more robust; the counts of [`Transitions`](crate::Transitions) in the
//! real chain average over those. The two-state prediction built from the fresh `q_s`
//! is therefore an approximation, and how far it lies from the drift zero measures the
//! memory the two-state picture neglects. (With the chain's own stationary counts, the
//! two-state condition `q_s = 1 - p_s` is *identical* to `pi_J = 1/2`, by flux balance,
//! so it would predict nothing.)

use crate::analysis::fit::{Point, fit_line};
use crate::analysis::sweep;
use crate::error::{Error, Result};
use crate::lattice::Lattice;
use crate::observables::Estimate;
use crate::params::Params;
use crate::process::{ConfigurationChain, DefaultRng, Phase};
use crate::propagator::Propagator;
use rand::SeedableRng;

use crate::stats::{Reliability, binomial};

fn check_samples(samples: u64) -> Result<()> {
    crate::error::at_least_one("samples", samples)?;
    super::check_steps("samples", Some(samples)).map(|_| ())
}

/// The most steps [`stick_autocorrelation`] keeps (one byte each): 2^28.
const MAX_AUTOCORRELATION_STEPS: u64 = 1 << 28;

/// `p_s`: the fraction of `samples` fresh configurations of `params` that slip, with its
/// binomial standard error.
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::mean_field::p_s;
///
/// // alpha = 0: practically every configuration slips (docs/MODEL.md section 6).
/// let params = Params::builder().with_half_width(10).with_alpha(0.0).build()?;
/// assert!(p_s(&params, 200, 1)?.value > 0.95);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Setting`] if `samples` is 0 or above [`MAX_STEPS`](super::MAX_STEPS).
pub fn p_s(params: &Params, samples: u64, seed: u64) -> Result<Estimate> {
    check_samples(samples)?;
    let mut rng = DefaultRng::seed_from_u64(seed);
    let mut lattice = Lattice::uniform(params, &mut rng)?;
    let mut prop = Propagator::new(params);
    let mut slips = 0;
    for j in 0..samples {
        if j > 0 {
            lattice.redraw_all(&mut rng)?;
        }
        slips += u64::from(prop.transmits(&lattice)?);
    }
    Ok(binomial(slips, samples))
}

/// The mean-field `q_s(p)`: over `samples` freshly drawn configurations that stick,
/// the fraction that slip after each of their numbers is redrawn with probability
/// `noise`, with its binomial standard error.
///
/// `q_s(0) = 0` and `q_s(1) = p_s` exactly (a full redraw is a fresh configuration).
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::mean_field::{p_s, q_s_fresh};
///
/// let params = Params::builder().with_half_width(6).with_alpha(0.9).build()?;
/// // q_s(0) = 0: a stuck configuration that is not redrawn sticks again.
/// assert_eq!(q_s_fresh(&params, 0.0, 100, 1)?.value, 0.0);
/// // q_s(1) is p_s: a full redraw is a fresh configuration.
/// let (full, fresh) = (q_s_fresh(&params, 1.0, 2000, 2)?, p_s(&params, 2000, 3)?);
/// assert!((full.value - fresh.value).abs() < 5.0 * full.std_error.hypot(fresh.std_error));
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Setting`] if `samples` is 0 or above [`MAX_STEPS`](super::MAX_STEPS); [`Error::Noise`] if `noise` is outside
/// `[0, 1]`; [`Error::InsufficientData`] if no stuck configuration turns up in
/// `1000 * samples` fresh draws.
pub fn q_s_fresh(params: &Params, noise: f64, samples: u64, seed: u64) -> Result<Estimate> {
    check_samples(samples)?;
    if !(0.0..=1.0).contains(&noise) {
        return Err(Error::Noise { value: noise });
    }
    let mut rng = DefaultRng::seed_from_u64(seed);
    let mut lattice = Lattice::uniform(params, &mut rng)?;
    let mut prop = Propagator::new(params);
    let mut slips = 0;
    let mut draws = 0u64;
    for _ in 0..samples {
        loop {
            lattice.redraw_all(&mut rng)?;
            draws += 1;
            if !prop.transmits(&lattice)? {
                break;
            }
            if draws >= samples.saturating_mul(1000) {
                return Err(Error::InsufficientData {
                    estimator: "q_s",
                    what: "stuck fresh configurations",
                    needed: 1,
                    got: 0,
                });
            }
        }
        lattice.redraw_fraction(noise, &mut rng)?;
        slips += u64::from(prop.transmits(&lattice)?);
    }
    Ok(binomial(slips, samples))
}

/// `p_s` and the mean-field `q_s` at one `alpha`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MeanFieldPoint {
    /// The jamming ability.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub alpha: f64,
    /// `p_s` with its error.
    pub p_s: Estimate,
    /// `q_s(p)` (fresh stuck configurations) with its error.
    pub q_s: Estimate,
}

impl MeanFieldPoint {
    /// `q_s + p_s - 1`, which vanishes at the two-state prediction of `alpha_c`.
    #[must_use]
    pub fn balance(&self) -> Estimate {
        Estimate::new(
            self.q_s.value + self.p_s.value - 1.0,
            self.q_s.std_error.hypot(self.p_s.std_error),
        )
        .with_reliability(Reliability::of_inputs([&self.p_s, &self.q_s]))
    }
}

/// Measures [`MeanFieldPoint`]s at each `alpha` (in parallel; point `j` seeded from
/// `(seed, j)`), with the noise `p` of `params`.
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::mean_field::mean_field_sweep;
///
/// let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
/// let points = mean_field_sweep(&params, &[0.5, 0.9], 500, 1)?;
/// // More anchoring, fewer slips.
/// assert!(points[0].p_s.value > points[1].p_s.value);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// As [`p_s`] and [`q_s_fresh`].
pub fn mean_field_sweep(
    params: &Params,
    alphas: &[f64],
    samples: u64,
    seed: u64,
) -> Result<Vec<MeanFieldPoint>> {
    sweep::run(alphas, seed, |_, &alpha, s| {
        let p = params.to_builder().with_alpha(alpha).build()?;
        Ok(MeanFieldPoint {
            alpha,
            p_s: p_s(&p, samples, s)?,
            q_s: q_s_fresh(&p, p.noise(), samples, s ^ 0x5555_5555_5555_5555)?,
        })
    })
}

/// The two-state prediction of `alpha_c`: where a weighted line through
/// `q_s + p_s - 1` against `alpha` vanishes.
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::mean_field::{mean_field_sweep, two_state_alpha_c};
///
/// let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
/// let points = mean_field_sweep(&params, &[0.6, 0.8, 1.0], 1000, 1)?;
/// let alpha_c = two_state_alpha_c(&points)?;
/// println!("two-state alpha_c = {alpha_c:.3}");
/// assert!(alpha_c.std_error > 0.0);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InsufficientData`] with fewer than two points with finite errors.
pub fn two_state_alpha_c(points: &[MeanFieldPoint]) -> Result<Estimate> {
    let balances: Vec<Estimate> = points.iter().map(MeanFieldPoint::balance).collect();
    let pts: Vec<Point> = points
        .iter()
        .zip(&balances)
        .map(|(m, b)| Point::from_estimate(m.alpha, *b))
        .collect();
    Ok(fit_line(&pts)?
        .root()?
        .with_reliability(Reliability::of_inputs(&balances)))
}

/// The autocorrelation `C(lag)` of the stick indicator of the configuration chain of
/// `params`, for `lag = 0 ..= max_lag`, from `steps` steps after `burn_in`
/// (`C(0) = 1`). A two-state Markov chain has `C(lag) = (1 - p_s - q_s)^lag`.
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::mean_field::stick_autocorrelation;
///
/// let params = Params::builder().with_half_width(6).with_alpha(0.8).build()?;
/// let c = stick_autocorrelation(&params, 500, 5000, 10, 1)?;
/// assert_eq!(c.len(), 11);
/// assert!((c[0] - 1.0).abs() < 1e-12);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Setting`] if `steps <= max_lag`, `steps > 2^28` (the steps are kept in
/// memory) or `burn_in >` [`MAX_STEPS`](super::MAX_STEPS); the chain's errors.
pub fn stick_autocorrelation(
    params: &Params,
    burn_in: u64,
    steps: u64,
    max_lag: usize,
    seed: u64,
) -> Result<Vec<f64>> {
    if steps <= max_lag as u64 {
        return Err(Error::Setting {
            name: "autocorrelation steps",
            value: steps,
            allowed: "> max_lag",
        });
    }
    if steps > MAX_AUTOCORRELATION_STEPS {
        return Err(Error::Setting {
            name: "autocorrelation steps",
            value: steps,
            allowed: "<= 2^28 (they are kept in memory)",
        });
    }
    super::check_steps("autocorrelation burn-in", Some(burn_in))?;
    let mut chain = ConfigurationChain::new(*params, seed)?;
    for _ in 0..burn_in {
        chain.step()?;
    }
    let sticks: Vec<u8> = (0..steps)
        .map(|_| chain.step().map(|p| u8::from(p == Phase::Stick)))
        .collect::<Result<_>>()?;
    let x = |j: usize| f64::from(sticks[j]);
    let n = sticks.len();
    let mean = (0..n).map(x).sum::<f64>() / n as f64;
    let var = (0..n).map(|j| (x(j) - mean).powi(2)).sum::<f64>() / n as f64;
    Ok((0..=max_lag)
        .map(|lag| {
            let c: f64 = (0..n - lag)
                .map(|j| (x(j) - mean) * (x(j + lag) - mean))
                .sum::<f64>()
                / (n - lag) as f64;
            if var > 0.0 { c / var } else { f64::NAN }
        })
        .collect())
}
