//! `alpha_c` in one call: [`alpha_c`] (the paper's q law and walls) and
//! [`alpha_c_with`] (any q law and wall rule), with a builder for the target error, a
//! time budget, the first bracket and a progress callback.
//!
//! # Model
//!
//! The estimator is the drift zero of [docs/MODEL.md section 5](crate::model): the configuration chain
//! sticks with the stationary probability `pi_J(alpha)`, and `alpha_c` is where
//! `pi_J = 1/2`. The search runs in two stages.
//!
//! 1. **Bracket** (cheap): [`find_drift_zero_with`] over the bracket (`[0, 1]` unless
//!    given) with short chain runs (`4 max(1000, 50/p)` steps per point, at most
//!    400,000), which narrows the root down to about `+-0.01` in a few rounds.
//! 2. **Refine**: points evenly spread over `root +- h` with
//!    `h = max(2 sigma, 0.004)` (`sigma` the bracket's error), each a long chain run
//!    with batches of `max(1000, 50/p)` steps (at least 20 batches per point); a
//!    weighted straight line through every refine point gives `alpha_c` and its
//!    propagated error (inflated by `sqrt(chi2/dof)` when above 1). While the error is
//!    above the target, the next round re-centres on the new root and adds the steps
//!    that `error ~ 1/sqrt(steps)` says are still missing (10% more, and at most
//!    three times the steps so far), so most calls end after one or two refine rounds.
//!    The work is bounded: at most `max_rounds` rounds, each at most four times the
//!    steps before it. The bracket's points are not in the final
//!    fit: their batches are too short for honest errors.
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
    find_drift_zero_with, stick_fraction_with,
};
use crate::analysis::sweep::{self, point_seed};
use crate::coefficients::{QLaw, UniformQ};
use crate::error::{Error, Result};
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
    /// Whether the standard error reached the target (false only when the time budget
    /// or the largest number of rounds ran out first).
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
pub struct AlphaCSearch<'a, D, W> {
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
}

/// The boxed progress callback of [`AlphaCSearch::with_progress`].
type ProgressCallback<'a> = Box<dyn FnMut(&Progress) + 'a>;

impl<D: fmt::Debug, W: fmt::Debug> fmt::Debug for AlphaCSearch<'_, D, W> {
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
            .field("progress", &self.progress.as_ref().map(|_| "callback"))
            .finish()
    }
}

