//! The lattice: geometry plus one configuration of random numbers.

use rand::Rng;

use crate::coefficients::{QLaw, Rows, UniformQ};
use crate::error::{Error, Result};
use crate::params::Params;
use crate::simd::aligned::AlignedF64;

mod sparse;

pub use crate::geometry::Side;
use crate::geometry::{Geometry, padded};

pub(crate) use sparse::SparseGrains;
pub use sparse::SparseLattice;
#[cfg(feature = "serde")]
pub(crate) use sparse::{Known, KnownRef};

/// How a full redraw (a slip) is carried out.
///
/// Both give every number a fresh, independent value from its law, and the process
/// observes the same law either way; they differ in cost and in the random stream a
/// seed gives (see [`Lattice`]'s `# Lazy drawing` for why lazy drawing is exact in
/// distribution).
///
/// # Notes
///
/// Eager is the default because it measured faster where the crate is used most: at
/// the paper's critical point (L = 30, b = 1, R_c = 0.5, p = 0.01, alpha = 0.838) about
/// 84% of fresh configurations transmit, so their load reaches the top row and lazy
/// drawing saves almost no numbers, while drawing eight rows at a time between propagation
/// steps costs more than drawing all rows in one call (2.6 against 3.3 us per step in
/// BENCHMARKS.md). Lazy drawing pays where loads die out low in the lattice, and for
/// every law whose draws are dear ([`QLaw::CHEAP`] false, a Beta law say), where it is
/// the default of a chain ([`Drawing::for_law`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Drawing {
    /// The default: draw all `N` numbers at once ([`Lattice::redraw_all`]).
    #[default]
    Eager,
    /// Mark every row as not drawn ([`Lattice::redraw_all_lazy`]) and draw a row when
    /// propagation first reaches it. A configuration whose load dies out low in the
    /// lattice never pays for its upper rows.
    Lazy,
}

impl Drawing {
    /// The default drawing of a chain whose q law is `D`: [`Eager`](Self::Eager) for a
    /// law drawn in bulk ([`QLaw::CHEAP`], the default law's case), [`Lazy`](Self::Lazy)
    /// for the others, so that a slip pays only for the rows the load reaches.
    #[must_use]
    pub const fn for_law<D: QLaw>() -> Self {
        if D::CHEAP {
            Drawing::Eager
        } else {
            Drawing::Lazy
        }
    }
}

