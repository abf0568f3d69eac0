//! q laws with fast exact samplers: [`BetaQ`], [`TriangularQ`] and [`PertQ`].
//!
//! `rand_distr`'s `Beta`, `Triangular` and `Pert` are q laws too (one `sample` call per
//! number), but their parameters cannot be read back, so the crate cannot give them a
//! faster sampler; these three are the same laws on `[0, 1]` with samplers written for
//! many draws, exact in distribution (each follows a textbook construction, and the
//! goodness-of-fit tests in `tests/it/laws.rs` check them at ten million draws).
//!
//! # Samplers
//!
//! - **Gamma(k)**, the building block of Beta: for a whole `k <= 8`, the sum of `k`
//!   exponential variates (ziggurat, [`rand_distr::Exp1`]); otherwise, for `k >= 1`,
//!   Marsaglia and Tsang's squeeze-and-reject method (G. Marsaglia and W. W. Tsang, *A
//!   simple method for generating gamma variables*, ACM TOMS 26, 363 (2000)) with
//!   ziggurat normals ([`rand_distr::StandardNormal`]); for `k < 1`,
//!   `Gamma(k + 1) U^(1 / k)` (the same paper, section 6).
//! - **Beta(a, b)** for whole shapes with `a + b - 1 <= 8`: the `a`-th smallest of
//!   `a + b - 1` independent uniform variates (the law of an order statistic; for
//!   Beta(2, 3), the second smallest of four), a handful of comparisons and no
//!   logarithm. Otherwise `X / (X + Y)` with `X ~ Gamma(a)`, `Y ~ Gamma(b)`
//!   independent.
//! - **Triangular(c)** on `[0, 1]` by its inverse distribution function:
//!   `sqrt(c u)` for `u < c`, `1 - sqrt((1 - c)(1 - u))` otherwise.
//! - **PERT(mode, shape)** on `[0, 1]` is `Beta(1 + shape mode, 1 + shape (1 - mode))`
//!   (it has no closed-form inverse distribution function).
//!
//! Uniform variates are [`open01`] of one 64-bit output. [`QLaw::fill`] draws blocks
//! of 128 values from one call of the generator each, with every operation the same
//! for the whole block (the order statistics sort the variates of each value in
//! registers, one loop over the block, with a copy per instruction set in
//! `coefficients::simd`, all bit-identical); the Marsaglia-Tsang path reads the
//! generator's outputs 32 at a time. A single [`sample`](Distribution::sample) call
//! reads the generator directly. All give the same law, from other numbers of the
//! stream.
//!
//! The three laws are [`QLaw::FAST_FILL`]: their `fill` costs a few nanoseconds a value
//! (about 3 for Beta(2, 3) on AVX-512), much less than a `sample` call, so the crate
//! draws them in bulk wherever it can. Sparse stepping takes their single draws from
//! values the fill drew ahead, and their [`redraw_fraction`](QLaw::redraw_fraction)
//! draws the numbers its walk picks by `fill`, 64 at a time.

use rand::Rng;
use rand_distr::{Distribution, Exp1, StandardNormal};

use super::simd::copies::{ORDER_BLOCK as BLOCK, ORDER_MAX, open01_bits};
use super::{QLaw, open01};
use crate::error::{Error, Result};
use crate::rng::buffer::Batch;

/// The [`QLaw`] items the three laws share: [`QLaw::FAST_FILL`], and the fraction-p
/// redraw whose picked coefficients are drawn by `fill`, 64 at a time.
macro_rules! fast_fill_law {
    () => {
        const FAST_FILL: bool = true;

        /// The default walk, the picked coefficients drawn by [`fill`](QLaw::fill), 64
        /// at a time.
        fn redraw_fraction<R: Rng + ?Sized>(
            &self,
            p: f64,
            rows: super::Rows<'_>,
            rng: &mut R,
        ) -> Result<()> {
            super::redraw_fraction_filled(self, p, rows, rng)
        }
    };
}

