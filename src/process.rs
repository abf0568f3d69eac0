//! The stick-slip process: the state machine over configurations ([docs/MODEL.md section 4](crate::model)).

use rand::{Rng, SeedableRng};

use crate::coefficients::{QLaw, UniformQ};
use crate::error::{Error, Result};
use crate::lattice::{Drawing, Lattice, SparseLattice};
use crate::noise::{self, NoiseRule, Stuck, UniformNoise};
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
pub const STREAM_VERSION: u32 = 2;

pub use crate::events::{Phase, Return, SlipEvent, Step};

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
///   loaded grains only ([`Propagator::transmits_sparse`]): the cost follows the loaded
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

/// The configuration as the chain keeps it.
#[derive(Debug, Clone)]
enum Config<D> {
    Dense(Lattice<D>),
    Sparse(Box<SparseLattice<D>>),
}

impl<D> Config<D> {
    fn lattice(&self) -> &Lattice<D> {
        match self {
            Config::Dense(l) => l,
            Config::Sparse(s) => s.lattice(),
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
        Self::with_rules(
            params,
            UniformQ,
            AnchoringWall,
            DefaultRng::seed_from_u64(seed),
        )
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
        Ok(Self {
            chain: ConfigurationChain::with_rules(params, law, wall, rng)?,
            k: 0,
            t: 0,
            slip_height: 0,
            slip_k_before: 0,
            last_return: 0,
            last_tested: None,
        })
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
            k: self.k,
            t: self.t,
            slip_height: self.slip_height,
            slip_k_before: self.slip_k_before,
            last_return: self.last_return,
            last_tested: self.last_tested,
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
        let tested = self.k > 0;
        let slips = tested && self.chain.transmits()?;
        let previous = if tested { self.last_tested } else { None };
        let phase = if slips { Phase::Slip } else { Phase::Stick };
        let mut ended_slip_event = None;
        let mut return_time = None;
        if slips {
            if self.slip_height == 0 {
                self.slip_k_before = self.k;
            }
            self.chain.redraw(Phase::Slip)?;
            self.k -= 1;
            self.slip_height += 1;
            if self.k == 0 {
                ended_slip_event = Some(self.end_slip_event(true));
                return_time = Some(self.t - self.last_return);
                self.last_return = self.t;
            }
        } else {
            #[allow(
                clippy::unnecessary_lazy_evaluations,
                reason = "the error value is built only on failure: no work on the hot path"
            )]
            let k = self.k.checked_add(1).ok_or_else(|| Error::Overflow {
                counter: "force index k",
                value: self.k,
            })?;
            #[allow(
                clippy::unnecessary_lazy_evaluations,
                reason = "the error value is built only on failure: no work on the hot path"
            )]
            let t = self.t.checked_add(1).ok_or_else(|| Error::Overflow {
                counter: "time index t",
                value: self.t,
            })?;
            self.chain.redraw(Phase::Stick)?;
            if self.slip_height > 0 {
                ended_slip_event = Some(self.end_slip_event(false));
            }
            self.k = k;
            self.t = t;
        }
        self.last_tested = tested.then_some(phase);
        Ok(Step {
            phase,
            tested,
            previous,
            k: self.k,
            t: self.t,
            force: self.force(),
            time: self.time(),
            returned_to_zero: return_time.is_some(),
            ended_slip_event,
            return_time,
        })
    }

    fn end_slip_event(&mut self, reached_zero: bool) -> SlipEvent {
        let event = SlipEvent {
            height: self.slip_height,
            t: self.t,
            k_before: self.slip_k_before,
            reached_zero,
        };
        self.slip_height = 0;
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
        while self.t < t_end {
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
        let mut rng = chain.rng.clone();
        match &chain.config {
            Config::Dense(lattice) if lattice.is_drawn() => chain.propagator.field(lattice, force),
            Config::Dense(lattice) => {
                let mut lattice = lattice.clone();
                lattice.draw_rows(lattice.rows(), &mut rng)?;
                chain.propagator.field(&lattice, force)
            }
            Config::Sparse(sparse) => {
                let mut sparse = sparse.clone();
                chain.propagator.field_sparse(&mut sparse, force, &mut rng)
            }
        }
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
        self.k
    }

    /// The time index `t`.
    #[must_use]
    pub fn t(&self) -> u64 {
        self.t
    }

    /// The force `F = k dF`.
    #[must_use]
    pub fn force(&self) -> f64 {
        self.k as f64 * self.chain.params.force_step()
    }

    /// The time `t dt`.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.t as f64 * self.chain.params.time_step()
    }
}

