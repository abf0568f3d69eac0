//! A configuration whose numbers are drawn when first read: the state of sparse
//! stepping ([`Stepping::Sparse`](crate::Stepping::Sparse)).

use core::convert::Infallible;

use rand::{Rng, TryRng};
use rand_distr::{Distribution, Exp1};

use super::{Lattice, Side};
use crate::coefficients::{QLaw, draw, open01};
use crate::error::{Error, Result};
use crate::rng::buffer::Batch;

/// A lattice configuration in which every number is either **known** (read since it was
/// last redrawn, with its value stored) or **unknown** (a fresh value of its law that
/// nobody has seen yet); an unknown number is drawn when it is first read.
///
/// This is what makes a step cost what the loaded grains cost
/// ([`Stepping::Sparse`](crate::Stepping::Sparse)): a slip forgets every number in
/// `O(1)`, a stick forgets each known number with probability `p` in `O(p K + 1)` for
/// `K` known numbers, and propagation
/// ([`Propagator::transmits`](crate::Propagator::transmits) of `(&mut sparse, &mut rng)`) reads only
/// the numbers of the grains that carry load.
///
/// # Exactness
///
/// The process observes the same law as with every number drawn at every redraw
/// ([docs/MODEL.md section 4](crate::model)). The invariant: *given everything observed
/// so far (every stick or slip, every known value), the unknown numbers are independent
/// of each other and of the known ones, each with its law.* It holds at the start (every
/// number unknown) and every operation keeps it:
/// - **reading** an unknown number draws it from its law, independently of everything
///   else, which is what the invariant says it is; which number is read next may depend
///   on the values read so far (propagation follows the load), but a number's value
///   never influences whether it is itself drawn, only whether others are read;
/// - **a slip** redraws every number: afterwards all are fresh and independent of the
///   past, which is "all unknown" (the epoch counter below);
/// - **a stick** redraws each number independently with probability `p`, the choice
///   independent of the values: a known number that is redrawn becomes a fresh
///   independent value, that is unknown; an unknown number that is redrawn is replaced
///   by another fresh independent value, which is still unknown. So only the known
///   numbers need visiting, each forgotten with probability `p`.
///
/// A step's outcome depends only on the numbers propagation reads, so the sequence of
/// sticks and slips, and everything computed from it, has the law of the dense process.
/// Only the random stream differs: a seed gives other numbers than with dense stepping.
///
/// # Storage
///
/// The numbers are known in two ways. The rows of a **dense block** at the bottom, rows
/// `0..dense_rows()`, are known whole, in the lattice's dense rows: they are the rows
/// propagation runs on the dense kernel, where most grains carry load. Above the block,
/// single numbers are known one by one: a bit in the row's bitmap (valid while the
/// row's epoch is the current one), a place in the list of known numbers, and, for a
/// `q`, an entry in one of the row's two sorted lists (one per parity of the column).
/// Propagation visits a row's loaded grains of one parity in increasing column order,
/// so it reads the row's list from start to end: neighbouring memory, whatever the
/// lattice's size.
///
/// # Stream
///
/// - An unknown `q` is drawn, when read, by one [`sample`](Distribution::sample) call of
///   the law (checked to lie in `[0, 1]`), a wall number by [`open01`] of one 64-bit
///   output; both from the generator's outputs read 32 at a time by one
///   [`Rng::fill_bytes`] call (the outputs left over are kept for the next draw).
/// - Except for a law with a fast bulk fill ([`QLaw::FAST_FILL`]: [`BetaQ`](crate::BetaQ),
///   [`TriangularQ`](crate::TriangularQ), [`PertQ`](crate::PertQ)), whose unknown `q`
///   is the next of the values its [`QLaw::fill`] drew ahead, 64 at a time straight
///   from the generator (the values left over are kept for the next draw): a single
///   draw then costs what a value of the vectorised fill costs.
/// - The dense block grows by one row when propagation runs that row densely: the row's
///   unknown numbers are drawn in the lattice's order (`q` from `i = -L` to `L`, then the
///   left and the right wall number) as single draws, or, if all are unknown, the row is
///   drawn straight from the generator by the law's [`QLaw::draw_rows`], as a dense
///   lattice draws it.
/// - [`forget_all`](Self::forget_all) uses no random number: the block is emptied and
///   the epoch counter goes up.
/// - [`forget_fraction`](Self::forget_fraction) first redraws the dense block's numbers,
///   each with probability `p`, as [`Lattice::redraw_fraction`] does (a redrawn number of
///   the block is fresh, hence as good as unknown, and the block stays whole), then
///   walks the list of single known numbers in its order (a forgotten number's slot is
///   taken by the last one) by geometric skipping: one exponential variate ([`Exp1`],
///   from 64-bit outputs read 32 at a time) per gap. The list may hold numbers that have
///   since joined the block; a gap that lands on one removes it and nothing else, so
///   every single known number is still forgotten with probability `p`.
///
/// # Memory
///
/// The lattice's storage (8 bytes per number) holds the block and the wall numbers;
/// above it, a known `q` takes 16 bytes in its row's list (up to 32 with the list's
/// spare capacity), every number one bit of bitmap and at most 4 bytes in the list of
/// known numbers, every row 4 bytes of epoch: at most about 45 bytes per number if all
/// were known singly, about 12 bytes per number plus 20 per known single in practice
/// ([`memory_bytes`](Self::memory_bytes)).
///
/// # Example
///
/// ```
/// use arching::{Lattice, Params, Propagator, SparseLattice};
/// use rand::SeedableRng;
///
/// let params = Params::builder().with_half_width(20).with_alpha(0.9).build()?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
/// let mut lattice = SparseLattice::unknown(&params, arching::UniformQ)?;
/// assert_eq!(lattice.known_numbers(), 0);
/// let mut propagator = Propagator::new(&params);
/// let slips = propagator.transmits((&mut lattice, &mut rng))?;
/// // Only the numbers of loaded grains (and of the rows run densely) were drawn.
/// assert!(lattice.known_numbers() <= lattice.lattice().random_numbers());
/// lattice.forget_fraction(0.01, &mut rng)?; // what a stick does
/// lattice.forget_all(); // what a slip does
/// assert_eq!(lattice.known_numbers(), 0);
/// # let _ = slips;
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct SparseLattice<D> {
    /// The dense block's rows and every wall number; only known numbers' values mean
    /// anything.
    lattice: Lattice<D>,
    /// Rows `0..block` are known whole.
    block: usize,
    /// Above the block, number `b` of row `n` (`q` of column `b` for `b < W`, then the
    /// left and the right wall number) is known exactly when `row_epoch[n] == epoch` and
    /// bit `b` of the row's bitmap `bits[n * words..(n + 1) * words]` is set.
    bits: Vec<u64>,
    words: usize,
    row_epoch: Vec<u32>,
    epoch: u32,
    /// The single known `q` of row `n` and columns of parity `e`, as `(column, q)`
    /// sorted by column, at `rows_q[2 n + e]` (valid while the row's epoch is current).
    rows_q: Vec<Vec<(u32, f64)>>,
    /// The single known numbers, each once, as `n * (W + 2) + b`, in the order they
    /// became known (up to the swaps of `forget_fraction`), and `stale` numbers that
    /// have since joined the block.
    known: Vec<u32>,
    stale: usize,
    /// The generator's outputs for single draws.
    draws: Draws,
    /// Values of a law with a fast bulk fill ([`QLaw::FAST_FILL`]), drawn ahead for
    /// single draws.
    pool: Pool,
    /// The list a row's list is rebuilt into when propagation draws in it.
    spare: Vec<(u32, f64)>,
}

