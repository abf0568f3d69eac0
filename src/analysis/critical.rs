//! The critical point `alpha_c(p, R_c, b)` by three estimators ([docs/MODEL.md section 5](crate::model)).
//!
//! 1. **Drift zero** ([`find_drift_zero`], [`drift_zero_fit`]): the configuration chain
//!    (the dynamics without the floor at `k = 0`, [`ConfigurationChain`]) has a
//!    stationary stick fraction `pi_J(alpha)`; the unreflected force drifts by
//!    `2 pi_J - 1` per step, so `alpha_c` is where `pi_J = 1/2`. `pi_J` is smooth in
//!    `alpha` and has honest batch-means errors from one run per `alpha`; a weighted
//!    straight line through the points around the root gives `alpha_c` with its
//!    propagated error. This estimator uses every step (no waiting for returns to zero
//!    or for the force to settle on a slope) and is the sharpest per CPU second.
//! 2. **`1/<tau>`** ([`tau_fit`]), the paper's estimator on the sliding side:
//!    `<tau> ~ 1 / (alpha_c - alpha)`, so a straight line through `1/<tau>` against
//!    `alpha` vanishes at `alpha_c`.
//! 3. **`<s>`** ([`slope_fit`]), the paper's estimator on the jammed side:
//!    `<s> ~ alpha - alpha_c` for the slope `s = F(t)/t`.
//!
//! Points are measured in parallel through [`sweep`], so every estimate is
//! the same on any number of threads.

use crate::analysis::fit::{LinearFit, Point, fit_line};
use crate::analysis::sweep::{self, point_seed};
use crate::coefficients::{QLaw, UniformQ};
use crate::error::{Error, Result};
use crate::noise::{NoiseRule, UniformNoise};
use crate::observables::{Estimate, Moments, ReturnTimes, Slope, StickCycles};
use crate::params::Params;
use crate::process::{ConfigurationChain, DefaultRng, Stepping, StickSlipProcess};
use crate::stats::Reliability;
use crate::wall::{AnchoringWall, WallRule};
use rand::SeedableRng;

/// How long to run the configuration chain at one `alpha`, and how it steps.
///
/// Every chain the analysis builds from a `ChainRun` ([`stick_fraction`],
/// [`find_drift_zero`], [`alpha_c`](super::alpha_c()), the sweeps) steps as
/// [`stepping`](Self::stepping) says.
///
/// # Example
///
/// ```
/// use arching::{Params, Stepping};
/// use arching::analysis::critical::{ChainRun, stick_fraction};
///
/// let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
/// let run = ChainRun::for_noise(0.1, 4000);
/// assert_eq!(run.stepping, None); // the default for each point's parameters
/// let sparse = stick_fraction(&params, &run.with_stepping(Stepping::Sparse), 1)?;
/// assert!((0.0..=1.0).contains(&sparse.stick_fraction.value));
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Saved form
///
/// With the `serde` feature, `stepping` is left out when `None` and read as `None`
/// when absent, so files saved before the field existed read back, and a sweep's
/// [`Fingerprint`](super::shard::Fingerprint) at the default stepping is the one it
/// had then. A forced mode is part of the fingerprint: resuming or merging a sweep
/// with another `stepping` (`None` included) is refused with an error naming it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ChainRun {
    /// Steps run first and not recorded. The stick fraction needs none (a fresh chain
    /// is at a regeneration point, [`StickCycles`]); after a burn-in the count starts at
    /// the next slip.
    pub burn_in: u64,
    /// Steps recorded.
    pub steps: u64,
    /// The batch length of the process's batch-means estimators; for the chain's stick
    /// fraction, which is regenerative since it needs no batches, only a bound:
    /// `steps >= 2 batch` (kept so that saved runs read back as they were).
    pub batch: u64,
    /// Dense or sparse stepping: `None` (the default) steps as
    /// [`Stepping::for_params`] says for each point's parameters, `Some(mode)` forces
    /// `mode` on every chain. Either mode is exact; they give other numbers for the
    /// same seed ([docs/MODEL.md section 4](crate::model)).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub stepping: Option<Stepping>,
}

