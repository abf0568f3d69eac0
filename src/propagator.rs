//! The propagator: pushes the piston's force up one configuration.

use rand::Rng;

use crate::coefficients::QLaw;
use crate::error::{Error, Result};
use crate::geometry::{Geometry, LANES, Side, padded};
#[cfg(doc)]
use crate::lattice::SparseLattice;
use crate::lattice::{Drawing, Lattice};
use crate::params::Params;
use crate::simd::aligned::AlignedF64;
use crate::simd::{Kernel, Simd};
use crate::wall::{AnchoringWall, Boundary, WallGrain, WallRule, checked_fraction};

mod balance;
mod feed;
mod source;
pub(crate) mod sparse;

use feed::*;
use kernel::rows::{RESCALE_BELOW, RESCALE_BITS, RESCALE_BY, lane_sum};
use source::*;

use balance::scaled;
pub use balance::{ForceBalance, LoadField};

/// What a [`Propagator`] runs on: a drawn [`Lattice`] (`&lattice`), a lattice drawn as
/// the load reaches its rows (`(&mut lattice, &mut rng)`: lazy drawing, eight rows at
/// a time; see [`Lattice`]'s `# Lazy drawing`), or a [`SparseLattice`] with the
/// generator its unknown numbers are drawn from (`(&mut sparse, &mut rng)`: the rows
/// at the bottom, where most grains carry load, run on the dense kernel with all their
/// numbers drawn, and from the first row where fewer than one grain in sixteen carries
/// load the pass visits the loaded grains only, reading and drawing only their
/// numbers). On the same numbers all three give the same bits. Sealed: the crate's
/// three are the ones there are.
///
/// ```
/// use arching::rand::SeedableRng;
/// use arching::{DefaultRng, Lattice, Params, Propagator, SparseLattice};
///
/// let params = Params::builder().with_half_width(6).build()?;
/// let mut rng = DefaultRng::seed_from_u64(1);
/// let lattice = Lattice::uniform(&params, &mut rng)?;
/// let mut sparse = SparseLattice::from_lattice(lattice.clone());
/// let mut propagator = Propagator::new(&params);
/// let dense = propagator.propagate(&lattice, 1.0)?;
/// let known = propagator.propagate((&mut sparse, &mut rng), 1.0)?;
/// assert_eq!(dense, known);
/// # Ok::<(), arching::Error>(())
/// ```
pub trait Configuration: source::Sealed {}

impl<T: source::Sealed> Configuration for T {}