/// 64-bit outputs of the generator, read [`Draws::LEN`] at a time by one
/// [`Rng::fill_bytes`] call and served in order, the rest kept for the next draw: single
/// draws cost a fraction of a call of the generator.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Draws {
    words: [u64; Draws::LEN],
    /// Words `pos..LEN` are still to be served.
    pos: usize,
}

impl Draws {
    const LEN: usize = 32;

    fn new() -> Self {
        Self {
            words: [0; Self::LEN],
            pos: Self::LEN,
        }
    }

    #[inline(always)]
    fn next<R: Rng + ?Sized>(&mut self, rng: &mut R) -> u64 {
        if self.pos == Self::LEN {
            self.refill(rng);
        }
        let x = self.words[self.pos];
        self.pos += 1;
        x
    }

    #[cold]
    fn refill<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let mut bytes = [0u8; 8 * Self::LEN];
        rng.fill_bytes(&mut bytes);
        for (w, b) in self.words.iter_mut().zip(bytes.as_chunks::<8>().0) {
            *w = u64::from_le_bytes(*b);
        }
        self.pos = 0;
    }

    /// The words not served yet (for checkpoints).
    #[cfg(feature = "serde")]
    pub(crate) fn pending(&self) -> &[u64] {
        &self.words[self.pos..]
    }

    /// Draws with `pending` still to be served.
    #[cfg(feature = "serde")]
    fn with_pending(pending: &[u64]) -> Result<Self> {
        let mut d = Self::new();
        if pending.len() > Self::LEN {
            return Err(Error::corrupt(
                "sparse configuration",
                format!(
                    "{} buffered generator outputs, at most {}",
                    pending.len(),
                    Self::LEN
                ),
            ));
        }
        d.pos = Self::LEN - pending.len();
        d.words[d.pos..].copy_from_slice(pending);
        Ok(d)
    }
}