/// Checkpoints: a process serializes as its parameters, configuration, wall rule,
/// generator state and counters, and deserializes (validated) into a process that
/// continues exactly where the saved one stopped.
#[cfg(feature = "serde")]
mod checkpoint {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::{
        Config, ConfigurationChain, Drawing, Error, Lattice, NoiseRule, Params, Phase, Propagator,
        SparseLattice, Stepping, StickSlipProcess, WallRule,
    };
    use rand_distr::Distribution;

    #[derive(Serialize)]
    struct ProcessRef<'a, R, D, W, N> {
        params: &'a Params,
        lattice: &'a Lattice<D>,
        wall: &'a W,
        /// The noise rule (`null` for the paper's).
        noise: &'a N,
        rng: &'a R,
        k: u64,
        t: u64,
        slip_height: u64,
        slip_k_before: u64,
        last_return: u64,
        last_tested: Option<Phase>,
        drawing: Drawing,
        stepping: Stepping,
        /// With sparse stepping: the rows known whole, the list of single known numbers
        /// in its order with their values, and the generator outputs buffered for
        /// single draws.
        #[serde(skip_serializing_if = "Option::is_none")]
        known: Option<KnownRef<'a>>,
    }

    #[derive(Deserialize)]
    #[serde(bound(
        deserialize = "R: Deserialize<'de>, D: Deserialize<'de> + Distribution<f64>, W: Deserialize<'de>, N: Deserialize<'de>"
    ))]
    struct ProcessRepr<R, D, W, N> {
        params: Params,
        lattice: Lattice<D>,
        wall: W,
        /// Checkpoints from before noise rules have none: the paper's rule.
        #[serde(default)]
        noise: Option<N>,
        rng: R,
        k: u64,
        t: u64,
        slip_height: u64,
        slip_k_before: u64,
        last_return: u64,
        last_tested: Option<Phase>,
        #[serde(default)]
        drawing: Drawing,
        /// Checkpoints from before sparse stepping are dense.
        #[serde(default = "dense")]
        stepping: Stepping,
        #[serde(default)]
        known: Option<KnownRepr>,
    }

    fn dense() -> Stepping {
        Stepping::Dense
    }

    /// What a sparse configuration knows ([`SparseLattice`]'s `# Storage`): the rows
    /// known whole, the list of single known numbers in its order with their values,
    /// and the generator outputs buffered for single draws.
    #[derive(Serialize)]
    struct KnownRef<'a> {
        dense_rows: usize,
        list: &'a [u32],
        values: Vec<f64>,
        pending: &'a [u64],
    }

    #[derive(Deserialize)]
    struct KnownRepr {
        dense_rows: usize,
        list: Vec<u32>,
        values: Vec<f64>,
        pending: Vec<u64>,
    }

    /// Every invariant of the state that the steps keep (the type's `# Model`): the
    /// lattice has the parameters' geometry; `k <= t` (a stick raises both, a slip
    /// lowers `k`); the last return is at most `t`, and is `t` when `k = 0` (only a slip
    /// to zero brings `k` there); inside a slip event (`slip_height > 0`) the force index
    /// before it is `k + slip_height`, `k > 0` and the last tested step slipped; outside
    /// one, a last tested stick leaves `k >= 2`; an untested last step (`None`) leaves
    /// `k = 1`, or nothing has happened (`k = t = 0`); `k dF` and `t dt` are finite.
    fn check_counters<R, D, W, N>(r: &ProcessRepr<R, D, W, N>) -> Result<(), Error> {
        let corrupt = |message: String| Error::corrupt("process checkpoint", message);
        let (lp, hp) = (r.params.half_width(), r.params.height());
        let (ll, hl) = (r.lattice.half_width(), r.lattice.height());
        if (ll, hl) != (lp, hp) {
            return Err(corrupt(format!(
                "the lattice is L = {ll}, H = {hl} but the parameters say L = {lp}, H = {hp}"
            )));
        }
        let (k, t) = (r.k, r.t);
        if k > t {
            return Err(corrupt(format!(
                "force index k = {k} above the time index t = {t} (every run has k <= t)"
            )));
        }
        if r.last_return > t {
            return Err(corrupt(format!(
                "last return at t = {} after the time index t = {t}",
                r.last_return
            )));
        }
        if k == 0 && t > 0 && r.last_return != t {
            return Err(corrupt(format!(
                "k = 0 at t = {t} but the last return is at t = {} (k reaches 0 only by a return)",
                r.last_return
            )));
        }
        if r.slip_k_before > t {
            return Err(corrupt(format!(
                "force index before the slip event {} above t = {t}",
                r.slip_k_before
            )));
        }
        if r.slip_height > 0 {
            if k == 0 || r.slip_k_before != k.saturating_add(r.slip_height) {
                return Err(corrupt(format!(
                    "slip event of height {} from k = {} does not end at the current k = {k} > 0",
                    r.slip_height, r.slip_k_before
                )));
            }
            if r.last_tested != Some(Phase::Slip) {
                return Err(corrupt(format!(
                    "inside a slip event of height {} but the last tested step is {:?}",
                    r.slip_height, r.last_tested
                )));
            }
        }
        let consistent = match r.last_tested {
            None => (k == 0 && t == 0) || (k == 1 && r.slip_height == 0),
            Some(Phase::Stick) => k >= 2 && r.slip_height == 0,
            Some(Phase::Slip) => r.slip_height > 0 || k == 0,
        };
        if !consistent {
            return Err(corrupt(format!(
                "last tested step {:?} with k = {k}, t = {t} and a slip event of height {}: no run reaches this",
                r.last_tested, r.slip_height
            )));
        }
        Ok(())
    }

    impl<R: Serialize, D: Serialize, W: WallRule + Serialize, N: Serialize> Serialize
        for StickSlipProcess<D, W, R, N>
    {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            let chain = &self.chain;
            ProcessRef {
                params: &chain.params,
                lattice: chain.config.lattice(),
                wall: chain.propagator.wall(),
                noise: &chain.noise,
                rng: &chain.rng,
                k: self.k,
                t: self.t,
                slip_height: self.slip_height,
                slip_k_before: self.slip_k_before,
                last_return: self.last_return,
                last_tested: self.last_tested,
                drawing: chain.drawing,
                stepping: chain.stepping(),
                known: match &chain.config {
                    Config::Sparse(s) => {
                        let (dense_rows, list, values, pending) = s.known_state();
                        Some(KnownRef {
                            dense_rows,
                            list,
                            values,
                            pending,
                        })
                    }
                    Config::Dense(_) => None,
                },
            }
            .serialize(serializer)
        }
    }

    /// A generator whose next outputs are all equal is stuck (an all-zero Xoshiro
    /// state, say): every "random" number would be the same, and a process would run
    /// on frozen numbers. The crate checks its own generator's state fully when it is
    /// read ([`DefaultRng`]); for another crate's generator this is the check it can
    /// make cheaply, on a copy, before the process uses it. It cannot see subtler
    /// broken states (a state that cycles quickly, say): those are the generator's
    /// own to refuse.
    fn check_generator<R: rand::Rng + Clone>(rng: &R) -> Result<(), Error> {
        let mut probe = rng.clone();
        let first = probe.next_u64();
        if (0..3).all(|_| probe.next_u64() == first) {
            return Err(Error::corrupt(
                "process checkpoint",
                format!(
                    "the generator's next four outputs are all {first:#x}: its state is \
                     stuck (an all-zero state?), so every number drawn would be the same"
                ),
            ));
        }
        Ok(())
    }

    impl<'de, R, D, W, N> Deserialize<'de> for StickSlipProcess<D, W, R, N>
    where
        R: Deserialize<'de> + rand::Rng + Clone,
        D: Deserialize<'de> + Distribution<f64>,
        W: Deserialize<'de> + WallRule,
        N: Deserialize<'de> + NoiseRule,
    {
        fn deserialize<De: Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
            let r = ProcessRepr::<R, D, W, N>::deserialize(deserializer)?;
            let bad = |e: Error| serde::de::Error::custom(e);
            check_counters(&r).map_err(bad)?;
            check_generator(&r.rng).map_err(bad)?;
            // No rule saved (a checkpoint from before noise rules, or the paper's rule
            // written as `null`): a rule that is a unit value (the paper's) reads from
            // nothing; any other is missing.
            let noise = match r.noise {
                Some(noise) => noise,
                None => N::deserialize(serde::de::value::UnitDeserializer::<De::Error>::new())
                    .map_err(|_| {
                        bad(Error::corrupt(
                            "process checkpoint",
                            "no noise rule saved, and the process's rule is not the paper's",
                        ))
                    })?,
            };
            noise.check(&r.params).map_err(bad)?;
            if r.stepping == Stepping::Sparse && noise.uniform(&r.params).is_none() {
                return Err(bad(Error::SparseNoise { rule: noise.name() }));
            }
            let propagator = Propagator::with_wall(&r.params, r.wall);
            let config = match (r.stepping, r.known) {
                (Stepping::Dense, None) => Config::Dense(r.lattice),
                (Stepping::Sparse, Some(k)) => Config::Sparse(Box::new(
                    SparseLattice::from_known(
                        r.lattice,
                        k.dense_rows,
                        k.list,
                        &k.values,
                        &k.pending,
                    )
                    .map_err(bad)?,
                )),
                (stepping, known) => {
                    return Err(bad(Error::corrupt(
                        "process checkpoint",
                        format!(
                            "{stepping:?} stepping {} a list of known numbers",
                            if known.is_some() { "with" } else { "without" }
                        ),
                    )));
                }
            };
            Ok(StickSlipProcess {
                chain: ConfigurationChain {
                    params: r.params,
                    config,
                    propagator,
                    rng: r.rng,
                    drawing: r.drawing,
                    noise,
                    noise_scratch: super::noise::Scratch::default(),
                    relative: Vec::new(),
                    share: crate::stats::Regenerative::new(),
                    share_open: (0.0, 0),
                    share_range: (f64::INFINITY, f64::NEG_INFINITY),
                },
                k: r.k,
                t: r.t,
                slip_height: r.slip_height,
                slip_k_before: r.slip_k_before,
                last_return: r.last_return,
                last_tested: r.last_tested,
            })
        }
    }
}