/// The value of rank `rank` (0 the smallest) among `n <= ORDER_MAX` independent uniform
/// variates on `(0, 1)`, one 64-bit output each: Beta(rank + 1, n - rank) in law. The
/// bulk fill's definition (`coefficients::simd`'s plain copy) on a block of one value:
/// the same network, the same bits.
#[inline]
fn order_statistic<R: Rng + ?Sized>(rank: u32, n: u32, rng: &mut R) -> f64 {
    let n = n as usize;
    let mut words = [[0u8; 8]; ORDER_MAX];
    for w in &mut words[..n] {
        *w = rng.next_u64().to_le_bytes();
    }
    let mut value = [0.0];
    super::simd::copies::scalar_order(n, rank as usize, &words[..n], &mut value);
    value[0]
}

/// The largest whole shape drawn as a sum of exponential variates.
const SUM_OF_EXPONENTIALS: f64 = 8.0;

/// A Gamma(k) sampler (unit scale), its constants computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
enum Gamma {
    /// A whole shape `k <= 8`: the sum of `k` exponential variates.
    Sum(u32),
    /// Marsaglia-Tsang for shape `d + 1/3 >= 1`, `c = 1 / sqrt(9 d)`; times
    /// `U^(1 / k)` when `boost` holds `1 / k` (shape `k < 1`, drawn as `k + 1`).
    Squeeze { d: f64, c: f64, boost: Option<f64> },
}

impl Gamma {
    fn new(k: f64) -> Self {
        if k.fract() == 0.0 && k <= SUM_OF_EXPONENTIALS {
            return Gamma::Sum(k as u32);
        }
        let (shape, boost) = if k < 1.0 {
            (k + 1.0, Some(1.0 / k))
        } else {
            (k, None)
        };
        let d = shape - 1.0 / 3.0;
        Gamma::Squeeze {
            d,
            c: 1.0 / (9.0 * d).sqrt(),
            boost,
        }
    }

    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match *self {
            Gamma::Sum(k) => (0..k).map(|_| -> f64 { Exp1.sample(rng) }).sum(),
            Gamma::Squeeze { d, c, boost } => {
                let g = loop {
                    let x: f64 = StandardNormal.sample(rng);
                    let v = 1.0 + c * x;
                    if v <= 0.0 {
                        continue;
                    }
                    let v = v * v * v;
                    let u = open01(rng.next_u64());
                    let x2 = x * x;
                    if u < 1.0 - 0.0331 * x2 * x2 || u.ln() < 0.5 * x2 + d * (1.0 - v + v.ln()) {
                        break d * v;
                    }
                };
                match boost {
                    Some(inv) => g * open01(rng.next_u64()).powf(inv),
                    None => g,
                }
            }
        }
    }
}

fn check_shape(
    law: &'static str,
    name: &'static str,
    value: f64,
    allowed: &'static str,
    ok: bool,
) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(Error::LawParameter {
            law,
            name,
            value,
            allowed,
        })
    }
}

