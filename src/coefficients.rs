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
    /// law). This changes which numbers a seed gives, never the law of the process.
    const CHEAP: bool = false;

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

    /// Draws the coefficients and wall numbers of a run of rows: row `r` is
    /// `q[r * stride..r * stride + width]` and `walls[r]`, for `r < walls.len()`
    /// (`q.len() == walls.len() * stride`). Rows are drawn one after another, in the
    /// stream order of the trait's `# Model`.
    ///
    /// Returns the number of rows drawn completely, and the first error: on an error
    /// ([`Error::Coefficient`] for a value outside `[0, 1]`) the rows before the failing
    /// one are drawn and the others are not.
    fn draw_rows<R: Rng + ?Sized>(
        &self,
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
        rng: &mut R,
    ) -> (usize, Result<()>) {
        let rows = walls.len();
        for (done, (row, wall)) in q.chunks_exact_mut(stride).zip(walls).enumerate() {
            if let Err(e) = self.fill(&mut row[..width], rng) {
                return (done, Err(e));
            }
            let left = open01(rng.next_u64());
            let right = open01(rng.next_u64());
            *wall = [left, right];
        }
        (rows, Ok(()))
    }

    /// Redraws each number of the rows given (laid out as in
    /// [`draw_rows`](Self::draw_rows)) independently with probability `p`, `0 < p < 1`,
    /// by the geometric skipping [`Lattice::redraw_fraction`](crate::Lattice::redraw_fraction)
    /// documents: for each redrawn index, in index order, one exponential variate for
    /// the gap, then one new value (a `q` by one [`sample`](Distribution::sample) call,
    /// a wall number from one 64-bit output).
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the law produces a value outside `[0, 1]`; the numbers
    /// redrawn before it stay redrawn.
    fn redraw_fraction<R: Rng + ?Sized>(
        &self,
        p: f64,
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
        rng: &mut R,
    ) -> Result<()> {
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

    fn fill<R: Rng + ?Sized>(&self, out: &mut [f64], rng: &mut R) -> Result<()> {
        (**self).fill(out, rng)
    }

    fn draw_rows<R: Rng + ?Sized>(
        &self,
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
        rng: &mut R,
    ) -> (usize, Result<()>) {
        (**self).draw_rows(q, stride, width, walls, rng)
    }

    fn redraw_fraction<R: Rng + ?Sized>(
        &self,
        p: f64,
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
        rng: &mut R,
    ) -> Result<()> {
        (**self).redraw_fraction(p, q, stride, width, walls, rng)
    }
}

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

/// The bulk fill: two coefficients per 64-bit output and many rows per call of the
/// generator (its `# Stream`); the fraction-p redraw reads the generator's outputs 32
/// at a time. Neither can fail (every value is in `(0, 1)`).
impl QLaw for UniformQ {
    const CHEAP: bool = true;

    fn draw_rows<R: Rng + ?Sized>(
        &self,
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
        rng: &mut R,
    ) -> (usize, Result<()>) {
        Self::fill_rows(q, stride, width, walls, rng);
        (walls.len(), Ok(()))
    }

