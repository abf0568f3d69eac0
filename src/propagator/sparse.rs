//! Sparse rows: the rest of a pass, grain by grain, once few grains carry load.
//!
//! The dense pass ([`Propagator::pass`](super::Propagator)) runs every grain of a row.
//! Above the bottom rows the load lives on a few force chains, so a source whose
//! numbers are drawn when read ([`SparseLattice`](crate::SparseLattice)) has the pass
//! switch, at the first row with fewer than `W / SPARSE_SHARE` loaded grains, to this
//! loop over the loaded grains only. The switch depends only on the loads, never on
//! timing or the CPU.
//!
//! # Same bits as the dense pass
//!
//! The loop does, for each loaded grain, the dense kernel's arithmetic
//! ([`kernel::scalar::grain`](super::kernel::scalar::grain)), and keeps the pass's sums
//! in the same order, so that a configuration whose numbers are all known gives the
//! dense pass's bits (tested in `tests/sparse.rs`):
//! - a grain without load adds `+0` to its lane total and writes `+0` outputs, which
//!   changes nothing, so skipping it changes no bit;
//! - the loaded grains of a row are visited in increasing column order within each
//!   parity of `j`. Lane `l` sums the columns `j = l (mod 8)`, all of one parity, so
//!   every lane total receives the same terms in the same order as in the dense
//!   kernel. The two parities are the two sub-lattices of docs/MODEL.md section 1
//!   (grain `j` feeds `j - 1` and `j + 1`), so visiting one list in order produces the
//!   next row's list of the other parity already sorted;
//! - the early exit, the rescaling (every loaded slot times `2^256`; the others are 0)
//!   and the wall grains' parts are the dense pass's, from the same values.

use core::hint::select_unpredictable;

use super::kernel::{rule_constant, scalar::grain};
use super::{
    LANES, RESCALE_BELOW, RESCALE_BITS, RESCALE_BY, Recorder, RowSource, Scratch, WallSplitter,
    add_wall_parts, lane_sum, scaled,
};
use crate::coefficients::QLaw;
use crate::error::Result;
use crate::lattice::SparseLattice;
use crate::simd::Simd;
use crate::wall::WallRule;
use rand::Rng;

/// A row is run grain by grain once fewer than `W / SPARSE_SHARE` of its grains carry
/// load: below that, visiting a loaded grain (a few nanoseconds, its number drawn one
/// at a time) costs less than the dense kernel's row (a fraction of a nanosecond a
/// grain, the whole row drawn). The same holds for a law with a fast bulk fill
/// ([`QLaw::FAST_FILL`]; a Beta law's step at L = 160 took the same time with one in
/// six, BENCHMARKS.md). For a law drawn one [`sample`](rand_distr::Distribution::sample)
/// call at a time, whose draws cost tens of nanoseconds, the whole row's draws cost
/// more than visits as soon as fewer than half the grains carry load:
/// [`DEAR_SPARSE_SHARE`].
pub(crate) const SPARSE_SHARE: usize = 16;
/// [`SPARSE_SHARE`] for a law that is neither [`QLaw::CHEAP`] nor [`QLaw::FAST_FILL`].
pub(crate) const DEAR_SPARSE_SHARE: usize = 2;

/// The pass's running sums, handed from the dense rows to the sparse ones and back.
pub(super) struct State {
    pub(super) lanes: [f64; LANES],
    pub(super) wall_lanes: [f64; LANES],
    pub(super) walls_total: f64,
    pub(super) exp: i64,
    pub(super) total: f64,
}

/// Whether fewer than `W / share` grains of the next row carry load, the slots counted
/// on `simd`'s copy of [`count_body`].
pub(super) fn few_loaded(
    simd: Simd,
    plus: &[f64],
    minus: &[f64],
    width: usize,
    share: usize,
) -> bool {
    // Enough loaded grains to stay dense: in a dense row the count passes it after the
    // first few chunks, so the scan stops there.
    let enough = width.div_ceil(share);
    let (p, m) = (&plus[..width], &minus[..width]);
    let mut loaded = 0;
    for (p, m) in p.chunks(8 * LANES).zip(m.chunks(8 * LANES)) {
        loaded += count_on(simd, p, m);
        if loaded >= enough {
            return false;
        }
    }
    loaded * share < width
}

