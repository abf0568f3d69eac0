//! Noise rules: which numbers a stick redraws ([docs/MODEL.md section 8](crate::model)).
//!
//! After a stick the paper redraws each of the `N` numbers with the same probability
//! `p` ([`UniformNoise`], the default). A [`NoiseRule`] gives each number `x` its own
//! probability `p_x` in `[0, 1]`, which may read the stuck configuration's load field;
//! the numbers are then redrawn independently, each with its `p_x`. A slip still redraws
//! everything. The rules shipped here:
//! - [`UniformNoise`]: `p_x = p`, the paper's rule;
//! - [`LoadNoise`]: `p_x = min(1, p (w_x / w_mean)^gamma)` for a loaded grain, a floor
//!   `p_0` for an unloaded grain and for the wall numbers;
//! - [`WallNoise`]: only the wall numbers move, each with probability `p`;
//! - [`DepthNoise`]: a probability per row, `p_x = p(n)`.
//!
//! # Writing a rule
//!
//! Implement [`NoiseRule::probability`]; it sees which number ([`Number`]) and the
//! stuck configuration ([`Stuck`]). Set [`READS_LOADS`](NoiseRule::READS_LOADS) if it
//! reads the loads: the chain then computes the load field at every stick. A rule that
//! shakes the top of the column harder:
//!
//! ```
//! use arching::noise::{NoiseRule, Number, Stuck};
//! use arching::{ConfigurationChain, Params};
//!
//! #[derive(Debug, Clone)]
//! struct Top;
//!
//! impl NoiseRule for Top {
//!     fn probability(&self, number: Number, stuck: &Stuck<'_>) -> f64 {
//!         let params = stuck.params();
//!         params.noise() * 2.0 * number.row() as f64 / params.height() as f64
//!     }
//! }
//!
//! let params = Params::builder().with_half_width(6).with_noise(0.05).build()?;
//! let mut chain = ConfigurationChain::new(params, 1)?.with_noise(Top)?;
//! for _ in 0..100 {
//!     chain.step()?;
//! }
//! // The mean share of numbers a stick redraws: p on average over the rows.
//! let share = chain.redraw_share();
//! assert!((share.value - 0.05).abs() < 0.01);
//! # Ok::<(), arching::Error>(())
//! ```
//!
//! A probability outside `[0, 1]` (or NaN) makes the step fail with
//! [`Error::NoiseProbability`], naming the number; nothing is redrawn then.
//!
//! # Stepping
//!
//! Only a rule that gives every number the same probability
//! ([`uniform`](NoiseRule::uniform)) runs with sparse stepping, which never stores the
//! numbers propagation does not read; the others need the whole configuration, and a
//! chain with one of them steps densely ([`Stepping::Dense`](crate::Stepping::Dense)).

use core::fmt;

use rand::Rng;

use crate::coefficients::{QLaw, open01};
use crate::error::{Error, Result};
pub use crate::geometry::Number;
use crate::geometry::Side;
use crate::lattice::Lattice;
use crate::params::Params;
use crate::propagator::LoadField;

/// What a noise rule may read after a stick: the parameters and, for a rule that
/// [reads loads](NoiseRule::READS_LOADS), the load field of the configuration that
/// just stuck.
///
/// Loads are fractions of the applied force (the field at `F = 1`): propagation is
/// linear, so that is all a stuck configuration's field depends on, and the
/// configuration chain, which has no force, and the process see the same field.
#[derive(Debug)]
pub struct Stuck<'a> {
    params: &'a Params,
    field: Option<&'a LoadField>,
    /// `w / w_mean` per grain, row by row (empty without a field).
    relative: &'a [f64],
    loaded: usize,
}