impl ChainRun {
    /// A run of `steps` recorded steps with a burn-in and batch length scaled to the
    /// noise `p`: batches of `max(1000, 50 / p)` steps (capped at `steps / 20`, so there
    /// are at least 20 batches) and a burn-in of two batches.
    #[must_use]
    pub fn for_noise(p: f64, steps: u64) -> Self {
        let corr = if p > 0.0 { 50.0 / p } else { f64::INFINITY };
        let batch = corr.max(1000.0).min((steps / 20).max(1) as f64) as u64;
        Self {
            burn_in: 2 * batch,
            steps,
            batch: batch.max(1),
            stepping: None,
        }
    }

    /// This run with every chain forced to `stepping` (see [`stepping`](Self::stepping)).
    #[must_use]
    pub fn with_stepping(self, stepping: Stepping) -> Self {
        Self {
            stepping: Some(stepping),
            ..self
        }
    }

    /// The stepping of a chain for `params`: the forced mode, or
    /// [`Stepping::for_params`].
    #[must_use]
    pub fn stepping_for(&self, params: &Params) -> Stepping {
        self.stepping
            .unwrap_or_else(|| Stepping::for_params(params))
    }

    fn validate(&self) -> Result<()> {
        crate::error::at_least_one("chain batch", self.batch)?;
        // steps >= 2 batch, without overflow.
        if self.steps / 2 < self.batch {
            return Err(Error::Setting {
                name: "chain steps",
                value: self.steps,
                allowed: ">= 2 batches",
            });
        }
        super::check_steps(
            "chain burn-in + steps",
            self.burn_in.checked_add(self.steps),
        )?;
        Ok(())
    }
}

/// The stick fraction `pi_J` of the configuration chain at one `alpha`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DriftPoint {
    /// The jamming ability.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub alpha: f64,
    /// `pi_J` with its regenerative standard error ([`StickCycles`]: the chain's cycles
    /// between slips are i.i.d.; `effective_samples` is the number of cycles).
    pub stick_fraction: Estimate,
    /// The number of recorded steps.
    pub steps: u64,
}

impl DriftPoint {
    /// The drift `2 pi_J - 1` of the unreflected force, with its error.
    #[must_use]
    pub fn drift(&self) -> Estimate {
        self.stick_fraction.affine(-1.0, 2.0)
    }
}

/// Runs the configuration chain of `params` and measures `pi_J`. The chain steps as
/// [`ChainRun::stepping`] says ([`ChainRun::stepping_for`] of `params`).
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::critical::{ChainRun, stick_fraction};
///
/// let params = Params::builder().with_half_width(8).with_alpha(0.9).build()?;
/// let run = ChainRun { burn_in: 200, steps: 4000, batch: 200, stepping: None };
/// let point = stick_fraction(&params, &run, 1)?;
/// assert!(point.stick_fraction.value > 0.0 && point.stick_fraction.std_error > 0.0);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Setting`] if `run` has a batch of 0, fewer than two batches of steps, or more
/// than [`MAX_STEPS`](super::MAX_STEPS) steps with its burn-in; the chain's own errors.
pub fn stick_fraction(params: &Params, run: &ChainRun, seed: u64) -> Result<DriftPoint> {
    stick_fraction_with(params, UniformQ, AnchoringWall, run, seed)
}

/// [`stick_fraction`] with any q law and wall rule, for example to measure how a
/// convention at the walls moves `alpha_c`. The generator is the default one seeded
/// from `seed`.
///
/// # Example
///
/// ```
/// use arching::{ConstantQ, FrictionWall, Params};
/// use arching::analysis::critical::{ChainRun, stick_fraction_with};
///
/// let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
/// let run = ChainRun { burn_in: 200, steps: 2000, batch: 200, stepping: None };
/// let law = ConstantQ::new(0.5)?;
/// let point = stick_fraction_with(&params, law, FrictionWall::new(0.5)?, &run, 1)?;
/// assert!((0.0..=1.0).contains(&point.stick_fraction.value));
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// As [`stick_fraction`].
pub fn stick_fraction_with<D, W>(
    params: &Params,
    law: D,
    wall: W,
    run: &ChainRun,
    seed: u64,
) -> Result<DriftPoint>
where
    D: QLaw,
    W: WallRule,
{
    stick_fraction_with_noise(params, law, wall, UniformNoise, run, seed)
}

