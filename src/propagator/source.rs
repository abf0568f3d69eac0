//! Where a pass gets each row's numbers: a drawn lattice, or one drawn as the pass
//! reaches each row.

use rand::Rng;

use super::sparse;
use crate::coefficients::QLaw;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::lattice::{Lattice, SparseLattice};

/// Where a pass gets each row's numbers: a drawn lattice, or a lattice whose rows are
/// drawn as the pass reaches them.
pub trait RowSource {
    /// Whether the pass finishes grain by grain once few grains carry load
    /// ([`sparse::finish`]): a source whose numbers are drawn when read.
    const SPARSE: bool = false;
    /// The pass goes grain by grain from the first row with fewer than
    /// `W / SPARSE_SHARE` loaded grains (with [`SPARSE`](Self::SPARSE)).
    const SPARSE_SHARE: usize = sparse::SPARSE_SHARE;
    /// Row `n` of `q` with its padding, and the row's wall numbers.
    fn row(&mut self, n: usize) -> Result<(&[f64], [f64; 2])>;
    /// The rows from `n` on that are drawn already, with no drawing: their `q`, one
    /// padded stride a row, and their wall numbers, one pair a row; none for a source
    /// that draws its numbers when read (the register kernel, which reads these, never
    /// runs on one).
    fn drawn(&self, n: usize) -> (&[f64], &[[f64; 2]]) {
        let _ = n;
        (&[], &[])
    }
    /// Row `n`'s coefficients one grain at a time (for the sparse rows).
    type Grains<'a>: sparse::Grains
    where
        Self: 'a;
    /// Row `n`'s coefficients one grain at a time.
    fn grains(&mut self, n: usize) -> Result<Self::Grains<'_>>;
    /// The wall number of `side` (0 left, 1 right) in row `n`, and the wall grain's `q`.
    fn wall(&mut self, n: usize, side: usize) -> Result<(f64, f64)>;
}

/// The column of the wall grain of `side` (0 left, 1 right) in a row of `width` grains.
#[inline]
pub(super) fn wall_column(width: usize, side: usize) -> usize {
    if side == 0 { 0 } else { width - 1 }
}

/// [`RowSource::wall`] of a drawn row `(q, walls)`.
#[inline]
pub(super) fn drawn_wall((q, a): (&[f64], [f64; 2]), width: usize, side: usize) -> (f64, f64) {
    (a[side], q[wall_column(width, side)])
}

/// A drawn row's coefficients, one grain at a time.
#[derive(Debug)]
pub struct DrawnGrains<'a>(pub(super) &'a [f64]);

impl sparse::Grains for DrawnGrains<'_> {
    #[inline]
    fn q(&mut self, j: usize) -> Result<f64> {
        Ok(self.0[j])
    }
}

/// The grain-by-grain and wall parts of [`RowSource`] for a source whose rows are drawn
/// when asked for: both read [`row`](RowSource::row). `$width` is the row width of the
/// source.
macro_rules! drawn_grains_and_walls {
    ($width:expr) => {
        type Grains<'b>
            = DrawnGrains<'b>
        where
            Self: 'b;

        fn grains(&mut self, n: usize) -> Result<DrawnGrains<'_>> {
            Ok(DrawnGrains(self.row(n)?.0))
        }

        fn wall(&mut self, n: usize, side: usize) -> Result<(f64, f64)> {
            let width = ($width)(&*self);
            Ok(drawn_wall(self.row(n)?, width, side))
        }
    };
}

/// Rows of a lattice as they are; a row not drawn yet is an error.
#[derive(Debug)]
pub struct AsDrawn<'a, D>(pub(super) &'a Lattice<D>);

