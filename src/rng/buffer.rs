//! The generator buffers of the redraws: the geometric walk of the fraction-p redraw
//! over a lattice's indices, and a batch of generator outputs read 32 at a time.

use core::convert::Infallible;

use rand::{Rng, TryRng};

/// The walk of the fraction-p redraw over the indices `0..total` (row `n`, place `k`
/// of index `n * per_row + k`): geometric gaps `floor(E / lambda)`, `E` exponential.
pub(crate) struct Skip {
    /// `1 / lambda = -1 / ln(1 - p)`.
    inv_lambda: f64,
    per_row: usize,
    /// `ceil(2^64 / per_row)`: `floor(i / per_row)` is `(i * magic) >> 64` for every
    /// index `i < 2^32` (so that `i * per_row < 2^64`), without a division.
    magic: u64,
    total: usize,
    /// The next index to consider.
    next: usize,
}

impl Skip {
    pub(crate) fn new(p: f64, per_row: usize, rows: usize) -> Self {
        let total = per_row * rows;
        // Lattices hold at most 2^27 grains, so indices stay far below 2^32.
        assert!(
            total < 1 << 32 && per_row >= 2,
            "index range of the fraction-p walk"
        );
        Self {
            inv_lambda: -1.0 / (-p).ln_1p(),
            per_row,
            magic: (u64::MAX / per_row as u64).wrapping_add(1),
            total,
            next: 0,
        }
    }

    /// The next index to redraw as `(row, place)`, its gap `floor(e / lambda)` from the
    /// exponential variate `e`; `None` once the gap passes the end.
    #[inline]
    pub(crate) fn next(&mut self, e: f64) -> Option<(usize, usize)> {
        // `as` saturates; a gap past the end ends the sweep.
        let gap = (e * self.inv_lambda) as usize;
        let i = self.next.checked_add(gap).filter(|&i| i < self.total)?;
        self.next = i + 1;
        // The row and place off the walk's dependency chain, by a multiplication.
        let n = ((i as u128 * u128::from(self.magic)) >> 64) as usize;
        debug_assert_eq!(n, i / self.per_row);
        Some((n, i - n * self.per_row))
    }
}

/// A generator's 64-bit outputs, read `BATCH` at a time with one `fill_bytes` call.
pub(crate) struct Batch<'a, R: ?Sized> {
    rng: &'a mut R,
    bytes: [u8; 8 * Batch::<()>::LEN],
    /// Outputs `pos..LEN` of `bytes` are still to be served.
    pos: usize,
}

impl<'a, R: Rng + ?Sized> Batch<'a, R> {
    pub(crate) fn new(rng: &'a mut R) -> Self {
        Self {
            rng,
            bytes: [0; 8 * Batch::<()>::LEN],
            pos: Batch::<()>::LEN,
        }
    }

    #[inline]
    pub(crate) fn next(&mut self) -> u64 {
        if self.pos == Batch::<()>::LEN {
            self.rng.fill_bytes(&mut self.bytes);
            self.pos = 0;
        }
        let b = self.bytes.as_chunks::<8>().0[self.pos];
        self.pos += 1;
        u64::from_le_bytes(b)
    }
}

impl Batch<'_, ()> {
    /// Outputs per call of the generator.
    const LEN: usize = 32;
}

/// The batch as a generator, for [`rand_distr::Exp1`]: each call takes whole outputs, in order.
impl<R: Rng + ?Sized> TryRng for Batch<'_, R> {
    type Error = Infallible;

    #[inline]
    fn try_next_u32(&mut self) -> core::result::Result<u32, Infallible> {
        Ok((self.next() >> 32) as u32)
    }

    #[inline]
    fn try_next_u64(&mut self) -> core::result::Result<u64, Infallible> {
        Ok(self.next())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> core::result::Result<(), Infallible> {
        for piece in dst.chunks_mut(8) {
            let n = piece.len();
            piece.copy_from_slice(&self.next().to_le_bytes()[..n]);
        }
        Ok(())
    }
}
