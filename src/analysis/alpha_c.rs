//! `alpha_c` in one call: [`alpha_c`] (the paper's q law and walls) and
//! [`alpha_c_with`] (any q law and wall rule), with a builder for the target error, a
//! time budget, the first bracket and a progress callback.
//!
//! # Model
//!
//! The estimator is the drift zero of [docs/MODEL.md section 5](crate::model): the
//! configuration chain sticks with the stationary probability `pi_J(alpha)`, and
//! `alpha_c` is where `pi_J = 1/2`. Every chain's `pi_J` is measured by the regenerative
//! method (docs/MODEL.md section 8, [`StickCycles`](crate::StickCycles)): the chain
//! starts afresh at every slip, so its error bar needs no burn-in, batch length or
//! autocorrelation window, and is reliable once the chain has enough cycles for the
//! skewness of their lengths (a few thousand at the paper's point). The search runs in
//! two stages.
//!
//! 1. **Bracket** (cheap): rounds of probes spread over the bracket (`[0, 1]` unless
//!    given, its ends measured in the first round), each a chain of
//!    `max(2000, 20 / p)` steps. A probe whose `pi_J` is more than three standard
//!    errors from 1/2 (six when its error is not reliable yet) says on which side the
//!    root is, and the bracket shrinks to the probes that straddle it; a probe that
//!    cannot tell is near the root: the bracket narrows to such probes and a probe's
//!    spacing either side. The stage ends when the bracket is narrower than
//!    `8 target` (between 0.004 and 0.05), or when probes near the root no longer
//!    narrow it by a quarter. When `pi_J` is on one side of
//!    1/2 at both ends, the search moves to the neighbouring interval of the same width.
//!    A loose target may be met here already, by a line through the reliable probes
//!    near the root: then the refine stage is skipped.
//! 2. **Refine**: `points` chains evenly spread over the root `+- h`, each of at least
//!    `max(8000, 80 / p)` steps; a weighted straight line through the refine points with
//!    reliable errors, within four standard errors of the root (at least `+-0.008`),
//!    gives `alpha_c` and its propagated error (inflated by `sqrt(chi2/dof)` when the fit
//!    is poor). The search stops when that error is reliable and at most the target
//!    (`target_met`). Otherwise the next round re-centres on the new root, with
//!    `h = max(3 sigma, 0.004)`, and adds the steps that `error ~ 1/sqrt(steps)` says
//!    are missing (20% more, at most four times the steps so far); a round whose
//!    points have no reliable error yet doubles their length. The work is bounded: at
//!    most `max_rounds` refine rounds. A root the refine points do not bracket moves
//!    the window that way and doubles it.
//!
//! So the cost follows the target: at the paper's point (L = 30), about 50,000 chain
//! steps for `+-0.01`, 100,000 for `+-0.002` and half a million for `+-0.0005`
//! (BENCHMARKS.md, "alpha_c in one call").
//!
//! Every chain of both stages steps as [`AlphaCSearch::with_stepping`] says (default:
//! [`Stepping::for_params`]).
//!
//! The points of a round run in parallel (`analysis::sweep`); point `j` of the bracket
//! stage is seeded by `point_seed(point_seed(seed, 0), j)` and point `j` of the refine
//! stage by `point_seed(point_seed(seed, 1), j)`, so without a time budget the result
//! depends on the parameters and the seed only, never on the thread count or the
//! machine's speed. A time budget makes the number of steps depend on the machine (the
//! result says whether the target was met).
//!
//! # Example
//!
//! ```
//! use arching::Params;
//! use arching::analysis::alpha_c;
//!
//! // A small silo and a loose target, to keep the example quick.
//! let params = Params::builder().with_half_width(6).with_noise(0.1).build()?;
//! let found = alpha_c(&params).with_target_error(0.01).with_seed(7).run()?;
//! println!("alpha_c = {:.3} ({} chain steps)", found.alpha_c, found.steps);
//! assert!(found.alpha_c.std_error <= 0.01 && found.target_met);
//! # Ok::<(), arching::Error>(())
//! ```