/// The lattice geometry and one configuration of its random numbers.
///
/// # Model
///
/// Columns `i = -L ..= L`, rows `n = 0 ..= H`; every site is a grain, and the grains at
/// `i = +-L` (every row, top and bottom included) are wall grains. The configuration is
/// one coefficient `q(i, n)` per grain, drawn from the q law `D` (uniform on (0, 1) by
/// default), and one wall number `a(side, n)`, uniform on (0, 1), per wall grain:
/// `N = (2L + 1)(H + 1) + 2(H + 1)` numbers in all ([docs/MODEL.md sections 1 and 2](crate::model)).
///
/// The numbers are indexed in a fixed order, which fixes the random stream: row by row
/// from `n = 0` to `H`, and within row `n` the `q` from `i = -L` to `+L`, then
/// `a(left, n)`, then `a(right, n)` (`W + 2` numbers per row).
///
/// # Lazy drawing
///
/// [`redraw_all_lazy`](Self::redraw_all_lazy) redraws every number *in distribution*
/// without touching the generator: it marks every row as not drawn yet, and a row is
/// drawn (its `W + 2` numbers, in the order above) only when propagation reaches it (the
/// propagator draws it with the rows above it up to a block of eight)
/// ([`draw_rows`](Self::draw_rows), called by
/// [`Propagator::transmits`](crate::Propagator::transmits) of `(&mut lattice, &mut rng)`). Rows not
/// drawn yet always form a top block `n >= drawn_rows()`, since propagation reaches rows
/// in order.
///
/// This is exact in distribution. The numbers of a row not drawn yet have been read by
/// nobody, so drawing them later, from the same law and independently of everything
/// else, gives them the same joint law with everything observed so far as drawing them
/// at once. A fraction-p redraw ([`redraw_fraction`](Self::redraw_fraction)) then only
/// needs to act on the rows already drawn: a fresh independent number that is replaced,
/// with probability `p`, by another fresh independent number is still a fresh
/// independent number. Only the random stream differs (the same seed gives other
/// numbers than eager drawing), not the law of anything the process observes.
///
/// # The q law
///
/// Any [`QLaw`]: the rows are drawn by the law's [`QLaw::draw_rows`] and
/// [`QLaw::redraw_fraction`]. The default law [`UniformQ`] draws its rows two
/// coefficients per 64-bit output (see its `# Stream`); every other law draws one value
/// after another through [`Distribution::sample`](rand_distr::Distribution::sample), in the order above.
///
/// While rows are not drawn yet, [`q`](Self::q) and [`wall_number`](Self::wall_number)
/// return `None` for them and the setters refuse them.
///
/// # Example
///
/// ```
/// use arching::{Lattice, Params, Side};
/// use rand::SeedableRng;
///
/// let params = Params::builder().with_half_width(5).with_height(8).build()?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
/// let mut lattice = Lattice::uniform(&params, &mut rng)?;
/// assert_eq!(lattice.random_numbers(), 11 * 9 + 2 * 9);
/// let q = lattice.q(-5, 0).unwrap();
/// assert!(q > 0.0 && q < 1.0);
/// lattice.redraw_fraction(0.1, &mut rng)?; // each number with probability 0.1
/// assert!(lattice.wall_number(Side::Right, 8).is_some());
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// Every draw checks the q law's values: one outside `[0, 1]` gives
/// [`Error::Coefficient`] and leaves the lattice holding the numbers drawn so far.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "serde_repr::LatticeRepr<D>",
        bound(
            serialize = "D: serde::Serialize",
            deserialize = "D: serde::Deserialize<'de> + rand_distr::Distribution<f64>"
        )
    )
)]
pub struct Lattice<D = UniformQ> {
    half_width: usize,
    height: usize,
    law: D,
    /// Row stride of `q`: `W` rounded up to a multiple of [`LANES`](crate::geometry::LANES).
    stride: usize,
    /// `q(i, n)` at `n * stride + (i + L)`; the padding `W..stride` of each row holds
    /// 0.5 and is never drawn. Its start is 64-byte aligned, so every row starts on a
    /// cache line.
    q: AlignedF64,
    /// `a(side, n)` at `[n][side]`.
    walls: Vec<[f64; 2]>,
    /// Rows `0..drawn` hold drawn numbers; rows `drawn..=H` are to be drawn when
    /// propagation reaches them (lazy drawing).
    drawn: usize,
}

/// Checks a given configuration, `q` in rows of `stride` values of which the first
/// `2 half_width + 1` are grains: every `q` in `[0, 1]` ([`Error::GrainCoefficient`],
/// naming the grain) and every wall number in `[0, 1]` ([`Error::WallNumber`]).
fn check_numbers(half_width: usize, stride: usize, q: &[f64], walls: &[[f64; 2]]) -> Result<()> {
    let geometry = Geometry::new(half_width, 0);
    let w = geometry.width();
    for (n, row) in q.chunks(stride).enumerate() {
        for (j, &v) in row[..w.min(row.len())].iter().enumerate() {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::GrainCoefficient {
                    i: geometry.column_i(j),
                    n,
                    value: v,
                });
            }
        }
    }
    for (row, pair) in walls.iter().enumerate() {
        for (side, &value) in [Side::Left, Side::Right].into_iter().zip(pair) {
            if !(0.0..=1.0).contains(&value) {
                return Err(Error::WallNumber { side, row, value });
            }
        }
    }
    Ok(())
}

/// Copies rows of width `w` into rows of stride `stride`, padding with 0.5.
fn pad_rows(q: &[f64], w: usize, stride: usize) -> Vec<f64> {
    let mut out = vec![0.5; q.len() / w * stride];
    for (dst, src) in out.chunks_exact_mut(stride).zip(q.chunks_exact(w)) {
        dst[..w].copy_from_slice(src);
    }
    out
}

