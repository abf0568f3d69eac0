//! A configuration whose numbers are drawn when first read: the state of sparse
//! stepping ([`Stepping::Sparse`](crate::Stepping::Sparse)).

use rand::Rng;
use rand_distr::{Distribution, Exp1};

use super::{Batch, Lattice, Side};
use crate::coefficients::{QLaw, draw, open01};
use crate::error::{Error, Result};

/// A lattice configuration in which every number is either **known** (read since it was
/// last redrawn, with its value stored) or **unknown** (a fresh value of its law that
/// nobody has seen yet); an unknown number is drawn when it is first read.
///
/// This is what makes a step cost what the loaded grains cost
/// ([`Stepping::Sparse`](crate::Stepping::Sparse)): a slip forgets every number in
/// `O(1)`, a stick forgets each known number with probability `p` in `O(p K + 1)` for
/// `K` known numbers, and propagation
/// ([`Propagator::transmits_sparse`](crate::Propagator::transmits_sparse)) reads only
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
/// # Stream
///
/// - An unknown `q` is drawn, when read, by one [`sample`](Distribution::sample) call of
///   the law (checked to lie in `[0, 1]`); a wall number by [`open01`] of one 64-bit
///   output. A row that propagation runs densely (its load reaches most of its grains)
///   first draws all its unknown numbers in the lattice's order (row-major, `q` from
///   `i = -L` to `L`, then the left and the right wall number); a row with every number
///   unknown is drawn by the law's [`QLaw::draw_rows`], as a dense lattice draws it.
/// - [`forget_all`](Self::forget_all) uses no random number.
/// - [`forget_fraction`](Self::forget_fraction) walks the list of known numbers, in the
///   order they became known (a forgotten number's slot is taken by the last one), by
///   geometric skipping: one exponential variate ([`Exp1`], from 64-bit outputs read 32
///   at a time) per gap, exactly as [`Lattice::redraw_fraction`] does over all numbers.
///
/// # Memory
///
/// On top of the lattice's storage, 4 bytes per number for the epoch stamps and at most
/// 4 bytes per number for the list of known ones: about 16 bytes per number in all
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
/// let slips = propagator.transmits_sparse(&mut lattice, &mut rng)?;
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
    /// The values; only those of known numbers mean anything.
    lattice: Lattice<D>,
    /// Rows `0..block` are known whole.
    block: usize,
    /// Above the block, `stamp[k] == epoch` exactly when number `k` is known; numbers
    /// are indexed `q` at `n * stride + j`, then wall number `(side, n)` at
    /// `rows * stride + 2 n + side`.
    stamp: Vec<u32>,
    epoch: u32,
    /// The single known numbers, each once, in the order they became known (up to the
    /// swaps of `forget_fraction`), and `stale` numbers that have since joined the block.
    known: Vec<u32>,
    stale: usize,
}

impl<D> SparseLattice<D> {
    /// Every number of the geometry of `lattice` unknown, `lattice`'s storage reused.
    fn with_storage(lattice: Lattice<D>) -> Self {
        let count = lattice.q.len() + 2 * lattice.walls.len();
        // Lattices hold at most 2^27 grains (`params::MAX_GRAINS`), so indices fit u32.
        assert!(u32::try_from(count).is_ok(), "number index range");
        Self {
            lattice,
            block: 0,
            stamp: vec![0; count],
            epoch: 1,
            known: Vec::new(),
            stale: 0,
        }
    }

    /// The storage: every number's slot, of which only the known ones hold the
    /// configuration (see [`is_known`](Self::is_known)); the others hold stale values.
    #[must_use]
    pub fn lattice(&self) -> &Lattice<D> {
        &self.lattice
    }

    /// How many numbers are known.
    #[must_use]
    pub fn known_numbers(&self) -> usize {
        self.block * (self.lattice.width() + 2) + self.known.len() - self.stale
    }

    /// The rows known whole, `0..dense_rows()` (the type's `# Stream`).
    #[must_use]
    pub fn dense_rows(&self) -> usize {
        self.block
    }