    fn redraw_fraction<R: Rng + ?Sized>(
        &self,
        p: f64,
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
        rng: &mut R,
    ) -> Result<()> {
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

/// `open01` of the two little-endian outputs in `b` (16 bytes).
fn wall_pair(b: &[u8]) -> [f64; 2] {
    let word = |k: usize| {
        let w: [u8; 8] = b[8 * k..8 * k + 8].try_into().expect("8 bytes");
        open01(u64::from_le_bytes(w))
    };
    [word(0), word(1)]
}

/// The conversion of 32-bit words to coefficients, one copy per instruction set, chosen
/// by the path [`crate::simd`] detected.
///
/// The plain-Rust `body` is the definition: an integer `or`, then an exact subtraction
/// and an exact multiplication. The AVX2 copy is the same body compiled with AVX2; the
/// AVX-512 and NEON copies convert the words with vector instructions and compute
/// `m 2^-32 + 2^-33`, whose exact value is a double, so every rounding changes nothing:
/// every copy gives the same bits (tested on every path the CPU has).
pub(crate) mod simd {
    use crate::simd::Simd;

    /// `out[i] = open01_u32(words[i])` (little-endian words) for every `i < out.len()`.
    #[inline(always)]
    fn body(words: &[[u8; 4]], out: &mut [f64]) {
        assert!(words.len() >= out.len(), "a word per coefficient");
        for (q, word) in out.iter_mut().zip(words) {
            // `open01_u32(m)` without a u32 -> f64 instruction: `2^52 + m` by its bits,
            // minus `2^52 - 1/2`, then times `2^-32`, both exact.
            let m = u32::from_le_bytes(*word);
            let big = f64::from_bits(0x4330_0000_0000_0000 | u64::from(m));
            *q = (big - (4_503_599_627_370_496.0 - 0.5)) * (1.0 / 4_294_967_296.0);
        }
    }

    /// The plain-Rust copy.
    fn scalar_words(words: &[[u8; 4]], out: &mut [f64]) {
        body(words, out);
    }

    /// AVX2: the body, compiled with AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(crate) fn avx2_words(words: &[[u8; 4]], out: &mut [f64]) {
        body(words, out);
    }

    /// AVX-512: eight words at a time by `vcvtudq2pd` and one fused multiply-add,
    /// `m 2^-32 + 2^-33`, whose exact value is a double, so the one rounding changes
    /// nothing. The last one to seven words take one masked load and store.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
    #[inline]
    pub(crate) fn avx512_words(words: &[[u8; 4]], out: &mut [f64]) {
        use crate::simd::x86::{load_words_tail, load_words8, store_pd_tail, store_pd8};
        use core::arch::x86_64::{_mm512_cvtepu32_pd, _mm512_fmadd_pd, _mm512_set1_pd};
        assert!(words.len() >= out.len(), "a word per coefficient");
        let scale = _mm512_set1_pd(1.0 / 4_294_967_296.0);
        let half = _mm512_set1_pd(0.5 / 4_294_967_296.0);
        let (outs, out_tail) = out.as_chunks_mut::<8>();
        let (ins, _) = words.as_chunks::<8>();
        for (o, w) in outs.iter_mut().zip(ins) {
            let q = _mm512_fmadd_pd(_mm512_cvtepu32_pd(load_words8(w)), scale, half);
            store_pd8(o, q);
        }
        if !out_tail.is_empty() {
            let done = 8 * outs.len();
            let w = &words[done..done + out_tail.len()];
            let q = _mm512_fmadd_pd(_mm512_cvtepu32_pd(load_words_tail(w)), scale, half);
            store_pd_tail(out_tail, q);
        }
    }

    /// NEON: four words at a time, widened to 64 bits, converted exactly, then
    /// `m 2^-32 + 2^-33` by an exact multiplication and an exact addition; the last
    /// one to three words by the body.
    #[cfg(target_arch = "aarch64")]
    #[target_feature(enable = "neon")]
    pub(crate) fn neon_words(words: &[[u8; 4]], out: &mut [f64]) {
        use crate::simd::aarch64::{load_words4, store_pd2};
        use core::arch::aarch64::{
            vaddq_f64, vcvtq_f64_u64, vdupq_n_f64, vget_low_u32, vmovl_high_u32, vmovl_u32,
            vmulq_f64,
        };
        assert!(words.len() >= out.len(), "a word per coefficient");
        let scale = vdupq_n_f64(1.0 / 4_294_967_296.0);
        let half = vdupq_n_f64(0.5 / 4_294_967_296.0);
        let (outs, out_tail) = out.as_chunks_mut::<4>();
        let (ins, _) = words.as_chunks::<4>();
        for (o, w) in outs.iter_mut().zip(ins) {
            let m = load_words4(w);
            let lo = vcvtq_f64_u64(vmovl_u32(vget_low_u32(m)));
            let hi = vcvtq_f64_u64(vmovl_high_u32(m));
            let (o_lo, o_hi) = o.as_chunks_mut::<2>().0.split_at_mut(1);
            store_pd2(&mut o_lo[0], vaddq_f64(vmulq_f64(lo, scale), half));
            store_pd2(&mut o_hi[0], vaddq_f64(vmulq_f64(hi, scale), half));
        }
        let done = 4 * outs.len();
        body(&words[done..], out_tail);
    }

    /// The rows of one group drawn by `UniformQ::fill_rows` from `bytes`: row `r`'s
    /// coefficients `q[r * stride..r * stride + width]` from its `4 width` bytes (in
    /// pieces of eight), its wall numbers from the 16 bytes after its `8 ceil(width /
    /// 2)`.
    #[inline(always)]
    fn rows_body(
        bytes: &[u8],
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
        convert: impl Fn(&[[u8; 4]], &mut [f64]),
    ) {
        let q_bytes = 8 * width.div_ceil(2);
        for ((row, wall), b) in q
            .chunks_exact_mut(stride)
            .zip(walls)
            .zip(bytes.chunks_exact(q_bytes + 16))
        {
            convert(b.as_chunks::<4>().0, &mut row[..width]);
            *wall = super::wall_pair(&b[q_bytes..]);
        }
    }

    fn scalar_rows(b: &[u8], q: &mut [f64], stride: usize, width: usize, w: &mut [[f64; 2]]) {
        rows_body(b, q, stride, width, w, body);
    }

    /// AVX2: the rows' body, compiled with AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(crate) fn avx2_rows(
        b: &[u8],
        q: &mut [f64],
        stride: usize,
        width: usize,
        w: &mut [[f64; 2]],
    ) {
        rows_body(b, q, stride, width, w, body);
    }