impl Lattice<UniformQ> {
    /// A lattice with the paper's uniform q law and a fresh configuration.
    ///
    /// # Errors
    ///
    /// None in practice (the uniform law stays in (0, 1)); the `Result` is the one of
    /// [`Lattice::new`].
    pub fn uniform<R: Rng + ?Sized>(params: &Params, rng: &mut R) -> Result<Self> {
        Self::new(params, UniformQ, rng)
    }
}

impl<D: QLaw> Lattice<D> {
    /// A lattice of the geometry of `params` whose `q` follow `law`, with a fresh
    /// configuration drawn from `rng`.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if `law` produces a value outside `[0, 1]`.
    pub fn new<R: Rng + ?Sized>(params: &Params, law: D, rng: &mut R) -> Result<Self> {
        let stride = padded(params.width());
        let mut lattice = Self {
            half_width: params.half_width(),
            height: params.height(),
            law,
            stride,
            q: AlignedF64::filled(stride * params.rows(), 0.5),
            walls: vec![[0.5; 2]; params.rows()],
            drawn: 0,
        };
        lattice.redraw_all(rng)?;
        Ok(lattice)
    }

    /// A lattice with a given configuration: `q` row by row (`n * W + (i + L)`) and the
    /// wall numbers `[a(left, n), a(right, n)]` row by row. For tests, pictures and
    /// hand-made configurations.
    ///
    /// # Errors
    ///
    /// [`Error::PartsLength`] if the lengths do not match the geometry of `params`;
    /// [`Error::GrainCoefficient`] for a `q` outside `[0, 1]`; [`Error::WallNumber`] for
    /// a wall number outside `[0, 1]`.
    pub fn from_parts(params: &Params, law: D, q: Vec<f64>, walls: Vec<[f64; 2]>) -> Result<Self> {
        if q.len() != params.grains() {
            return Err(Error::PartsLength {
                what: "q coefficients, (2L + 1)(H + 1)",
                len: q.len(),
                expected: params.grains(),
            });
        }
        if walls.len() != params.rows() {
            return Err(Error::PartsLength {
                what: "wall-number pairs, H + 1",
                len: walls.len(),
                expected: params.rows(),
            });
        }
        check_numbers(params.half_width(), params.width(), &q, &walls)?;
        let stride = padded(params.width());
        Ok(Self {
            half_width: params.half_width(),
            height: params.height(),
            law,
            stride,
            q: AlignedF64::from_slice(&pad_rows(&q, params.width(), stride)),
            drawn: walls.len(),
            walls,
        })
    }

    /// Redraws all `N` numbers (what a slip does).
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the q law produces a value outside `[0, 1]`.
    pub fn redraw_all<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<()> {
        self.drawn = 0;
        self.draw_rows(self.rows(), rng)
    }

    /// Redraws all `N` numbers, eagerly or lazily as `drawing` says.
    ///
    /// # Errors
    ///
    /// As [`redraw_all`](Self::redraw_all) (never for [`Drawing::Lazy`]).
    pub fn redraw_all_with<R: Rng + ?Sized>(
        &mut self,
        drawing: Drawing,
        rng: &mut R,
    ) -> Result<()> {
        match drawing {
            Drawing::Eager => self.redraw_all(rng),
            Drawing::Lazy => {
                self.redraw_all_lazy();
                Ok(())
            }
        }
    }

    /// Redraws all `N` numbers *in distribution*, lazily: marks every row as not drawn
    /// yet, in `O(1)` and without using the generator. Each row is drawn when
    /// propagation reaches it (see the type's `# Lazy drawing`).
    pub fn redraw_all_lazy(&mut self) {
        self.drawn = 0;
    }