impl<'a, D, W> AlphaCSearch<'a, D, W>
where
    D: QLaw + Clone + Send + Sync,
    W: WallRule + Clone,
{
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
    ) -> AlphaCSearch<'b, D, W> {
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
            progress: Some(Box::new(callback)),
        }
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
        if self.max_rounds == 0 {
            return Err(Error::Setting {
                name: "alpha_c refine rounds",
                value: 0,
                allowed: ">= 1",
            });
        }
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
    /// configuration transmits) or the refine points cannot be fitted; the chain's own
    /// errors.
    pub fn run(mut self) -> Result<AlphaC> {
        self.validate()?;
        let start = Instant::now();
        let p = self.params.noise();
        // Batches of many correlation times (the stick/slip sequence decorrelates in
        // about 1/p steps); the bracket stage uses four of them per point.
        let batch = if p > 0.0 {
            (50.0 / p).clamp(1000.0, 1e5) as u64
        } else {
            100_000
        };
        let bracket_steps = (4 * batch).min(400_000);
        let bracket_run = ChainRun {
            stepping: self.stepping,
            ..ChainRun::for_noise(p, bracket_steps)
        };
        let search = DriftZeroSearch {
            lower: self.bracket.0,
            upper: self.bracket.1,
            points_per_round: self.points,
            rounds: 12,
            tolerance: (4.0 * self.target).max(0.002),
            min_half_width: 0.01,
            run: bracket_run,
        };
        let per_point = bracket_run.burn_in + bracket_run.steps;
        let target = self.target;
        let report = move |stage, round, steps, planned, estimate| Progress {
            stage,
            round,
            steps,
            planned_steps: planned,
            estimate,
            target,
            elapsed: start.elapsed(),
        };
        let first = report(Stage::Bracket, 0, 0, per_point * self.points as u64, None);
        self.notify(&first);
        let bracket = find_drift_zero_with(
            &self.params,
            self.law.clone(),
            self.wall.clone(),
            &search,
            point_seed(self.seed, 0),
        )?;
        let mut steps = per_point * bracket.points.len() as u64;
        let rough = bracket.estimate.alpha_c;
        let done = report(Stage::Bracket, 0, steps, steps, Some(rough));
        self.notify(&done);

        // The refine stage: long runs concentrated at the root.
        let min_steps = 20 * batch;
        let burn_in = 2 * batch;
        let m = self.points as u64;
        // error ~ 1/sqrt(steps): steps the bracket's fit says the target needs. The
        // bracket's errors come from short batches and are too small, so this first
        // guess tends to be low; the next round tops it up.
        let used: u64 = bracket
            .points
            .iter()
            .filter(|d| bracket.estimate.points.iter().any(|q| q.x == d.alpha))
            .map(|d| d.steps)
            .sum();
        let ratio = (rough.std_error / self.target).powi(2);
        // Capped at a million steps per point for the first round.
        let mut wanted = if ratio.is_finite() {
            (used as f64 * ratio).min(m as f64 * 1e6) as u64
        } else {
            0
        };
        let mut center = rough.value;
        let mut half = (2.0 * rough.std_error).max(MIN_HALF_WIDTH);
        if !half.is_finite() {
            half = MIN_HALF_WIDTH;
        }
        let mut points: Vec<DriftPoint> = Vec::new();
        let mut recorded = 0u64;
        let mut best: Option<CriticalEstimate> = None;
        let mut rounds = 0;
        let mut target_met = false;
        let refine_seed = point_seed(self.seed, 1);
        while rounds < self.max_rounds {
            let mut per = wanted.div_ceil(m).max(min_steps).div_ceil(batch) * batch;
            if rounds > 0
                && let Some(budget) = self.budget
            {
                // Throughput so far, to see what the rest of the budget affords.
                let secs = start.elapsed().as_secs_f64();
                let rate = steps as f64 / secs.max(1e-9);
                let left = budget.as_secs_f64() - secs;
                let afford = (left * rate) as u64 / m;
                if afford < min_steps + burn_in {
                    break;
                }
                per = per.min((afford - burn_in) / batch * batch);
            }
            rounds += 1;
            let alphas: Vec<f64> = (0..m)
                .map(|j| {
                    let x = center - half + 2.0 * half * j as f64 / (m - 1) as f64;
                    x.clamp(0.0, 1.0)
                })
                .collect();
            let run = ChainRun {
                burn_in,
                steps: per,
                batch,
                stepping: self.stepping,
            };
            let planned = steps + m * (burn_in + per);
            let before = report(
                Stage::Refine,
                rounds,
                steps,
                planned,
                best.as_ref().map(|b| b.alpha_c).or(Some(rough)),
            );
            self.notify(&before);
            let (law, wall, params) = (&self.law, &self.wall, &self.params);
            let new = sweep::run_range(&alphas, points.len() as u64, refine_seed, |_, &a, s| {
                let pa = params.to_builder().with_alpha(a).build()?;
                stick_fraction_with(&pa, law.clone(), wall.clone(), &run, s)
            })?;
            steps += m * (burn_in + per);
            recorded += m * per;
            points.extend(new);
            let mut sorted = points.clone();
            sorted.sort_by(|a, b| a.alpha.total_cmp(&b.alpha));
            let est = drift_zero_fit(&sorted)?;
            let e = est.alpha_c;
            let after = report(Stage::Refine, rounds, steps, steps, Some(e));
            self.notify(&after);
            let stop = e.std_error <= self.target;
            if e.value.is_finite() && e.std_error.is_finite() {
                center = e.value.clamp(0.0, 1.0);
                half = (2.0 * e.std_error).max(MIN_HALF_WIDTH);
                let need = recorded as f64 * (e.std_error / self.target).powi(2) * 1.1;
                // At most three times the steps so far per round, so a bad round (or a
                // target far below what the budget affords) cannot ask for an absurd
                // run; the next round corrects the estimate.
                wanted = (need.min(4.0 * recorded as f64) as u64).saturating_sub(recorded);
            } else {
                wanted = recorded;
            }
            best = Some(est);
            if stop {
                target_met = true;
                break;
            }
        }
        let fit = best.ok_or(Error::InsufficientData {
            estimator: "alpha_c refine stage",
            what: "rounds within the time budget",
            needed: 1,
            got: 0,
        })?;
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

    fn notify(&mut self, progress: &Progress) {
        if let Some(cb) = self.progress.as_mut() {
            cb(progress);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Params {
        Params::builder()
            .with_half_width(5)
            .with_noise(0.1)
            .build()
            .unwrap()
    }

    #[test]
    fn invalid_settings_name_themselves() {
        let p = small();
        let e = alpha_c(&p).with_target_error(0.0).run().unwrap_err();
        assert!(e.to_string().contains("target error"), "{e}");
        let e = alpha_c(&p).with_target_error(f64::NAN).run().unwrap_err();
        assert!(matches!(e, Error::AnalysisSetting { .. }));
        let e = alpha_c(&p).with_bracket(0.6, 0.4).run().unwrap_err();
        assert!(e.to_string().contains("lower end"), "{e}");
        let e = alpha_c(&p).with_bracket(0.1, 1.5).run().unwrap_err();
        assert!(e.to_string().contains("upper end"), "{e}");
        let e = alpha_c(&p).with_points_per_round(1).run().unwrap_err();
        assert!(e.to_string().contains("points per round"), "{e}");
        let e = alpha_c(&p).with_max_rounds(0).run().unwrap_err();
        assert!(e.to_string().contains("refine rounds"), "{e}");
        let e = alpha_c(&p)
            .with_time_budget(Duration::ZERO)
            .run()
            .unwrap_err();
        assert!(e.to_string().contains("time budget"), "{e}");
    }

    #[test]
    fn no_crossing_is_a_typed_error() {
        // Arching off: every configuration transmits, pi_J = 0 for every alpha.
        let p = small().to_builder().with_threshold(2.0).build().unwrap();
        let e = alpha_c(&p).with_target_error(0.05).run().unwrap_err();
        assert!(matches!(e, Error::InsufficientData { .. }), "{e}");
    }

    #[test]
    fn same_seed_same_answer_and_target_met() {
        let p = small();
        let a = alpha_c(&p)
            .with_target_error(0.01)
            .with_seed(3)
            .run()
            .unwrap();
        let b = alpha_c(&p)
            .with_target_error(0.01)
            .with_seed(3)
            .run()
            .unwrap();
        assert_eq!(a.alpha_c, b.alpha_c);
        assert_eq!(a.points, b.points);
        assert!(a.target_met && a.alpha_c.std_error <= 0.01);
        // The refine points sit around the root, and the fit uses only them.
        assert_eq!(a.fit.points.len(), a.points.len());
        for d in &a.points {
            assert!((d.alpha - a.alpha_c.value).abs() < 0.1, "{}", d.alpha);
        }
    }

    #[test]
    fn budget_and_rounds_stop_the_search() {
        let p = small();
        let a = alpha_c(&p)
            .with_target_error(1e-5)
            .with_max_rounds(1)
            .run()
            .unwrap();
        assert!(!a.target_met);
        assert_eq!(a.rounds, 1);
        // The first refine round is capped at a million steps per point.
        assert!(a.steps <= a.bracket.points.len() as u64 * 100_000 + 4 * 1_100_000);
        let b = alpha_c(&p)
            .with_target_error(1e-5)
            .with_time_budget(Duration::from_millis(1))
            .run()
            .unwrap();
        assert!(!b.target_met);
        assert_eq!(b.rounds, 1);
    }

    #[test]
    fn progress_is_reported_in_order() {
        let p = small();
        let mut seen = Vec::new();
        let a = alpha_c(&p)
            .with_target_error(0.01)
            .with_progress(|r| seen.push(*r))
            .run()
            .unwrap();
        assert_eq!(seen[0].stage, Stage::Bracket);
        assert_eq!(seen[0].steps, 0);
        assert!(seen.windows(2).all(|w| w[0].steps <= w[1].steps));
        assert_eq!(seen.last().unwrap().steps, a.steps);
        assert_eq!(seen.last().unwrap().estimate, Some(a.alpha_c));
    }
}