/// Values of a law drawn ahead, [`Pool::LEN`] at a time by one [`QLaw::fill`] call
/// from the generator, and served in order, the rest kept for the next draw: the
/// single draws of a law with [`QLaw::FAST_FILL`] cost what its bulk fill costs a
/// value (a Beta law's order statistic, vectorised), not a call of its `sample`. The
/// values are independent draws of the law that nobody has seen, so serving them in a
/// fixed order, whatever they are, gives every read number its law (the type's
/// `# Exactness`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Pool {
    values: [f64; Pool::LEN],
    /// Values `pos..LEN` are still to be served.
    pos: usize,
}

impl Pool {
    pub(crate) const LEN: usize = 64;

    fn new() -> Self {
        Self {
            values: [0.5; Self::LEN],
            pos: Self::LEN,
        }
    }

    #[inline(always)]
    fn next<D: QLaw, R: Rng + ?Sized>(&mut self, law: &D, rng: &mut R) -> Result<f64> {
        if self.pos == Self::LEN {
            self.refill(law, rng)?;
        }
        let q = self.values[self.pos];
        self.pos += 1;
        Ok(q)
    }

    /// A new batch of values (the pool stays empty if the law fails).
    #[cold]
    #[inline(never)]
    fn refill<D: QLaw, R: Rng + ?Sized>(&mut self, law: &D, rng: &mut R) -> Result<()> {
        law.fill(&mut self.values, rng)?;
        self.pos = 0;
        Ok(())
    }

    /// The values not served yet (for checkpoints).
    #[cfg(feature = "serde")]
    pub(crate) fn pending(&self) -> &[f64] {
        &self.values[self.pos..]
    }

    /// A pool with `pending` still to be served.
    #[cfg(feature = "serde")]
    fn with_pending(pending: &[f64]) -> Result<Self> {
        let mut pool = Self::new();
        if pending.len() > Self::LEN {
            return Err(Error::corrupt(
                "sparse configuration",
                format!(
                    "{} values drawn ahead, at most {}",
                    pending.len(),
                    Self::LEN
                ),
            ));
        }
        if let Some(v) = pending.iter().find(|v| !(0.0..=1.0).contains(*v)) {
            return Err(Error::corrupt(
                "sparse configuration",
                format!("a value drawn ahead is {v}, outside [0, 1]"),
            ));
        }
        pool.pos = Self::LEN - pending.len();
        pool.values[pool.pos..].copy_from_slice(pending);
        Ok(pool)
    }
}

/// One fresh `q` of `law` for a single draw: from the pool for a law with a fast bulk
/// fill ([`QLaw::FAST_FILL`]), else one [`sample`](Distribution::sample) call on the
/// buffered outputs (the type's `# Stream`).
#[inline(always)]
fn draw_one<D: QLaw, R: Rng + ?Sized>(
    law: &D,
    pool: &mut Pool,
    draws: &mut Draws,
    rng: &mut R,
) -> Result<f64> {
    if D::FAST_FILL {
        pool.next(law, rng)
    } else {
        draw(law, &mut Buffered { draws, rng })
    }
}

/// [`Draws`] as a generator: every call takes whole outputs, in order.
#[derive(Debug)]
struct Buffered<'a, R: ?Sized> {
    draws: &'a mut Draws,
    rng: &'a mut R,
}

