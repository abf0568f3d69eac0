//! The stick-slip process: the state machine over configurations ([docs/MODEL.md section 4](crate::model)).

use rand::Rng;

use crate::coefficients::{QLaw, UniformQ};
use crate::error::{Error, Result};
use crate::lattice::{Drawing, Lattice, SparseLattice};
use crate::noise::{NoiseRule, UniformNoise};
use crate::observables::Observer;
use crate::params::Params;
use crate::propagator::{LoadField, Propagator};
use crate::wall::{AnchoringWall, WallRule};

/// The crate's default generator: eight Xoshiro256++ lanes, 2^128 steps apart, seeded
/// from a `u64` through SplitMix64 ([`Xoshiro256PlusPlusX8`](crate::rng::Xoshiro256PlusPlusX8)).
///
/// Its stream is fixed by Xoshiro256++'s published definition, its `jump`, and
/// `rand_xoshiro`'s documented seeding, so the same seed gives the same numbers on every
/// platform and in every version of this crate that keeps this alias (a change would be
/// a breaking change, announced in the changelog). Its bulk fill runs eight lanes per
/// vector instruction, which makes a full redraw about five times cheaper than one
/// Xoshiro256++ would (BENCHMARKS.md).
pub type DefaultRng = crate::rng::Xoshiro256PlusPlusX8;

/// The version of the crate's random stream: which numbers a seed gives. It goes up by
/// one with every change that makes a seed give other numbers (the pins of the
/// value-stability tests move; announced in the changelog). Saved sweep results carry
/// it in their fingerprint ([`analysis::shard::Fingerprint`](crate::analysis::shard::Fingerprint)),
/// so results of another stream are never mixed with new ones.
pub const STREAM_VERSION: u32 = 3;

pub use crate::events::{Phase, Return, SlipEvent, Step};

mod chain;
mod config;
#[cfg(feature = "serde")]
mod saved;

pub use chain::ConfigurationChain;
use config::{Config, Store, each_store};

/// How a process keeps its configuration and steps: every number stored and redrawn
/// (dense), or only the numbers propagation reads (sparse).
///
/// Both are exact: the process observes the same law either way (see
/// [`SparseLattice`]'s `# Exactness`). They differ in cost and in the random stream a
/// seed gives. The default, [`Stepping::for_params`], depends on the parameters alone,
/// so a seed gives the same numbers on every machine; it is part of the documented
/// stream ([`STREAM_VERSION`]).
///
/// # Cost
///
/// - **Dense**: a step propagates over every row the load reaches, and redraws all `N`
///   numbers after a slip and `p N` of them after a stick: `O(N)`.
/// - **Sparse** ([`SparseLattice`]): a slip forgets every number in `O(1)`, a stick
///   forgets each known number with probability `p`, and propagation runs the dense
///   kernel only on the bottom rows, where most grains carry load, then visits the
///   loaded grains only ([`Propagator::transmits`] of a [`Configuration`](crate::propagator::Configuration)): the cost follows the loaded
///   grains, which are a shrinking share of the lattice as `L` grows (BENCHMARKS.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Stepping {
    /// Every number stored; redraws as [`Drawing`] says.
    Dense,
    /// Numbers drawn when propagation first reads them ([`SparseLattice`]).
    Sparse,
}

impl Stepping {
    /// The smallest half-width at which [`for_params`](Self::for_params) chooses
    /// sparse stepping.
    pub const SPARSE_FROM_HALF_WIDTH: usize = 150;

    /// The default for `params`: [`Sparse`](Self::Sparse) from
    /// [`SPARSE_FROM_HALF_WIDTH`](Self::SPARSE_FROM_HALF_WIDTH) up, where it measured
    /// faster (BENCHMARKS.md), [`Dense`](Self::Dense) below. It depends on the
    /// geometry only, never on timing or the CPU.
    #[must_use]
    pub fn for_params(params: &Params) -> Self {
        if params.half_width() >= Self::SPARSE_FROM_HALF_WIDTH {
            Stepping::Sparse
        } else {
            Stepping::Dense
        }
    }
}