impl<'a> Stuck<'a> {
    /// Builds what a rule sees from `params` and, optionally, the field (at any force)
    /// of the stuck configuration; `scratch` holds the relative loads. For testing a
    /// rule by hand; the chain builds its own.
    ///
    /// ```
    /// use arching::noise::{LoadNoise, NoiseRule, Number, Stuck};
    /// use arching::rand::SeedableRng;
    /// use arching::{Lattice, Params, Propagator};
    ///
    /// let params = Params::builder().with_half_width(4).with_noise(0.1).build()?;
    /// let lattice = Lattice::uniform(&params, &mut arching::DefaultRng::seed_from_u64(2))?;
    /// let field = Propagator::new(&params).field(&lattice, 1.0)?;
    /// let mut scratch = Vec::new();
    /// let stuck = Stuck::new(&params, Some(&field), &mut scratch);
    /// // Every bottom grain carries F / W; the mean over loaded grains is lower.
    /// assert!(stuck.relative_load(0, 0).unwrap() > 1.0);
    /// let rule = LoadNoise::new(1.0, 0.0)?;
    /// let p = rule.probability(Number::Grain { i: 0, n: 0 }, &stuck);
    /// assert!(p > 0.1 && p <= 1.0);
    /// # Ok::<(), arching::Error>(())
    /// ```
    #[must_use]
    pub fn new(
        params: &'a Params,
        field: Option<&'a LoadField>,
        scratch: &'a mut Vec<f64>,
    ) -> Self {
        let loaded = field.map_or(0, |f| f.relative_loads(scratch));
        if field.is_none() {
            scratch.clear();
        }
        Self {
            params,
            field,
            relative: scratch,
            loaded,
        }
    }

    /// The parameters (`p`, `alpha`, the geometry).
    #[must_use]
    pub fn params(&self) -> &Params {
        self.params
    }

    /// The load field at `F = 1`, if the rule reads loads.
    #[must_use]
    pub fn field(&self) -> Option<&LoadField> {
        self.field
    }

    /// Whether grain `(i, n)` carries load (`None` without a field or outside).
    #[must_use]
    pub fn is_loaded(&self, i: isize, n: usize) -> Option<bool> {
        let field = self.field?;
        self.index(i, n).map(|_| field.is_loaded(i, n))
    }

    /// The grain's load over the mean load of the loaded grains, `w(i, n) / w_mean`
    /// (0 for an unloaded grain; `None` without a field or outside). Exact where the
    /// load itself would underflow an `f64`.
    #[must_use]
    pub fn relative_load(&self, i: isize, n: usize) -> Option<f64> {
        self.field?;
        self.index(i, n).map(|k| self.relative[k])
    }

    /// The number of loaded grains (0 without a field).
    #[must_use]
    pub fn loaded_grains(&self) -> usize {
        self.loaded
    }

    fn index(&self, i: isize, n: usize) -> Option<usize> {
        self.params.geometry().grain_index(i, n)
    }
}

/// Which numbers a stick redraws: number `x` independently with probability `p_x`
/// ([docs/MODEL.md section 8](crate::model)). See the [module docs](self) for writing one.
pub trait NoiseRule: Send + Sync + fmt::Debug {
    /// Whether [`probability`](Self::probability) reads the load field ([`Stuck`]):
    /// if so, the chain propagates the whole stuck configuration at every stick.
    const READS_LOADS: bool = false;

    /// `Some(p)` if the rule gives every number the same probability `p` (the
    /// paper's rule): the chain then redraws by geometric skipping in `O(p N)` and may
    /// step sparsely. `None`, the default, for a rule that asks
    /// [`probability`](Self::probability) number by number.
    fn uniform(&self, _params: &Params) -> Option<f64> {
        None
    }

    /// Whether this value of the rule reads the load field: [`READS_LOADS`](Self::READS_LOADS)
    /// unless overridden (a type that wraps several rules answers for the one it holds,
    /// so that the chain propagates only for a rule that reads loads).
    fn reads_loads(&self) -> bool {
        Self::READS_LOADS
    }

    /// The probability `p_x` in `[0, 1]` that a stick redraws `number`.
    fn probability(&self, number: Number, stuck: &Stuck<'_>) -> f64;

    /// Checks the rule against the parameters it will run with (a profile's length,
    /// say), when it is attached to a chain.
    ///
    /// # Errors
    ///
    /// The rule's own; none by default.
    fn check(&self, _params: &Params) -> Result<()> {
        Ok(())
    }

    /// The rule's name, for messages (`"user rule"` by default).
    fn name(&self) -> &'static str {
        "user rule"
    }
}