/// [`stick_fraction_with`] with a noise rule too ([`noise`](crate::noise#writing-a-rule)); a rule that
/// is not uniform steps densely, whatever the run's stepping.
///
/// # Errors
///
/// As [`stick_fraction`]; the rule's [`check`](NoiseRule::check).
pub fn stick_fraction_with_noise<D, W, N>(
    params: &Params,
    law: D,
    wall: W,
    noise: N,
    run: &ChainRun,
    seed: u64,
) -> Result<DriftPoint>
where
    D: QLaw,
    W: WallRule,
    N: NoiseRule,
{
    run.validate()?;
    let rng = DefaultRng::seed_from_u64(seed);
    let stepping = match noise.uniform(params) {
        Some(_) => run.stepping_for(params),
        None => Stepping::Dense,
    };
    let mut chain = ConfigurationChain::with_rules(*params, law, wall, rng)?
        .with_stepping(stepping)?
        .with_noise(noise)?;
    for _ in 0..run.burn_in {
        chain.step()?;
    }
    // A fresh chain starts at a regeneration point; after a burn-in, the count starts at
    // the next slip.
    let mut pi = if run.burn_in == 0 {
        StickCycles::new()
    } else {
        StickCycles::from_next_slip()
    };
    for _ in 0..run.steps {
        pi.record(chain.step()?);
    }
    Ok(DriftPoint {
        alpha: params.alpha(),
        stick_fraction: pi.estimate(),
        steps: run.steps,
    })
}

/// A critical point from a straight-line fit, with the fit and the points it used.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CriticalEstimate {
    /// `alpha_c` with its standard error (propagated from the fit's covariance, and
    /// inflated by `sqrt(chi2 / dof)` when the fit is poor: `chi2` above the 95% point
    /// of its law for `dof` degrees of freedom, a sign that the line does not describe
    /// the points; inflating a good fit too would make the error bar too wide).
    pub alpha_c: Estimate,
    /// The fitted line (`y` against `alpha`).
    pub fit: LinearFit,
    /// The points `(alpha, y +- sigma)` the fit went through.
    pub points: Vec<Point>,
}

/// How far a fitted crossing may lie from the points it was fitted to.
#[derive(Clone, Copy)]
enum Support {
    /// Between the smallest and the largest `alpha` measured (an interpolation: the
    /// drift zero, whose points bracket the root).
    Within,
    /// At most twice the span of the measured `alpha` beyond them (the paper's
    /// extrapolations of `1/<tau>` and `<s>` to zero, from one side of the transition).
    /// Not clipped to `[0, 1]`: near an end, an unbiased estimate may fall just outside.
    TwoSpans,
}

/// [`critical_from_fit`] of points `(alpha, estimate)`, reliable as their estimates are.
fn line_root<'a>(
    estimates: impl Iterator<Item = (f64, &'a Estimate)> + Clone,
    level: f64,
    estimator: &'static str,
    support: Support,
) -> Result<CriticalEstimate> {
    let points = estimates
        .clone()
        .map(|(x, e)| Point::from_estimate(x, *e))
        .collect();
    let reliability = Reliability::of_inputs(estimates.map(|(_, e)| e));
    critical_from_fit(points, level, estimator, reliability, support)
}

