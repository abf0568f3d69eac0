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

/// Converts a 32-bit word to a double in the open interval `(0, 1)`: `(m + 1/2) / 2^32`.
///
/// 2^32 equally likely values from `2^-33` to `1 - 2^-33`, each exactly representable,
/// symmetric about 1/2 (so `1 - u` is exact and maps the set onto itself), never 0 and
/// never 1. The resolution of the default q law ([`UniformQ`]).
#[inline]
#[must_use]
pub fn open01_u32(m: u32) -> f64 {
    const SCALE: f64 = 1.0 / (1u64 << 32) as f64;
    (f64::from(m) + 0.5) * SCALE
}

/// The paper's law: `q` uniform on the open interval `(0, 1)`, at a resolution of
/// `2^-32`: `q = (m + 1/2) / 2^32` with `m` a uniform 32-bit word ([`open01_u32`]).
///
/// # Resolution
///
/// 32 random bits per coefficient let one 64-bit generator output serve two grains,
/// which halves the cost of a full redraw, the largest part of a step at the critical
/// point (BENCHMARKS.md). The grid is finer than anything the model resolves: coupling
/// each `q` with a continuous uniform value in the same grid cell moves it by at most
/// `2^-33`, and `tests/resolution.rs` measures the effect directly, by drawing the
/// same configurations at 32 and at 52 bits and counting those whose outcome (stick or
/// slip) differs: none in 200,000 at the paper's critical point, which bounds the bias
/// of every stick or slip probability by `1.5e-5` (95%), far below the statistical
/// error of any run of the paper's length. The grid keeps the exact mirror symmetry
/// (`1 - q` is on the grid and computed exactly).
///
/// # Stream
///
/// [`sample`](Distribution::sample) uses the top 32 bits of one 64-bit output. A
/// lattice draws a whole row of `q` at once, two per 64-bit output: `q(i)` of the row
/// uses the `i`-th little-endian 32-bit word of the bytes [`Rng::fill_bytes`] gives for
/// the row (for a generator of 64-bit outputs, the low half of output `i / 2` for even
/// `i`, the high half for odd `i`). Both are the crate's own and part of its
/// value-stability promise: they do not change with the version of `rand`.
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
/// assert_eq!((q * 2f64.powi(32)).fract(), 0.5);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UniformQ;

impl Distribution<f64> for UniformQ {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        open01_u32((rng.next_u64() >> 32) as u32)
    }
}

impl UniformQ {
    /// Fills `out` with independent draws, two per 64-bit output, then draws `open01` of
    /// two more outputs (a row's wall numbers): `out[i]` from the `i`-th little-endian
    /// 32-bit word of the bytes `rng.fill_bytes` gives (`4 * out.len()` rounded up to a
    /// multiple of 8), the two extra values from the next 16 bytes, in one stream.
    pub(crate) fn fill_row<R: Rng + ?Sized>(out: &mut [f64], rng: &mut R) -> [f64; 2] {
        /// Coefficients per call of the generator (a multiple of 2).
        const PIECE: usize = 128;
        let mut bytes = [0u8; 4 * PIECE + 16];
        // At least one piece, so that the extra outputs are drawn for an empty row too.
        let n = out.len();
        let pieces = n.div_ceil(PIECE).max(1);
        let mut extra = [0.0; 2];
        for p in 0..pieces {
            let piece = &mut out[p * PIECE..((p + 1) * PIECE).min(n)];
            let len = 8 * piece.len().div_ceil(2);
            // The last piece also takes the two extra outputs.
            let last = p + 1 == pieces;
            let total = if last { len + 16 } else { len };
            rng.fill_bytes(&mut bytes[..total]);
            for (q, word) in piece.iter_mut().zip(bytes.chunks_exact(4)) {
                let m = u32::from_le_bytes([word[0], word[1], word[2], word[3]]);
                // `open01_u32(m)`, written so that it vectorises without a u32 -> f64
                // instruction: `2^52 + m` by its bits, minus `2^52 - 1/2`, both exact.
                let big = f64::from_bits(0x4330_0000_0000_0000 | u64::from(m));
                *q = (big - (4_503_599_627_370_496.0 - 0.5)) * (1.0 / 4_294_967_296.0);
            }
            if last {
                let word = |k: usize| {
                    let b: [u8; 8] = bytes[len + 8 * k..len + 8 * k + 8]
                        .try_into()
                        .expect("8 bytes");
                    open01(u64::from_le_bytes(b))
                };
                extra = [word(0), word(1)];
            }
        }
        extra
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
    fn open01_u32_is_open_symmetric_and_exact() {
        let scale = 2f64.powi(-32);
        assert_eq!(open01_u32(0), 0.5 * scale);
        assert_eq!(open01_u32(u32::MAX), 1.0 - 0.5 * scale);
        for m in [
            0u32,
            1,
            12345,
            1 << 31,
            (1 << 31) - 1,
            u32::MAX - 7,
            u32::MAX,
        ] {
            let u = open01_u32(m);
            assert_eq!(1.0 - u, open01_u32(u32::MAX - m), "mirror of {m}");
            assert_eq!(u / scale, f64::from(m) + 0.5);
        }
    }

    /// The row fill is `open01_u32` of the little-endian words, two per output, then
    /// `open01` of the next two outputs.
    #[test]
    fn fill_uses_both_halves_of_each_output() {
        use rand::SeedableRng;
        for len in [0usize, 1, 2, 3, 61, 127, 128, 129, 255, 256, 257, 1001] {
            let mut a = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(len as u64);
            let mut b = a.clone();
            let mut out = vec![-1.0; len];
            let walls = UniformQ::fill_row(&mut out, &mut a);
            let mut expect = Vec::new();
            while expect.len() < len {
                let x = b.next_u64();
                expect.push(open01_u32(x as u32));
                expect.push(open01_u32((x >> 32) as u32));
            }
            expect.truncate(len);
            assert_eq!(out, expect, "length {len}");
            assert_eq!(walls, [open01(b.next_u64()), open01(b.next_u64())]);
            // Both generators used the same number of outputs.
            assert_eq!(a.next_u64(), b.next_u64(), "length {len}");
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