impl<T: NoiseRule + ?Sized> NoiseRule for &T {
    const READS_LOADS: bool = T::READS_LOADS;
    fn uniform(&self, params: &Params) -> Option<f64> {
        (**self).uniform(params)
    }
    fn reads_loads(&self) -> bool {
        (**self).reads_loads()
    }
    fn probability(&self, number: Number, stuck: &Stuck<'_>) -> f64 {
        (**self).probability(number, stuck)
    }
    fn check(&self, params: &Params) -> Result<()> {
        (**self).check(params)
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}

/// The paper's noise: every number with the noise `p` of the parameters (the
/// default). Its redraw and its random stream are those of
/// [`Lattice::redraw_fraction`], and it runs with sparse stepping.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UniformNoise;

impl NoiseRule for UniformNoise {
    fn uniform(&self, params: &Params) -> Option<f64> {
        Some(params.noise())
    }
    fn probability(&self, _number: Number, stuck: &Stuck<'_>) -> f64 {
        stuck.params().noise()
    }
    fn name(&self) -> &'static str {
        "uniform"
    }
}

/// Load-dependent noise: a loaded grain's `q` is redrawn with probability
/// `min(1, p (w / w_mean)^gamma)`, `p` the noise of the parameters and `w_mean` the
/// mean load over the loaded grains of the stuck configuration; an unloaded grain's
/// with the floor `p_0`, and each wall number with `p_0` too unless
/// [`with_wall_probability`](Self::with_wall_probability) says otherwise.
///
/// `gamma > 0`: the loaded grains move more (a force chain is where the packing
/// gives); `gamma < 0`: they are held more firmly; `gamma = 0` with `p_0 = p` is the
/// paper's rule, drawn number by number.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "LoadNoiseRepr"))]
pub struct LoadNoise {
    gamma: f64,
    floor: f64,
    wall: Option<f64>,
}

saved_form! {
    struct LoadNoiseRepr {
        gamma: f64,
        floor: f64,
        wall: Option<f64>,
    }
    => LoadNoise, |r| {
        let rule = Self::new(r.gamma, r.floor)?;
        match r.wall {
            Some(w) => rule.with_wall_probability(w),
            None => Ok(rule),
        }
    }
}

/// A probability parameter of a built-in rule, checked.
fn probability_parameter(rule: &'static str, name: &'static str, value: f64) -> Result<f64> {
    if (0.0..=1.0).contains(&value) {
        Ok(value)
    } else {
        Err(Error::NoiseParameter {
            rule,
            name,
            value,
            allowed: "0 <= value <= 1",
        })
    }
}

impl LoadNoise {
    /// The rule with exponent `gamma` (finite) and floor `p_0` (in `[0, 1]`).
    ///
    /// # Errors
    ///
    /// [`Error::NoiseParameter`] for a `gamma` that is not finite or a `p_0` outside
    /// `[0, 1]`.
    pub fn new(gamma: f64, floor: f64) -> Result<Self> {
        if !gamma.is_finite() || gamma.abs() > 64.0 {
            return Err(Error::NoiseParameter {
                rule: "load",
                name: "gamma",
                value: gamma,
                allowed: "-64 <= gamma <= 64",
            });
        }
        let floor = probability_parameter("load", "floor p_0", floor)?;
        Ok(Self {
            gamma,
            floor,
            wall: None,
        })
    }

    /// Wall numbers redrawn with probability `p_wall` instead of the floor.
    ///
    /// # Errors
    ///
    /// [`Error::NoiseParameter`] for a `p_wall` outside `[0, 1]`.
    pub fn with_wall_probability(mut self, p_wall: f64) -> Result<Self> {
        self.wall = Some(probability_parameter("load", "wall probability", p_wall)?);
        Ok(self)
    }

    /// The exponent `gamma`.
    #[must_use]
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The floor `p_0`.
    #[must_use]
    pub fn floor(&self) -> f64 {
        self.floor
    }

    /// The probability of a wall number.
    #[must_use]
    pub fn wall_probability(&self) -> f64 {
        self.wall.unwrap_or(self.floor)
    }
}