    /// AVX-512: the rows' body around [`avx512_words`], all compiled with AVX-512.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
    pub(crate) fn avx512_rows(
        b: &[u8],
        q: &mut [f64],
        stride: usize,
        width: usize,
        w: &mut [[f64; 2]],
    ) {
        rows_body(b, q, stride, width, w, |words, out| {
            avx512_words(words, out)
        });
    }

    /// NEON: the rows' body around [`neon_words`].
    #[cfg(target_arch = "aarch64")]
    #[target_feature(enable = "neon")]
    pub(crate) fn neon_rows(
        b: &[u8],
        q: &mut [f64],
        stride: usize,
        width: usize,
        w: &mut [[f64; 2]],
    ) {
        rows_body(b, q, stride, width, w, |words, out| neon_words(words, out));
    }

    /// [`open01_words`] over a group of rows and their wall numbers, on one path for
    /// the group.
    #[inline]
    pub(super) fn open01_rows(
        bytes: &[u8],
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
    ) {
        match Simd::detected() {
            Simd::Scalar => scalar_rows(bytes, q, stride, width, walls),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2(t) => t.open01_rows(bytes, q, stride, width, walls),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512(t) => t.open01_rows(bytes, q, stride, width, walls),
            #[cfg(target_arch = "aarch64")]
            Simd::Neon(t) => t.open01_rows(bytes, q, stride, width, walls),
        }
    }

    /// `out[i] = open01_u32(words[i])` on `simd`.
    #[inline]
    fn words_on(simd: Simd, words: &[[u8; 4]], out: &mut [f64]) {
        match simd {
            Simd::Scalar => scalar_words(words, out),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2(t) => t.open01_words(words, out),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512(t) => t.open01_words(words, out),
            #[cfg(target_arch = "aarch64")]
            Simd::Neon(t) => t.open01_words(words, out),
        }
    }

    /// `out[i] = open01_u32(words[i])` on the detected path.
    #[inline]
    pub(super) fn open01_words(words: &[[u8; 4]], out: &mut [f64]) {
        words_on(Simd::detected(), words, out);
    }

    #[cfg(test)]
    mod tests {
        use crate::simd::{Kernel, Simd};