    /// The bytes this configuration takes (storage, stamps, and the list of known
    /// numbers at its current capacity).
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.lattice.q.len() * 8
            + self.lattice.walls.len() * 16
            + self.stamp.len() * 4
            + self.known.capacity() * 4
    }

    /// Whether `q(i, n)` is known (`None` outside the lattice).
    #[must_use]
    pub fn is_known(&self, i: isize, n: usize) -> Option<bool> {
        let j = self.lattice.column(i)?;
        (n < self.lattice.rows())
            .then(|| n < self.block || self.known_at(n * self.lattice.stride + j))
    }

    /// `q(i, n)` if it is known, `None` if it is unknown or outside the lattice.
    #[must_use]
    pub fn q(&self, i: isize, n: usize) -> Option<f64> {
        let j = self.lattice.column(i)?;
        self.is_known(i, n)?
            .then(|| self.lattice.q[n * self.lattice.stride + j])
    }

    /// The wall number `a(side, n)` if it is known.
    #[must_use]
    pub fn wall_number(&self, side: Side, n: usize) -> Option<f64> {
        let known = n < self.block || self.known_at(self.wall_index(n, side.index()));
        (n < self.lattice.rows() && known).then(|| self.lattice.walls[n][side.index()])
    }

    /// Forgets every number (what a slip does: all are redrawn), in `O(1)`.
    pub fn forget_all(&mut self) {
        self.known.clear();
        self.stale = 0;
        self.block = 0;
        if self.epoch == u32::MAX {
            // Once in 2^32 slips: stamps of the old epochs could come round again.
            self.stamp.fill(0);
            self.epoch = 0;
        }
        self.epoch += 1;
    }

    #[inline]
    fn known_at(&self, k: usize) -> bool {
        self.stamp[k] == self.epoch
    }

    #[inline]
    fn wall_index(&self, n: usize, side: usize) -> usize {
        self.lattice.q.len() + 2 * n + side
    }

    #[inline]
    fn learn(&mut self, k: usize) {
        self.stamp[k] = self.epoch;
        // `k` < the number count, which fits u32 (checked at construction).
        self.known.push(k as u32);
    }

    /// The indices of the numbers of row `n`.
    fn row_numbers(&self, n: usize) -> impl Iterator<Item = usize> + use<D> {
        let base = n * self.lattice.stride;
        let walls = [self.wall_index(n, 0), self.wall_index(n, 1)];
        (base..base + self.lattice.width()).chain(walls)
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
        let rows = params.height() + 1;
        let w = 2 * params.half_width() + 1;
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
            let (w, stride, block) = (self.lattice.width(), self.lattice.stride, self.block);
            let l = &mut self.lattice;
            l.law.redraw_fraction(
                p,
                &mut l.q[..block * stride],
                stride,
                w,
                &mut l.walls[..block],
                rng,
            )?;
        }
        if self.known.is_empty() {
            return Ok(());
        }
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
            let k = self.known.swap_remove(at) as usize;
            if self.known_at(k) {
                self.stamp[k] = 0;
            } else {
                // A number that has joined the dense block since it became known.
                self.stale -= 1;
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
    #[inline(always)]
    pub(crate) fn read_q<R: Rng + ?Sized>(
        &mut self,
        n: usize,
        j: usize,
        rng: &mut R,
    ) -> Result<f64> {
        let k = n * self.lattice.stride + j;
        if n >= self.block && !self.known_at(k) {
            return self.draw_q(k, rng);
        }
        Ok(self.lattice.q[k])
    }

    /// Asks for the cache lines of `q` of grain `j` of row `n` and of its stamp (a hint
    /// for the row the pass reaches next).
    #[inline(always)]
    pub(crate) fn prefetch_q(&self, n: usize, j: usize) {
        let k = n * self.lattice.stride + j;
        crate::simd::prefetch(&self.lattice.q, k);
        crate::simd::prefetch(&self.stamp, k);
    }

    /// Draws the unknown `q` of index `k` (out of line: the known case stays small).
    #[inline(never)]
    fn draw_q<R: Rng + ?Sized>(&mut self, k: usize, rng: &mut R) -> Result<f64> {
        let q = draw(&self.lattice.law, rng)?;
        self.lattice.q[k] = q;
        self.learn(k);
        Ok(q)
    }

    /// The wall number `(side, n)`, drawn if unknown.
    #[inline]
    pub(crate) fn read_wall<R: Rng + ?Sized>(&mut self, n: usize, side: usize, rng: &mut R) -> f64 {
        let k = self.wall_index(n, side);
        if n >= self.block && !self.known_at(k) {
            self.lattice.walls[n][side] = open01(rng.next_u64());
            self.learn(k);
        }
        self.lattice.walls[n][side]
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
        let known = self.row_numbers(n).filter(|&k| self.known_at(k)).count();
        if known == 0 {
            let l = &mut self.lattice;
            let (_, result) = l.law.draw_rows(
                &mut l.q[n * stride..(n + 1) * stride],
                stride,
                w,
                &mut l.walls[n..=n],
                rng,
            );
            result?;
        } else {
            for k in self.row_numbers(n) {
                if !self.known_at(k) {
                    if k < self.lattice.q.len() {
                        self.lattice.q[k] = draw(&self.lattice.law, rng)?;
                    } else {
                        let side = k - self.wall_index(n, 0);
                        self.lattice.walls[n][side] = open01(rng.next_u64());
                    }
                }
                // Known through the block from now on; a listed number becomes stale.
                self.stamp[k] = 0;
            }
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

impl<D> SparseLattice<D> {
    /// The checkpoint state: the dense block's rows and the list of single known
    /// numbers, in its order.
    pub(crate) fn known_state(&self) -> (usize, &[u32]) {
        (self.block, &self.known)
    }

    /// `lattice`'s storage with rows `0..block` known whole and the list `known` (a
    /// checkpoint's state; listed numbers below `block` are the list's stale entries).
    ///
    /// # Errors
    ///
    /// [`Error::Corrupt`] if `block` is beyond the lattice, or an index is outside the
    /// lattice's numbers or repeated.
    pub(crate) fn from_known(lattice: Lattice<D>, block: usize, known: Vec<u32>) -> Result<Self> {
        let corrupt = |m: String| Error::corrupt("sparse configuration", m);
        let mut s = Self::with_storage(lattice);
        if block > s.lattice.rows() {
            return Err(corrupt(format!(
                "dense block of {block} rows in a lattice of {} rows",
                s.lattice.rows()
            )));
        }
        s.block = block;
        let (count, q_len, stride, w) = (
            s.stamp.len(),
            s.lattice.q.len(),
            s.lattice.stride,
            s.lattice.width(),
        );
        let mut seen = vec![false; count];
        for &k in &known {
            let k = k as usize;
            if k >= count || (k < q_len && k % stride >= w) {
                return Err(corrupt(format!(
                    "number index {k} is not one of the lattice's numbers"
                )));
            }
            if std::mem::replace(&mut seen[k], true) {
                return Err(corrupt(format!("number index {k} is listed twice")));
            }
            let row = if k < q_len {
                k / stride
            } else {
                (k - q_len) / 2
            };
            if row < block {
                s.stale += 1;
            } else {
                s.stamp[k] = s.epoch;
            }
        }
        s.known = known;
        Ok(s)
    }
}