    /// Draws the rows not drawn yet below row `rows` (rows `drawn_rows()..rows`), each
    /// row's numbers in the stream order of the type's docs. Rows already drawn are
    /// left alone; `rows` is capped at `H + 1`.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the q law produces a value outside `[0, 1]`; the rows
    /// finished before it stay drawn.
    pub fn draw_rows<R: Rng + ?Sized>(&mut self, rows: usize, rng: &mut R) -> Result<()> {
        let rows = rows.min(self.walls.len());
        if self.drawn >= rows {
            return Ok(());
        }
        let from = self.drawn;
        let (law, range) = self.law_and_rows(from..rows);
        let (done, result) = law.draw_rows(range, rng);
        self.drawn = from + done;
        result
    }

    /// Redraws each of the `N` numbers independently with probability `p` (what a stick
    /// does), in expected `O(p N)` time.
    ///
    /// # Model
    ///
    /// The indices redrawn are found by geometric skipping: the gap `G` to the next
    /// redrawn number has `P(G >= g) = (1 - p)^g`, and is drawn as `floor(E / lambda)`
    /// with `E` exponential and `lambda = -ln(1 - p)`, which has exactly that law. `E`
    /// is drawn by the ziggurat method of [`rand_distr::Exp1`] (one 64-bit output in
    /// about 99% of draws, more in the others), which costs a third of `-ln U`. For each
    /// redrawn index one gap and then one new value are drawn, in index order, the value
    /// from one 64-bit output (a `q` of the default law [`UniformQ`] from its top 32
    /// bits). With the default law the outputs are read from the generator 32 at a time,
    /// by one [`Rng::fill_bytes`] call, and those left over when the sweep ends are
    /// discarded. `p = 0` draws nothing; `p = 1` is [`redraw_all`](Self::redraw_all).
    ///
    /// Only the rows already drawn are visited (indices `0..drawn_rows() * (W + 2)`):
    /// the rows not drawn yet are fresh in distribution and stay so (see the type's
    /// `# Lazy drawing`). On a fully drawn lattice this is the plain rule above.
    ///
    /// # Errors
    ///
    /// [`Error::Noise`] if `p` is outside `[0, 1]`; [`Error::Coefficient`] if the q law
    /// produces a value outside `[0, 1]`.
    pub fn redraw_fraction<R: Rng + ?Sized>(&mut self, p: f64, rng: &mut R) -> Result<()> {
        if !(0.0..=1.0).contains(&p) {
            return Err(Error::Noise { value: p });
        }
        if p == 0.0 {
            return Ok(());
        }
        if p == 1.0 {
            return self.redraw_all(rng);
        }
        let (law, rows) = self.law_and_rows(0..self.drawn);
        law.redraw_fraction(p, rows, rng)
    }

    /// The law, and rows `range` of the configuration as the law fills them.
    pub(crate) fn law_and_rows(&mut self, range: core::ops::Range<usize>) -> (&D, Rows<'_>) {
        let (stride, width) = (self.stride, self.width());
        let rows = Rows::new(
            &mut self.q[range.start * stride..range.end * stride],
            stride,
            width,
            &mut self.walls[range],
        );
        (&self.law, rows)
    }

    /// The mirror image: `i -> -i`, `q -> 1 - q`, the two walls swapped ([docs/MODEL.md section 7](crate::model)).
    /// Rows not drawn yet stay not drawn (and will be drawn from the law `D`).
    #[must_use]
    pub fn mirrored(&self) -> Self
    where
        D: Clone,
    {
        let w = self.width();
        let mut q = AlignedF64::filled(self.q.len(), 0.5);
        for (dst, src) in q
            .chunks_exact_mut(self.stride)
            .zip(self.q.chunks_exact(self.stride))
        {
            for (d, &s) in dst[..w].iter_mut().zip(src[..w].iter().rev()) {
                *d = 1.0 - s;
            }
        }
        Self {
            half_width: self.half_width,
            height: self.height,
            law: self.law.clone(),
            stride: self.stride,
            q,
            walls: self.walls.iter().map(|&[l, r]| [r, l]).collect(),
            drawn: self.drawn,
        }
    }
}

