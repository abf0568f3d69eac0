//! Laws for the coefficients `q`.
//!
//! A grain sends the fraction `q` of its load to its upper-left neighbour and `1 - q`
//! to its upper-right one. The law of `q` is any [`QLaw`]: the default [`UniformQ`],
//! [`ConstantQ`], the laws of `rand_distr` on `[0, 1]` ([`rand_distr::Beta`],
//! [`rand_distr::Uniform`], [`rand_distr::Triangular`], [`rand_distr::Pert`]), any other
//! [`rand_distr::Distribution<f64>`] wrapped in [`AnyLaw`], or a law of your own after
//! one line, `impl QLaw for MyLaw {}`. Every value a law produces is checked: one outside
//! `[0, 1]`, or NaN, stops the draw with [`Error::Coefficient`] instead of being used.

use rand::Rng;
use rand_distr::{Beta, Distribution, Exp1, Pert, Triangular, Uniform};

use crate::error::{Error, Result};
use crate::rng::buffer::{Batch, Skip};

mod laws;
pub use laws::{BetaQ, PertQ, TriangularQ};

/// A law for the coefficients `q`: a [`Distribution<f64>`] with values in `[0, 1]` that
/// also knows how to fill a lattice's rows.
///
/// # Model
///
/// Every grain's `q` is drawn independently from the law, and every value is checked to
/// lie in `[0, 1]` ([docs/MODEL.md section 2](crate::model)). The two methods fill whole
/// rows, and a fraction of the numbers of the rows drawn so far, in the order
/// [`Lattice`](crate::Lattice) documents: for each row, its `2L + 1` coefficients from
/// left to right, each by one [`sample`](Distribution::sample) call, then its two wall
/// numbers from one 64-bit output each ([`open01`]). The defaults do exactly that, so
/// that a law of your own needs no code beyond its `Distribution<f64>`:
/// `impl QLaw for MyLaw {}`. [`UniformQ`] overrides both with its bulk fill (two
/// coefficients per 64-bit output, many rows per call of the generator, its `# Stream`),
/// which is why it is the fastest law, and why the trait has methods at all.
/// [`CHEAP`](Self::CHEAP) tells the crate how dear a draw is, so that a dear law is
/// drawn only where propagation reads it.
///
/// # Example
///
/// A law of one's own: `q` uniform on `[a, 1 - a]`, symmetric about one half.
///
/// ```
/// use arching::{Lattice, Params, QLaw};
/// use rand::{Rng, RngExt, SeedableRng};
/// use rand_distr::Distribution;
///
/// #[derive(Debug, Clone, Copy)]
/// struct Narrow(f64);
///
/// impl Distribution<f64> for Narrow {
///     fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
///         self.0 + (1.0 - 2.0 * self.0) * rng.random::<f64>()
///     }
/// }
///
/// impl QLaw for Narrow {}
///
/// let params = Params::builder().with_half_width(4).with_height(6).build()?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
/// let lattice = Lattice::new(&params, Narrow(0.25), &mut rng)?;
/// let q = lattice.q(2, 3).unwrap();
/// assert!((0.25..=0.75).contains(&q));
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Notes
///
/// - A law need not be `'static`: it may borrow its data, for example a table of
///   measured coefficients.
/// - A law whose values may leave `[0, 1]` (a normal law, say) is refused at the first
///   such value with [`Error::Coefficient`]; clamp or truncate it in its `sample`.
/// - Any `Distribution<f64>` of another crate becomes a law through [`AnyLaw`].
/// - Overriding a method gives the law its own random stream; an override must fill
///   the same numbers with the same law, and check every `q` with [`check`].
pub trait QLaw: Distribution<f64> {
    /// Whether the law's numbers are drawn in bulk for about a nanosecond each, as
    /// [`UniformQ`]'s are (`true` for it and [`ConstantQ`]); `false`, the default, for
    /// a law drawn one [`sample`](Distribution::sample) call at a time, which costs
    /// tens of nanoseconds for a Beta law. A law that is not cheap is drawn only where
    /// propagation reads it: a dense chain draws a slip's new configuration row by row
    /// as the load reaches it ([`Drawing::Lazy`](crate::Drawing::Lazy), its default
    /// there), and sparse stepping visits the loaded grains one at a time from the
    /// first row where fewer than half of them carry load (one in sixteen for a cheap
    /// law, or one with a fast bulk fill, [`FAST_FILL`](Self::FAST_FILL)). This changes
    /// which numbers a seed gives, never the law of the process.
    const CHEAP: bool = false;