impl NoiseRule for LoadNoise {
    const READS_LOADS: bool = true;
    fn probability(&self, number: Number, stuck: &Stuck<'_>) -> f64 {
        match number {
            Number::Wall { .. } => self.wall_probability(),
            Number::Grain { i, n } => match (stuck.is_loaded(i, n), stuck.relative_load(i, n)) {
                (Some(true), Some(v)) => {
                    let p = stuck.params().noise() * v.powf(self.gamma);
                    // `v = 0` (a load below the smallest f64) with `gamma < 0` is +inf:
                    // capped at 1, the limit of the rule.
                    if p.is_nan() { 1.0 } else { p.min(1.0) }
                }
                _ => self.floor,
            },
        }
    }
    fn name(&self) -> &'static str {
        "load"
    }
}

/// Only the walls move: each wall number `a(side, n)` is redrawn with the noise `p`
/// of the parameters, no `q` ever after a stick.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WallNoise;

impl NoiseRule for WallNoise {
    fn probability(&self, number: Number, stuck: &Stuck<'_>) -> f64 {
        if number.is_wall_number() {
            stuck.params().noise()
        } else {
            0.0
        }
    }
    fn name(&self) -> &'static str {
        "walls only"
    }
}

/// A depth profile: every number of row `n` (its grains' `q` and its two wall
/// numbers) is redrawn with probability `p(n)`, given for every row `0 ..= H`. It
/// replaces the noise `p` of the parameters.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "DepthNoiseRepr"))]
pub struct DepthNoise {
    profile: Vec<f64>,
}

saved_form! {
    struct DepthNoiseRepr {
        profile: Vec<f64>,
    }
    => DepthNoise, |r| {
        Self::new(r.profile)
    }
}

impl DepthNoise {
    /// The profile `p(0), ..., p(H)`, one probability per row.
    ///
    /// # Errors
    ///
    /// [`Error::NoiseRow`] naming the first row whose probability is outside `[0, 1]`;
    /// [`Error::NoiseProfile`] for an empty profile.
    pub fn new(profile: Vec<f64>) -> Result<Self> {
        if profile.is_empty() {
            return Err(Error::NoiseProfile {
                rows: 0,
                expected: 1,
            });
        }
        if let Some((row, &value)) = profile
            .iter()
            .enumerate()
            .find(|(_, v)| !(0.0..=1.0).contains(*v))
        {
            return Err(Error::NoiseRow { row, value });
        }
        Ok(Self { profile })
    }

    /// A straight profile from `bottom` (row 0) to `top` (row `H`) for `params`.
    ///
    /// # Errors
    ///
    /// As [`new`](Self::new).
    pub fn linear(params: &Params, bottom: f64, top: f64) -> Result<Self> {
        let h = params.height();
        Self::new(
            (0..=h)
                .map(|n| {
                    if h == 0 {
                        bottom
                    } else {
                        bottom + (top - bottom) * n as f64 / h as f64
                    }
                })
                .collect(),
        )
    }

    /// The profile, row by row.
    #[must_use]
    pub fn profile(&self) -> &[f64] {
        &self.profile
    }
}

impl NoiseRule for DepthNoise {
    fn probability(&self, number: Number, _stuck: &Stuck<'_>) -> f64 {
        self.profile.get(number.row()).copied().unwrap_or(f64::NAN)
    }
    fn check(&self, params: &Params) -> Result<()> {
        if self.profile.len() == params.rows() {
            Ok(())
        } else {
            Err(Error::NoiseProfile {
                rows: self.profile.len(),
                expected: params.rows(),
            })
        }
    }
    fn name(&self) -> &'static str {
        "depth"
    }
}