impl<D> Lattice<D> {
    crate::geometry::geometry_accessors!();

    /// The number of rows drawn: rows `0..drawn_rows()` hold drawn numbers, the rows
    /// above are drawn when propagation reaches them (see the type's `# Lazy drawing`).
    /// `H + 1` unless [`redraw_all_lazy`](Self::redraw_all_lazy) was called.
    #[must_use]
    pub fn drawn_rows(&self) -> usize {
        self.drawn
    }

    /// Whether every row is drawn.
    #[must_use]
    pub fn is_drawn(&self) -> bool {
        self.drawn == self.walls.len()
    }

    /// The q law.
    #[must_use]
    pub fn law(&self) -> &D {
        &self.law
    }

    /// `q(i, n)`, or `None` outside the lattice or in a row not drawn yet.
    #[must_use]
    pub fn q(&self, i: isize, n: usize) -> Option<f64> {
        let j = self.column(i)?;
        (n < self.drawn).then(|| self.q[n * self.stride + j])
    }

    /// The coefficients of row `n`, from `i = -L` to `+L`, or `None` if `n > H` or row
    /// `n` is not drawn yet (`n >= drawn_rows()`).
    #[must_use]
    pub fn q_row(&self, n: usize) -> Option<&[f64]> {
        (n < self.drawn).then(|| {
            let start = n * self.stride;
            &self.q[start..start + self.width()]
        })
    }