    /// Whether the law's [`fill`](Self::fill) costs a value a few nanoseconds, much less
    /// than a [`sample`](Distribution::sample) call (a vectorised exact sampler: `true`
    /// for [`BetaQ`], [`TriangularQ`] and [`PertQ`]; `false`, the default). Sparse
    /// stepping then draws such a law as it draws a cheap one, the rows it runs densely
    /// whole and the rest grain by grain from the first row where fewer than one grain
    /// in sixteen carries load, and takes its single draws from values the fill drew
    /// ahead (`SparseLattice`'s `# Stream`). This changes which numbers a seed gives,
    /// never the law of the process.
    const FAST_FILL: bool = false;

    /// Fills `out` with independent values of the law, in order. The default is one
    /// checked [`sample`](Distribution::sample) call per value; a law with a faster
    /// exact sampler for many values at once overrides it (the rows of
    /// [`draw_rows`](Self::draw_rows) are filled by it).
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] for a value outside `[0, 1]`; the values before it are
    /// filled.
    fn fill<R: Rng + ?Sized>(&self, out: &mut [f64], rng: &mut R) -> Result<()> {
        for q in out {
            *q = draw(self, rng)?;
        }
        Ok(())
    }

    /// Draws the coefficients and wall numbers of a run of [`Rows`], one row after
    /// another, in the stream order of the trait's `# Model`.
    ///
    /// Returns the number of rows drawn completely, and the first error: on an error
    /// ([`Error::Coefficient`] for a value outside `[0, 1]`) the rows before the failing
    /// one are drawn and the others are not.
    fn draw_rows<R: Rng + ?Sized>(&self, mut rows: Rows<'_>, rng: &mut R) -> (usize, Result<()>) {
        let count = rows.len();
        for (done, (row, wall)) in rows.iter_mut().enumerate() {
            if let Err(e) = self.fill(row, rng) {
                return (done, Err(e));
            }
            let left = open01(rng.next_u64());
            let right = open01(rng.next_u64());
            *wall = [left, right];
        }
        (count, Ok(()))
    }

    /// Redraws each number of the [`Rows`] given independently with probability `p`, `0 < p < 1`,
    /// by the geometric skipping [`Lattice::redraw_fraction`](crate::Lattice::redraw_fraction)
    /// documents: for each redrawn index, in index order, one exponential variate for
    /// the gap, then one new value (a `q` by one [`sample`](Distribution::sample) call,
    /// a wall number from one 64-bit output).
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the law produces a value outside `[0, 1]`; the numbers
    /// redrawn before it stay redrawn.
    fn redraw_fraction<R: Rng + ?Sized>(&self, p: f64, rows: Rows<'_>, rng: &mut R) -> Result<()> {
        let (q, stride, width, walls) = rows.into_parts();
        let mut skip = Skip::new(p, width + 2, walls.len());
        while let Some((n, k)) = skip.next(Exp1.sample(rng)) {
            if k < width {
                q[n * stride + k] = draw(self, rng)?;
            } else {
                walls[n][k - width] = open01(rng.next_u64());
            }
        }
        Ok(())
    }
}

/// A run of rows of a configuration, as a q law fills them ([`QLaw::draw_rows`],
/// [`QLaw::redraw_fraction`]): for each row its `W = 2L + 1` coefficients, from
/// `i = -L` to `+L`, and its two wall numbers (left, right).
///
/// ```
/// use arching::{Lattice, Params, QLaw, coefficients::Rows};
/// use rand::SeedableRng;
///
/// // A law that fills its rows with one constant, and its wall numbers with 1/2.
/// #[derive(Debug)]
/// struct Flat;
/// impl rand_distr::Distribution<f64> for Flat {
///     fn sample<R: rand::Rng + ?Sized>(&self, _: &mut R) -> f64 {
///         0.25
///     }
/// }
/// impl QLaw for Flat {
///     fn draw_rows<R: rand::Rng + ?Sized>(
///         &self,
///         mut rows: Rows<'_>,
///         _: &mut R,
///     ) -> (usize, arching::Result<()>) {
///         for (q, walls) in rows.iter_mut() {
///             q.fill(0.25);
///             *walls = [0.5, 0.5];
///         }
///         (rows.len(), Ok(()))
///     }
/// }
///
/// let params = Params::builder().with_half_width(2).with_height(3).build()?;
/// let lattice = Lattice::new(&params, Flat, &mut rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1))?;
/// assert_eq!(lattice.q(1, 2), Some(0.25));
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug)]
pub struct Rows<'a> {
    /// Row `r`'s coefficients are `q[r * stride..r * stride + width]` (the rest of the
    /// stride is padding).
    q: &'a mut [f64],
    stride: usize,
    width: usize,
    walls: &'a mut [[f64; 2]],
}