/// The Beta(a, b) law of `q` on `[0, 1]`, density proportional to
/// `q^(a - 1) (1 - q)^(b - 1)`, with a fast exact sampler (module docs).
///
/// # Example
///
/// ```
/// use arching::coefficients::BetaQ;
/// use arching::{ConfigurationChain, DefaultRng, AnchoringWall, Params};
/// use arching::rand::SeedableRng;
///
/// let params = Params::builder().with_half_width(10).with_alpha(0.8).build()?;
/// let law = BetaQ::new(2.0, 3.0)?;
/// let mut chain = ConfigurationChain::with_rules(params, law, AnchoringWall, DefaultRng::seed_from_u64(1))?;
/// chain.step()?;
/// assert!(BetaQ::new(0.0, 1.0).is_err());
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::LawParameter`] for a shape that is not finite and positive.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "BetaRepr"))]
pub struct BetaQ {
    a: f64,
    b: f64,
    /// Whole shapes with `a + b - 1 <= ORDER_MAX`: `(a - 1, a + b - 1)`, the rank and the
    /// number of uniform variates of the order statistic.
    #[cfg_attr(feature = "serde", serde(skip_serializing))]
    order: Option<(u32, u32)>,
    #[cfg_attr(feature = "serde", serde(skip_serializing))]
    x: Gamma,
    #[cfg_attr(feature = "serde", serde(skip_serializing))]
    y: Gamma,
}

saved_form! {
    /// The saved form of [`BetaQ`]: its two shapes, checked on the way in.
    struct BetaRepr {
        a: f64,
        b: f64,
    }
    => BetaQ, |r| {
        BetaQ::new(r.a, r.b)
    }
}

impl BetaQ {
    /// Beta(a, b), both shapes finite and positive.
    ///
    /// # Errors
    ///
    /// [`Error::LawParameter`] naming the shape outside `(0, inf)`.
    pub fn new(a: f64, b: f64) -> Result<Self> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        check_shape("Beta", "a", a, "finite a > 0", ok(a))?;
        check_shape("Beta", "b", b, "finite b > 0", ok(b))?;
        let whole = a.fract() == 0.0 && b.fract() == 0.0 && a + b - 1.0 <= ORDER_MAX as f64;
        Ok(Self {
            a,
            b,
            order: whole.then(|| (a as u32 - 1, (a + b) as u32 - 1)),
            x: Gamma::new(a),
            y: Gamma::new(b),
        })
    }

    /// The shapes `(a, b)`.
    #[must_use]
    pub fn shapes(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    #[inline]
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if let Some((rank, n)) = self.order {
            return order_statistic(rank, n, rng);
        }
        loop {
            let x = self.x.sample(rng);
            let y = self.y.sample(rng);
            // X + Y > 0 with probability 1; a sum that underflowed is drawn again.
            if x + y > 0.0 {
                return x / (x + y);
            }
        }
    }
}

impl Distribution<f64> for BetaQ {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.draw(rng)
    }
}

impl QLaw for BetaQ {
    fast_fill_law!();

    fn fill<R: Rng + ?Sized>(&self, out: &mut [f64], rng: &mut R) -> Result<()> {
        match self.order {
            // In [0, 1] by construction: a uniform variate, or x / (x + y) with
            // x, y >= 0 and x + y > 0.
            Some((rank, n)) => fill_order_statistic(rank, n, out, rng),
            None => {
                let mut batch = Batch::new(rng);
                for q in out {
                    *q = self.draw(&mut batch);
                }
            }
        }
        Ok(())
    }
}

/// Fills `out` with the value of rank `rank` among `n` uniform variates, for each entry
/// independently (Beta(rank + 1, n - rank) in law), a block of [`BLOCK`] entries at a
/// time: the block's `n * BLOCK` uniform variates come from one call of the generator,
/// laid out as `n` columns, and the sorting network runs across the columns, so that
/// every operation is the same for the whole block: one copy per instruction set
/// (`coefficients::simd`), all with the bits of the plain one.
fn fill_order_statistic<R: Rng + ?Sized>(rank: u32, n: u32, out: &mut [f64], rng: &mut R) {
    let rank = rank as usize;
    match n {
        1 => fill_sorted::<1, R>(rank, out, rng),
        2 => fill_sorted::<2, R>(rank, out, rng),
        3 => fill_sorted::<3, R>(rank, out, rng),
        4 => fill_sorted::<4, R>(rank, out, rng),
        5 => fill_sorted::<5, R>(rank, out, rng),
        6 => fill_sorted::<6, R>(rank, out, rng),
        7 => fill_sorted::<7, R>(rank, out, rng),
        _ => fill_sorted::<8, R>(rank, out, rng),
    }
}

/// [`fill_order_statistic`] for `N` variates a value: the bytes of one block, `N`
/// columns of [`BLOCK`] words (no more, so that a fill clears only what it uses).
fn fill_sorted<const N: usize, R: Rng + ?Sized>(rank: usize, out: &mut [f64], rng: &mut R) {
    let mut bytes = [[[0u8; 8]; BLOCK]; N];
    let bytes = bytes.as_flattened_mut();
    for chunk in out.chunks_mut(BLOCK) {
        let words = &mut bytes[..N * chunk.len()];
        rng.fill_bytes(words.as_flattened_mut());
        super::simd::order_block(N, rank, words, chunk);
    }
}

/// The triangular law of `q` on `[0, 1]` with its mode at `mode`, drawn by its inverse
/// distribution function (module docs).
///
/// # Errors
///
/// [`Error::LawParameter`] for a mode outside `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "TriangularRepr"))]
pub struct TriangularQ {
    mode: f64,
}