use std::fmt;
use std::time::{Duration, Instant};

use crate::analysis::critical::{
    ChainRun, CriticalEstimate, DriftPoint, DriftZero, DriftZeroSearch, drift_zero_fit,
    stick_fraction_with_noise,
};
use crate::analysis::sweep::{self, point_seed};
use crate::coefficients::{QLaw, UniformQ};
use crate::error::{Error, Result};
use crate::noise::{NoiseRule, UniformNoise};
use crate::observables::Estimate;
use crate::params::Params;
use crate::process::Stepping;
use crate::wall::{AnchoringWall, WallRule};

/// The default target error (one standard error) of [`AlphaCSearch`].
pub const DEFAULT_TARGET_ERROR: f64 = 1e-3;

/// The smallest half-width of the refine window.
const MIN_HALF_WIDTH: f64 = 0.004;

/// The estimate of `alpha_c` for the parameters of `params` (its `alpha` is ignored),
/// with the paper's uniform q law and anchoring walls: a builder whose
/// [`run`](AlphaCSearch::run) does the search described in the
/// [module docs](self).
///
/// # Example
///
/// ```
/// use arching::Params;
/// use arching::analysis::alpha_c;
///
/// let params = Params::builder().with_half_width(5).with_noise(0.1).build()?;
/// let found = alpha_c(&params).with_target_error(0.02).run()?;
/// assert!(found.alpha_c.value > 0.0 && found.alpha_c.value < 1.0);
/// # Ok::<(), arching::Error>(())
/// ```
pub fn alpha_c(params: &Params) -> AlphaCSearch<'static, UniformQ, AnchoringWall> {
    alpha_c_with(params, UniformQ, AnchoringWall)
}

/// [`alpha_c`] with any q law and wall rule.
///
/// # Example
///
/// ```
/// use arching::{AnchoringWall, Params};
/// use arching::analysis::alpha_c_with;
///
/// // q drawn from Beta(2, 2) instead of the uniform law.
/// let params = Params::builder().with_half_width(5).with_noise(0.1).build()?;
/// let law = arching::rand_distr::Beta::new(2.0, 2.0).unwrap();
/// let found = alpha_c_with(&params, law, AnchoringWall)
///     .with_target_error(0.02)
///     .run()?;
/// assert!(found.target_met && found.alpha_c.std_error <= 0.02);
/// # Ok::<(), arching::Error>(())
/// ```
pub fn alpha_c_with<D, W>(params: &Params, law: D, wall: W) -> AlphaCSearch<'static, D, W>
where
    D: QLaw + Clone + Send + Sync,
    W: WallRule + Clone,
{
    AlphaCSearch {
        params: *params,
        law,
        wall,
        target: DEFAULT_TARGET_ERROR,
        budget: None,
        bracket: (0.0, 1.0),
        points: 4,
        max_rounds: 8,
        seed: 0,
        stepping: None,
        progress: None,
        noise: UniformNoise,
    }
}

/// The settings [`alpha_c`] uses for the paper's point, as a plain
/// [`DriftZeroSearch`]: the whole bracket `[0, 1]`, four points per round, up to twelve
/// rounds, a tolerance of 0.001, a window of at least `+-0.01`, and chain runs of
/// 200,000 steps with the batches [`ChainRun::for_noise`] gives for `p = 0.01`.
/// (Defined here, next to the search that chose them.)
///
/// ```
/// use arching::Params;
/// use arching::analysis::critical::{ChainRun, DriftZeroSearch, find_drift_zero};
///
/// let params = Params::builder().with_half_width(5).with_noise(0.1).build()?;
/// let search = DriftZeroSearch {
///     tolerance: 0.02,
///     run: ChainRun::for_noise(0.1, 20_000),
///     ..DriftZeroSearch::default()
/// };
/// assert!(find_drift_zero(&params, &search, 1)?.estimate.alpha_c.value > 0.0);
/// # Ok::<(), arching::Error>(())
/// ```
impl Default for DriftZeroSearch {
    fn default() -> Self {
        Self {
            lower: 0.0,
            upper: 1.0,
            points_per_round: 4,
            rounds: 12,
            tolerance: DEFAULT_TARGET_ERROR,
            min_half_width: 0.01,
            run: ChainRun::for_noise(0.01, 200_000),
        }
    }
}