impl<R: Rng + ?Sized> TryRng for Buffered<'_, R> {
    type Error = Infallible;

    #[inline(always)]
    fn try_next_u32(&mut self) -> core::result::Result<u32, Infallible> {
        Ok((self.draws.next(self.rng) >> 32) as u32)
    }

    #[inline(always)]
    fn try_next_u64(&mut self) -> core::result::Result<u64, Infallible> {
        Ok(self.draws.next(self.rng))
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> core::result::Result<(), Infallible> {
        for piece in dst.chunks_mut(8) {
            let n = piece.len();
            piece.copy_from_slice(&self.draws.next(self.rng).to_le_bytes()[..n]);
        }
        Ok(())
    }
}

/// The entry of column `j` in a sorted row list: `Ok(place)` or `Err(insertion place)`.
#[inline]
fn find(list: &[(u32, f64)], j: usize) -> core::result::Result<usize, usize> {
    list.binary_search_by_key(&(j as u32), |&(c, _)| c)
}

impl<D> SparseLattice<D> {
    /// Every number of the geometry of `lattice` unknown, `lattice`'s storage reused.
    fn with_storage(lattice: Lattice<D>) -> Self {
        let (rows, per_row) = (lattice.rows(), lattice.width() + 2);
        // Lattices hold at most 2^27 grains (`params::MAX_GRAINS`), so indices fit u32.
        assert!(u32::try_from(rows * per_row).is_ok(), "number index range");
        let words = per_row.div_ceil(64);
        Self {
            lattice,
            block: 0,
            bits: vec![0; rows * words],
            words,
            row_epoch: vec![0; rows],
            epoch: 1,
            rows_q: vec![Vec::new(); 2 * rows],
            known: Vec::new(),
            stale: 0,
            draws: Draws::new(),
            pool: Pool::new(),
            spare: Vec::new(),
        }
    }

    /// The storage: the dense block's rows and the wall numbers; the single known `q`
    /// above the block are elsewhere (read them with [`q`](Self::q)), and unknown numbers
    /// hold stale values.
    #[must_use]
    pub fn lattice(&self) -> &Lattice<D> {
        &self.lattice
    }

    /// How many numbers are known.
    #[must_use]
    pub fn known_numbers(&self) -> usize {
        self.block * (self.lattice.width() + 2) + self.known.len() - self.stale
    }

    /// The rows known whole, `0..dense_rows()` (the type's `# Storage`).
    #[must_use]
    pub fn dense_rows(&self) -> usize {
        self.block
    }

    /// The bytes this configuration takes (storage, bitmaps, epochs, row lists and the
    /// list of known numbers at their current capacities).
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        let lists: usize = self.rows_q.iter().map(|l| 24 + 16 * l.capacity()).sum();
        self.lattice.q.len() * 8
            + self.lattice.walls.len() * 16
            + self.bits.len() * 8
            + self.row_epoch.len() * 4
            + lists
            + 16 * self.spare.capacity()
            + self.known.capacity() * 4
    }

    /// Whether `q(i, n)` is known (`None` outside the lattice).
    #[must_use]
    pub fn is_known(&self, i: isize, n: usize) -> Option<bool> {
        let j = self.lattice.column(i)?;
        (n < self.lattice.rows()).then(|| self.known_at(n, j))
    }

    /// `q(i, n)` if it is known, `None` if it is unknown or outside the lattice.
    #[must_use]
    pub fn q(&self, i: isize, n: usize) -> Option<f64> {
        let j = self.lattice.column(i)?;
        if !self.is_known(i, n)? {
            return None;
        }
        if n < self.block {
            return Some(self.lattice.q[n * self.lattice.stride + j]);
        }
        let list = &self.rows_q[2 * n + j % 2];
        find(list, j).ok().map(|k| list[k].1)
    }

    /// The wall number `a(side, n)` if it is known.
    #[must_use]
    pub fn wall_number(&self, side: Side, n: usize) -> Option<f64> {
        let b = self.lattice.width() + side.index();
        (n < self.lattice.rows() && self.known_at(n, b))
            .then(|| self.lattice.walls[n][side.index()])
    }

    /// Forgets every number (what a slip does: all are redrawn), in `O(1)`.
    pub fn forget_all(&mut self) {
        self.known.clear();
        self.stale = 0;
        self.block = 0;
        if self.epoch == u32::MAX {
            // Once in 2^32 slips: the epochs of old rows could come round again.
            self.row_epoch.fill(0);
            self.epoch = 0;
        }
        self.epoch += 1;
    }

    /// Whether number `b` of row `n` is known.
    #[inline(always)]
    fn known_at(&self, n: usize, b: usize) -> bool {
        n < self.block || self.single_known(n, b)
    }

    /// Whether number `b` of row `n` is known singly (above the block).
    #[inline(always)]
    fn single_known(&self, n: usize, b: usize) -> bool {
        self.row_epoch[n] == self.epoch && (self.bits[n * self.words + b / 64] >> (b % 64)) & 1 != 0
    }

    /// Makes row `n`'s single knowledge current: an old epoch's bitmap and lists are
    /// cleared.
    #[inline]
    fn touch(&mut self, n: usize) {
        if self.row_epoch[n] != self.epoch {
            self.bits[n * self.words..(n + 1) * self.words].fill(0);
            self.rows_q[2 * n].clear();
            self.rows_q[2 * n + 1].clear();
            self.row_epoch[n] = self.epoch;
        }
    }

    /// Number `b` of row `n` becomes known singly (its row touched already).
    #[inline]
    fn learn(&mut self, n: usize, b: usize) {
        self.bits[n * self.words + b / 64] |= 1 << (b % 64);
        // `< rows (W + 2)`, which fits u32 (checked at construction).
        self.known.push((n * (self.lattice.width() + 2) + b) as u32);
    }

    /// How many numbers of row `n` are known singly.
    fn single_known_in_row(&self, n: usize) -> usize {
        if self.row_epoch[n] != self.epoch {
            return 0;
        }
        let row = &self.bits[n * self.words..(n + 1) * self.words];
        row.iter().map(|w| w.count_ones() as usize).sum()
    }
}