impl<'a> Rows<'a> {
    /// Rows laid out with a stride: row `r` is `q[r * stride..r * stride + width]` and
    /// `walls[r]` (`q.len() == walls.len() * stride`).
    pub(crate) fn new(
        q: &'a mut [f64],
        stride: usize,
        width: usize,
        walls: &'a mut [[f64; 2]],
    ) -> Self {
        debug_assert_eq!(q.len(), walls.len() * stride);
        debug_assert!(width <= stride);
        Self {
            q,
            stride,
            width,
            walls,
        }
    }

    /// The number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.walls.len()
    }

    /// Whether there is no row.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.walls.is_empty()
    }

    /// The number of coefficients per row, `W = 2L + 1`.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Each row's coefficients and wall numbers, in row order.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = (&mut [f64], &mut [f64; 2])> {
        let width = self.width;
        self.q
            .chunks_exact_mut(self.stride)
            .map(move |row| &mut row[..width])
            .zip(self.walls.iter_mut())
    }

    /// The raw layout: the coefficients with their padding, the stride, the width and
    /// the wall numbers.
    pub(crate) fn into_parts(self) -> (&'a mut [f64], usize, usize, &'a mut [[f64; 2]]) {
        (self.q, self.stride, self.width, self.walls)
    }
}

/// Any [`Distribution<f64>`] as a q law, drawn by the trait's default methods (one
/// [`sample`](Distribution::sample) call per coefficient, every value checked to lie in
/// `[0, 1]`).
///
/// For a law of another crate, which cannot implement [`QLaw`] itself; for a type of
/// your own, `impl QLaw for MyLaw {}` is shorter.
///
/// # Example
///
/// ```
/// use arching::{AnyLaw, Lattice, Params};
/// use rand::SeedableRng;
/// use rand_distr::Distribution;
///
/// // q = u^2 for u uniform (density 1 / (2 sqrt(q))), made by `Distribution::map`.
/// let law = AnyLaw(rand_distr::StandardUniform.map(|u: f64| u * u));
/// let params = Params::builder().with_half_width(3).with_height(4).build()?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
/// let lattice = Lattice::new(&params, law, &mut rng)?;
/// assert!(lattice.q(0, 0).is_some());
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
pub struct AnyLaw<D>(pub D);

impl<D: Distribution<f64>> Distribution<f64> for AnyLaw<D> {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.0.sample(rng)
    }
}

impl<D: Distribution<f64>> QLaw for AnyLaw<D> {}

impl QLaw for ConstantQ {
    const CHEAP: bool = true;
}
impl QLaw for Beta<f64> {}
impl QLaw for Uniform<f64> {}
impl QLaw for Triangular<f64> {}
impl QLaw for Pert<f64> {}

/// A borrowed law draws as the law itself (the same stream).
impl<L: QLaw + ?Sized> QLaw for &L {
    const CHEAP: bool = L::CHEAP;
    const FAST_FILL: bool = L::FAST_FILL;

    fn fill<R: Rng + ?Sized>(&self, out: &mut [f64], rng: &mut R) -> Result<()> {
        (**self).fill(out, rng)
    }

    fn draw_rows<R: Rng + ?Sized>(&self, rows: Rows<'_>, rng: &mut R) -> (usize, Result<()>) {
        (**self).draw_rows(rows, rng)
    }

    fn redraw_fraction<R: Rng + ?Sized>(&self, p: f64, rows: Rows<'_>, rng: &mut R) -> Result<()> {
        (**self).redraw_fraction(p, rows, rng)
    }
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

/// The bulk fill: two coefficients per 64-bit output and many rows per call of the
/// generator (its `# Stream`); the fraction-p redraw reads the generator's outputs 32
/// at a time. Neither can fail (every value is in `(0, 1)`).
impl QLaw for UniformQ {
    const CHEAP: bool = true;

    fn draw_rows<R: Rng + ?Sized>(&self, rows: Rows<'_>, rng: &mut R) -> (usize, Result<()>) {
        let count = rows.len();
        let (q, stride, width, walls) = rows.into_parts();
        Self::fill_rows(q, stride, width, walls, rng);
        (count, Ok(()))
    }