        /// Every path gives the definition's bits, and writes nothing past the slice.
        #[test]
        fn every_copy_gives_the_same_bits() {
            let words: Vec<[u8; 4]> = (0..1000u32)
                .map(|k| {
                    k.wrapping_mul(0x9E37_79B9)
                        .rotate_left(k % 32)
                        .to_le_bytes()
                })
                .chain([[0; 4], [255; 4], [0, 0, 0, 128], [255, 255, 255, 127]])
                .collect();
            for len in [0, 1, 3, 4, 5, 7, 8, 9, 61, 64, 1004] {
                let mut want = vec![0.0; len];
                super::scalar_words(&words, &mut want);
                for (k, w) in want.iter().enumerate() {
                    assert_eq!(*w, super::super::open01_u32(u32::from_le_bytes(words[k])));
                }
                for kernel in Kernel::available() {
                    let simd = Simd::new(kernel).expect("available");
                    let mut padded = vec![-1.0; len + 8];
                    super::words_on(simd, &words[..len], &mut padded[..len]);
                    assert_eq!(padded[..len], want[..], "{kernel}, length {len}");
                    assert!(padded[len..].iter().all(|&v| v == -1.0), "{kernel}, {len}");
                }
            }
        }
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
    /// `open01` of the next two outputs, row after row, for narrow rows (several rows per
    /// call of the generator) and wide ones (several calls per row).
    #[test]
    fn fill_rows_uses_both_halves_of_each_output() {
        use rand::SeedableRng;
        for width in [
            1usize, 2, 3, 61, 127, 128, 129, 2047, 2048, 2049, 4001, 9001,
        ] {
            let stride = width.div_ceil(8) * 8;
            for rows in [1usize, 2, 5, 40] {
                let mut a = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(width as u64);
                let mut b = a.clone();
                let mut q = vec![-1.0; rows * stride];
                let mut walls = vec![[-1.0; 2]; rows];
                UniformQ::fill_rows(&mut q, stride, width, &mut walls, &mut a);
                for r in 0..rows {
                    let mut expect = Vec::new();
                    while expect.len() < width {
                        let x = b.next_u64();
                        expect.push(open01_u32(x as u32));
                        expect.push(open01_u32((x >> 32) as u32));
                    }
                    expect.truncate(width);
                    let row = &q[r * stride..r * stride + width];
                    assert_eq!(row, &expect[..], "width {width}, row {r}");
                    assert!(
                        q[r * stride + width..(r + 1) * stride]
                            .iter()
                            .all(|&v| v == -1.0)
                    );
                    let pair = [open01(b.next_u64()), open01(b.next_u64())];
                    assert_eq!(walls[r], pair, "width {width}, row {r}");
                }
                // Both generators used the same number of outputs.
                assert_eq!(a.next_u64(), b.next_u64(), "width {width}, {rows} rows");
            }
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

    use crate::lattice::{Lattice, Side};
    use crate::params::Params;
    use crate::process::StickSlipProcess;
    use crate::wall::AnchoringWall;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;
    use std::cell::Cell;

    fn small() -> Params {
        Params::builder()
            .with_half_width(3)
            .with_height(5)
            .build()
            .expect("valid")
    }

    /// The default methods draw the documented stream (the generic path before the
    /// trait): per row, one `sample` per coefficient from left to right, then the two
    /// wall numbers from one output each; the fraction-p redraw one gap, then one value.
    #[test]
    fn the_defaults_draw_one_sample_per_coefficient_in_stream_order() {
        let params = small();
        let law = Beta::new(2.0, 3.0).expect("valid shapes");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut lattice = Lattice::new(&params, law, &mut rng).expect("in [0, 1]");
        let mut want = Xoshiro256PlusPlus::seed_from_u64(11);
        let l = params.half_width() as isize;
        for n in 0..params.rows() {
            for i in -l..=l {
                assert_eq!(lattice.q(i, n), Some(law.sample(&mut want)), "q({i}, {n})");
            }
            for side in [Side::Left, Side::Right] {
                let a = open01(want.next_u64());
                assert_eq!(lattice.wall_number(side, n), Some(a), "{side:?} {n}");
            }
        }
        assert_eq!(rng.next_u64(), want.next_u64(), "nothing else drawn");

        let before = lattice.clone();
        lattice.redraw_fraction(0.3, &mut rng).expect("in [0, 1]");
        let w = params.width();
        let mut skip = Skip::new(0.3, w + 2, params.rows());
        let mut expected = before.clone();
        let mut changed = 0;
        while let Some((n, k)) = skip.next(Exp1.sample(&mut want)) {
            changed += 1;
            if k < w {
                let q = law.sample(&mut want);
                expected.set_q(k as isize - l, n, q).expect("in [0, 1]");
            } else {
                let side = [Side::Left, Side::Right][k - w];
                let a = open01(want.next_u64());
                expected.set_wall_number(side, n, a).expect("in [0, 1]");
            }
        }
        assert!(changed > 5, "the redraw changed {changed} numbers");
        assert_eq!(lattice.to_parts(), expected.to_parts());
        assert_ne!(lattice.to_parts(), before.to_parts());
        assert_eq!(rng.next_u64(), want.next_u64(), "nothing else drawn");
    }

    /// A borrowed law draws as the law itself, the bulk fill of `UniformQ` included.
    #[test]
    fn a_borrowed_law_draws_as_the_law() {
        let params = small();
        fn both<L: QLaw + Clone>(params: &Params, law: L) {
            let mut a = Xoshiro256PlusPlus::seed_from_u64(5);
            let mut b = a.clone();
            let mut owned = Lattice::new(params, law.clone(), &mut a).expect("in [0, 1]");
            let mut borrowed = Lattice::new(params, &law, &mut b).expect("in [0, 1]");
            owned.redraw_fraction(0.4, &mut a).expect("in [0, 1]");
            borrowed.redraw_fraction(0.4, &mut b).expect("in [0, 1]");
            assert_eq!(owned.to_parts(), borrowed.to_parts());
            assert_eq!(a.next_u64(), b.next_u64());
        }
        both(&params, UniformQ);
        both(&params, Beta::new(0.5, 0.5).expect("valid shapes"));
        both(
            &params,
            AnyLaw(Triangular::new(0.0, 1.0, 0.2).expect("valid")),
        );
    }

    /// A law that is 0.5, except for the sample numbered `bad` (counted from 0), which
    /// is 2; it borrows its counters, so it is not `'static`.
    struct Failing<'a> {
        count: &'a Cell<usize>,
        bad: &'a Cell<usize>,
    }

    impl Distribution<f64> for Failing<'_> {
        fn sample<R: Rng + ?Sized>(&self, _rng: &mut R) -> f64 {
            let c = self.count.get();
            self.count.set(c + 1);
            if c == self.bad.get() { 2.0 } else { 0.5 }
        }
    }