/// Which stage of the search a [`Progress`] report comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Stage {
    /// The cheap bracketing stage (short runs).
    Bracket,
    /// The refine stage (long runs concentrated at the root).
    Refine,
}

/// What the progress callback of [`AlphaCSearch::with_progress`] is told, before and
/// after each round.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Progress {
    /// The stage.
    pub stage: Stage,
    /// The refine round (1-based; 0 in the bracket stage).
    pub round: usize,
    /// Chain steps run so far (burn-in included).
    pub steps: u64,
    /// Chain steps planned up to the end of the current round: `steps / planned_steps`
    /// is the fraction of the known work that is done.
    pub planned_steps: u64,
    /// The latest estimate of `alpha_c`, once there is one.
    pub estimate: Option<Estimate>,
    /// The target error.
    pub target: f64,
    /// Wall time since [`run`](AlphaCSearch::run) began.
    pub elapsed: Duration,
}

/// The result of [`AlphaCSearch::run`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AlphaC {
    /// `alpha_c` with its standard error.
    pub alpha_c: Estimate,
    /// Whether the standard error is reliable and at most the target (false only when
    /// the time budget or the largest number of rounds ran out first; the estimate then
    /// says whether its error bar is reliable).
    pub target_met: bool,
    /// The final fit through the refine points.
    pub fit: CriticalEstimate,
    /// The refine points, in the order measured.
    pub points: Vec<DriftPoint>,
    /// The bracket stage's search.
    pub bracket: DriftZero,
    /// Refine rounds run.
    pub rounds: usize,
    /// Chain steps run in all (both stages, burn-in included).
    pub steps: u64,
    /// Wall time of the whole search.
    pub elapsed: Duration,
}

impl fmt::Display for AlphaC {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let digits = f.precision().unwrap_or(4);
        write!(
            f,
            "alpha_c = {:.*} +- {:.*} ({} chain steps, {} refine rounds, {:.1} s{})",
            digits,
            self.alpha_c.value,
            digits,
            self.alpha_c.std_error,
            self.steps,
            self.rounds,
            self.elapsed.as_secs_f64(),
            if self.target_met {
                ""
            } else {
                ", target error not reached"
            }
        )
    }
}

/// The settings of one `alpha_c` estimate; made by [`alpha_c`] or [`alpha_c_with`],
/// run by [`run`](Self::run). Every setter documents its default.
#[must_use]
pub struct AlphaCSearch<'a, D, W, N = UniformNoise> {
    params: Params,
    law: D,
    wall: W,
    target: f64,
    budget: Option<Duration>,
    bracket: (f64, f64),
    points: usize,
    max_rounds: usize,
    seed: u64,
    stepping: Option<Stepping>,
    progress: Option<ProgressCallback<'a>>,
    noise: N,
}

/// The boxed progress callback of [`AlphaCSearch::with_progress`].
type ProgressCallback<'a> = Box<dyn FnMut(&Progress) + 'a>;

impl<D: fmt::Debug, W: fmt::Debug, N: fmt::Debug> fmt::Debug for AlphaCSearch<'_, D, W, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("AlphaCSearch")
            .field("params", &self.params)
            .field("law", &self.law)
            .field("wall", &self.wall)
            .field("target", &self.target)
            .field("budget", &self.budget)
            .field("bracket", &self.bracket)
            .field("points", &self.points)
            .field("max_rounds", &self.max_rounds)
            .field("seed", &self.seed)
            .field("stepping", &self.stepping)
            .field("noise", &self.noise)
            .field("progress", &self.progress.as_ref().map(|_| "callback"))
            .finish()
    }
}

