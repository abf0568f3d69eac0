//! Wall rules: what a wall grain does with its load.
//!
//! A wall grain (`i = -L` or `i = +L`) has one upper neighbour inside the lattice (the
//! interior one) and one outside it. A [`WallRule`] says which fraction of the grain's
//! load goes into the wall; the rest goes on to the interior neighbour (or, from the
//! top row, to the free surface). The arching rule does not act at wall grains.
//!
//! The rules shipped here:
//! - [`AnchoringWall`], the paper's stochastic anchoring ([docs/MODEL.md section 3](crate::model));
//! - [`FrictionWall`], a Janssen-like wall that always takes a fixed fraction `mu`;
//! - [`ReflectingWall`], which sends everything back into the lattice;
//! - [`PeriodicSides`], no walls at all: the row is a ring of `2L + 1` grains.
//!
//! # Writing a rule
//!
//! Implement [`WallRule::wall_fraction`]; it sees the grain's side, row, wall number,
//! `q` and the model's `alpha`. A rule whose walls grip more firmly higher up:
//!
//! ```
//! use arching::{Params, Propagator, Lattice, WallGrain, WallRule};
//! use rand::SeedableRng;
//!
//! /// Anchored when `a < alpha * n / H`; otherwise sends everything inwards.
//! #[derive(Debug)]
//! struct Graded;
//!
//! impl WallRule for Graded {
//!     fn wall_fraction(&self, grain: &WallGrain) -> f64 {
//!         // `grain.height` is the lattice's own H, so the rule needs no copy of it.
//!         let threshold = grain.alpha * grain.row as f64 / grain.height as f64;
//!         if grain.a < threshold { 1.0 } else { 0.0 }
//!     }
//! }
//!
//! let params = Params::builder().with_half_width(10).build()?;
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
//! let lattice = Lattice::uniform(&params, &mut rng)?;
//! let mut propagator = Propagator::with_wall(&params, Graded);
//! let balance = propagator.propagate(&lattice, 1.0)?;
//! assert!((balance.walls() + balance.free_surface() - 1.0).abs() < 1e-12);
//! # Ok::<(), arching::Error>(())
//! ```
//!
//! A rule returning a fraction outside `[0, 1]` (or NaN) makes the propagation fail
//! with [`Error::WallFraction`]; it is never used.

use core::fmt::Debug;

use crate::error::{Error, Result};
use crate::geometry::Side;

/// What a wall rule sees of one wall grain.
///
/// `#[non_exhaustive]`: the crate may tell rules more in later versions, so a rule
/// reads the fields it needs and never builds a `WallGrain` itself (except through
/// [`WallGrain::new`], for testing a rule).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct WallGrain {
    /// Which wall.
    pub side: Side,
    /// The row `n`.
    pub row: usize,
    /// The lattice's height `H` (rows `0 ..= H`): the lattice being propagated, so a
    /// rule that depends on `n / H` stays right in a sweep over `L` or `H`.
    pub height: usize,
    /// The wall number `a(side, n)`, uniform on (0, 1).
    pub a: f64,
    /// The grain's own coefficient `q` (fraction aimed upper-left).
    pub q: f64,
    /// The model's jamming ability `alpha`.
    pub alpha: f64,
}

impl WallGrain {
    /// A wall grain with these values, for testing a rule by hand.
    ///
    /// ```
    /// use arching::{AnchoringWall, Side, WallGrain, WallRule};
    ///
    /// // Row 3 of 10, wall number 0.2 < alpha = 0.5: anchored.
    /// let grain = WallGrain::new(Side::Left, 3, 10, 0.2, 0.7, 0.5);
    /// assert_eq!(AnchoringWall.wall_fraction(&grain), 1.0);
    /// ```
    #[must_use]
    pub fn new(side: Side, row: usize, height: usize, a: f64, q: f64, alpha: f64) -> Self {
        Self {
            side,
            row,
            height,
            a,
            q,
            alpha,
        }
    }

    /// The two wall grains of row `row` of a lattice `width` grains wide and `height`
    /// high: the left one with `q[0]` and `a[0]`, the right one with `q[width - 1]` and
    /// `a[1]`.
    #[inline]
    pub(crate) fn of_row(
        width: usize,
        row: usize,
        height: usize,
        alpha: f64,
        q: &[f64],
        a: [f64; 2],
    ) -> [Self; 2] {
        [
            Self::new(Side::Left, row, height, a[0], q[0], alpha),
            Self::new(Side::Right, row, height, a[1], q[width - 1], alpha),
        ]
    }