/// The stick-slip dynamics over random configurations.
///
/// # Model
///
/// [docs/MODEL.md section 4](crate::model). The state is two integers, `k` (force `F = k dF`) and `t`
/// (time `t dt`), both starting at 0, and a fresh configuration. Each step:
/// 1. the configuration **sticks** if no load reaches the free surface, which includes
///    every step with `k = 0`; otherwise it **slips**;
/// 2. stick: `k += 1`, `t += 1`, then each of the `N` random numbers is redrawn
///    independently with probability `p`;
/// 3. slip: `k -= 1`, `t` unchanged, then all `N` numbers are redrawn.
///
/// Consecutive slips form one slip event, ending when a configuration sticks or `k`
/// reaches 0. Since propagation is linear, whether a configuration slips does not
/// depend on the force, so the step asks the propagator's early-exit
/// [`transmits`](Propagator::transmits) path. `k` and `t` are `u64`: a return to zero is
/// exact after any number of steps, and an overflow is an error, never a wrap.
///
/// # Example
///
/// ```
/// use arching::{Observables, Params, StickSlipProcess};
///
/// let params = Params::builder().with_half_width(10).with_alpha(0.5).build()?;
/// let mut process = StickSlipProcess::new(params, 42)?;
/// let mut obs = Observables::new();
/// process.run_until_time(1000, &mut obs)?;
/// assert_eq!(process.t(), 1000);
/// println!("{} returns to zero, <tau> = {}", obs.returns.count(), obs.returns.mean());
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`step`](Self::step) fails with [`Error::Overflow`] before `k` or `t` would
/// overflow (the state is left unchanged), with [`Error::Coefficient`] if the q law
/// misbehaves, and with [`Error::WallFraction`] if the wall rule does.
#[derive(Debug, Clone)]
pub struct StickSlipProcess<D = UniformQ, W = AnchoringWall, R = DefaultRng, N = UniformNoise> {
    /// The configurations: tested and redrawn by the rules of the unreflected chain.
    chain: ConfigurationChain<D, W, R, N>,
    /// The counters.
    clock: Clock,
}

/// The process's counters: the force and time indices, the slip event under way, the
/// last return to zero and the phase of the last tested step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct Clock {
    k: u64,
    t: u64,
    slip_height: u64,
    slip_k_before: u64,
    last_return: u64,
    last_tested: Option<Phase>,
}

impl StickSlipProcess<UniformQ, AnchoringWall, DefaultRng> {
    /// The paper's process (uniform q, anchoring walls) with the default generator
    /// seeded from `seed`.
    ///
    /// # Errors
    ///
    /// None in practice; the `Result` is the one of [`with_rules`](Self::with_rules).
    pub fn new(params: Params, seed: u64) -> Result<Self> {
        ConfigurationChain::new(params, seed).map(Self::from_chain)
    }
}

impl<R: Rng> StickSlipProcess<UniformQ, AnchoringWall, R> {
    /// The paper's process driven by the caller's generator (`&mut rng` works too).
    ///
    /// # Errors
    ///
    /// None in practice; see [`with_rules`](Self::with_rules).
    pub fn with_rng(params: Params, rng: R) -> Result<Self> {
        Self::with_rules(params, UniformQ, AnchoringWall, rng)
    }
}

impl<R: Rng, D: QLaw, W: WallRule> StickSlipProcess<D, W, R> {
    /// A process with the q law `law`, the wall rule `wall` and the generator `rng`;
    /// the first configuration is drawn from `rng` at once.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if `law` produces a value outside `[0, 1]`.
    pub fn with_rules(params: Params, law: D, wall: W, rng: R) -> Result<Self> {
        ConfigurationChain::with_rules(params, law, wall, rng).map(Self::from_chain)
    }
}

impl<D, W, R, N> StickSlipProcess<D, W, R, N> {
    /// The process at `k = t = 0` on the chain's configuration.
    fn from_chain(chain: ConfigurationChain<D, W, R, N>) -> Self {
        Self {
            chain,
            clock: Clock::default(),
        }
    }
}

impl<R: Rng, D: QLaw, W: WallRule, N: NoiseRule> StickSlipProcess<D, W, R, N> {
    /// The same process with the noise rule `rule` for the redraws after a stick
    /// ([`noise`](crate::noise#writing-a-rule)); the state and the configuration are kept. A rule that is
    /// not [uniform](NoiseRule::uniform) needs the whole configuration: a sparse process
    /// becomes dense (its unknown numbers are drawn).
    ///
    /// ```
    /// use arching::noise::LoadNoise;
    /// use arching::{Params, StickSlipProcess};
    ///
    /// let params = Params::builder().with_half_width(8).with_alpha(0.8).build()?;
    /// let mut process = StickSlipProcess::new(params, 7)?.with_noise(LoadNoise::new(2.0, 0.0)?)?;
    /// process.run_steps(500, &mut ())?;
    /// assert!(process.t() > 0);
    /// # Ok::<(), arching::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// The rule's [`check`](NoiseRule::check) (a depth profile of the wrong length);
    /// [`Error::Coefficient`] if the q law misbehaves while the unknown numbers are drawn.
    pub fn with_noise<M: NoiseRule>(self, rule: M) -> Result<StickSlipProcess<D, W, R, M>> {
        Ok(StickSlipProcess {
            chain: self.chain.with_noise(rule)?,
            clock: self.clock,
        })
    }