    fn redraw_fraction<R: Rng + ?Sized>(&self, p: f64, rows: Rows<'_>, rng: &mut R) -> Result<()> {
        let (q, stride, width, walls) = rows.into_parts();
        let mut skip = Skip::new(p, width + 2, walls.len());
        let mut batch = Batch::new(rng);
        while let Some((n, k)) = skip.next(Exp1.sample(&mut batch)) {
            if k < width {
                q[n * stride + k] = open01_u32((batch.next() >> 32) as u32);
            } else {
                walls[n][k - width] = open01(batch.next());
            }
        }
        Ok(())
    }
}

impl UniformQ {
    /// Draws rows of coefficients and their wall numbers: row `r` is
    /// `q[r * stride..r * stride + width]` and `walls[r]`. Each row takes
    /// `ceil(width / 2) + 2` outputs of `rng`, in order: its coefficients two per output
    /// (`q(i)` from the row's `i`-th little-endian 32-bit word, [`open01_u32`]), then its
    /// two wall numbers ([`open01`] of one output each). Rows are drawn with one
    /// `fill_bytes` call per group of rows (the same stream as one call per row).
    pub(crate) fn fill_rows<R: Rng + ?Sized>(
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
        rng: &mut R,
    ) {
        /// Bytes drawn per call of the generator.
        const BUF: usize = 8192;
        let q_bytes = 8 * width.div_ceil(2);
        let row_bytes = q_bytes + 16;
        debug_assert_eq!(q.len(), walls.len() * stride);
        let mut bytes = [0u8; BUF];
        if row_bytes > BUF {
            // Wide rows: each row in pieces of `PIECE` (even) coefficients, the last one
            // (1 to `PIECE` coefficients) with the wall numbers.
            const PIECE: usize = (BUF - 16) / 4;
            for (row, wall) in q.chunks_exact_mut(stride).zip(walls) {
                let row = &mut row[..width];
                let (head, last) = row.split_at_mut((width - 1) / PIECE * PIECE);
                for piece in head.chunks_exact_mut(PIECE) {
                    rng.fill_bytes(&mut bytes[..4 * PIECE]);
                    simd::open01_words(bytes.as_chunks::<4>().0, piece);
                }
                let len = 8 * last.len().div_ceil(2);
                rng.fill_bytes(&mut bytes[..len + 16]);
                simd::open01_words(bytes.as_chunks::<4>().0, last);
                *wall = wall_pair(&bytes[len..len + 16]);
            }
            return;
        }
        let per_call = BUF / row_bytes;
        for (rows, group) in q
            .chunks_mut(per_call * stride)
            .zip(walls.chunks_mut(per_call))
        {
            let used = group.len() * row_bytes;
            rng.fill_bytes(&mut bytes[..used]);
            simd::open01_rows(&bytes[..used], rows, stride, width, group);
        }
    }
}

pub(crate) mod simd;
mod unit;

use simd::copies::wall_pair;
pub use unit::{open01, open01_u32};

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

/// [`QLaw::redraw_fraction`] for a law whose bulk [`fill`](QLaw::fill) costs much less
/// a value than its [`sample`](Distribution::sample) (the laws of [`laws`]): the walk of
/// the default picks the numbers as it does (an [`Exp1`] gap each, from outputs read 32
/// at a time, a wall number by [`open01`] of the next output), up to [`FILL_PICKS`]
/// coefficients at a time, and their new values come from one `fill` call of the law,
/// in the order they were picked (the outputs left in the batch are not used).
pub(crate) fn redraw_fraction_filled<D, R>(
    law: &D,
    p: f64,
    rows: Rows<'_>,
    rng: &mut R,
) -> Result<()>
where
    D: QLaw + ?Sized,
    R: Rng + ?Sized,
{
    let (q, stride, width, walls) = rows.into_parts();
    let mut skip = Skip::new(p, width + 2, walls.len());
    let mut at = [0usize; FILL_PICKS];
    let mut values = [0.0f64; FILL_PICKS];
    loop {
        let (mut picked, mut done) = (0, false);
        let mut batch = Batch::new(&mut *rng);
        while picked < FILL_PICKS {
            match skip.next(Exp1.sample(&mut batch)) {
                None => {
                    done = true;
                    break;
                }
                Some((n, k)) if k < width => {
                    at[picked] = n * stride + k;
                    picked += 1;
                }
                Some((n, k)) => walls[n][k - width] = open01(batch.next()),
            }
        }
        law.fill(&mut values[..picked], rng)?;
        for (&i, &v) in at[..picked].iter().zip(&values) {
            q[i] = v;
        }
        if done {
            return Ok(());
        }
    }
}

/// The coefficients [`redraw_fraction_filled`] draws with one `fill` call.
const FILL_PICKS: usize = 64;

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
mod tests;