    /// The fraction of the grain's own split aimed outside the lattice: `q` at the left
    /// wall (upper-left is outside), `1 - q` at the right wall.
    #[must_use]
    pub fn outward(&self) -> f64 {
        match self.side {
            Side::Left => self.q,
            Side::Right => 1.0 - self.q,
        }
    }
}

/// The side boundaries a rule implies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Boundary {
    /// Wall grains at `i = +-L`, handled by [`WallRule::wall_fraction`].
    Walls,
    /// No walls: column `-L` and column `+L` are neighbours, each row is a ring.
    Periodic,
}

/// A rule for wall grains. Small, `Send + Sync` and dyn-compatible: the propagator is
/// generic over it (monomorphised in the hot loop), and `Box<dyn WallRule>` works where
/// the rule is chosen at run time.
///
/// # Example
///
/// A wall that never anchors and keeps only the outward part of the split (the
/// paper's rule at `alpha = 0`), chosen at run time next to the paper's:
///
/// ```
/// use arching::{AnchoringWall, Lattice, Params, Propagator, WallGrain, WallRule};
/// use arching::rand::SeedableRng;
///
/// #[derive(Debug)]
/// struct Slippery;
///
/// impl WallRule for Slippery {
///     fn wall_fraction(&self, grain: &WallGrain) -> f64 {
///         grain.outward()
///     }
/// }
///
/// let params = Params::builder().with_half_width(8).with_alpha(0.0).build()?;
/// let lattice = Lattice::uniform(&params, &mut arching::DefaultRng::seed_from_u64(5))?;
/// let rules: [Box<dyn WallRule>; 2] = [Box::new(Slippery), Box::new(AnchoringWall)];
/// let [a, b] = rules.map(|rule| Propagator::with_wall(&params, rule).propagate(&lattice, 1.0));
/// // At alpha = 0 the paper's walls anchor nothing: the two rules agree.
/// assert_eq!(a?, b?);
/// # Ok::<(), arching::Error>(())
/// ```
pub trait WallRule: Send + Sync + Debug {
    /// The fraction of the wall grain's load that goes into the wall, in `[0, 1]`; the
    /// rest goes on to the interior upper neighbour.
    fn wall_fraction(&self, grain: &WallGrain) -> f64;

    /// The side boundaries; [`Boundary::Walls`] unless overridden.
    fn boundary(&self) -> Boundary {
        Boundary::Walls
    }

    /// Whether this rule is the crate's [`AnchoringWall`], whose fractions the register
    /// kernels compute in their row loop (for any other rule the pass asks the rule
    /// before each block of rows). Sealed: no rule outside the crate can implement it,
    /// since its argument's type cannot be named there; forwarding rules forward it.
    #[doc(hidden)]
    fn is_anchoring_wall(&self, _: sealed::Token) -> bool {
        false
    }
}

/// The argument type of [`WallRule::is_anchoring_wall`], which only this crate can name.
mod sealed {
    #[derive(Debug, Clone, Copy)]
    pub struct Token;
}

/// Whether `rule` is the crate's [`AnchoringWall`] (through any `&` and `Box`), for
/// the register kernels (x86-64).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn is_anchoring_wall<W: WallRule + ?Sized>(rule: &W) -> bool {
    rule.is_anchoring_wall(sealed::Token)
}

impl<T: WallRule + ?Sized> WallRule for &T {
    fn wall_fraction(&self, grain: &WallGrain) -> f64 {
        (**self).wall_fraction(grain)
    }
    fn boundary(&self) -> Boundary {
        (**self).boundary()
    }
    fn is_anchoring_wall(&self, token: sealed::Token) -> bool {
        (**self).is_anchoring_wall(token)
    }
}

impl<T: WallRule + ?Sized> WallRule for Box<T> {
    fn wall_fraction(&self, grain: &WallGrain) -> f64 {
        (**self).wall_fraction(grain)
    }
    fn boundary(&self) -> Boundary {
        (**self).boundary()
    }
    fn is_anchoring_wall(&self, token: sealed::Token) -> bool {
        (**self).is_anchoring_wall(token)
    }
}

/// The paper's stochastic anchoring wall.
///
/// # Model
///
/// A wall grain is *anchored* when its wall number `a(side, n) < alpha`: all of its
/// load goes into the wall. Otherwise it splits with its own `q`: the part aimed
/// outside the lattice (`q` at the left wall, `1 - q` at the right) goes into the wall,
/// the rest to the interior neighbour. The slip threshold does not apply.
///
/// # Notes
///
/// P. Claudin and J.-P. Bouchaud, *Stick-slip transition in the Scalar Arching Model*
/// (1998); `alpha` is the walls' "jamming ability".
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AnchoringWall;