/// Checkpoint helpers: JSON strings and files, with the crate's own errors (see
/// [`checkpoint`](crate::checkpoint)).
#[cfg(feature = "serde")]
impl<R, D, W, N> StickSlipProcess<D, W, R, N>
where
    R: serde::Serialize + serde::de::DeserializeOwned + Rng + Clone,
    D: serde::Serialize + serde::de::DeserializeOwned + rand_distr::Distribution<f64>,
    W: serde::Serialize + serde::de::DeserializeOwned + WallRule,
    N: serde::Serialize + serde::de::DeserializeOwned + NoiseRule,
{
    /// The process as a JSON checkpoint: parameters, configuration, wall rule,
    /// generator state and counters.
    ///
    /// ```
    /// use arching::{Params, StickSlipProcess};
    ///
    /// let mut process = StickSlipProcess::new(Params::builder().with_half_width(8).build()?, 1)?;
    /// process.run_steps(100, &mut ())?;
    /// let saved = process.to_checkpoint()?;
    /// let mut resumed = StickSlipProcess::from_checkpoint(&saved)?;
    /// process.run_steps(100, &mut ())?;
    /// resumed.run_steps(100, &mut ())?;
    /// assert_eq!((resumed.k(), resumed.t()), (process.k(), process.t()));
    /// # Ok::<(), arching::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`Error::Checkpoint`] if a part refuses to serialize.
    pub fn to_checkpoint(&self) -> Result<String> {
        crate::checkpoint::to_json(self)
    }

    /// Writes the checkpoint to `path` (atomically: a temporary file, then a rename).
    ///
    /// # Errors
    ///
    /// [`Error::Io`] naming the file; [`Error::Checkpoint`].
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<()> {
        crate::checkpoint::save(self, path)
    }
}

