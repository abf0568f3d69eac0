//! Laws for the coefficients `q`.
//!
//! A grain sends the fraction `q` of its load to its upper-left neighbour and `1 - q`
//! to its upper-right one. Any [`rand_distr::Distribution<f64>`] with values in
//! `[0, 1]` serves as the law of `q` (for example [`rand_distr::Beta`]); the default is
//! [`UniformQ`]. Every value a law produces is checked: one outside `[0, 1]`, or NaN,
//! stops the draw with [`Error::Coefficient`] instead of
//! being used.

use rand::Rng;
use rand_distr::Distribution;

use crate::error::{Error, Result};

/// Converts 64 random bits to a double in the open interval `(0, 1)`.
///
/// The top 52 bits `m` give `(m + 1/2) / 2^52`: 2^52 equally likely values from
/// `2^-53` to `1 - 2^-53`, each exactly representable (`m + 1/2` needs 53 significant
/// bits), symmetric about 1/2, so that `1 - u` is computed exactly and maps the set onto
/// itself (mirror symmetry stays exact); never 0 and never 1. This conversion is the
/// crate's own and part of its value-stability promise: it does not change with the
/// version of `rand`.
#[inline]
#[must_use]
pub fn open01(bits: u64) -> f64 {
    const SCALE: f64 = 1.0 / (1u64 << 52) as f64;
    ((bits >> 12) as f64 + 0.5) * SCALE
}

/// The paper's law: `q` uniform on the open interval `(0, 1)`.
///
/// One 64-bit draw per value, converted by [`open01`]; the stream is stable across
/// versions of this crate and of `rand`.
///
/// # Example
///
/// ```
/// use arching::UniformQ;
/// use rand::SeedableRng;
/// use rand_distr::Distribution;
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let q: f64 = UniformQ.sample(&mut rng);
/// assert!(q > 0.0 && q < 1.0);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UniformQ;

impl Distribution<f64> for UniformQ {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        open01(rng.next_u64())
    }
}

/// A degenerate law: every grain has the same `q`.
///
/// `ConstantQ(0.5)` is the symmetric, noise-free limit; tests use `ConstantQ` to build
/// configurations whose loads are known by hand.
///
/// # Errors
///
/// [`ConstantQ::new`] refuses a value outside `[0, 1]` with
/// [`Error::Coefficient`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "f64", into = "f64"))]
pub struct ConstantQ(f64);

impl TryFrom<f64> for ConstantQ {
    type Error = Error;
    fn try_from(q: f64) -> Result<Self> {
        Self::new(q)
    }
}

impl From<ConstantQ> for f64 {
    fn from(c: ConstantQ) -> f64 {
        c.0
    }
}

impl ConstantQ {
    /// The law that always gives `q`.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if `q` is outside `[0, 1]` or NaN.
    pub fn new(q: f64) -> Result<Self> {
        check(q).map(Self)
    }

    /// The constant value.
    #[must_use]
    pub fn value(&self) -> f64 {
        self.0
    }
}

impl Distribution<f64> for ConstantQ {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, _rng: &mut R) -> f64 {
        self.0
    }
}

/// Checks that `q` is in `[0, 1]`.
///
/// # Errors
///
/// [`Error::Coefficient`] naming the value otherwise (NaN included).
#[inline]
pub fn check(q: f64) -> Result<f64> {
    if (0.0..=1.0).contains(&q) {
        Ok(q)
    } else {
        Err(Error::Coefficient { value: q })
    }
}

/// Draws one `q` from `law` and checks it.
#[inline]
pub(crate) fn draw<D, R>(law: &D, rng: &mut R) -> Result<f64>
where
    D: Distribution<f64> + ?Sized,
    R: Rng + ?Sized,
{
    check(law.sample(rng))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open01_is_open_and_symmetric() {
        assert!(open01(0) > 0.0);
        assert!(open01(u64::MAX) < 1.0);
        assert_eq!(open01(0), 1.0 - open01(u64::MAX));
        assert_eq!(open01(u64::MAX), 1.0 - 0.5 / (1u64 << 52) as f64);
        assert_eq!(open01(1 << 63), 0.5 + 0.5 / (1u64 << 52) as f64);
        // Every value is of the form (m + 1/2) 2^-52 and its mirror is exact.
        for bits in [
            1u64 << 63,
            u64::MAX - 12345,
            0x9E37_79B9_7F4A_7C15,
            4096 * 7,
        ] {
            let u = open01(bits);
            assert_eq!(1.0 - (1.0 - u), u);
            assert_eq!((u * (1u64 << 52) as f64).fract(), 0.5);
        }
    }

    #[test]
    fn check_rejects_outside() {
        assert!(check(0.0).is_ok() && check(1.0).is_ok());
        assert!(matches!(check(-1e-300), Err(Error::Coefficient { .. })));
        assert!(matches!(
            check(1.0 + f64::EPSILON),
            Err(Error::Coefficient { .. })
        ));
        assert!(check(f64::NAN).is_err());
        assert!(ConstantQ::new(2.0).is_err());
    }
}