    /// Chooses how slips redraw the configuration; the default is
    /// [`Drawing::for_law`]: [`Drawing::Eager`] (all `N` numbers at every slip) for a
    /// law drawn in bulk such as the default one, [`Drawing::Lazy`] for the others.
    /// [`Drawing::Lazy`] draws a row only when
    /// propagation reaches it (exact in distribution: see [`Lattice`]'s
    /// `# Lazy drawing`). The two give the same law for everything observed but
    /// different numbers for the same seed; see [`Drawing`] for which is faster.
    #[must_use]
    pub fn with_drawing(mut self, drawing: Drawing) -> Self {
        self.chain.drawing = drawing;
        self
    }

    /// How slips redraw the configuration (with [`Stepping::Dense`]).
    #[must_use]
    pub fn drawing(&self) -> Drawing {
        self.chain.drawing
    }

    /// Chooses dense or sparse stepping; the default is [`Stepping::for_params`]. The
    /// current configuration is kept: to sparse, every number stays known; to dense,
    /// the unknown numbers are drawn. The two give the same law for everything
    /// observed but different numbers for the same seed.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the q law produces a value outside `[0, 1]`.
    pub fn with_stepping(mut self, stepping: Stepping) -> Result<Self> {
        self.chain = self.chain.with_stepping(stepping)?;
        Ok(self)
    }

    /// Dense or sparse stepping.
    #[must_use]
    pub fn stepping(&self) -> Stepping {
        self.chain.stepping()
    }

    /// Runs propagation on `kernel` instead of the fastest path of this CPU (see
    /// [`Propagator::with_kernel`]): the same numbers, for checking a result on another
    /// path. Not saved in checkpoints (a resumed process runs on the detected path).
    ///
    /// # Errors
    ///
    /// [`Error::Kernel`] if this CPU cannot run `kernel`.
    pub fn with_kernel(mut self, kernel: crate::Kernel) -> Result<Self> {
        self.chain = self.chain.with_kernel(kernel)?;
        Ok(self)
    }

    /// One step of the dynamics.
    ///
    /// # Errors
    ///
    /// See the type's `# Errors`.
    pub fn step(&mut self) -> Result<Step> {
        let tested = self.clock.k > 0;
        let slips = tested && self.chain.transmits()?;
        let previous = if tested { self.clock.last_tested } else { None };
        let phase = if slips { Phase::Slip } else { Phase::Stick };
        let mut ended_slip_event = None;
        let mut return_time = None;
        if slips {
            if self.clock.slip_height == 0 {
                self.clock.slip_k_before = self.clock.k;
            }
            self.chain.redraw(Phase::Slip)?;
            self.clock.k -= 1;
            self.clock.slip_height += 1;
            if self.clock.k == 0 {
                ended_slip_event = Some(self.end_slip_event(true));
                return_time = Some(self.clock.t - self.clock.last_return);
                self.clock.last_return = self.clock.t;
            }
        } else {
            #[allow(
                clippy::unnecessary_lazy_evaluations,
                reason = "the error value is built only on failure: no work on the hot path"
            )]
            let k = self.clock.k.checked_add(1).ok_or_else(|| Error::Overflow {
                counter: "force index k",
                value: self.clock.k,
            })?;
            #[allow(
                clippy::unnecessary_lazy_evaluations,
                reason = "the error value is built only on failure: no work on the hot path"
            )]
            let t = self.clock.t.checked_add(1).ok_or_else(|| Error::Overflow {
                counter: "time index t",
                value: self.clock.t,
            })?;
            self.chain.redraw(Phase::Stick)?;
            if self.clock.slip_height > 0 {
                ended_slip_event = Some(self.end_slip_event(false));
            }
            self.clock.k = k;
            self.clock.t = t;
        }
        self.clock.last_tested = tested.then_some(phase);
        Ok(Step {
            phase,
            tested,
            previous,
            k: self.clock.k,
            t: self.clock.t,
            force: self.force(),
            time: self.time(),
            returned_to_zero: return_time.is_some(),
            ended_slip_event,
            return_time,
        })
    }

    fn end_slip_event(&mut self, reached_zero: bool) -> SlipEvent {
        let event = SlipEvent {
            height: self.clock.slip_height,
            t: self.clock.t,
            k_before: self.clock.slip_k_before,
            reached_zero,
        };
        self.clock.slip_height = 0;
        event
    }

    /// One step, reported to `observer`.
    ///
    /// Hooks are called in this order: for a stick, `on_slip_event_end` (if it ended a
    /// slip event) then `on_stick`; for a slip, `on_slip`, then, if the force reached
    /// zero, `on_slip_event_end` and `on_return_to_zero`.
    ///
    /// # Errors
    ///
    /// As [`step`](Self::step).
    pub fn step_observed<O: Observer + ?Sized>(&mut self, observer: &mut O) -> Result<Step> {
        let step = self.step()?;
        match step.phase {
            Phase::Stick => {
                if let Some(event) = &step.ended_slip_event {
                    observer.on_slip_event_end(event);
                }
                observer.on_stick(&step);
            }
            Phase::Slip => {
                observer.on_slip(&step);
                if let Some(event) = &step.ended_slip_event {
                    observer.on_slip_event_end(event);
                }
                if let Some(tau) = step.return_time {
                    observer.on_return_to_zero(&Return { t: step.t, tau });
                }
            }
        }
        Ok(step)
    }

    /// Runs `steps` steps (sticks and slips alike), feeding `observer`.
    ///
    /// # Errors
    ///
    /// The first error of [`step`](Self::step); the steps before it have been taken.
    pub fn run_steps<O: Observer + ?Sized>(&mut self, steps: u64, observer: &mut O) -> Result<()> {
        for _ in 0..steps {
            self.step_observed(observer)?;
        }
        Ok(())
    }

    /// Runs until the time index reaches `t_end` (nothing if it already has), feeding
    /// `observer`. The run ends right after the stick that reaches `t_end`.
    ///
    /// It always ends: from any state, at most `k` slips can follow one another before
    /// the force is zero, and a step at zero force sticks.
    ///
    /// # Errors
    ///
    /// The first error of [`step`](Self::step).
    pub fn run_until_time<O: Observer + ?Sized>(
        &mut self,
        t_end: u64,
        observer: &mut O,
    ) -> Result<()> {
        while self.clock.t < t_end {
            self.step_observed(observer)?;
        }
        Ok(())
    }
}