/// Reading checkpoints back: for the paper's process (the default type parameters),
/// so that `StickSlipProcess::from_checkpoint(..)` needs no type annotation. A process
/// with other rules reads back with [`checkpoint::from_json`](crate::checkpoint::from_json)
/// or [`checkpoint::load`](crate::checkpoint::load) and its type named, e.g.
/// `checkpoint::load::<StickSlipProcess<ConstantQ, FrictionWall>>(path)`.
#[cfg(feature = "serde")]
impl StickSlipProcess<UniformQ, AnchoringWall, DefaultRng> {
    /// The process saved by [`to_checkpoint`](Self::to_checkpoint), validated; it
    /// continues exactly where the saved one stopped.
    ///
    /// # Errors
    ///
    /// [`Error::Checkpoint`] for malformed JSON or invalid contents.
    pub fn from_checkpoint(json: &str) -> Result<Self> {
        crate::checkpoint::from_json(json)
    }

    /// Reads a checkpoint written by [`save`](Self::save).
    ///
    /// # Errors
    ///
    /// [`Error::Io`] naming the file; [`Error::Checkpoint`].
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self> {
        crate::checkpoint::load(path)
    }
}

/// The configuration chain: steps 1-3 of the dynamics without the floor at `k = 0`.
///
/// # Model
///
/// Each step tests the configuration as if the force were positive: it sticks
/// (`F_fs = 0`) and has each number redrawn with probability `p`, or slips and has all
/// redrawn. The chain of configurations is a Markov chain on its own; its stationary
/// fraction of sticks `pi_J` gives the drift `2 pi_J - 1` of the unreflected force, whose
/// zero is the critical point `alpha_c` ([docs/MODEL.md section 5](crate::model)).
///
/// # Example
///
/// ```
/// use arching::{ConfigurationChain, Params, Phase, StickFraction};
///
/// let params = Params::builder().with_half_width(10).build()?;
/// let mut chain = ConfigurationChain::new(params, 5)?;
/// let mut pi = StickFraction::new(100)?;
/// for _ in 0..2000 {
///     pi.record(chain.step()?);
/// }
/// assert!(pi.estimate().value >= 0.0 && pi.estimate().value <= 1.0);
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct ConfigurationChain<D = UniformQ, W = AnchoringWall, R = DefaultRng, N = UniformNoise> {
    params: Params,
    config: Config<D>,
    propagator: Propagator<W>,
    rng: R,
    drawing: Drawing,
    noise: N,
    /// Buffers of a noise rule that is not uniform.
    noise_scratch: noise::Scratch,
    /// The relative loads a rule that reads loads sees.
    relative: Vec<f64>,
    /// The share of the numbers a stick redraws, `sum p_x / N`, over the cycles "sticks,
    /// then a slip" (with a rule that is not uniform).
    share: crate::stats::Regenerative,
    /// The open cycle's sum of shares and number of sticks.
    share_open: (f64, u64),
    /// The smallest and largest share of one stick: equal for a rule whose share never
    /// changes, which is then exact.
    share_range: (f64, f64),
}