/// [`count_body`] on `simd`.
#[inline]
fn count_on(simd: Simd, plus: &[f64], minus: &[f64]) -> usize {
    match simd {
        Simd::Scalar => scalar_count(plus, minus),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2(t) => t.count_loaded(plus, minus),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512(t) => t.count_loaded(plus, minus),
        #[cfg(target_arch = "aarch64")]
        Simd::Neon(t) => t.count_loaded(plus, minus),
    }
}

/// How many of the slots `j` carry load, `plus[j]` or `minus[j]` positive (the two of
/// one length). A load is never negative, so a slot carries load exactly when the bits
/// of its two inputs are not both zero (`+0`): integer operations on whole chunks,
/// which vectorise. Each instruction set's copy is this body compiled with it; a count
/// is exact, so every copy gives the same.
#[inline(always)]
fn count_body(plus: &[f64], minus: &[f64]) -> usize {
    plus.iter()
        .zip(minus)
        .map(|(p, m)| usize::from((p.to_bits() | m.to_bits()) != 0))
        .sum()
}

/// [`count_body`] for the target's baseline.
pub(crate) fn scalar_count(plus: &[f64], minus: &[f64]) -> usize {
    count_body(plus, minus)
}

/// [`count_body`] compiled with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) fn avx2_count(plus: &[f64], minus: &[f64]) -> usize {
    count_body(plus, minus)
}

/// [`count_body`] compiled with AVX-512 F, DQ and VL.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub(crate) fn avx512_count(plus: &[f64], minus: &[f64]) -> usize {
    count_body(plus, minus)
}

/// [`count_body`] compiled with NEON.
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
pub(crate) fn neon_count(plus: &[f64], minus: &[f64]) -> usize {
    count_body(plus, minus)
}

/// Rows `rows` of a pass (non-periodic sides), grain by grain. On entry `s.next_plus`
/// and `s.next_minus` hold the inputs of row `rows.start`, and `state` the pass's sums
/// before it.
pub(super) fn finish<S: RowSource, W: WallRule>(
    s: &mut Scratch,
    walls: &WallSplitter<'_, W>,
    source: &mut S,
    rc: f64,
    rows: core::ops::Range<usize>,
    state: &mut State,
    rec: Option<Recorder<'_>>,
) -> Result<()> {
    // The lists live in the scratch between passes (no allocation per pass).
    let mut lists = core::mem::take(&mut s.frontier);
    let result = run(s, &mut lists, walls, source, rc, rows, state, rec);
    s.frontier = lists;
    result
}

/// The loaded grains of the current and of the next row, by parity of `j`, each list
/// increasing.
#[derive(Debug, Clone, Default)]
pub(super) struct Lists {
    cur: [Frontier; 2],
    next: [Frontier; 2],
}

/// An increasing list of columns, pushed to without branches.
#[derive(Debug, Clone, Default)]
pub(super) struct Frontier {
    /// `W + 2` slots: at most `W` columns, and the slot a push that is not kept writes.
    buf: Vec<u32>,
    len: usize,
}

impl Frontier {
    fn reset(&mut self, width: usize) {
        if self.buf.len() < width + 2 {
            self.buf.resize(width + 2, 0);
        }
        self.len = 0;
    }

    fn clear(&mut self) {
        self.len = 0;
    }

    fn as_slice(&self) -> &[u32] {
        &self.buf[..self.len]
    }

    fn first(&self) -> Option<u32> {
        self.as_slice().first().copied()
    }

    fn last(&self) -> Option<u32> {
        self.as_slice().last().copied()
    }