fn critical_from_fit(
    points: Vec<Point>,
    level: f64,
    estimator: &'static str,
    reliability: Reliability,
    support: Support,
) -> Result<CriticalEstimate> {
    let fit = fit_line(&points).map_err(|_| Error::InsufficientData {
        estimator,
        what: "points with finite errors and distinct alpha",
        needed: 2,
        got: points
            .iter()
            .filter(|p| p.sigma.is_finite() && p.sigma > 0.0)
            .count(),
    })?;
    let mut alpha_c = fit.crossing(level)?.with_reliability(reliability);
    // A root the data do not support is no estimate: a nearly flat line puts it
    // anywhere (once at alpha = -2.92 from points between 0 and 1).
    let used = points
        .iter()
        .filter(|p| p.sigma.is_finite() && p.sigma > 0.0);
    let (lo, hi) = used.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.x), hi.max(p.x))
    });
    let (min, max) = match support {
        Support::Within => (lo, hi),
        Support::TwoSpans => (lo - 2.0 * (hi - lo), hi + 2.0 * (hi - lo)),
    };
    if !(alpha_c.value >= min && alpha_c.value <= max) {
        return Err(Error::Unsupported {
            estimator,
            value: alpha_c.value,
            lower: min,
            upper: max,
        });
    }
    let r = fit.reduced_chi2();
    if r.is_finite() && fit.dof > 0 && fit.chi2 > chi2_95(fit.dof) {
        alpha_c.std_error *= r.sqrt();
    }
    Ok(CriticalEstimate {
        alpha_c,
        fit,
        points,
    })
}

/// The 95% point of the chi-square law with `dof` degrees of freedom: exact for 1 and 2
/// (`3.8415`, `-2 ln 0.05`), Wilson-Hilferty beyond (within 0.6% from 3 on).
fn chi2_95(dof: usize) -> f64 {
    match dof {
        1 => return 3.841_458_820_694_124,
        2 => return 5.991_464_547_107_979,
        _ => {}
    }
    let k = dof as f64;
    let h = 2.0 / (9.0 * k);
    k * (1.0 - h + 1.644_853_626_951_472 * h.sqrt()).powi(3)
}

/// `alpha_c` where a straight line through `pi_J(alpha)` crosses `1/2`.
///
/// Uses every point given; choose points around the root (where `pi_J` is close to
/// linear), or let [`find_drift_zero`] choose them.
///
/// # Example
///
/// ```
/// use arching::Estimate;
/// use arching::analysis::critical::{DriftPoint, drift_zero_fit};
///
/// // pi_J = 0.4, 0.5, 0.6 at alpha = 0.7, 0.8, 0.9: the line crosses 1/2 at 0.8.
/// let points: Vec<DriftPoint> = [(0.7, 0.4), (0.8, 0.5), (0.9, 0.6)]
///     .iter()
///     .map(|&(alpha, pi)| DriftPoint {
///         alpha,
///         stick_fraction: Estimate::new(pi, 0.01),
///         steps: 10_000,
///     })
///     .collect();
/// let found = drift_zero_fit(&points)?;
/// assert!((found.alpha_c.value - 0.8).abs() < 1e-12);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InsufficientData`] with fewer than two points with finite errors, or a flat
/// line.
pub fn drift_zero_fit(points: &[DriftPoint]) -> Result<CriticalEstimate> {
    let estimates = points.iter().map(|d| (d.alpha, &d.stick_fraction));
    line_root(estimates, 0.5, "drift-zero fit", Support::Within)
}

/// Settings of the drift-zero root search.
///
/// # Model
///
/// Round 1 measures `points_per_round` values of `alpha` evenly spread over
/// `[lower, upper]` (or, when all lie on one side of 1/2, the neighbouring interval of
/// the same width next). Since `pi_J` grows with `alpha`, the two neighbouring points
/// that straddle 1/2 bracket the root; while that bracket is wider than
/// `2 min_half_width` the next round spreads its points inside it (a bisection with
/// several points). Once it is narrow, a weighted line through the points within
/// `max(3 sigma, min_half_width)` of the root gives the root `alpha*` and its error
/// `sigma`, and the next round adds points in `alpha* +- max(3 sigma, min_half_width)`. The search
/// stops when `sigma <= tolerance` or after `rounds` rounds; the final estimate is the
/// fit through the points in the final window (at least the four nearest the root).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftZeroSearch {
    /// Lower end of the first bracket.
    pub lower: f64,
    /// Upper end of the first bracket.
    pub upper: f64,
    /// New `alpha` values per round (`2 ..= 4096`).
    pub points_per_round: usize,
    /// The largest number of rounds (>= 1; at most 2^20 points over all rounds).
    pub rounds: usize,
    /// Stop when the root's standard error is at most this.
    pub tolerance: f64,
    /// The smallest half-width of the window around the root.
    pub min_half_width: f64,
    /// The chain run at each point, its [`stepping`](ChainRun::stepping) included.
    pub run: ChainRun,
}

