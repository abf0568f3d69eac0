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

use super::kernel::{rule_constant, scalar::grain};
use super::{
    LANES, RESCALE_BELOW, RESCALE_BITS, RESCALE_BY, Recorder, RowSource, Scratch, WallSplitter,
    add_wall_parts, lane_sum, scaled,
};
use crate::coefficients::QLaw;
use crate::error::Result;
use crate::lattice::SparseLattice;
use crate::wall::WallRule;
use rand::Rng;

/// A row is run grain by grain once fewer than `W / SPARSE_SHARE` of its grains carry
/// load: below that, visiting a loaded grain (a few nanoseconds, its number drawn one
/// at a time) costs less than the dense kernel's row (a fraction of a nanosecond a
/// grain, the whole row drawn).
pub(crate) const SPARSE_SHARE: usize = 8;

/// The pass's running sums, handed from the dense rows to the sparse ones and back.
pub(super) struct State {
    pub(super) lanes: [f64; LANES],
    pub(super) wall_lanes: [f64; LANES],
    pub(super) walls_total: f64,
    pub(super) exp: i64,
    pub(super) total: f64,
}

/// Whether fewer than `W / SPARSE_SHARE` grains of the next row carry load.
pub(super) fn few_loaded(plus: &[f64], minus: &[f64], width: usize) -> bool {
    let loaded = plus[..width]
        .iter()
        .zip(&minus[..width])
        .filter(|&(&p, &m)| p != 0.0 || m != 0.0)
        .count();
    loaded * SPARSE_SHARE < width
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
    cur: [Vec<u32>; 2],
    next: [Vec<u32>; 2],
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
        list.clear();
    }
    for j in 0..width {
        if s.next_plus[j] != 0.0 || s.next_minus[j] != 0.0 {
            // `j < W < 2^32` (lattices hold at most 2^27 grains).
            lists.next[j % 2].push(j as u32);
        }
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
            for &j in lists.next.iter().flatten() {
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
        let fl = if lists.cur[0].first() == Some(&0) {
            let (a, q) = source.wall(n, 0)?;
            walls.fraction(0, n, a, q)?
        } else {
            0.0
        };
        let fr = if lists.cur[0].last() == Some(&right_wall) {
            let (a, q) = source.wall(n, 1)?;
            walls.fraction(1, n, a, q)?
        } else {
            0.0
        };
        let wall_q = [fl, 1.0 - fr];
        let mut acc = [0.0f64; LANES];
        let (mut wl, mut wr) = (0.0, 0.0);
        for parity in 0..2 {
            let (cur, next) = (&lists.cur[parity], &mut lists.next[1 - parity]);
            for &jj in cur {
                let j = jj as usize;
                let (p, m) = (s.plus[j], s.minus[j]);
                s.plus[j] = 0.0;
                s.minus[j] = 0.0;
                // The next row's grains `j - 1` and `j + 1` share these cache lines.
                source.prefetch(n + 1, j);
                let b = s.bulk[j];
                let wall = b == 0.0;
                let (q, qwall) = if wall {
                    (
                        0.5,
                        if s.side[j] < 0.0 {
                            wall_q[0]
                        } else {
                            wall_q[1]
                        },
                    )
                } else {
                    (source.q(n, j)?, 0.0)
                };
                // The dense kernel's arithmetic for this grain (`scalar::row`).
                let (left, right, w) = grain(p, m, q, rc, c, wall, qwall);
                acc[j % LANES] += w * b;
                if j == 0 {
                    wl = p + m;
                } else {
                    s.next_plus[j - 1] = left;
                    if left != 0.0 && next.last() != Some(&(jj - 1)) {
                        next.push(jj - 1);
                    }
                }
                if j + 1 == width {
                    wr = p + m;
                }
                let right = f64::from_bits(right.to_bits() & s.keep[j + 1].to_bits());
                s.next_minus[j + 1] = right;
                if right != 0.0 {
                    next.push(jj + 1);
                }
                if let Some(r) = rec.as_mut() {
                    r.mantissa[n * width + j] = p + m;
                }
            }
        }
        state.lanes = acc;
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

/// The rows of a [`SparseLattice`], each number drawn when first read; a row the pass
/// runs densely has all its numbers drawn.
pub(super) struct SparseRows<'a, D, R: ?Sized> {
    pub(super) lattice: &'a mut SparseLattice<D>,
    pub(super) rng: &'a mut R,
}

impl<D: QLaw, R: Rng + ?Sized> RowSource for SparseRows<'_, D, R> {
    const SPARSE: bool = true;

    #[inline]
    fn row(&mut self, n: usize) -> Result<(&[f64], [f64; 2])> {
        self.lattice.read_row(n, self.rng)
    }

    #[inline]
    fn q(&mut self, n: usize, j: usize) -> Result<f64> {
        self.lattice.read_q(n, j, self.rng)
    }

    #[inline(always)]
    fn prefetch(&self, n: usize, j: usize) {
        self.lattice.prefetch_q(n, j);
    }

    #[inline]
    fn wall(&mut self, n: usize, side: usize) -> Result<(f64, f64)> {
        let a = self.lattice.read_wall(n, side, self.rng);
        let j = if side == 0 {
            0
        } else {
            self.lattice.lattice().width() - 1
        };
        Ok((a, self.lattice.read_q(n, j, self.rng)?))
    }
}