    /// Appends `x` if `keep` (the slot is written either way).
    #[inline(always)]
    fn push_if(&mut self, x: u32, keep: bool) {
        self.buf[self.len] = x;
        self.len += usize::from(keep);
    }
}

#[allow(clippy::too_many_arguments)]
fn run<S: RowSource, W: WallRule>(
    s: &mut Scratch,
    lists: &mut Lists,
    walls: &WallSplitter<'_, W>,
    source: &mut S,
    rc: f64,
    rows: core::ops::Range<usize>,
    state: &mut State,
    mut rec: Option<Recorder<'_>>,
) -> Result<()> {
    let width = s.width;
    let c = rule_constant(rc);
    let last_lane = (width - 1) % LANES;
    let right_wall = (width - 1) as u32;
    for list in lists.next.iter_mut().chain(lists.cur.iter_mut()) {
        list.reset(width);
    }
    for j in 0..width {
        // `j < W < 2^32` (lattices hold at most 2^27 grains).
        lists.next[j % 2].push_if(j as u32, s.next_plus[j] != 0.0 || s.next_minus[j] != 0.0);
    }
    // The inputs of the row the dense kernel ran last: from here on every slot of the
    // four buffers is zero except the loaded ones.
    s.plus.fill(0.0);
    s.minus.fill(0.0);
    for n in rows {
        if state.total == 0.0 {
            break;
        }
        if state.total < 16.0 * RESCALE_BELOW && state.lanes.iter().all(|&v| v < RESCALE_BELOW) {
            state.walls_total += scaled(lane_sum(state.wall_lanes), state.exp);
            state.wall_lanes = [0.0; LANES];
            for &j in lists.next.iter().flat_map(Frontier::as_slice) {
                s.next_plus[j as usize] *= RESCALE_BY;
                s.next_minus[j as usize] *= RESCALE_BY;
            }
            state.exp -= i64::from(RESCALE_BITS);
        }
        core::mem::swap(&mut s.plus, &mut s.next_plus);
        core::mem::swap(&mut s.minus, &mut s.next_minus);
        core::mem::swap(&mut lists.cur, &mut lists.next);
        lists.next[0].clear();
        lists.next[1].clear();
        // The wall rule's fractions for the wall grains that carry load (columns 0 and
        // W - 1, both even: the first and the last of the even list); an unloaded wall
        // grain's parts are 0 whatever its fraction.
        let fl = if lists.cur[0].first() == Some(0) {
            let (a, q) = source.wall(n, 0)?;
            walls.fraction(0, n, a, q)?
        } else {
            0.0
        };
        let fr = if lists.cur[0].last() == Some(right_wall) {
            let (a, q) = source.wall(n, 1)?;
            walls.fraction(1, n, a, q)?
        } else {
            0.0
        };
        if let Some(r) = rec.as_mut() {
            for &j in lists.cur.iter().flat_map(Frontier::as_slice) {
                let j = j as usize;
                r.mantissa[n * width + j] = s.plus[j] + s.minus[j];
            }
        }
        let mut acc = [0.0f64; LANES];
        let mut grains = source.grains(n)?;
        let [even, odd] = &lists.cur;
        let (even, odd) = (even.as_slice(), odd.as_slice());
        let [next_even, next_odd] = &mut lists.next;
        let mut b = Buffers {
            plus: &mut s.plus,
            minus: &mut s.minus,
            next_plus: &mut s.next_plus,
            next_minus: &mut s.next_minus,
        };
        // The wall grains add `w * 0 = +0` to their lanes in the dense kernel: nothing.
        let (mut lo, mut hi) = (0, even.len());
        let mut wl = 0.0;
        if even.first() == Some(&0) {
            let (p, m) = b.take(0);
            wl = p + m;
            // What it sends upper-left goes into the wall (the parts below).
            let (_, right, _) = grain(p, m, 0.5, rc, c, true, fl);
            // `keep[1]` is all ones: it goes on to grain 1 of the next row.
            b.next_minus[1] = right;
            next_odd.push_if(1, right != 0.0);
            lo = 1;
        }
        let right_loaded = hi > lo && even[hi - 1] == right_wall;
        if right_loaded {
            hi -= 1;
        }
        grains.start(0);
        interior(
            &even[lo..hi],
            &mut grains,
            &mut acc,
            &mut b,
            next_odd,
            rc,
            c,
        )?;
        grains.finish();
        let mut wr = 0.0;
        if right_loaded {
            let j = width - 1;
            let (p, m) = b.take(j);
            wr = p + m;
            // What it sends upper-right goes into the wall (`keep[W]` is zero).
            let (left, _, _) = grain(p, m, 0.5, rc, c, true, 1.0 - fr);
            b.next_plus[j - 1] = left;
            let a = right_wall - 1;
            next_odd.push_if(a, left != 0.0 && next_odd.last() != Some(a));
        }
        grains.start(1);
        interior(odd, &mut grains, &mut acc, &mut b, next_even, rc, c)?;
        grains.finish();
        // Lane by lane: the lanes were just stored one by one (an 8-byte store forwards
        // to an 8-byte load, not to a wider one).
        for (lane, &a) in state.lanes.iter_mut().zip(&acc) {
            *lane = core::hint::black_box(a);
        }
        state.total = lane_sum(acc);
        if let Some(r) = rec.as_mut() {
            r.row_exp[n] = state.exp;
        }
        // The dense pass's wall parts (`Propagator::pass`), from the same values.
        let tl = wl * fl;
        let ir = wr * (1.0 - fr);
        let (take, inward) = ([tl, wr - ir], [wl - tl, ir]);
        if let Some(r) = rec.as_mut() {
            r.wall[n] = take;
        }
        add_wall_parts(
            &mut state.lanes,
            &mut state.wall_lanes,
            last_lane,
            take,
            inward,
        );
        state.total += inward[0] + inward[1];
    }
    Ok(())
}