/// Pushes the applied force up a [`Lattice`] and reports where it goes.
///
/// # Model
///
/// [docs/MODEL.md section 3](crate::model). The piston loads every bottom grain with `F / (2L + 1)`. Row by
/// row, each grain with load `w` sends the fraction `q` upper-left and `1 - q`
/// upper-right, except:
/// - a **bulk grain above row 0** fed `w_plus` from its lower-right and `w_minus` from
///   its lower-left neighbour sends everything upper-right if
///   `(w_minus - w_plus) / w >= R_c` and everything upper-left if
///   `(w_plus - w_minus) / w >= R_c` (the arching rule; when both hold, only at
///   `R_c = 0` with equal inputs, it splits with `q`);
/// - a **wall grain** gives the fraction chosen by the [`WallRule`] to the wall and the
///   rest to its interior neighbour (the arching rule does not act there).
///
/// What leaves the top row upward reaches the free surface.
///
/// # Implementation
///
/// One pass per row over two row buffers padded to a multiple of 8 grains (the padding
/// carries no load, so the kernel has no edge cases); the arching rule is branch-free
/// selects. For `R_c > 0` it is evaluated as `w_minus >= c w_plus` (everything
/// upper-right) and `w_plus >= c w_minus` (upper-left) with `c = (1 + R_c) / (1 - R_c)`,
/// which is the rule multiplied through by `w (1 - R_c) > 0` (for `R_c = 1`, `c` is the
/// largest double; for `R_c > 1`, where the rule is off, infinity); for `R_c = 0` as
/// `w_minus - w_plus >= 0`. The kernel runs over every grain of the row, wall grains
/// included, with the wall rule's fraction in place of `q` there.
///
/// The kernel has one copy per instruction set (`propagator::kernel`): plain Rust for
/// any target, which is *the* definition of the arithmetic, and copies for AVX2,
/// AVX-512 and NEON, chosen once per process from what the CPU has ([`Kernel`]; pick
/// one with [`with_kernel`](Self::with_kernel)). Every copy does the same IEEE
/// operations in the same order (no fast-math, no FMA contraction: Rust never fuses
/// `a * b + c` on its own; the row sums use eight fixed accumulators, combined in a
/// fixed order), so results are bit-identical whichever copy runs (tested on every
/// path the CPU has). With AVX-512 and rows of up to 64 padded grains, a register copy
/// keeps the whole row in registers from row to row, with the pass's per-row
/// bookkeeping (the lane totals that decide the early exit and the rescaling, the
/// walls' sums) in registers too; with AVX2 and rows of up to 256 padded grains, a
/// copy does the same bookkeeping inline with the row kept in L1.
///
/// The propagation is done at unit injection and scaled by `F / W` at the end, so
/// `F_fs` is exactly linear in `F` up to one rounding. A row whose lane totals all drop
/// below `2^-256` is rescaled by `2^256` (exact) and its exponent kept, so deep lattices
/// neither underflow nor lose the support of the load. Propagation stops at the first
/// row that carries no load, and that row's numbers are not read, which is what makes
/// lazy drawing (`transmits((&mut lattice, &mut rng))`, a [`Configuration`]) possible. Scratch
/// buffers live in the propagator and are reused: no allocation per call once the
/// lattice shape is known.
///
/// Given a [`SparseLattice`] and a generator, the same methods run the same pass on
/// numbers drawn when first read:
/// dense rows at the bottom, then, from the first row where fewer than one grain in
/// sixteen carries load, a loop over the loaded grains only, with the same arithmetic
/// and sums in the same order (the module `propagator::sparse` says why the bits are
/// the dense pass's).
///
/// # Example
///
/// ```
/// use arching::{Lattice, Params, Propagator};
/// use rand::SeedableRng;
///
/// let params = Params::builder().with_alpha(0.85).build()?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
/// let lattice = Lattice::uniform(&params, &mut rng)?;
/// let mut propagator = Propagator::new(&params);
/// let balance = propagator.propagate(&lattice, 61.0)?;
/// assert!(balance.conservation_error() < 1e-12);
/// assert_eq!(balance.transmits(), propagator.transmits(&lattice)?);
///
/// // Lazy drawing: redraw everything in distribution, draw rows only as reached.
/// let mut lattice = lattice;
/// lattice.redraw_all_lazy();
/// let slips = propagator.transmits((&mut lattice, &mut rng))?;
/// assert!(slips || lattice.drawn_rows() <= lattice.rows());
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Force`] for a force that is neither 0 nor in `[1e-300, 1e300]`;
/// [`Error::Kernel`] from [`with_kernel`](Self::with_kernel) for a path this CPU lacks;
/// [`Error::WallFraction`] if the wall rule returns a fraction outside `[0, 1]`;
/// [`Error::RowNotDrawn`] if the load reaches a row of a `&lattice` that is not drawn
/// yet (only after [`Lattice::redraw_all_lazy`]; give `(&mut lattice, &mut rng)` to
/// have such rows drawn as the load reaches them).
#[derive(Debug, Clone)]
pub struct Propagator<W = AnchoringWall> {
    wall: W,
    alpha: f64,
    /// `min(R_c, 2)`: any value above 1 switches the rule off, and 2 avoids `inf * 0`.
    threshold: f64,
    /// The path the kernels run on.
    simd: Simd,
    scratch: Scratch,
}

/// Double-buffered row inputs, `stride` slots each: `plus[j]` is what grain `j`
/// receives from its lower-right neighbour, `minus[j]` from its lower-left one; the
/// kernel writes the next row's `next_plus`, `next_minus` directly. The padding
/// `W..stride` carries no load; what the wall grains give their walls is counted
/// apart.
#[derive(Debug, Clone, Default)]
struct Scratch {
    width: usize,
    periodic: bool,
    plus: AlignedF64,
    minus: AlignedF64,
    next_plus: AlignedF64,
    next_minus: AlignedF64,
    /// 1 at bulk grains, 0 at wall grains and in the padding: the kernel's row sum
    /// counts bulk grains only, which decides exactly whether the next row has load,
    /// and the kernel splits the non-bulk grains with the wall rule's fractions.
    bulk: AlignedF64,
    /// -1 at the left wall grain, +1 at the right one, 0 elsewhere (all 0 with
    /// periodic sides): which wall fraction a non-bulk grain uses.
    side: AlignedF64,
    /// All-ones bit patterns where the next row's `next_minus` may carry load, zero
    /// elsewhere: the kernel clears, in registers, what the right wall grain aims
    /// outside the lattice.
    keep: AlignedF64,
    /// [`kernel::plain_grains`] of `bulk` and `keep`.
    plain: core::ops::Range<usize>,
    /// The loaded grains of the sparse rows ([`sparse::finish`]).
    frontier: sparse::Lists,
    /// The wall fractions of a block of rows for the register kernel (`register_rows`).
    #[cfg(target_arch = "x86_64")]
    wall_q: Vec<[f64; 2]>,
}

impl Scratch {
    fn reset(&mut self, width: usize, periodic: bool) {
        let stride = padded(width);
        if self.width != width || self.periodic != periodic || self.bulk.len() != stride {
            self.width = width;
            self.periodic = periodic;
            self.bulk.reset(stride, 0.0);
            let bulk = if periodic { 0..width } else { 1..width - 1 };
            self.bulk[bulk].fill(1.0);
            self.side.reset(stride, 0.0);
            let ones = f64::from_bits(u64::MAX);
            if periodic {
                // The wrapped load passes through slot W; the pass moves it to slot 0.
                self.keep.reset(stride, ones);
            } else {
                self.side[0] = -1.0;
                self.side[width - 1] = 1.0;
                self.keep.reset(stride, 0.0);
                self.keep[..width].fill(ones);
            }
            self.plain = kernel::plain_grains(&self.bulk, &self.keep);
        }
        for b in [
            &mut self.plus,
            &mut self.minus,
            &mut self.next_plus,
            &mut self.next_minus,
        ] {
            b.reset(stride, 0.0);
        }
    }
}

/// What a propagation pass found, in internal units.
struct Pass {
    walls: f64,
    free_mantissa: f64,
    free_exp: i64,
}

/// Receives each row's loads during a pass (for [`LoadField`]).
struct Recorder<'a> {
    mantissa: &'a mut [f64],
    wall: &'a mut [[f64; 2]],
    row_exp: &'a mut [i64],
}

impl Propagator<AnchoringWall> {
    /// A propagator with the paper's anchoring walls, for the `R_c` and `alpha` of
    /// `params`.
    #[must_use]
    pub fn new(params: &Params) -> Self {
        Self::with_wall(params, AnchoringWall)
    }
}

impl<W: WallRule> Propagator<W> {
    /// A propagator with the wall rule `wall`, for the `R_c` and `alpha` of `params`.
    #[must_use]
    pub fn with_wall(params: &Params, wall: W) -> Self {
        Self {
            wall,
            alpha: params.alpha(),
            threshold: params.threshold().min(2.0),
            simd: Simd::detected(),
            scratch: Scratch::default(),
        }
    }

    /// Runs propagation on `kernel` instead of the fastest path this CPU has
    /// ([`Kernel::detected`], the default). Every path gives the same bits: this is
    /// for benches, tests, and checking a result on another path.
    ///
    /// # Errors
    ///
    /// [`Error::Kernel`] if this CPU cannot run `kernel`.
    pub fn with_kernel(mut self, kernel: Kernel) -> Result<Self> {
        self.simd = Simd::try_new(kernel)?;
        Ok(self)
    }

    /// The path propagation runs on.
    #[must_use]
    pub fn kernel(&self) -> Kernel {
        self.simd.kernel()
    }

    /// The wall rule.
    #[must_use]
    pub fn wall(&self) -> &W {
        &self.wall
    }

    /// Changes `alpha` (the lattice and scratch stay as they are).
    ///
    /// # Errors
    ///
    /// [`Error::Alpha`] if `alpha` is outside `[0, 1]`.
    pub fn set_alpha(&mut self, alpha: f64) -> Result<()> {
        if !(0.0..=1.0).contains(&alpha) {
            return Err(Error::Alpha { value: alpha });
        }
        self.alpha = alpha;
        Ok(())
    }

    /// The balance of `config` under the applied force `force`. `config` is a drawn
    /// lattice (`&lattice`), a lattice drawn as the load reaches its rows
    /// (`(&mut lattice, &mut rng)`), or a sparse configuration with the generator its
    /// unknown numbers come from (`(&mut sparse, &mut rng)`; see [`Configuration`]).
    ///
    /// # Errors
    ///
    /// [`Error::Force`] if `force` is not 0 or in `[1e-300, 1e300]`; [`Error::WallFraction`]
    /// for a misbehaving wall rule; [`Error::RowNotDrawn`] if the load reaches a row of a
    /// drawn lattice that is not drawn yet; [`Error::Coefficient`] if the q law of a
    /// configuration drawn as it goes produces a value outside `[0, 1]`.
    pub fn propagate<C: Configuration>(&mut self, config: C, force: f64) -> Result<ForceBalance> {
        check_force(force)?;
        let (geometry, rows) = config.into_source();
        let pass = self.pass(geometry.width(), geometry.rows(), rows, None)?;
        Ok(balance(geometry.width(), force, &pass))
    }

    /// Whether `config` (see [`propagate`](Self::propagate)) transmits any load to the
    /// free surface under a positive force (by linearity this does not depend on the
    /// force). Stops at the first row that carries no load.
    ///
    /// # Errors
    ///
    /// As [`propagate`](Self::propagate), [`Error::Force`] aside.
    pub fn transmits<C: Configuration>(&mut self, config: C) -> Result<bool> {
        let (geometry, rows) = config.into_source();
        Ok(self
            .pass(geometry.width(), geometry.rows(), rows, None)?
            .free_mantissa
            > 0.0)
    }

    /// Whether `lattice` transmits, drawing as `drawing` says: with [`Drawing::Lazy`]
    /// the rows the load reaches, eight at a time, as it reaches them (`(&mut lattice,
    /// &mut rng)`); with [`Drawing::Eager`] every row not drawn yet first.
    ///
    /// # Errors
    ///
    /// As [`transmits`](Self::transmits).
    pub fn transmits_with<D, R>(
        &mut self,
        lattice: &mut Lattice<D>,
        drawing: Drawing,
        rng: &mut R,
    ) -> Result<bool>
    where
        D: QLaw,
        R: Rng + ?Sized,
    {
        match drawing {
            Drawing::Lazy => self.transmits((lattice, rng)),
            Drawing::Eager => {
                lattice.draw_rows(lattice.rows(), rng)?;
                self.transmits(&*lattice)
            }
        }
    }

    /// The full load field of `config` (see [`propagate`](Self::propagate)) under
    /// `force`: every `w(i, n)` and the wall load per row. Allocates the field; use
    /// [`propagate`](Self::propagate) in hot loops.
    ///
    /// # Errors
    ///
    /// As [`propagate`](Self::propagate).
    pub fn field<C: Configuration>(&mut self, config: C, force: f64) -> Result<LoadField> {
        let (geometry, rows) = config.into_source();
        self.field_from(geometry, rows, force)
    }

    /// The load field of the lattice of `geometry` whose numbers `rows` gives.
    fn field_from<S: RowSource>(
        &mut self,
        geometry: Geometry,
        rows: S,
        force: f64,
    ) -> Result<LoadField> {
        check_force(force)?;
        let (width, n_rows) = (geometry.width(), geometry.rows());
        let mut mantissa = vec![0.0; geometry.grains()];
        let mut wall = vec![[0.0; 2]; n_rows];
        let mut row_exp = vec![0; n_rows];
        let pass = self.pass(
            width,
            n_rows,
            rows,
            Some(Recorder {
                mantissa: &mut mantissa,
                wall: &mut wall,
                row_exp: &mut row_exp,
            }),
        )?;
        let balance = balance(width, force, &pass);
        Ok(LoadField {
            half_width: geometry.half_width(),
            height: geometry.height(),
            unit: force / width as f64,
            mantissa,
            wall,
            row_exp,
            balance,
        })
    }

    /// One pass at unit injection per bottom grain, over the `n_rows` rows of `rows`.
    ///
    /// # Bookkeeping
    ///
    /// Every kernel keeps the same sums, in the same order, so that all give the same
    /// bits. The load entering the next row is kept in [`LANES`] *lane totals*: lane
    /// `l` sums the loads of the bulk grains in columns `j = l (mod LANES)`, chunk by
    /// chunk, then adds what the left wall grain sends inwards (lane 0) and what the
    /// right one does (lane `(W - 1) mod LANES`). A row is propagated only if some lane
    /// is positive (a sum of loads is zero exactly when every load is), and its inputs
    /// are rescaled first if every lane is below `2^-RESCALE_BITS`. What the wall grains
    /// give their walls is summed the same way, lane 0 and lane `(W - 1) mod LANES`,
    /// and added to the pass's wall total, times `2^exp`, before each rescaling and at
    /// the end. The free-surface load is the top row's lane totals, summed by
    /// [`lane_sum`].
    fn pass<S: RowSource>(
        &mut self,
        width: usize,
        n_rows: usize,
        mut rows: S,
        mut rec: Option<Recorder<'_>>,
    ) -> Result<Pass> {
        let periodic = self.wall.boundary() == Boundary::Periodic;
        let rc = self.threshold;
        let walls = WallSplitter {
            rule: &self.wall,
            alpha: self.alpha,
            height: n_rows.saturating_sub(1),
        };
        let s = &mut self.scratch;
        s.reset(width, periodic);
        let stride = s.bulk.len();
        let kernel = kernel::RowKernel(self.simd);
        // The lanes of the two wall grains.
        let last = (width - 1) % LANES;

        // Row 0: every grain carries 1 and splits with its q (nothing below it).
        let (q0, a0) = rows.row(0)?;
        // Grain `j` sends `q` to slot `j - 1` of the plus inputs and `1 - q` to slot
        // `j + 1` of the minus inputs (as slices, so that the loops vectorise).
        let q0w = &q0[..width];
        s.next_plus[..width - 1].copy_from_slice(&q0w[1..]);
        for (m, &q) in s.next_minus[1..=width].iter_mut().zip(q0w) {
            *m = 1.0 - q;
        }
        if periodic {
            s.next_plus[width - 1] = q0[0];
            s.next_minus[0] = s.next_minus[width];
            s.next_minus[width] = 0.0;
        }
        if let Some(r) = rec.as_mut() {
            r.mantissa[..width].fill(1.0);
        }
        // The lane totals of the load entering the next row, and the walls' lane sums.
        // Each bulk grain carries 1 (`bulk` is 1 there, 0 elsewhere): lane `l` counts
        // the bulk grains `j = l mod 8`, a sum of ones and zeros, exact in any order.
        let mut lanes = [0.0f64; LANES];
        for chunk in s.bulk.as_chunks::<LANES>().0 {
            for (v, &b) in lanes.iter_mut().zip(chunk) {
                *v += b;
            }
        }
        let mut wall_lanes = [0.0f64; LANES];
        if !periodic {
            let (take, inward) = walls.split(
                width,
                0,
                q0,
                a0,
                [1.0, 1.0],
                &mut s.next_plus,
                &mut s.next_minus,
            )?;
            if let Some(r) = rec.as_mut() {
                r.wall[0] = take;
            }
            add_wall_parts(&mut lanes, &mut wall_lanes, last, take, inward);
        }
        let mut walls_total = 0.0;
        let mut exp: i64 = 0; // true load = stored * 2^exp
        // A sum of the lane totals, for the checks between rows.
        let mut total = lane_sum(lanes);

        #[cfg(target_arch = "x86_64")]
        if rec.is_none()
            && !S::SPARSE
            && let Some(rows_kernel) = kernel::RowsKernel::new(self.simd, stride)
        {
            // The whole row in registers (or L1) from row 1 up; the same arithmetic, in the
            // same order.
            let mut state = kernel::RowsState {
                plus: &mut s.next_plus,
                minus: &mut s.next_minus,
                lanes,
                wall_lanes,
                walls_total,
                exp,
            };
            register_rows(
                rows_kernel,
                &mut rows,
                &walls,
                [&s.bulk, &s.side, &s.keep],
                &mut s.wall_q,
                (rc, width, n_rows, periodic),
                &mut state,
            )?;
            let walls_total = state.walls_total + scaled(lane_sum(state.wall_lanes), state.exp);
            return Ok(Pass::new(walls_total, lane_sum(state.lanes), state.exp));
        }

        for n in 1..n_rows {
            // `total` is a sum of the lanes (>= 0): it is 0 exactly when every lane is,
            // and below 16 times the threshold when every lane is below it.
            if total == 0.0 {
                // No load beyond this row: the rest is never read (nor drawn).
                break;
            }
            if S::SPARSE
                && !periodic
                && sparse::few_loaded(
                    self.simd,
                    &s.next_plus,
                    &s.next_minus,
                    width,
                    S::SPARSE_SHARE,
                )
            {
                let mut state = sparse::State {
                    lanes,
                    wall_lanes,
                    walls_total,
                    exp,
                    total,
                };
                sparse::finish(s, &walls, &mut rows, rc, n..n_rows, &mut state, rec)?;
                (lanes, wall_lanes, walls_total, exp) =
                    (state.lanes, state.wall_lanes, state.walls_total, state.exp);
                break;
            }
            if total < 16.0 * RESCALE_BELOW && lanes.iter().all(|&v| v < RESCALE_BELOW) {
                walls_total += scaled(lane_sum(wall_lanes), exp);
                wall_lanes = [0.0; LANES];
                for v in s.next_plus.iter_mut().chain(s.next_minus.iter_mut()) {
                    *v *= RESCALE_BY;
                }
                exp -= i64::from(RESCALE_BITS);
            }
            core::mem::swap(&mut s.plus, &mut s.next_plus);
            core::mem::swap(&mut s.minus, &mut s.next_minus);
            let (q, a) = rows.row(n)?;
            // The wall rule's fractions (they do not depend on the loads): the kernel
            // splits the left wall grain with `fl` (to the wall) and the right one with
            // `1 - fr` (inwards).
            let [fl, fr] = if periodic {
                [0.5, 0.5]
            } else {
                walls.fractions(width, n, q, a)?
            };
            let row_in = kernel::RowIn {
                plus: &s.plus,
                minus: &s.minus,
                q: &q[..stride],
                bulk: &s.bulk,
                side: &s.side,
                keep: &s.keep,
                rc,
                wall_q: [fl, 1.0 - fr],
                plain: s.plain.clone(),
            };
            let (bulk_total, left0) =
                kernel.run(&row_in, &mut s.next_plus, &mut s.next_minus, &mut lanes);
            total = bulk_total;
            if periodic {
                // Column -L and column +L are neighbours.
                s.next_plus[width - 1] = left0;
                s.next_minus[0] = s.next_minus[width];
                s.next_minus[width] = 0.0;
            }
            if let Some(r) = rec.as_mut() {
                let plus = &s.plus[..width];
                let minus = &s.minus[..width];
                for (m, (&p, &mi)) in r.mantissa[n * width..(n + 1) * width]
                    .iter_mut()
                    .zip(plus.iter().zip(minus))
                {
                    *m = p + mi;
                }
                r.row_exp[n] = exp;
            }
            if !periodic {
                let wl = s.plus[0] + s.minus[0];
                let wr = s.plus[width - 1] + s.minus[width - 1];
                // The kernel's arithmetic for the two wall grains, repeated for the
                // totals (bit-identical to what it stored).
                let tl = wl * fl;
                let ir = wr * (1.0 - fr);
                let (take, inward) = ([tl, wr - ir], [wl - tl, ir]);
                if let Some(r) = rec.as_mut() {
                    r.wall[n] = take;
                }
                add_wall_parts(&mut lanes, &mut wall_lanes, last, take, inward);
                total += inward[0] + inward[1];
            }
        }
        // What the top row sends upward, apart from what its wall grains give the walls.
        walls_total += scaled(lane_sum(wall_lanes), exp);
        Ok(Pass::new(walls_total, lane_sum(lanes), exp))
    }
}

/// The largest applied force: `1e300` leaves room for rounding in the totals, which
/// could otherwise overflow to infinity just below `f64::MAX`.
pub const MAX_FORCE: f64 = 1e300;

/// The smallest positive applied force. From `1e-300` up the injection per bottom grain
/// `F / W` is a normal double for every allowed width, so the walls' load and the
/// free-surface load keep full precision and `F = F_w + F_fs` holds to rounding; below
/// it (subnormal forces) they would lose bits until both rounded to zero while the
/// configuration still transmits. `F = 0` is allowed (nothing is applied).
pub const MIN_FORCE: f64 = 1e-300;

// F / W stays normal for the widest lattice.
const _: () =
    assert!(MIN_FORCE / (2 * crate::params::MAX_HALF_WIDTH + 1) as f64 >= f64::MIN_POSITIVE);

fn check_force(force: f64) -> Result<()> {
    if force == 0.0 || (MIN_FORCE..=MAX_FORCE).contains(&force) {
        Ok(())
    } else {
        Err(Error::Force { value: force })
    }
}

pub(crate) mod kernel;

#[cfg(test)]
mod tests;