impl<D: QLaw> SparseLattice<D> {
    /// A configuration of the geometry of `params` with every number unknown (a fresh
    /// configuration, drawn as it is read).
    ///
    /// # Errors
    ///
    /// None in practice (no number is drawn); the `Result` is the one of
    /// [`Lattice::from_parts`].
    pub fn unknown(params: &crate::Params, law: D) -> Result<Self> {
        let (rows, w) = (params.rows(), params.width());
        let lattice = Lattice::from_parts(params, law, vec![0.5; w * rows], vec![[0.5; 2]; rows])?;
        Ok(Self::with_storage(lattice))
    }

    /// `lattice` with every drawn number known (rows not drawn yet stay unknown).
    #[must_use]
    pub fn from_lattice(lattice: Lattice<D>) -> Self {
        let drawn = lattice.drawn_rows();
        let mut s = Self::with_storage(lattice);
        s.block = drawn;
        s
    }

    /// Forgets each known number independently with probability `p` (what a stick
    /// does: each number redrawn with probability `p`; see the type's `# Exactness`),
    /// in `O(p K + 1)` for `K` known numbers.
    ///
    /// # Errors
    ///
    /// [`Error::Noise`] if `p` is outside `[0, 1]`; [`Error::Coefficient`] if the q law
    /// produces a value outside `[0, 1]` (in the dense block's redraw).
    pub fn forget_fraction<R: Rng + ?Sized>(&mut self, p: f64, rng: &mut R) -> Result<()> {
        if !(0.0..=1.0).contains(&p) {
            return Err(Error::Noise { value: p });
        }
        if p == 0.0 {
            return Ok(());
        }
        if p == 1.0 {
            self.forget_all();
            return Ok(());
        }
        if self.block > 0 {
            let (law, rows) = self.lattice.law_and_rows(0..self.block);
            law.redraw_fraction(p, rows, rng)?;
        }
        if self.known.is_empty() {
            return Ok(());
        }
        let (w, per_row) = (self.lattice.width(), self.lattice.width() + 2);
        let inv_lambda = -1.0 / (-p).ln_1p();
        let mut batch = Batch::new(rng);
        let mut pos = 0usize;
        loop {
            let gap: f64 = Exp1.sample(&mut batch);
            // `as` saturates: a gap past the end ends the walk.
            let Some(at) = pos
                .checked_add((gap * inv_lambda) as usize)
                .filter(|&at| at < self.known.len())
            else {
                return Ok(());
            };
            let e = self.known.swap_remove(at) as usize;
            let (n, b) = (e / per_row, e % per_row);
            if n < self.block {
                // A number that has joined the dense block since it became known.
                self.stale -= 1;
            } else {
                self.bits[n * self.words + b / 64] &= !(1 << (b % 64));
                if b < w {
                    let list = &mut self.rows_q[2 * n + b % 2];
                    if let Ok(k) = find(list, b) {
                        list.remove(k);
                    }
                }
            }
            // The last listed number now sits at `at`, not visited yet: the next gap
            // counts from it.
            pos = at;
        }
    }