/// The four load buffers of the pass.
struct Buffers<'a> {
    plus: &'a mut [f64],
    minus: &'a mut [f64],
    next_plus: &'a mut [f64],
    next_minus: &'a mut [f64],
}

impl Buffers<'_> {
    /// The inputs of grain `j`, its slots cleared.
    #[inline(always)]
    fn take(&mut self, j: usize) -> (f64, f64) {
        let pm = (self.plus[j], self.minus[j]);
        self.plus[j] = 0.0;
        self.minus[j] = 0.0;
        pm
    }
}

/// The bulk grains `list` of a row (increasing, one parity, none a wall grain): the
/// dense kernel's arithmetic for each (`scalar::row`, with `bulk = 1` and `keep` all
/// ones), the loads added to their lanes, the loaded grains of the next row pushed on
/// `next` in increasing order.
#[inline(always)]
fn interior<G: Grains>(
    list: &[u32],
    grains: &mut G,
    acc: &mut [f64; LANES],
    b: &mut Buffers<'_>,
    next: &mut Frontier,
    rc: f64,
    c: f64,
) -> Result<()> {
    let mut last = next.last().unwrap_or(u32::MAX);
    for &jj in list {
        let j = jj as usize;
        let (p, m) = b.take(j);
        let q = grains.q(j)?;
        let (left, right, w) = grain(p, m, q, rc, c, false, 0.0);
        // `w * 1`, as the dense kernel adds it.
        acc[j % LANES] += w;
        b.next_plus[j - 1] = left;
        b.next_minus[j + 1] = right;
        // Grain `j - 2` of this list may have pushed `j - 1` already. No branches: which
        // way the load goes follows the numbers.
        let (a, z) = (jj - 1, jj + 1);
        let push_a = (left != 0.0) & (last != a);
        next.push_if(a, push_a);
        last = select_unpredictable(push_a, a, last);
        let push_z = right != 0.0;
        next.push_if(z, push_z);
        last = select_unpredictable(push_z, z, last);
    }
    Ok(())
}