/// The most `alpha` values one round of [`find_drift_zero`] may measure.
const MAX_POINTS_PER_ROUND: usize = 4096;
/// The most `alpha` values a whole search may measure (each is one chain run).
const MAX_SEARCH_POINTS: usize = 1 << 20;

impl DriftZeroSearch {
    fn validate(&self) -> Result<()> {
        let ok = |x: f64| (0.0..=1.0).contains(&x);
        if !ok(self.lower) {
            return Err(Error::AnalysisSetting {
                name: "lower end of the alpha bracket",
                value: self.lower,
                allowed: "0 <= lower < upper <= 1",
            });
        }
        if !ok(self.upper) || self.upper <= self.lower {
            return Err(Error::AnalysisSetting {
                name: "upper end of the alpha bracket",
                value: self.upper,
                allowed: "0 <= lower < upper <= 1",
            });
        }
        if !(2..=MAX_POINTS_PER_ROUND).contains(&self.points_per_round) {
            return Err(Error::Setting {
                name: "points per round",
                value: self.points_per_round as u64,
                allowed: "2 ..= 4096",
            });
        }
        crate::error::at_least_one("rounds", self.rounds)?;
        if self
            .rounds
            .checked_mul(self.points_per_round)
            .is_none_or(|n| n > MAX_SEARCH_POINTS)
        {
            return Err(Error::Setting {
                name: "rounds",
                value: self.rounds as u64,
                allowed: "rounds * points per round <= 2^20",
            });
        }
        if self.tolerance.is_nan() || self.tolerance < 0.0 {
            return Err(Error::AnalysisSetting {
                name: "tolerance",
                value: self.tolerance,
                allowed: ">= 0",
            });
        }
        if !(self.min_half_width > 0.0 && self.min_half_width.is_finite()) {
            return Err(Error::AnalysisSetting {
                name: "minimum window half-width",
                value: self.min_half_width,
                allowed: "finite > 0",
            });
        }
        self.run.validate()
    }
}

/// The result of [`find_drift_zero`].
#[derive(Debug, Clone, PartialEq)]
pub struct DriftZero {
    /// The final estimate (fit through the points around the root).
    pub estimate: CriticalEstimate,
    /// Every point measured, in increasing `alpha` (each round's points are merged in).
    pub points: Vec<DriftPoint>,
    /// The number of rounds run.
    pub rounds: usize,
}

/// Finds `alpha_c` (where `pi_J = 1/2`) for the other parameters of `params`, by the
/// bracketing search of [`DriftZeroSearch`]; each round's points run in parallel.
///
/// Point `j` of the search (counted over all rounds) is seeded by
/// [`point_seed`]`(seed, j)`.
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::critical::{ChainRun, DriftZeroSearch, find_drift_zero};
///
/// let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
/// let search = DriftZeroSearch {
///     lower: 0.3,
///     upper: 1.0,
///     points_per_round: 4,
///     rounds: 2,
///     tolerance: 0.01,
///     min_half_width: 0.05,
///     run: ChainRun { burn_in: 500, steps: 5000, batch: 500, stepping: None },
/// };
/// let found = find_drift_zero(&params, &search, 3)?;
/// let a = found.estimate.alpha_c;
/// assert!(a.value > 0.3 && a.value < 1.0 && a.std_error > 0.0);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::AnalysisSetting`] / [`Error::Setting`] for invalid settings;
/// [`Error::InsufficientData`] if no crossing of 1/2 can be fitted (for instance when
/// `pi_J` stays on one side of 1/2 over all of `[0, 1]`).
pub fn find_drift_zero(params: &Params, search: &DriftZeroSearch, seed: u64) -> Result<DriftZero> {
    find_drift_zero_with(params, UniformQ, AnchoringWall, search, seed)
}