    impl QLaw for Failing<'_> {}

    /// A law that borrows its data runs through the lattice and the process, and a
    /// value outside [0, 1] stops the draw with the rows before it drawn.
    #[test]
    fn a_borrowed_law_runs_and_a_bad_value_keeps_the_rows_before() {
        let params = small();
        let (count, bad) = (Cell::new(0), Cell::new(usize::MAX));
        let law = Failing {
            count: &count,
            bad: &bad,
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let mut lattice = Lattice::new(&params, law, &mut rng).expect("in [0, 1]");
        assert_eq!(count.get(), params.grains());
        // The first coefficient of row 2 fails.
        bad.set(count.get() + 2 * params.width());
        let err = lattice
            .redraw_all(&mut rng)
            .expect_err("2 is outside [0, 1]");
        assert_eq!(err, Error::Coefficient { value: 2.0 });
        assert_eq!(lattice.drawn_rows(), 2);
        assert_eq!(lattice.q(0, 1), Some(0.5));
        assert_eq!(lattice.q(0, 2), None);

        let law = Failing {
            count: &count,
            bad: &bad,
        };
        bad.set(usize::MAX);
        let rng = crate::process::DefaultRng::seed_from_u64(1);
        let mut process =
            StickSlipProcess::with_rules(params, law, AnchoringWall, rng).expect("valid");
        process.run_steps(50, &mut ()).expect("in [0, 1]");
        assert!(count.get() > params.grains());
    }
}