    /// `q` of grain `j` (`0..W`) of row `n`, drawn if unknown.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the law produces a value outside `[0, 1]`.
    pub(crate) fn read_q<R: Rng + ?Sized>(
        &mut self,
        n: usize,
        j: usize,
        rng: &mut R,
    ) -> Result<f64> {
        if n < self.block {
            return Ok(self.lattice.q[n * self.lattice.stride + j]);
        }
        self.touch(n);
        let place = find(&self.rows_q[2 * n + j % 2], j);
        match place {
            Ok(k) => Ok(self.rows_q[2 * n + j % 2][k].1),
            Err(k) => {
                let q = self.draw_single(rng)?;
                self.rows_q[2 * n + j % 2].insert(k, (j as u32, q));
                self.learn(n, j);
                Ok(q)
            }
        }
    }

    /// One fresh `q` of the law (the type's `# Stream`).
    fn draw_single<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<f64> {
        draw_one(&self.lattice.law, &mut self.pool, &mut self.draws, rng)
    }

    /// The wall number `(side, n)`, drawn if unknown.
    pub(crate) fn read_wall<R: Rng + ?Sized>(&mut self, n: usize, side: usize, rng: &mut R) -> f64 {
        let b = self.lattice.width() + side;
        if !self.known_at(n, b) {
            self.touch(n);
            self.lattice.walls[n][side] = open01(self.draws.next(rng));
            self.learn(n, b);
        }
        self.lattice.walls[n][side]
    }

    /// Row `n`'s coefficients one grain at a time, each drawn when first read.
    #[inline]
    pub(crate) fn grains<'a, R: Rng + ?Sized>(
        &'a mut self,
        n: usize,
        rng: &'a mut R,
    ) -> SparseGrains<'a, D, R> {
        let (stride, words, per_row) = (self.lattice.stride, self.words, self.lattice.width() + 2);
        let block = n < self.block;
        if !block {
            self.touch(n);
        }
        let block_row = if block {
            &self.lattice.q[n * stride..(n + 1) * stride]
        } else {
            &[]
        };
        SparseGrains {
            block_row,
            block,
            lists: &mut self.rows_q[2 * n..2 * n + 2],
            parity: 0,
            cursor: 0,
            rebuilding: false,
            spare: &mut self.spare,
            bits: &mut self.bits[n * words..(n + 1) * words],
            base: (n * per_row) as u32,
            known: &mut self.known,
            law: &self.lattice.law,
            pool: &mut self.pool,
            draws: &mut self.draws,
            rng,
        }
    }

    /// Row `n` as the dense kernels read it, the dense block grown to hold it (its
    /// unknown numbers drawn; see the type's `# Stream`).
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the law produces a value outside `[0, 1]`.
    pub(crate) fn read_row<R: Rng + ?Sized>(
        &mut self,
        n: usize,
        rng: &mut R,
    ) -> Result<(&[f64], [f64; 2])> {
        // A pass runs its dense rows from row 0 up, so `n <= block`; rows between are
        // joined in order all the same.
        while self.block <= n {
            self.join_block(rng)?;
        }
        let (stride, l) = (self.lattice.stride, &self.lattice);
        Ok((&l.q[n * stride..(n + 1) * stride], l.walls[n]))
    }

    /// Row `block` joins the dense block.
    fn join_block<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<()> {
        let n = self.block;
        let (w, stride) = (self.lattice.width(), self.lattice.stride);
        let known = self.single_known_in_row(n);
        if known == 0 {
            let (law, rows) = self.lattice.law_and_rows(n..n + 1);
            let (_, result) = law.draw_rows(rows, rng);
            result?;
        } else {
            for &(j, q) in self.rows_q[2 * n].iter().chain(&self.rows_q[2 * n + 1]) {
                self.lattice.q[n * stride + j as usize] = q;
            }
            for j in 0..w {
                if !self.single_known(n, j) {
                    self.lattice.q[n * stride + j] = self.draw_single(rng)?;
                }
            }
            for side in 0..2 {
                if !self.single_known(n, w + side) {
                    self.lattice.walls[n][side] = open01(self.draws.next(rng));
                }
            }
            // Known through the block from now on; their list entries become stale.
            self.stale += known;
        }
        self.block = n + 1;
        Ok(())
    }

    /// The configuration as a dense lattice: every unknown number drawn, row by row in
    /// the lattice's order.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the law produces a value outside `[0, 1]`.
    pub fn into_lattice<R: Rng + ?Sized>(mut self, rng: &mut R) -> Result<Lattice<D>> {
        while self.block < self.lattice.rows() {
            self.join_block(rng)?;
        }
        Ok(self.lattice)
    }
}