/// [`find_drift_zero`] with any q law and wall rule (each point runs
/// [`stick_fraction_with`] on a clone of them).
///
/// # Example
///
/// ```
/// use arching::{Params, UniformQ, ReflectingWall};
/// use arching::analysis::critical::{ChainRun, DriftZeroSearch, find_drift_zero_with};
///
/// let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
/// let search = DriftZeroSearch {
///     lower: 0.0,
///     upper: 1.0,
///     points_per_round: 4,
///     rounds: 2,
///     tolerance: 0.05,
///     min_half_width: 0.05,
///     run: ChainRun { burn_in: 200, steps: 2000, batch: 200, stepping: None },
/// };
/// // Reflecting walls never take load: pi_J = 0 whatever alpha, so there is no root.
/// let found = find_drift_zero_with(&params, UniformQ, ReflectingWall, &search, 1);
/// assert!(found.is_err());
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// As [`find_drift_zero`].
pub fn find_drift_zero_with<D, W>(
    params: &Params,
    law: D,
    wall: W,
    search: &DriftZeroSearch,
    seed: u64,
) -> Result<DriftZero>
where
    D: QLaw + Clone + Send + Sync,
    W: WallRule + Clone,
{
    search.validate()?;
    let (mut lo, mut hi) = (search.lower, search.upper);
    let mut points: Vec<DriftPoint> = Vec::new();
    let mut best: Option<(f64, f64)> = None;
    let mut rounds = 0;
    for round in 0..search.rounds {
        rounds += 1;
        let m = search.points_per_round;
        // The first round includes the bracket's ends; later rounds put their points
        // strictly inside the window (its ends are usually measured already).
        let alphas: Vec<f64> = if round == 0 {
            (0..m)
                .map(|j| lo + (hi - lo) * j as f64 / (m - 1) as f64)
                .collect()
        } else {
            (1..=m)
                .map(|j| lo + (hi - lo) * j as f64 / (m + 1) as f64)
                .collect()
        };
        let first = points.len() as u64;
        let new = sweep::run_range(&alphas, first, seed, |_, &alpha, s| {
            let p = params.to_builder().with_alpha(alpha).build()?;
            stick_fraction_with(&p, law.clone(), wall.clone(), &search.run, s)
        })?;
        points.extend(new);
        points.sort_by(|a, b| a.alpha.total_cmp(&b.alpha));
        // pi_J grows with alpha: the first neighbours straddling 1/2 bracket the root.
        let Some(j) = points
            .windows(2)
            .position(|w| w[0].stick_fraction.value <= 0.5 && w[1].stick_fraction.value > 0.5)
        else {
            let width = hi - lo;
            if points.iter().all(|d| d.stick_fraction.value > 0.5) && lo > 0.0 {
                (lo, hi) = ((lo - width).max(0.0), lo);
                continue;
            }
            if points.iter().all(|d| d.stick_fraction.value <= 0.5) && hi < 1.0 {
                (lo, hi) = (hi, (hi + width).min(1.0));
                continue;
            }
            break;
        };
        let (a0, a1) = (points[j].alpha, points[j + 1].alpha);
        if a1 - a0 > 2.0 * search.min_half_width {
            // Still coarse: refine the straddling interval (a bisection with m points).
            (lo, hi) = (a0, a1);
            best = Some((0.5 * (a0 + a1), 0.5 * (a1 - a0)));
            continue;
        }
        // Fine enough for a straight line through the points around the root.
        let guess = 0.5 * (a0 + a1);
        let window = (best.map_or(0.0, |b| 3.0 * b.1)).max(search.min_half_width);
        let est = final_fit(&points, guess, window / 3.0, search.min_half_width)?;
        let (root, err) = (est.alpha_c.value, est.alpha_c.std_error);
        best = Some((root, err));
        if err <= search.tolerance {
            break;
        }
        let half = (3.0 * err).max(search.min_half_width);
        (lo, hi) = ((root - half).max(0.0), (root + half).min(1.0));
    }
    let (root, err) = best.ok_or(Error::InsufficientData {
        estimator: "drift-zero search",
        what: "brackets with pi_J on both sides of 1/2",
        needed: 1,
        got: 0,
    })?;
    let estimate = final_fit(&points, root, err, search.min_half_width)?;
    Ok(DriftZero {
        estimate,
        points,
        rounds,
    })
}