impl ConfigurationChain<UniformQ, AnchoringWall, DefaultRng> {
    /// The paper's chain with the default generator seeded from `seed`.
    ///
    /// # Errors
    ///
    /// None in practice; see [`with_rules`](Self::with_rules).
    pub fn new(params: Params, seed: u64) -> Result<Self> {
        Self::with_rules(
            params,
            UniformQ,
            AnchoringWall,
            DefaultRng::seed_from_u64(seed),
        )
    }
}

impl<R: Rng, D: QLaw, W: WallRule> ConfigurationChain<D, W, R> {
    /// A chain with the given q law, wall rule and generator, stepping as
    /// [`Stepping::for_params`] says: with dense stepping the first configuration is
    /// drawn from `rng` at once, with sparse stepping every number is drawn when first
    /// read.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if `law` produces a value outside `[0, 1]`.
    pub fn with_rules(params: Params, law: D, wall: W, mut rng: R) -> Result<Self> {
        let config = match Stepping::for_params(&params) {
            Stepping::Dense => Config::Dense(Lattice::new(&params, law, &mut rng)?),
            Stepping::Sparse => Config::Sparse(Box::new(SparseLattice::unknown(&params, law)?)),
        };
        let propagator = Propagator::with_wall(&params, wall);
        Ok(Self {
            params,
            config,
            propagator,
            rng,
            drawing: Drawing::for_law::<D>(),
            noise: UniformNoise,
            noise_scratch: noise::Scratch::default(),
            relative: Vec::new(),
            share: crate::stats::Regenerative::new(),
            share_open: (0.0, 0),
            share_range: (f64::INFINITY, f64::NEG_INFINITY),
        })
    }
}