impl<R, D, W, N> StickSlipProcess<D, W, R, N> {
    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &Params {
        &self.chain.params
    }

    /// The current configuration. With [`Stepping::Sparse`] only the numbers read since
    /// they were last redrawn are the configuration's, the others hold stale values:
    /// see [`sparse_lattice`](Self::sparse_lattice).
    #[must_use]
    pub fn lattice(&self) -> &Lattice<D> {
        self.chain.config.lattice()
    }

    /// The configuration with what is known of it, with [`Stepping::Sparse`].
    #[must_use]
    pub fn sparse_lattice(&self) -> Option<&SparseLattice<D>> {
        self.chain.sparse_lattice()
    }

    /// The full load field of the current configuration under the force `force`
    /// (every `w(i, n)` and each wall's load per row; see
    /// [`Propagator::field`]), without touching the process: it does not count as a
    /// step and draws nothing from the generator. Under [`Drawing::Lazy`] the rows not
    /// drawn yet are drawn on a copy of the lattice with a copy of the generator, so the
    /// field is that of the configuration the next step will test.
    ///
    /// ```
    /// use arching::{Params, StickSlipProcess};
    ///
    /// let mut process = StickSlipProcess::new(Params::builder().with_half_width(8).build()?, 3)?;
    /// process.run_steps(50, &mut ())?;
    /// let field = process.field(1.0)?;
    /// let b = field.balance();
    /// assert!((b.walls() + b.free_surface() - 1.0).abs() < 1e-12);
    /// # Ok::<(), arching::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`Error::Force`] for a force outside `[0, 1e300]`; the rules' own errors.
    pub fn field(&mut self, force: f64) -> Result<LoadField>
    where
        R: Rng + Clone,
        D: QLaw + Clone,
        W: WallRule,
    {
        let chain = &mut self.chain;
        each_store!(&chain.config, c => c.field(&mut chain.propagator, force, &chain.rng))
    }

    /// The propagator (with its wall rule).
    #[must_use]
    pub fn propagator(&self) -> &Propagator<W> {
        &self.chain.propagator
    }

    /// The noise rule of the redraws after a stick.
    #[must_use]
    pub fn noise(&self) -> &N {
        &self.chain.noise
    }

    /// The mean share of the numbers a stick redraws (see
    /// [`ConfigurationChain::redraw_share`]).
    #[must_use]
    pub fn redraw_share(&self) -> crate::stats::Estimate
    where
        N: NoiseRule,
    {
        self.chain.redraw_share()
    }

    /// The generator.
    #[must_use]
    pub fn rng(&self) -> &R {
        &self.chain.rng
    }

    /// The force index `k` (`F = k dF`).
    #[must_use]
    pub fn k(&self) -> u64 {
        self.clock.k
    }

    /// The time index `t`.
    #[must_use]
    pub fn t(&self) -> u64 {
        self.clock.t
    }

    /// The force `F = k dF`.
    #[must_use]
    pub fn force(&self) -> f64 {
        self.clock.k as f64 * self.chain.params.force_step()
    }

    /// The time `t dt`.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.clock.t as f64 * self.chain.params.time_step()
    }
}