fn final_fit(
    points: &[DriftPoint],
    root: f64,
    err: f64,
    min_half: f64,
) -> Result<CriticalEstimate> {
    let half = (3.0 * err).max(min_half);
    let mut used: Vec<DriftPoint> = points
        .iter()
        .copied()
        .filter(|d| (d.alpha - root).abs() <= half + 1e-12)
        .collect();
    if used.len() < 4 {
        let mut sorted = points.to_vec();
        sorted.sort_by(|a, b| (a.alpha - root).abs().total_cmp(&(b.alpha - root).abs()));
        used = sorted.into_iter().take(4).collect();
    }
    used.sort_by(|a, b| a.alpha.total_cmp(&b.alpha));
    drift_zero_fit(&used)
}

/// How long to run the stick-slip process at one `alpha`, and how many times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ProcessRun {
    /// Each replica runs until this time index.
    pub t_end: u64,
    /// Independent replicas (their seeds are [`point_seed`]`(seed, r)`); `replicas *
    /// t_end` may be at most [`MAX_STEPS`](super::MAX_STEPS).
    pub replicas: usize,
}

/// What the paper's estimators need at one `alpha`: `<tau>` and `<s>`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ProcessPoint {
    /// The jamming ability.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub alpha: f64,
    /// The return times of all replicas together.
    pub returns: ReturnTimes,
    /// `<s>` over the replicas, `s = F(t_end) / t_end`, with the replicas' standard
    /// error (NaN with one replica).
    pub slope: Estimate,
}

impl ProcessPoint {
    /// `<tau>` with its standard error.
    #[must_use]
    pub fn mean_tau(&self) -> Estimate {
        self.returns.mean()
    }
}

/// Runs `run.replicas` independent stick-slip processes of `params` until `run.t_end`
/// and collects return times and slopes.
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::critical::{ProcessRun, measure_process};
///
/// let params = Params::builder().with_half_width(6).with_alpha(0.5).build()?;
/// let point = measure_process(&params, &ProcessRun { t_end: 500, replicas: 2 }, 1)?;
/// assert!(point.returns.count() > 0 && point.mean_tau().value >= 1.0);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Setting`] if `t_end` or `replicas` is 0, or `replicas * t_end` is above
/// [`MAX_STEPS`](super::MAX_STEPS); the process's own errors.
pub fn measure_process(params: &Params, run: &ProcessRun, seed: u64) -> Result<ProcessPoint> {
    crate::error::at_least_one("t_end", run.t_end)?;
    crate::error::at_least_one("replicas", run.replicas)?;
    super::check_steps(
        "replicas * t_end",
        (run.replicas as u64).checked_mul(run.t_end),
    )?;
    let mut returns = ReturnTimes::new();
    let mut slopes = Moments::new();
    for r in 0..run.replicas {
        let mut process = StickSlipProcess::new(*params, point_seed(seed, r as u64))?;
        let mut slope = Slope::new();
        process.run_until_time(run.t_end, &mut (&mut returns, &mut slope))?;
        slopes.add(slope.slope());
    }
    Ok(ProcessPoint {
        alpha: params.alpha(),
        returns,
        slope: slopes.estimate(),
    })
}

/// Measures [`measure_process`] at each `alpha` in parallel (point `j` seeded by
/// [`point_seed`]`(seed, j)`).
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::critical::{ProcessRun, measure_process_sweep};
///
/// let params = Params::builder().with_half_width(6).build()?;
/// let run = ProcessRun { t_end: 300, replicas: 2 };
/// let points = measure_process_sweep(&params, &[0.3, 0.5], &run, 1)?;
/// assert_eq!(points.len(), 2);
/// assert_eq!(points[1].alpha, 0.5);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// As [`measure_process`], and [`Error::Alpha`] for an `alpha` outside `[0, 1]`.
pub fn measure_process_sweep(
    params: &Params,
    alphas: &[f64],
    run: &ProcessRun,
    seed: u64,
) -> Result<Vec<ProcessPoint>> {
    sweep::run(alphas, seed, |_, &alpha, s| {
        let p = params.to_builder().with_alpha(alpha).build()?;
        measure_process(&p, run, s)
    })
}