    /// The coefficients row by row, from `n = 0` up to the last drawn row, each row from
    /// `i = -L` to `+L` (`2L + 1` values, no padding), without allocating.
    ///
    /// ```
    /// use arching::{Lattice, Params};
    /// use arching::rand::SeedableRng;
    ///
    /// let params = Params::builder().with_half_width(3).with_height(4).build()?;
    /// let lattice = Lattice::uniform(&params, &mut arching::DefaultRng::seed_from_u64(1))?;
    /// assert_eq!(lattice.q_rows().len(), 5);
    /// assert!(lattice.q_rows().all(|row| row.len() == 7));
    /// # Ok::<(), arching::Error>(())
    /// ```
    pub fn q_rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        let w = self.width();
        self.q
            .chunks_exact(self.stride)
            .take(self.drawn)
            .map(move |row| &row[..w])
    }

    /// The wall numbers of the drawn rows: entry `n` is `[a(left, n), a(right, n)]`.
    #[must_use]
    pub fn wall_numbers(&self) -> &[[f64; 2]] {
        &self.walls[..self.drawn]
    }

    /// The configuration as flat vectors, the inverse of [`from_parts`](Self::from_parts):
    /// the `(2L + 1)(H + 1)` coefficients row by row (`q(i, n)` at index
    /// `n (2L + 1) + (i + L)`) and the `H + 1` wall-number pairs `[left, right]`.
    ///
    /// ```
    /// use arching::{Lattice, Params, UniformQ};
    /// use arching::rand::SeedableRng;
    ///
    /// let params = Params::builder().with_half_width(5).build()?;
    /// let lattice = Lattice::uniform(&params, &mut arching::DefaultRng::seed_from_u64(2))?;
    /// let (q, walls) = lattice.to_parts()?;
    /// assert_eq!(q.len(), params.grains());
    /// assert_eq!(q[params.width() + 5], lattice.q(0, 1).unwrap()); // q(0, 1)
    /// assert_eq!(Lattice::from_parts(&params, UniformQ, q, walls)?, lattice);
    /// # Ok::<(), arching::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if some rows are not drawn yet (lazy drawing): draw them
    /// first with [`draw_rows`](Self::draw_rows).
    pub fn to_parts(&self) -> Result<(Vec<f64>, Vec<[f64; 2]>)> {
        if self.drawn < self.walls.len() {
            return Err(Error::Setting {
                name: "drawn rows of the lattice",
                value: self.drawn as u64,
                allowed: "all H + 1 rows drawn",
            });
        }
        Ok((
            self.q_rows().flatten().copied().collect(),
            self.walls.clone(),
        ))
    }

    /// The wall number `a(side, n)`, or `None` if `n > H` or row `n` is not drawn yet.
    #[must_use]
    pub fn wall_number(&self, side: Side, n: usize) -> Option<f64> {
        (n < self.drawn).then(|| self.walls[n][side.index()])
    }

    /// Sets `q(i, n)`.
    ///
    /// # Errors
    ///
    /// [`Error::GrainOutside`] outside the lattice, [`Error::RowNotDrawn`] in a row not
    /// drawn yet, [`Error::GrainCoefficient`] for a value outside `[0, 1]`.
    pub fn set_q(&mut self, i: isize, n: usize, q: f64) -> Result<()> {
        #[allow(
            clippy::unnecessary_lazy_evaluations,
            reason = "the error value is built only on failure: no work on the hot path"
        )]
        let j = self
            .column(i)
            .filter(|_| n <= self.height)
            .ok_or_else(|| Error::GrainOutside {
                i,
                n,
                half_width: self.half_width,
                height: self.height,
            })?;
        self.check_drawn(n)?;
        if !(0.0..=1.0).contains(&q) {
            return Err(Error::GrainCoefficient { i, n, value: q });
        }
        self.q[n * self.stride + j] = q;
        Ok(())
    }

    /// Sets the wall number `a(side, n)`.
    ///
    /// # Errors
    ///
    /// [`Error::RowOutside`] if `n > H`, [`Error::RowNotDrawn`] in a row not drawn yet,
    /// [`Error::WallNumber`] for a value outside `[0, 1]`.
    pub fn set_wall_number(&mut self, side: Side, n: usize, a: f64) -> Result<()> {
        if n > self.height {
            return Err(Error::RowOutside {
                row: n,
                height: self.height,
            });
        }
        self.check_drawn(n)?;
        if !(0.0..=1.0).contains(&a) {
            return Err(Error::WallNumber {
                side,
                row: n,
                value: a,
            });
        }
        self.walls[n][side.index()] = a;
        Ok(())
    }

    /// [`Error::RowNotDrawn`] unless row `n` is drawn.
    fn check_drawn(&self, n: usize) -> Result<()> {
        if n < self.drawn {
            Ok(())
        } else {
            Err(Error::RowNotDrawn {
                row: n,
                drawn: self.drawn,
            })
        }
    }

    /// The column index `j = i + L` of column `i`, if inside.
    fn column(&self, i: isize) -> Option<usize> {
        self.geometry().column(i)
    }

    /// Row `n` of `q` with its padding (`stride` values), and the row's wall numbers,
    /// or `None` if the row is not drawn.
    #[inline]
    pub(crate) fn padded_row(&self, n: usize) -> Option<(&[f64], [f64; 2])> {
        (n < self.drawn).then(|| {
            let start = n * self.stride;
            (&self.q[start..start + self.stride], self.walls[n])
        })
    }

    /// The drawn rows from `n` on: their `q` with padding, one stride a row, and their
    /// wall numbers (empty from the first row not drawn).
    #[inline]
    pub(crate) fn drawn_from(&self, n: usize) -> (&[f64], &[[f64; 2]]) {
        let n = n.min(self.drawn);
        (
            &self.q[n * self.stride..self.drawn * self.stride],
            &self.walls[n..self.drawn],
        )
    }
}

/// Validated deserialization: a saved lattice is checked like
/// [`Lattice::from_parts`] (geometry within the size cap, padding consistent, every `q`
/// and wall number in `[0, 1]`, at most `H + 1` rows drawn). The lazy-drawing state is
/// kept, so a resumed process draws the same rows from the same generator state.
#[cfg(feature = "serde")]
mod serde_repr {
    use super::{Error, Lattice, Params, Result, padded};
    use rand_distr::Distribution;

    #[derive(serde::Deserialize)]
    pub(super) struct LatticeRepr<D> {
        half_width: usize,
        height: usize,
        law: D,
        stride: usize,
        q: Vec<f64>,
        walls: Vec<[f64; 2]>,
        drawn: usize,
    }