/// One row of a [`SparseLattice`], read grain by grain by sparse propagation, one
/// parity of columns at a time in increasing column order: each `q` drawn when first
/// read (the type's `# Stream`), the row's list walked from start to end.
#[derive(Debug)]
pub struct SparseGrains<'a, D, R: ?Sized> {
    /// The row, if it is in the dense block.
    block_row: &'a [f64],
    block: bool,
    /// The row's two sorted lists.
    lists: &'a mut [Vec<(u32, f64)>],
    parity: usize,
    /// Entries `..cursor` of the current list are behind the walk.
    cursor: usize,
    /// Whether the walk has drawn: the list is then being rebuilt into `spare`.
    rebuilding: bool,
    spare: &'a mut Vec<(u32, f64)>,
    bits: &'a mut [u64],
    /// The row's first number index, `n (W + 2)`.
    base: u32,
    known: &'a mut Vec<u32>,
    law: &'a D,
    pool: &'a mut Pool,
    draws: &'a mut Draws,
    rng: &'a mut R,
}

impl<D: QLaw, R: Rng + ?Sized> crate::propagator::sparse::Grains for SparseGrains<'_, D, R> {
    #[inline]
    fn start(&mut self, parity: usize) {
        self.parity = parity;
        self.cursor = 0;
        self.rebuilding = false;
    }

    #[inline(always)]
    fn q(&mut self, j: usize) -> Result<f64> {
        if self.block {
            return Ok(self.block_row[j]);
        }
        let list = &self.lists[self.parity];
        let jj = j as u32;
        if self.rebuilding {
            while let Some(&entry) = list.get(self.cursor).filter(|e| e.0 < jj) {
                self.spare.push(entry);
                self.cursor += 1;
            }
        } else {
            while list.get(self.cursor).is_some_and(|e| e.0 < jj) {
                self.cursor += 1;
            }
        }
        match list.get(self.cursor) {
            Some(&(c, q)) if c == jj => {
                if self.rebuilding {
                    self.spare.push((c, q));
                }
                self.cursor += 1;
                Ok(q)
            }
            _ => self.draw(j),
        }
    }

    #[inline]
    fn finish(&mut self) {
        if self.rebuilding {
            let list = &mut self.lists[self.parity];
            self.spare.extend_from_slice(&list[self.cursor..]);
            core::mem::swap(list, self.spare);
            self.spare.clear();
            self.rebuilding = false;
        }
    }
}

impl<D: QLaw, R: Rng + ?Sized> SparseGrains<'_, D, R> {
    /// Draws the unknown `q` of grain `j`, the walk's list rebuilt from here on (out of
    /// line: the known case stays small).
    #[inline(never)]
    fn draw(&mut self, j: usize) -> Result<f64> {
        let q = match draw_one(self.law, self.pool, self.draws, self.rng) {
            Ok(q) => q,
            Err(e) => {
                // The list keeps every number drawn before the error.
                crate::propagator::sparse::Grains::finish(self);
                return Err(e);
            }
        };
        if !self.rebuilding {
            self.rebuilding = true;
            self.spare.clear();
            self.spare
                .extend_from_slice(&self.lists[self.parity][..self.cursor]);
        }
        self.spare.push((j as u32, q));
        self.bits[j / 64] |= 1 << (j % 64);
        // `j < W`: the index stays below the number count, which fits u32.
        self.known.push(self.base + j as u32);
        Ok(q)
    }
}

#[cfg(feature = "serde")]
mod saved;
#[cfg(feature = "serde")]
pub(crate) use saved::{Known, KnownRef};
#[cfg(test)]
mod tests;