/// Redraws `lattice` after a stick by `rule`, as a chain with that rule does (see
/// [`ConfigurationChain::with_noise`](crate::ConfigurationChain::with_noise)), given
/// what the rule sees of the stuck configuration. Returns `sum_x p_x`, the expected
/// number of numbers redrawn. Rows not drawn yet are drawn first.
///
/// # Model
///
/// Every number of every row, in the stream order of [`Lattice::redraw_fraction`]
/// (row by row; in a row the grains from `i = -L` to `+L`, then the left and the
/// right wall number), is given its probability `p_x` and redrawn if a uniform `u`
/// in `[0, 1)` from one 64-bit output (its top 53 bits) is below it, so `p_x = 0`
/// never and `p_x = 1` always. Then the new values are drawn: the `q` by
/// [`QLaw::fill`] in index order, then the wall numbers, one 64-bit output each.
///
/// ```
/// use arching::noise::{self, Stuck, WallNoise};
/// use arching::rand::SeedableRng;
/// use arching::{Lattice, Params};
///
/// let params = Params::builder().with_half_width(4).with_noise(1.0).build()?;
/// let mut rng = arching::DefaultRng::seed_from_u64(5);
/// let mut lattice = Lattice::uniform(&params, &mut rng)?;
/// let before = lattice.clone();
/// let mut scratch = Vec::new();
/// let expected = noise::redraw(&mut lattice, &WallNoise, &Stuck::new(&params, None, &mut scratch), &mut rng)?;
/// // p = 1 for the wall numbers, 0 for q: every wall number moves, no q does.
/// assert_eq!(expected, 2.0 * params.rows() as f64);
/// assert_eq!(lattice.q_row(3), before.q_row(3));
/// assert_ne!(lattice.wall_numbers(), before.wall_numbers());
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::NoiseProbability`] for a `p_x` outside `[0, 1]`, with the lattice
/// unchanged; [`Error::Coefficient`] if the q law misbehaves.
pub fn redraw<D, N, R>(
    lattice: &mut Lattice<D>,
    rule: &N,
    stuck: &Stuck<'_>,
    rng: &mut R,
) -> Result<f64>
where
    D: QLaw,
    N: NoiseRule,
    R: Rng + ?Sized,
{
    lattice.draw_rows(lattice.rows(), rng)?;
    Scratch::default().redraw(lattice, rule, stuck, rng)
}

/// Buffers of the number-by-number redraw, kept by the chain between sticks.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    grains: Vec<u32>,
    walls: Vec<u32>,
    values: Vec<f64>,
}

impl Scratch {
    /// [`redraw`] on a lattice drawn whole, with these buffers (kept by the chain).
    pub(crate) fn redraw<D: QLaw, N: NoiseRule, R: Rng + ?Sized>(
        &mut self,
        lattice: &mut Lattice<D>,
        rule: &N,
        stuck: &Stuck<'_>,
        rng: &mut R,
    ) -> Result<f64> {
        let geometry = lattice.geometry();
        let (width, h) = (geometry.width(), geometry.height());
        self.grains.clear();
        self.walls.clear();
        let mut sum = 0.0;
        let mut decide = |number: Number, rng: &mut R| -> Result<bool> {
            let p = rule.probability(number, stuck);
            if !(0.0..=1.0).contains(&p) {
                return Err(Error::NoiseProbability { number, value: p });
            }
            sum += p;
            let u = (rng.next_u64() >> 11) as f64 * f64::powi(2.0, -53);
            Ok(u < p)
        };
        for n in 0..=h {
            for j in 0..width {
                let i = geometry.column_i(j);
                if decide(Number::Grain { i, n }, rng)? {
                    self.grains
                        .push(u32::try_from(n * width + j).unwrap_or(u32::MAX));
                }
            }
            for (s, side) in [Side::Left, Side::Right].into_iter().enumerate() {
                if decide(Number::Wall { side, n }, rng)? {
                    self.walls
                        .push(u32::try_from(2 * n + s).unwrap_or(u32::MAX));
                }
            }
        }
        self.values.clear();
        self.values.resize(self.grains.len(), 0.0);
        lattice.law().fill(&mut self.values, rng)?;
        for (&k, &v) in self.grains.iter().zip(&self.values) {
            let (i, n) = geometry.grain_at(k as usize).unwrap_or((0, usize::MAX));
            lattice.set_q(i, n, v)?;
        }
        for &k in &self.walls {
            let side = if k % 2 == 0 { Side::Left } else { Side::Right };
            lattice.set_wall_number(side, k as usize / 2, open01(rng.next_u64()))?;
        }
        Ok(sum)
    }
}