impl<D> RowSource for AsDrawn<'_, D> {
    #[inline]
    #[allow(
        clippy::unnecessary_lazy_evaluations,
        reason = "the error value is built only on failure: no work on the hot path"
    )]
    fn row(&mut self, n: usize) -> Result<(&[f64], [f64; 2])> {
        let drawn = self.0.drawn_rows();
        self.0
            .padded_row(n)
            .ok_or_else(|| Error::RowNotDrawn { row: n, drawn })
    }

    #[inline]
    fn drawn(&self, n: usize) -> (&[f64], &[[f64; 2]]) {
        self.0.drawn_from(n)
    }

    drawn_grains_and_walls!(|s: &Self| s.0.width());
}

/// Rows drawn at once by lazy drawing when propagation reaches a row not drawn yet.
pub(super) const LAZY_ROWS: usize = 8;

/// Rows of a lattice, drawn from `rng` when first reached (lazy drawing), in blocks of
/// [`LAZY_ROWS`].
#[derive(Debug)]
pub struct DrawingRows<'a, D, R: ?Sized> {
    pub(super) lattice: &'a mut Lattice<D>,
    pub(super) rng: &'a mut R,
}

impl<D: QLaw, R: Rng + ?Sized> DrawingRows<'_, D, R> {
    /// Draws rows up to `n + LAZY_ROWS` (out of line: the register kernel's row loop
    /// keeps its registers when the row is drawn already).
    #[cold]
    #[inline(never)]
    pub(super) fn draw_from(&mut self, n: usize) -> Result<()> {
        self.lattice.draw_rows(n + LAZY_ROWS, self.rng)
    }
}

impl<D: QLaw, R: Rng + ?Sized> RowSource for DrawingRows<'_, D, R> {
    #[inline]
    fn row(&mut self, n: usize) -> Result<(&[f64], [f64; 2])> {
        if n >= self.lattice.drawn_rows() {
            // Rows are drawn `LAZY_ROWS` at a time: a number drawn early that nobody
            // reads is as fresh as one drawn later, and one call of the generator per
            // block of rows costs less than one per row.
            self.draw_from(n)?;
        }
        // Drawn just above; `padded_row` only fails for n > H, which a pass never asks.
        self.lattice.padded_row(n).ok_or_else(|| Error::RowOutside {
            row: n,
            height: self.lattice.height(),
        })
    }

    #[inline]
    fn drawn(&self, n: usize) -> (&[f64], &[[f64; 2]]) {
        self.lattice.drawn_from(n)
    }

    drawn_grains_and_walls!(|s: &Self| s.lattice.width());
}

/// The configurations a propagator runs on, and the row source of each (the sealed side
/// of [`Configuration`](super::Configuration)).
pub trait Sealed {
    /// Where the pass gets the rows.
    type Source: RowSource;
    /// The lattice's geometry, and the source.
    fn into_source(self) -> (Geometry, Self::Source);
}

impl<'a, D> Sealed for &'a Lattice<D> {
    type Source = AsDrawn<'a, D>;
    fn into_source(self) -> (Geometry, Self::Source) {
        (self.geometry(), AsDrawn(self))
    }
}

impl<'a, D> Sealed for &'a mut Lattice<D> {
    type Source = AsDrawn<'a, D>;
    fn into_source(self) -> (Geometry, Self::Source) {
        (&*self).into_source()
    }
}

impl<'a, D: QLaw, R: Rng + ?Sized> Sealed for (&'a mut Lattice<D>, &'a mut R) {
    type Source = DrawingRows<'a, D, R>;
    fn into_source(self) -> (Geometry, Self::Source) {
        let (lattice, rng) = self;
        (lattice.geometry(), DrawingRows { lattice, rng })
    }
}

impl<'a, D: QLaw, R: Rng + ?Sized> Sealed for (&'a mut SparseLattice<D>, &'a mut R) {
    type Source = sparse::SparseRows<'a, D, R>;
    fn into_source(self) -> (Geometry, Self::Source) {
        let (lattice, rng) = self;
        (
            lattice.lattice().geometry(),
            sparse::SparseRows { lattice, rng },
        )
    }
}
