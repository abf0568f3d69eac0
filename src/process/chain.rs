//! The configuration chain: the configurations a process tests, stepped without the
//! floor at `k = 0`, and how they are kept (dense or sparse).

use rand::{Rng, SeedableRng};

use super::config::{Config, Store, each_store};
use super::{DefaultRng, Phase, Stepping};
use crate::coefficients::{QLaw, UniformQ};
use crate::error::{Error, Result};
use crate::lattice::{Drawing, Lattice, SparseLattice};
use crate::noise::{self, NoiseRule, Stuck, UniformNoise};
use crate::params::Params;
use crate::propagator::Propagator;
use crate::wall::{AnchoringWall, WallRule};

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
    pub(super) params: Params,
    pub(super) config: Config<D>,
    pub(super) propagator: Propagator<W>,
    pub(super) rng: R,
    pub(super) drawing: Drawing,
    pub(super) noise: N,
    /// Buffers of a noise rule that is not uniform.
    pub(super) noise_scratch: noise::Scratch,
    /// The relative loads a rule that reads loads sees.
    pub(super) relative: Vec<f64>,
    /// The share of the numbers a stick redraws, `sum p_x / N`, over the cycles "sticks,
    /// then a slip" (with a rule that is not uniform).
    pub(super) share: crate::stats::Regenerative,
    /// The open cycle's sum of shares and number of sticks.
    pub(super) share_open: (f64, u64),
    /// The smallest and largest share of one stick: equal for a rule whose share never
    /// changes, which is then exact.
    pub(super) share_range: (f64, f64),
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
        let config = Config::new(&params, law, Stepping::for_params(&params), &mut rng)?;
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
    /// [`StickSlipProcess::with_noise`](super::StickSlipProcess::with_noise)).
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
        self.config = self.config.into_stepping(Stepping::Dense, &mut self.rng)?;
        Ok(self)
    }

    /// Chooses dense or sparse stepping (see [`StickSlipProcess::with_stepping`](super::StickSlipProcess::with_stepping)).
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
        self.config = self.config.into_stepping(stepping, &mut self.rng)?;
        Ok(self)
    }

    /// Chooses how slips redraw the configuration (default [`Drawing::for_law`]; see
    /// [`StickSlipProcess::with_drawing`](super::StickSlipProcess::with_drawing)).
    #[must_use]
    pub fn with_drawing(mut self, drawing: Drawing) -> Self {
        self.drawing = drawing;
        self
    }

    /// Runs propagation on `kernel` (see [`StickSlipProcess::with_kernel`](super::StickSlipProcess::with_kernel)).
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
    pub(super) fn transmits(&mut self) -> Result<bool> {
        let (propagator, rng) = (&mut self.propagator, &mut self.rng);
        each_store!(&mut self.config, c => c.transmits(propagator, self.drawing, rng))
    }

    /// The redraw that follows a stick (each number with probability `p`) or a slip
    /// (every number; rules 2 and 3).
    pub(super) fn redraw(&mut self, after: Phase) -> Result<()> {
        let Some(p) = self.noise.uniform(&self.params) else {
            return self.redraw_by_rule(after);
        };
        let rng = &mut self.rng;
        each_store!(&mut self.config, c => match after {
            Phase::Stick => c.after_stick(p, rng),
            Phase::Slip => c.after_slip(self.drawing, rng),
        })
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
            Some(self.propagator.field(&*lattice, 1.0)?)
        } else {
            None
        };
        let stuck = Stuck::new(&self.params, field.as_ref(), &mut self.relative);
        let sum = self
            .noise_scratch
            .redraw(lattice, &self.noise, &stuck, &mut self.rng)?;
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
    /// [`StickSlipProcess::lattice`](super::StickSlipProcess::lattice)).
    #[must_use]
    pub fn lattice(&self) -> &Lattice<D> {
        self.config.lattice()
    }

    /// The configuration with what is known of it, with [`Stepping::Sparse`].
    #[must_use]
    pub fn sparse_lattice(&self) -> Option<&SparseLattice<D>> {
        self.config.sparse()
    }

    /// Dense or sparse stepping.
    #[must_use]
    pub fn stepping(&self) -> Stepping {
        self.config.stepping()
    }
}