impl<'a, D, W, N> AlphaCSearch<'a, D, W, N>
where
    D: QLaw + Clone + Send + Sync,
    W: WallRule + Clone,
    N: NoiseRule + Clone,
{
    /// Every chain of the search redraws after a stick by `rule` instead of the
    /// paper's uniform noise ([`noise`](crate::noise#writing-a-rule)); a rule that is not uniform
    /// steps densely.
    ///
    /// ```
    /// use arching::{Params, WallNoise};
    /// use arching::analysis::alpha_c;
    ///
    /// let params = Params::builder().with_half_width(5).with_noise(0.1).build()?;
    /// let found = alpha_c(&params).with_target_error(0.02).with_noise(WallNoise).run()?;
    /// assert!(found.alpha_c.value > 0.0 && found.alpha_c.value < 1.0);
    /// # Ok::<(), arching::Error>(())
    /// ```
    pub fn with_noise<M: NoiseRule + Clone>(self, rule: M) -> AlphaCSearch<'a, D, W, M> {
        self.with_parts(|progress| progress, |_| rule)
    }

    /// The same settings with the progress callback and the noise rule mapped (their
    /// types may change, so that `..self` cannot say it).
    fn with_parts<'b, M>(
        self,
        progress: impl FnOnce(Option<ProgressCallback<'a>>) -> Option<ProgressCallback<'b>>,
        noise: impl FnOnce(N) -> M,
    ) -> AlphaCSearch<'b, D, W, M> {
        AlphaCSearch {
            params: self.params,
            law: self.law,
            wall: self.wall,
            target: self.target,
            budget: self.budget,
            bracket: self.bracket,
            points: self.points,
            max_rounds: self.max_rounds,
            seed: self.seed,
            stepping: self.stepping,
            progress: progress(self.progress),
            noise: noise(self.noise),
        }
    }

    /// Stop when the standard error of `alpha_c` is at most `target` (finite, > 0;
    /// default [`DEFAULT_TARGET_ERROR`] = 0.001).
    pub fn with_target_error(mut self, target: f64) -> Self {
        self.target = target;
        self
    }

    /// Stop refining when the next round would end after `budget` of wall time
    /// (at least 1 ms; default: no budget). The bracket stage and the first refine
    /// round always run, so the call can take a little longer than a very short
    /// budget.
    pub fn with_time_budget(mut self, budget: Duration) -> Self {
        self.budget = Some(budget);
        self
    }

    /// The first bracket `[lower, upper]` of the bracket stage, `0 <= lower < upper <=
    /// 1` (default `[0, 1]`); when `pi_J` is on one side of 1/2 over all of it, the
    /// search moves on to the neighbouring interval of the same width.
    pub fn with_bracket(mut self, lower: f64, upper: f64) -> Self {
        self.bracket = (lower, upper);
        self
    }

    /// New points per round, at least 2 (default 4: two per core on two cores).
    pub fn with_points_per_round(mut self, points: usize) -> Self {
        self.points = points;
        self
    }

    /// The largest number of refine rounds, at least 1 (default 8).
    pub fn with_max_rounds(mut self, rounds: usize) -> Self {
        self.max_rounds = rounds;
        self
    }

    /// The base seed (default 0).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Forces every chain of the search, bracket and refine stages alike, to
    /// `stepping` (default: [`Stepping::for_params`] of the parameters; see
    /// [`ChainRun::stepping`]). Either mode is exact; they give other numbers for the
    /// same seed.
    ///
    /// ```
    /// use arching::{Params, Stepping};
    /// use arching::analysis::alpha_c;
    ///
    /// let params = Params::builder().with_half_width(5).with_noise(0.1).build()?;
    /// let sparse = alpha_c(&params).with_target_error(0.02).with_stepping(Stepping::Sparse);
    /// assert!(sparse.run()?.target_met);
    /// # Ok::<(), arching::Error>(())
    /// ```
    pub fn with_stepping(mut self, stepping: Stepping) -> Self {
        self.stepping = Some(stepping);
        self
    }

    /// A callback told about the search before and after each round (see
    /// [`Progress`]); for example to drive a progress bar.
    ///
    /// ```
    /// use arching::Params;
    /// use arching::analysis::alpha_c;
    ///
    /// let params = Params::builder().with_half_width(5).with_noise(0.1).build()?;
    /// let mut reports = 0;
    /// let found = alpha_c(&params)
    ///     .with_target_error(0.02)
    ///     .with_progress(|p| {
    ///         reports += 1;
    ///         assert!(p.steps <= p.planned_steps);
    ///     })
    ///     .run()?;
    /// assert!(reports >= 2 && found.steps > 0);
    /// # Ok::<(), arching::Error>(())
    /// ```
    pub fn with_progress<'b, F: FnMut(&Progress) + 'b>(
        self,
        callback: F,
    ) -> AlphaCSearch<'b, D, W, N> {
        self.with_parts(|_| Some(Box::new(callback)), |noise| noise)
    }

    fn validate(&self) -> Result<()> {
        if !(self.target.is_finite() && self.target > 0.0) {
            return Err(Error::AnalysisSetting {
                name: "target error of alpha_c",
                value: self.target,
                allowed: "finite > 0",
            });
        }
        let (lo, hi) = self.bracket;
        if !(0.0..=1.0).contains(&lo) || lo >= hi {
            return Err(Error::AnalysisSetting {
                name: "lower end of the alpha_c bracket",
                value: lo,
                allowed: "0 <= lower < upper <= 1",
            });
        }
        if !(0.0..=1.0).contains(&hi) {
            return Err(Error::AnalysisSetting {
                name: "upper end of the alpha_c bracket",
                value: hi,
                allowed: "0 <= lower < upper <= 1",
            });
        }
        if self.points < 2 {
            return Err(Error::Setting {
                name: "alpha_c points per round",
                value: self.points as u64,
                allowed: ">= 2",
            });
        }
        crate::error::at_least_one("alpha_c refine rounds", self.max_rounds)?;
        if let Some(b) = self.budget
            && b < Duration::from_millis(1)
        {
            return Err(Error::Setting {
                name: "alpha_c time budget in microseconds",
                value: b.as_micros().min(u128::from(u64::MAX)) as u64,
                allowed: ">= 1000",
            });
        }
        Ok(())
    }

    /// Runs the search.
    ///
    /// # Errors
    ///
    /// [`Error::AnalysisSetting`] / [`Error::Setting`] for an invalid setting (naming
    /// it); [`Error::InsufficientData`] when `pi_J` does not cross 1/2 anywhere in
    /// `[0, 1]` (for instance with the arching rule off, `R_c > 1`, where every
    /// configuration transmits); the chain's own errors.
    pub fn run(mut self) -> Result<AlphaC> {
        self.validate()?;
        let start = Instant::now();
        let p = self.params.noise();
        // A probe's length: enough cycles to tell a side of the root from the noise at
        // the paper's point, and more where the chain relaxes slowly (about 1/p steps).
        // The refine stage's shortest run: enough cycles for a reliable error at the
        // paper's point (about 2,600 cycles for the skewness of their lengths there), and
        // more where the chain relaxes slowly (about 1/p steps). The bracket's probes
        // are a quarter of that: they only tell a side of the root.
        let probe = if p > 0.0 {
            (80.0 / p).clamp(8000.0, 2e6) as u64
        } else {
            2_000_000
        };
        let bracket_probe = probe / 4;
        let target = self.target;
        let m = self.points as u64;
        let mut steps = 0u64;

        // 1. Bracket: rounds of `m` probes spread over the bracket, in parallel. A probe
        // whose pi_J is more than three standard errors from 1/2 tells on which side of
        // it the root lies; one that is not (or has no reliable error) is near the root.
        let (mut lo, mut hi) = self.bracket;
        let mut bracket_points: Vec<DriftPoint> = Vec::new();
        let mut center = None;
        let mut bracket_rounds = 0;
        let stop_width = (8.0 * target).clamp(0.004, 0.05);
        let bracket_seed = point_seed(self.seed, 0);
        let (mut checked_lo, mut checked_hi) = (false, false);
        while bracket_rounds < MAX_BRACKET_ROUNDS {
            bracket_rounds += 1;
            // The first round measures the bracket's ends too.
            let mut alphas: Vec<f64> = (1..=m)
                .map(|j| lo + (hi - lo) * j as f64 / (m + 1) as f64)
                .collect();
            if !checked_lo {
                alphas.insert(0, lo);
            }
            if !checked_hi {
                alphas.push(hi);
            }
            let planned = steps + alphas.len() as u64 * bracket_probe;
            let before = self.report(start, Stage::Bracket, 0, steps, planned, None);
            self.notify(&before);
            let run = ChainRun {
                burn_in: 0,
                steps: bracket_probe,
                batch: 1,
                stepping: self.stepping,
            };
            let new = self.measure(&alphas, bracket_points.len() as u64, bracket_seed, &run)?;
            steps += new.len() as u64 * bracket_probe;
            let sides: Vec<Side> = new.iter().map(side).collect();
            if !checked_lo && sides[0] == Side::Above {
                // Jammed already at the lower end: the root is below the bracket.
                let width = hi - lo;
                if lo == 0.0 {
                    return Err(no_crossing(true));
                }
                (lo, hi) = ((lo - width).max(0.0), lo);
                checked_hi = true;
                bracket_points.extend(new);
                continue;
            }
            if !checked_hi && sides[sides.len() - 1] == Side::Below {
                let width = hi - lo;
                if hi == 1.0 {
                    return Err(no_crossing(false));
                }
                (lo, hi) = (hi, (hi + width).min(1.0));
                checked_lo = true;
                bracket_points.extend(new);
                continue;
            }
            (checked_lo, checked_hi) = (true, true);
            // pi_J grows with alpha: the last probe below and the first above bound the root.
            let near: Vec<f64> = alphas
                .iter()
                .zip(&sides)
                .filter(|(_, s)| **s == Side::Near)
                .map(|(a, _)| *a)
                .collect();
            for (a, s) in alphas.iter().zip(&sides) {
                match s {
                    Side::Below => lo = lo.max(*a),
                    Side::Above => hi = hi.min(*a),
                    Side::Near => {}
                }
            }
            bracket_points.extend(new);
            if !near.is_empty() {
                // The probes cannot tell the root from these: the root is among them, or
                // next to them. Narrow the bracket to them (and a probe's spacing either
                // side), and stop once that is narrow or nothing narrows any more.
                center = Some(near.iter().sum::<f64>() / near.len() as f64);
                let spacing = (hi - lo) / (m + 1) as f64;
                let (first, last) = (near[0], near[near.len() - 1]);
                let (new_lo, new_hi) = ((first - spacing).max(lo), (last + spacing).min(hi));
                let shrunk = new_hi - new_lo < 0.75 * (hi - lo);
                (lo, hi) = (new_lo, new_hi);
                if !shrunk || hi - lo <= stop_width {
                    break;
                }
                continue;
            }
            center = None;
            if hi - lo <= stop_width {
                break;
            }
        }
        let mut center = center.unwrap_or(0.5 * (lo + hi)).clamp(0.0, 1.0);
        // A loose target may be met by the probes themselves: a line through the
        // reliable ones near the root.
        bracket_points.sort_by(|a, b| a.alpha.total_cmp(&b.alpha));
        let near_root: Vec<DriftPoint> = bracket_points
            .iter()
            .filter(|d| d.stick_fraction.is_reliable() && (d.alpha - center).abs() <= 0.05)
            .copied()
            .collect();
        let quick = (near_root.len() >= 3)
            .then(|| drift_zero_fit(&near_root).ok())
            .flatten()
            .filter(|f| f.alpha_c.is_reliable() && f.alpha_c.std_error <= target);
        let done = self.report(
            start,
            Stage::Bracket,
            0,
            steps,
            steps,
            quick.as_ref().map(|f| f.alpha_c),
        );
        self.notify(&done);
        if let Some(fit) = quick {
            return Ok(AlphaC {
                alpha_c: fit.alpha_c,
                target_met: true,
                bracket: DriftZero {
                    estimate: fit.clone(),
                    points: bracket_points,
                    rounds: bracket_rounds,
                },
                fit,
                points: Vec::new(),
                rounds: 0,
                steps,
                elapsed: start.elapsed(),
            });
        }

        // 2. Refine: `m` points over `center +- half`, each a chain recording its cycles;
        // a weighted line through every refine point gives alpha_c and its error. While
        // that error is above the target, or not reliable, the next round re-centres and
        // adds the steps that `error ~ 1 / sqrt(steps)` says are missing.
        let mut half = (0.5 * (hi - lo)).clamp(MIN_HALF_WIDTH, 0.05);
        let mut per = probe;
        let mut points: Vec<DriftPoint> = Vec::new();
        let mut recorded = 0u64;
        let mut best: Option<CriticalEstimate> = None;
        let mut rounds = 0;
        let mut target_met = false;
        let refine_seed = point_seed(self.seed, 1);
        while rounds < self.max_rounds {
            if rounds > 0
                && let Some(budget) = self.budget
            {
                // Throughput so far, to see what the rest of the budget affords.
                let secs = start.elapsed().as_secs_f64();
                let rate = steps as f64 / secs.max(1e-9);
                let afford = ((budget.as_secs_f64() - secs) * rate) as u64 / m;
                if afford < probe {
                    break;
                }
                per = per.min(afford);
            }
            rounds += 1;
            let alphas: Vec<f64> = (0..m)
                .map(|j| (center - half + 2.0 * half * j as f64 / (m - 1) as f64).clamp(0.0, 1.0))
                .collect();
            let planned = steps + m * per;
            let latest = best.as_ref().map(|b| b.alpha_c);
            let before = self.report(start, Stage::Refine, rounds, steps, planned, latest);
            self.notify(&before);
            let run = ChainRun {
                burn_in: 0,
                steps: per,
                batch: 1,
                stepping: self.stepping,
            };
            let new = self.measure(&alphas, points.len() as u64, refine_seed, &run)?;
            steps += m * per;
            recorded += m * per;
            points.extend(new);
            // The line goes through the points with reliable errors: a point with too
            // few cycles for the skewness of its cycle lengths has none yet, and would
            // make the whole fit's error unreliable.
            // Once there is an estimate, only the points within four of its errors (and
            // at least the window's width) of it: a straight line is good near the root.
            let window = best.as_ref().map_or(f64::INFINITY, |b| {
                (4.0 * b.alpha_c.std_error).max(2.0 * MIN_HALF_WIDTH)
            });
            let mut sorted: Vec<DriftPoint> = points
                .iter()
                .filter(|d| d.stick_fraction.is_reliable() && (d.alpha - center).abs() <= window)
                .copied()
                .collect();
            sorted.sort_by(|a, b| a.alpha.total_cmp(&b.alpha));
            if sorted.len() < 2 {
                per = per.saturating_mul(2);
                continue;
            }
            let fit = match drift_zero_fit(&sorted) {
                Ok(fit) => fit,
                Err(Error::Unsupported { value, .. }) if value.is_finite() => {
                    // The root is beyond the points: move the window that way.
                    let (first, last) = (sorted[0].alpha, sorted[sorted.len() - 1].alpha);
                    center = value.clamp(first - half, last + half).clamp(0.0, 1.0);
                    half = (2.0 * half).min(0.1);
                    per = per.saturating_mul(2);
                    continue;
                }
                Err(e) => return Err(e),
            };
            let e = fit.alpha_c;
            let after = self.report(start, Stage::Refine, rounds, steps, steps, Some(e));
            self.notify(&after);
            best = Some(fit);
            if e.is_reliable() && e.std_error <= target {
                target_met = true;
                break;
            }
            center = e.value.clamp(0.0, 1.0);
            // The window follows the error, never narrower than the line needs.
            half = (3.0 * e.std_error).clamp(MIN_HALF_WIDTH, half.max(MIN_HALF_WIDTH));
            let need = if e.std_error.is_finite() && e.is_reliable() {
                // 10% more than error ~ 1/sqrt(steps) says, at most four times the
                // steps so far in one round.
                (recorded as f64 * (e.std_error / target).powi(2) * 1.2).min(4.0 * recorded as f64)
            } else {
                // No reliable error yet (too few cycles for their skewness): double.
                2.0 * recorded as f64
            };
            per = ((need as u64).saturating_sub(recorded) / m).max(probe);
        }
        let fit = best.ok_or(Error::InsufficientData {
            estimator: "alpha_c refine stage",
            what: "rounds within the time budget",
            needed: 1,
            got: 0,
        })?;
        let bracket = DriftZero {
            estimate: fit.clone(),
            points: bracket_points,
            rounds: bracket_rounds,
        };
        Ok(AlphaC {
            alpha_c: fit.alpha_c,
            target_met,
            fit,
            points,
            bracket,
            rounds,
            steps,
            elapsed: start.elapsed(),
        })
    }

    /// The stick fraction at each of `alphas`, point `j` seeded by
    /// `point_seed(seed, first + j)`, in parallel.
    fn measure(
        &self,
        alphas: &[f64],
        first: u64,
        seed: u64,
        run: &ChainRun,
    ) -> Result<Vec<DriftPoint>> {
        let (law, wall, noise, params) = (&self.law, &self.wall, &self.noise, &self.params);
        sweep::run_range(alphas, first, seed, |_, &a, s| {
            let pa = params.to_builder().with_alpha(a).build()?;
            stick_fraction_with_noise(&pa, law.clone(), wall.clone(), noise.clone(), run, s)
        })
    }

    fn report(
        &self,
        start: Instant,
        stage: Stage,
        round: usize,
        steps: u64,
        planned: u64,
        estimate: Option<Estimate>,
    ) -> Progress {
        Progress {
            stage,
            round,
            steps,
            planned_steps: planned.max(steps),
            estimate,
            target: self.target,
            elapsed: start.elapsed(),
        }
    }

    fn notify(&mut self, progress: &Progress) {
        if let Some(cb) = self.progress.as_mut() {
            cb(progress);
        }
    }
}