saved_form! {
    /// The saved form of [`TriangularQ`], checked on the way in.
    struct TriangularRepr {
        mode: f64,
    }
    => TriangularQ, |r| {
        TriangularQ::new(r.mode)
    }
}

impl TriangularQ {
    /// The triangular law on `[0, 1]` with mode `mode` in `[0, 1]`.
    ///
    /// # Errors
    ///
    /// [`Error::LawParameter`] for a mode outside `[0, 1]`.
    pub fn new(mode: f64) -> Result<Self> {
        check_shape(
            "Triangular",
            "mode",
            mode,
            "0 <= mode <= 1",
            (0.0..=1.0).contains(&mode),
        )?;
        Ok(Self { mode })
    }

    /// The mode.
    #[must_use]
    pub fn mode(&self) -> f64 {
        self.mode
    }

    #[inline]
    fn of_uniform(&self, u: f64) -> f64 {
        let c = self.mode;
        if u < c {
            (c * u).sqrt()
        } else {
            1.0 - ((1.0 - c) * (1.0 - u)).sqrt()
        }
    }
}

impl Distribution<f64> for TriangularQ {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.of_uniform(open01(rng.next_u64()))
    }
}

impl QLaw for TriangularQ {
    fast_fill_law!();

    fn fill<R: Rng + ?Sized>(&self, out: &mut [f64], rng: &mut R) -> Result<()> {
        let mut bytes = [0u8; 8 * BLOCK];
        for chunk in out.chunks_mut(BLOCK) {
            let bytes = &mut bytes[..8 * chunk.len()];
            rng.fill_bytes(bytes);
            for (q, w) in chunk.iter_mut().zip(bytes.as_chunks::<8>().0) {
                *q = self.of_uniform(open01_bits(u64::from_le_bytes(*w)));
            }
        }
        Ok(())
    }
}

/// The PERT law of `q` on `[0, 1]`: `Beta(1 + shape mode, 1 + shape (1 - mode))`, the
/// mode at `mode`; `shape = 4` is the classical PERT.
///
/// # Errors
///
/// [`Error::LawParameter`] for a mode outside `[0, 1]` or a shape that is not finite
/// and positive.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "PertRepr"))]
pub struct PertQ {
    mode: f64,
    shape: f64,
    #[cfg_attr(feature = "serde", serde(skip_serializing))]
    beta: BetaQ,
}

saved_form! {
    /// The saved form of [`PertQ`], checked on the way in.
    struct PertRepr {
        mode: f64,
        shape: f64,
    }
    => PertQ, |r| {
        PertQ::new(r.mode, r.shape)
    }
}

impl PertQ {
    /// The PERT law with mode `mode` in `[0, 1]` and shape `shape > 0` (4 classically).
    ///
    /// # Errors
    ///
    /// [`Error::LawParameter`] naming the parameter out of range.
    pub fn new(mode: f64, shape: f64) -> Result<Self> {
        check_shape(
            "PERT",
            "mode",
            mode,
            "0 <= mode <= 1",
            (0.0..=1.0).contains(&mode),
        )?;
        check_shape(
            "PERT",
            "shape",
            shape,
            "finite shape > 0",
            shape.is_finite() && shape > 0.0,
        )?;
        Ok(Self {
            mode,
            shape,
            beta: BetaQ::new(1.0 + shape * mode, 1.0 + shape * (1.0 - mode))?,
        })
    }

    /// The Beta law it is.
    #[must_use]
    pub fn beta(&self) -> BetaQ {
        self.beta
    }
}

impl Distribution<f64> for PertQ {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.beta.sample(rng)
    }
}

impl QLaw for PertQ {
    fast_fill_law!();

    fn fill<R: Rng + ?Sized>(&self, out: &mut [f64], rng: &mut R) -> Result<()> {
        self.beta.fill(out, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bit_trick_is_open01() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for bits in [0, 1, 4095, 4096, u64::MAX, u64::MAX - 4096, 1 << 63] {
            assert_eq!(
                open01_bits(bits).to_bits(),
                open01(bits).to_bits(),
                "{bits:#x}"
            );
        }
        for _ in 0..100_000 {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            assert_eq!(open01_bits(x).to_bits(), open01(x).to_bits(), "{x:#x}");
        }
    }
}