impl<R: Rng, D: QLaw, W: WallRule, N: NoiseRule> ConfigurationChain<D, W, R, N> {
    /// The same chain with the noise rule `rule` for the redraws after a stick (see
    /// [`StickSlipProcess::with_noise`]).
    ///
    /// # Errors
    ///
    /// The rule's [`check`](NoiseRule::check); [`Error::Coefficient`] if the q law
    /// misbehaves while the unknown numbers of a sparse chain are drawn.
    pub fn with_noise<M: NoiseRule>(mut self, rule: M) -> Result<ConfigurationChain<D, W, R, M>> {
        rule.check(&self.params)?;
        if rule.uniform(&self.params).is_none() {
            self = self.into_dense()?;
        }
        Ok(ConfigurationChain {
            params: self.params,
            config: self.config,
            propagator: self.propagator,
            rng: self.rng,
            drawing: self.drawing,
            noise: rule,
            noise_scratch: self.noise_scratch,
            relative: self.relative,
            share: crate::stats::Regenerative::new(),
            share_open: (0.0, 0),
            share_range: (f64::INFINITY, f64::NEG_INFINITY),
        })
    }

    fn into_dense(mut self) -> Result<Self> {
        self.config = match self.config {
            Config::Sparse(s) => Config::Dense(s.into_lattice(&mut self.rng)?),
            config => config,
        };
        Ok(self)
    }

    /// Chooses dense or sparse stepping (see [`StickSlipProcess::with_stepping`]).
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the q law produces a value outside `[0, 1]`;
    /// [`Error::SparseNoise`] for sparse stepping with a noise rule that is not
    /// [uniform](NoiseRule::uniform).
    pub fn with_stepping(mut self, stepping: Stepping) -> Result<Self> {
        if stepping == Stepping::Sparse && self.noise.uniform(&self.params).is_none() {
            return Err(Error::SparseNoise {
                rule: self.noise.name(),
            });
        }
        self.config = match (self.config, stepping) {
            (Config::Dense(l), Stepping::Sparse) => {
                Config::Sparse(Box::new(SparseLattice::from_lattice(l)))
            }
            (Config::Sparse(s), Stepping::Dense) => Config::Dense(s.into_lattice(&mut self.rng)?),
            (config, _) => config,
        };
        Ok(self)
    }

    /// Chooses how slips redraw the configuration (default [`Drawing::for_law`]; see
    /// [`StickSlipProcess::with_drawing`]).
    #[must_use]
    pub fn with_drawing(mut self, drawing: Drawing) -> Self {
        self.drawing = drawing;
        self
    }

    /// Runs propagation on `kernel` (see [`StickSlipProcess::with_kernel`]).
    ///
    /// # Errors
    ///
    /// [`Error::Kernel`] if this CPU cannot run `kernel`.
    pub fn with_kernel(mut self, kernel: crate::Kernel) -> Result<Self> {
        self.propagator = self.propagator.with_kernel(kernel)?;
        Ok(self)
    }

    /// One step: tests the configuration, then redraws a fraction `p` (stick) or all
    /// (slip) of its numbers.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] or [`Error::WallFraction`] for a misbehaving law or rule.
    pub fn step(&mut self) -> Result<Phase> {
        let phase = if self.transmits()? {
            Phase::Slip
        } else {
            Phase::Stick
        };
        self.redraw(phase)?;
        Ok(phase)
    }

    /// Whether the current configuration transmits ([docs/MODEL.md section 4](crate::model), rule 1 at `F > 0`).
    fn transmits(&mut self) -> Result<bool> {
        match &mut self.config {
            Config::Dense(lattice) => {
                self.propagator
                    .transmits_with(lattice, self.drawing, &mut self.rng)
            }
            Config::Sparse(sparse) => self.propagator.transmits_sparse(sparse, &mut self.rng),
        }
    }