/// The paper's sliding-side estimator: a weighted line through `1/<tau>` against
/// `alpha` (error of `1/<tau>` = `se(<tau>) / <tau>^2`), `alpha_c` where it vanishes.
///
/// Points without returns are skipped. Give points on the sliding side only.
///
/// # Example
///
/// ```
/// use arching::{Error, Params};
/// use arching::analysis::critical::{ProcessRun, measure_process_sweep, tau_fit};
///
/// // Sliding side of a small silo; a few short runs give a rough estimate, or none.
/// let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
/// let run = ProcessRun { t_end: 2000, replicas: 2 };
/// let points = measure_process_sweep(&params, &[0.6, 0.7, 0.75], &run, 3)?;
/// match tau_fit(&points) {
///     Ok(found) => println!("alpha_c from 1/<tau>: {:.3}", found.alpha_c),
///     // Short runs far from alpha_c can leave the line too flat to place its root:
///     // the fit says so rather than return a number the data do not support.
///     Err(Error::Unsupported { value, lower, upper, .. }) => {
///         assert!(value < lower || value > upper);
///     }
///     Err(e) => return Err(e),
/// }
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InsufficientData`] with fewer than two usable points;
/// [`Error::Unsupported`] when the line's root lies more than twice the points' span
/// beyond them (a nearly flat line).
pub fn tau_fit(points: &[ProcessPoint]) -> Result<CriticalEstimate> {
    let used: Vec<&ProcessPoint> = points.iter().filter(|p| p.returns.count() >= 2).collect();
    let taus: Vec<Estimate> = used.iter().map(|p| p.mean_tau()).collect();
    let pts = used
        .iter()
        .map(|p| {
            let t = p.mean_tau();
            Point {
                x: p.alpha,
                y: 1.0 / t.value,
                sigma: t.std_error / (t.value * t.value),
            }
        })
        .collect();
    critical_from_fit(
        pts,
        0.0,
        "1/<tau> fit",
        Reliability::of_inputs(&taus),
        Support::TwoSpans,
    )
}

/// The paper's jammed-side estimator: a weighted line through `<s>` against `alpha`,
/// `alpha_c` where it vanishes. Give points on the jammed side only.
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::critical::{ProcessRun, measure_process_sweep, slope_fit};
///
/// // Jammed side: the slope s = F/t grows with alpha.
/// let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
/// let run = ProcessRun { t_end: 2000, replicas: 3 };
/// let points = measure_process_sweep(&params, &[0.85, 0.9, 0.95], &run, 4)?;
/// match slope_fit(&points) {
///     Ok(found) => assert!(found.fit.slope().value > 0.0),
///     // A root further below the points than twice their span is not an estimate.
///     Err(e) => assert!(matches!(e, arching::Error::Unsupported { .. }), "{e}"),
/// }
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InsufficientData`] with fewer than two points with finite errors (at least
/// two replicas each); [`Error::Unsupported`] when the line's root lies more than twice
/// the points' span beyond them.
pub fn slope_fit(points: &[ProcessPoint]) -> Result<CriticalEstimate> {
    let estimates = points.iter().map(|p| (p.alpha, &p.slope));
    line_root(estimates, 0.0, "<s> fit", Support::TwoSpans)
}

#[cfg(test)]
mod tests {
    #[test]
    fn chi2_95_points() {
        // Tables: 3.841 (1), 5.991 (2), 7.815 (3), 18.307 (10).
        for (dof, q) in [(1, 3.841), (2, 5.991), (3, 7.815), (10, 18.307)] {
            let got = super::chi2_95(dof);
            assert!((got / q - 1.0).abs() < 0.006, "{dof}: {got}");
        }
    }
}