/// The most rounds of the bracket stage (each at least halves the bracket).
const MAX_BRACKET_ROUNDS: usize = 24;

/// Where a probe says the root is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// pi_J below 1/2 here: the root is above.
    Below,
    /// pi_J above 1/2 here: the root is below.
    Above,
    /// Within three standard errors of 1/2, or no reliable error.
    Near,
}

/// A probe's verdict: from its regenerative estimate when reliable; otherwise only
/// a stick fraction far from 1/2 (below 0.1 or above 0.9, or exactly 0: every step a
/// slip) counts.
fn side(d: &DriftPoint) -> Side {
    let e = d.stick_fraction;
    // An error bar that is not reliable is only a rough guide: it counts at twice the
    // distance.
    let sigmas = if e.is_reliable() { 3.0 } else { 6.0 };
    if e.std_error.is_finite() && e.value - 0.5 > sigmas * e.std_error {
        Side::Above
    } else if e.std_error.is_finite() && 0.5 - e.value > sigmas * e.std_error {
        Side::Below
    } else if e.is_reliable() {
        Side::Near
    } else if e.value < 0.1 {
        Side::Below
    } else if e.value > 0.9 || !e.value.is_finite() {
        // No complete cycle (NaN): the chain never slipped, it jams.
        Side::Above
    } else {
        Side::Near
    }
}

/// No root in `[0, 1]`: the chain jams everywhere (`jams`) or slides everywhere.
fn no_crossing(jams: bool) -> Error {
    Error::InsufficientData {
        estimator: "alpha_c bracket",
        what: if jams {
            "alphas where pi_J < 1/2 (the chain jams over all of [0, 1])"
        } else {
            "alphas where pi_J > 1/2 (the chain slides over all of [0, 1])"
        },
        needed: 1,
        got: 0,
    }
}

#[cfg(test)]
mod tests;