    /// The redraw that follows a stick (each number with probability `p`) or a slip
    /// (every number; rules 2 and 3).
    fn redraw(&mut self, after: Phase) -> Result<()> {
        let Some(p) = self.noise.uniform(&self.params) else {
            return self.redraw_by_rule(after);
        };
        match (&mut self.config, after) {
            (Config::Dense(l), Phase::Slip) => l.redraw_all_with(self.drawing, &mut self.rng),
            (Config::Dense(l), Phase::Stick) => l.redraw_fraction(p, &mut self.rng),
            (Config::Sparse(s), Phase::Slip) => {
                s.forget_all();
                Ok(())
            }
            (Config::Sparse(s), Phase::Stick) => s.forget_fraction(p, &mut self.rng),
        }
    }

    /// The redraws with a rule that is not uniform (dense stepping only): after a
    /// stick, every number is asked for its probability, from the whole stuck
    /// configuration (drawn whole first: rows not drawn yet are fresh, and drawing them
    /// now changes nothing in distribution) and, for a rule that reads loads, its
    /// field at `F = 1`.
    #[cold]
    fn redraw_by_rule(&mut self, after: Phase) -> Result<()> {
        let Config::Dense(lattice) = &mut self.config else {
            return Err(Error::SparseNoise {
                rule: self.noise.name(),
            });
        };
        if after == Phase::Slip {
            let (sum, sticks) = core::mem::take(&mut self.share_open);
            self.share.add(sum, sticks as f64);
            return lattice.redraw_all_with(self.drawing, &mut self.rng);
        }
        lattice.draw_rows(lattice.rows(), &mut self.rng)?;
        let field = if self.noise.reads_loads() {
            Some(self.propagator.field(lattice, 1.0)?)
        } else {
            None
        };
        let stuck = Stuck::new(&self.params, field.as_ref(), &mut self.relative);
        let sum = noise::redraw_by_rule(
            lattice,
            &self.noise,
            &stuck,
            &mut self.noise_scratch,
            &mut self.rng,
        )?;
        let share = sum / self.params.random_numbers() as f64;
        self.share_open.0 += share;
        self.share_open.1 += 1;
        self.share_range = (self.share_range.0.min(share), self.share_range.1.max(share));
        Ok(())
    }
}

impl<R, D, W, N: NoiseRule> ConfigurationChain<D, W, R, N> {
    /// The noise rule.
    #[must_use]
    pub fn noise(&self) -> &N {
        &self.noise
    }

    /// The mean share of the `N` numbers a stick redraws, `sum_x p_x / N` averaged
    /// over the sticks, with its regenerative error bar (over the cycles "sticks, then
    /// a slip" completed so far): `p` exactly, with no error, for a
    /// [uniform](NoiseRule::uniform) rule, and exact too when every stick redrew the same
    /// share (a rule that does not read loads). Rules are compared fairly at the same
    /// share.
    #[must_use]
    pub fn redraw_share(&self) -> crate::stats::Estimate {
        match self.noise.uniform(&self.params) {
            Some(p) => crate::stats::Estimate::new(p, 0.0),
            // Every stick redrew the same share (a rule that does not read loads, say).
            None if self.share_range.0 == self.share_range.1 => {
                crate::stats::Estimate::new(self.share_range.0, 0.0)
            }
            None => self.share.estimate(),
        }
    }
}

impl<R, D, W, N> ConfigurationChain<D, W, R, N> {
    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The current configuration (with sparse stepping, see
    /// [`StickSlipProcess::lattice`]).
    #[must_use]
    pub fn lattice(&self) -> &Lattice<D> {
        self.config.lattice()
    }

    /// The configuration with what is known of it, with [`Stepping::Sparse`].
    #[must_use]
    pub fn sparse_lattice(&self) -> Option<&SparseLattice<D>> {
        match &self.config {
            Config::Sparse(s) => Some(s),
            Config::Dense(_) => None,
        }
    }

    /// Dense or sparse stepping.
    #[must_use]
    pub fn stepping(&self) -> Stepping {
        match self.config {
            Config::Dense(_) => Stepping::Dense,
            Config::Sparse(_) => Stepping::Sparse,
        }
    }
}