    impl<D: Distribution<f64>> TryFrom<LatticeRepr<D>> for Lattice<D> {
        type Error = Error;
        fn try_from(r: LatticeRepr<D>) -> Result<Self> {
            let params = Params::builder()
                .with_half_width(r.half_width)
                .with_height(r.height)
                .build()?;
            let corrupt = |message: String| Error::corrupt("lattice", message);
            let stride = padded(params.width());
            if r.stride != stride {
                return Err(corrupt(format!(
                    "row stride {} for W = {}: expected {stride}",
                    r.stride,
                    params.width()
                )));
            }
            if r.q.len() != stride * params.rows() {
                return Err(corrupt(format!(
                    "{} q values: expected {} (H + 1 rows of {stride})",
                    r.q.len(),
                    stride * params.rows()
                )));
            }
            if r.walls.len() != params.rows() {
                return Err(corrupt(format!(
                    "{} wall-number pairs: expected H + 1 = {}",
                    r.walls.len(),
                    params.rows()
                )));
            }
            if r.drawn > params.rows() {
                return Err(corrupt(format!(
                    "{} rows drawn: at most H + 1 = {}",
                    r.drawn,
                    params.rows()
                )));
            }
            super::check_numbers(r.half_width, stride, &r.q, &r.walls)?;
            // The padding of every row holds 0.5, as every constructor leaves it.
            let w = params.width();
            if let Some((n, v)) =
                r.q.chunks(stride)
                    .enumerate()
                    .find_map(|(n, row)| row[w..].iter().find(|&&v| v != 0.5).map(|&v| (n, v)))
            {
                return Err(corrupt(format!(
                    "padding of row {n} holds {v}: every constructor leaves 0.5 there"
                )));
            }
            Ok(Lattice {
                half_width: r.half_width,
                height: r.height,
                law: r.law,
                stride: r.stride,
                q: crate::simd::aligned::AlignedF64::from_slice(&r.q),
                walls: r.walls,
                drawn: r.drawn,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn params() -> Params {
        Params::builder()
            .with_half_width(3)
            .with_height(4)
            .build()
            .unwrap()
    }

    #[test]
    fn fraction_zero_changes_nothing_and_one_changes_all() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut l = Lattice::uniform(&params(), &mut rng).unwrap();
        let before = l.clone();
        l.redraw_fraction(0.0, &mut rng).unwrap();
        assert_eq!(l, before);
        l.redraw_fraction(1.0, &mut rng).unwrap();
        for n in 0..l.rows() {
            assert!(
                l.q_row(n)
                    .unwrap()
                    .iter()
                    .zip(before.q_row(n).unwrap())
                    .all(|(a, b)| a != b)
            );
        }
        assert!(l.redraw_fraction(1.5, &mut rng).is_err());
        assert!(l.redraw_fraction(f64::NAN, &mut rng).is_err());
    }

    #[test]
    fn mirror_is_an_involution() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let l = Lattice::uniform(&params(), &mut rng).unwrap();
        let m = l.mirrored();
        assert_eq!(m.q(3, 2).unwrap(), 1.0 - l.q(-3, 2).unwrap());
        assert_eq!(m.wall_number(Side::Left, 1), l.wall_number(Side::Right, 1));
        // 1 - (1 - q) == q for q = (m + 1/2) 2^-53, so mirroring twice is exact.
        assert_eq!(m.mirrored(), l);
    }

    #[test]
    fn accessors_refuse_outside() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut l = Lattice::uniform(&params(), &mut rng).unwrap();
        assert_eq!(l.q(4, 0), None);
        assert_eq!(l.q(-4, 0), None);
        assert_eq!(l.q(0, 5), None);
        assert!(l.set_q(0, 5, 0.5).is_err());
        assert!(l.set_q(0, 0, 1.5).is_err());
        assert!(l.set_wall_number(Side::Left, 9, 0.5).is_err());
        l.set_q(-3, 4, 0.25).unwrap();
        assert_eq!(l.q(-3, 4), Some(0.25));
    }
}