impl WallRule for AnchoringWall {
    #[inline]
    fn wall_fraction(&self, grain: &WallGrain) -> f64 {
        if grain.a < grain.alpha {
            1.0
        } else {
            grain.outward()
        }
    }

    fn is_anchoring_wall(&self, _: sealed::Token) -> bool {
        true
    }
}

/// A Janssen-like friction wall: it always takes the fraction `mu` of a wall grain's
/// load, and the rest goes to the interior neighbour. `alpha`, `a` and `q` play no
/// part.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "FrictionWallRepr"))]
pub struct FrictionWall {
    mu: f64,
}

saved_form! {
    /// The serialized form of a [`FrictionWall`], checked on the way in.
    struct FrictionWallRepr {
        mu: f64,
    }
    => FrictionWall, |r| {
        Self::new(r.mu)
    }
}

impl FrictionWall {
    /// A wall taking the fraction `mu` of each wall grain's load.
    ///
    /// # Errors
    ///
    /// [`Error::Friction`] if `mu` is outside `[0, 1]` or NaN.
    pub fn new(mu: f64) -> Result<Self> {
        if (0.0..=1.0).contains(&mu) {
            Ok(Self { mu })
        } else {
            Err(Error::Friction { value: mu })
        }
    }

    /// The fraction taken.
    #[must_use]
    pub fn mu(&self) -> f64 {
        self.mu
    }
}

impl WallRule for FrictionWall {
    #[inline]
    fn wall_fraction(&self, _grain: &WallGrain) -> f64 {
        self.mu
    }
}

/// A reflecting wall: what is aimed at the wall goes back into the lattice, so a wall
/// grain sends all its load to its interior neighbour and the walls carry nothing.
/// With it every load reaches the free surface.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReflectingWall;

impl WallRule for ReflectingWall {
    #[inline]
    fn wall_fraction(&self, _grain: &WallGrain) -> f64 {
        0.0
    }
}

/// Periodic side boundaries: no walls, each row a ring of `W = 2L + 1` grains in which
/// column `-L` and column `+L` are neighbours. Every grain is a bulk grain (the arching
/// rule acts everywhere above row 0) and the wall numbers are not used. This is the
/// pure q-model geometry of the exact oracle ([docs/MODEL.md section 7](crate::model)).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PeriodicSides;

impl WallRule for PeriodicSides {
    fn wall_fraction(&self, _grain: &WallGrain) -> f64 {
        0.0
    }
    fn boundary(&self) -> Boundary {
        Boundary::Periodic
    }
}

/// Whether a rule's answer is a fraction, in `[0, 1]` (not NaN).
#[inline]
pub(crate) fn is_fraction(f: f64) -> bool {
    (0.0..=1.0).contains(&f)
}

/// Evaluates a rule and checks its answer.
#[inline]
pub(crate) fn checked_fraction<W: WallRule + ?Sized>(rule: &W, grain: &WallGrain) -> Result<f64> {
    let f = rule.wall_fraction(grain);
    if is_fraction(f) {
        Ok(f)
    } else {
        Err(Error::WallFraction {
            value: f,
            side: grain.side,
            row: grain.row,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grain(side: Side, a: f64, q: f64) -> WallGrain {
        WallGrain::new(side, 0, 10, a, q, 0.5)
    }

    #[test]
    fn anchoring_rule() {
        let w = AnchoringWall;
        assert_eq!(w.wall_fraction(&grain(Side::Left, 0.49, 0.3)), 1.0);
        assert_eq!(w.wall_fraction(&grain(Side::Left, 0.5, 0.3)), 0.3);
        assert_eq!(w.wall_fraction(&grain(Side::Right, 0.5, 0.25)), 0.75);
        assert_eq!(w.wall_fraction(&grain(Side::Right, 0.1, 0.25)), 1.0);
    }

    #[test]
    fn friction_checks_mu() {
        assert!(FrictionWall::new(1.1).is_err());
        assert!(FrictionWall::new(f64::NAN).is_err());
        let f = FrictionWall::new(0.25).unwrap();
        assert_eq!(f.wall_fraction(&grain(Side::Left, 0.0, 0.9)), 0.25);
    }

    #[test]
    fn bad_rule_is_reported() {
        #[derive(Debug)]
        struct Bad;
        impl WallRule for Bad {
            fn wall_fraction(&self, _: &WallGrain) -> f64 {
                f64::NAN
            }
        }
        let boxed: Box<dyn WallRule> = Box::new(Bad);
        assert!(checked_fraction(&boxed, &grain(Side::Left, 0.0, 0.5)).is_err());
    }
}