/// The rows of a [`SparseLattice`], each number drawn when first read; a row the pass
/// runs densely has all its numbers drawn.
#[derive(Debug)]
pub struct SparseRows<'a, D, R: ?Sized> {
    pub(super) lattice: &'a mut SparseLattice<D>,
    pub(super) rng: &'a mut R,
}

impl<D: QLaw, R: Rng + ?Sized> RowSource for SparseRows<'_, D, R> {
    const SPARSE: bool = true;
    const SPARSE_SHARE: usize = if D::CHEAP || D::FAST_FILL {
        SPARSE_SHARE
    } else {
        DEAR_SPARSE_SHARE
    };

    type Grains<'b>
        = crate::lattice::SparseGrains<'b, D, R>
    where
        Self: 'b;

    #[inline]
    fn row(&mut self, n: usize) -> Result<(&[f64], [f64; 2])> {
        self.lattice.read_row(n, self.rng)
    }

    #[inline]
    fn grains(&mut self, n: usize) -> Result<Self::Grains<'_>> {
        Ok(self.lattice.grains(n, self.rng))
    }

    #[inline]
    fn wall(&mut self, n: usize, side: usize) -> Result<(f64, f64)> {
        let a = self.lattice.read_wall(n, side, self.rng);
        let j = super::wall_column(self.lattice.lattice().width(), side);
        Ok((a, self.lattice.read_q(n, j, self.rng)?))
    }
}

/// A row's coefficients, one grain at a time.
pub trait Grains {
    /// Begins a walk over the grains of one parity of columns, in increasing order.
    #[inline]
    fn start(&mut self, parity: usize) {
        let _ = parity;
    }
    /// `q` of grain `j` (columns increasing within a walk).
    fn q(&mut self, j: usize) -> Result<f64>;
    /// Ends the walk.
    #[inline]
    fn finish(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Kernel;

    /// Every path counts the slots with a positive input on either side, subnormal
    /// loads included, on slices of every length around the vector widths; and
    /// `few_loaded` switches at the same count on every path: one loaded grain fewer
    /// than `W / share` is few, `W / share` (rounded up) is not.
    #[test]
    fn every_path_counts_the_loaded_slots() {
        let values = [
            0.0,
            0.0,
            0.0,
            1.0,
            0.5,
            5e-324,
            f64::MIN_POSITIVE / 4.0,
            1e300,
        ];
        let pick = |k: usize| values[(k.wrapping_mul(0x9E37_79B9) >> 7) % values.len()];
        let plus: Vec<f64> = (0..700).map(pick).collect();
        let minus: Vec<f64> = (0..700).map(|k| pick(k + 1000)).collect();
        for len in [0, 1, 3, 4, 7, 8, 9, 16, 63, 64, 65, 601, 700] {
            let (p, m) = (&plus[..len], &minus[..len]);
            let want = (0..len).filter(|&j| p[j] > 0.0 || m[j] > 0.0).count();
            assert_eq!(scalar_count(p, m), want, "length {len}");
            for kernel in Kernel::available() {
                let simd = Simd::new(kernel).expect("available");
                assert_eq!(count_on(simd, p, m), want, "{kernel}, length {len}");
            }
        }
        let (width, share): (usize, usize) = (601, SPARSE_SHARE);
        let threshold = width.div_ceil(share);
        for loaded in [0, 1, threshold - 1, threshold, threshold + 1, width] {
            // The loaded grains spread over the row, one side or the other.
            let mut p = vec![0.0; width];
            let mut m = vec![0.0; width];
            for k in 0..loaded {
                let j = k * width / loaded.max(1);
                if k % 2 == 0 {
                    p[j] = 0.25
                } else {
                    m[j] = 5e-324
                }
            }
            for kernel in Kernel::available() {
                let simd = Simd::new(kernel).expect("available");
                assert_eq!(
                    few_loaded(simd, &p, &m, width, share),
                    loaded < threshold,
                    "{kernel}, {loaded} loaded grains"
                );
            }
        }
    }
}
