//! What the row kernels take and give: a row's inputs, the block of rows and the
//! carried state of the register kernels, the rule's constant and the checks every
//! copy makes.

use crate::geometry::LANES;
#[cfg(target_arch = "x86_64")]
use crate::propagator::balance::scaled;
#[cfg(target_arch = "x86_64")]
use crate::wall::{AnchoringWall, WallGrain, WallRule, is_fraction};

/// A row whose lane totals (in internal units; see `Propagator::pass`) all fall below
/// `2^-RESCALE_BITS` is multiplied by `2^RESCALE_BITS`, exactly, and the row's exponent
/// is lowered to match. Row totals thus stay within `[2^-256, W]`, and a grain's load
/// underflows only if it is below `2^-818` times its row's total.
pub(crate) const RESCALE_BITS: i32 = 256;
/// `2^-RESCALE_BITS`, built from its bit pattern so that it is exact.
pub(crate) const RESCALE_BELOW: f64 = f64::from_bits(((1023 - RESCALE_BITS) as u64) << 52);
/// `2^RESCALE_BITS`, exact.
pub(crate) const RESCALE_BY: f64 = f64::from_bits(((1023 + RESCALE_BITS) as u64) << 52);

/// The sum of the lane totals of a pass, in the order of every kernel:
/// `((a0 + a4) + (a2 + a6)) + ((a1 + a5) + (a3 + a7))`.
#[inline]
pub(crate) fn lane_sum(a: [f64; LANES]) -> f64 {
    let a = [a[0] + a[4], a[1] + a[5], a[2] + a[6], a[3] + a[7]];
    (a[0] + a[2]) + (a[1] + a[3])
}

/// The largest `R_c` whose [`rule_constant`] rounds to 1. For two doubles
/// `m > p >= 0`, `(m - p) / (m + p) > 2^-54` (the smallest ratio is
/// `2^-54 / (1 - 2^-54)`, at `p = 2^(e+1) - ulp`, `m = 2^(e+1)`), so for
/// `0 < R_c <= 2^-54` the exact rule sends everything upper-right exactly when
/// `m > p`, upper-left exactly when `p > m`, and splits a tie with q; with `c = 1`
/// the tests `m >= c p` and `p >= c m` do exactly that, provided a tie, which meets
/// both, splits with q (MODEL.md section 3), as it does at `R_c = 0`.
#[cfg(test)]
pub(crate) const TINY_THRESHOLD: f64 = f64::from_bits((1023 - 54) << 52);

/// The arching rule's constant for `R_c > 0`. A bulk grain with inputs `p` (from
/// the lower right) and `m` (from the lower left) sends everything upper-right when
/// `(m - p) / (m + p) >= R_c`, that is when `m (1 - R_c) >= p (1 + R_c)`: every
/// kernel tests `m >= c p` (and `p >= c m` for upper-left) with
/// `c = (1 + R_c) / (1 - R_c)`, two multiplications and no subtraction. For
/// `R_c = 1`, `c` is the largest double (only a grain fed from one side, up to
/// ratios of inputs below `2^-1024`), for `R_c > 1` infinity (the rule is off: `inf
/// * p` exceeds any load, and `inf * 0` is NaN, for which the tests are false).
#[inline]
pub(crate) fn rule_constant(rc: f64) -> f64 {
    if rc < 1.0 {
        (1.0 + rc) / (1.0 - rc)
    } else if rc == 1.0 {
        f64::MAX
    } else {
        f64::INFINITY
    }
}

/// One row's inputs. All slices are `stride` long, a multiple of [`LANES`].
pub(crate) struct RowIn<'a> {
    /// `plus[j]`: what grain `j` receives from its lower-right neighbour.
    pub(crate) plus: &'a [f64],
    /// `minus[j]`: what grain `j` receives from its lower-left neighbour.
    pub(crate) minus: &'a [f64],
    /// The row's coefficients.
    pub(crate) q: &'a [f64],
    /// 1 at bulk grains (the arching rule applies), 0 elsewhere.
    pub(crate) bulk: &'a [f64],
    /// Negative at the left wall grain: which of `wall_q` a non-bulk grain uses.
    pub(crate) side: &'a [f64],
    /// Bit masks (all ones or zero) applied to `next_minus`.
    pub(crate) keep: &'a [f64],
    /// The threshold `R_c` (capped at 2).
    pub(crate) rc: f64,
    /// The fraction sent upper-left by a non-bulk grain: `[left side, right side]`.
    pub(crate) wall_q: [f64; 2],
    /// Grains `j` that are bulk grains with `keep[j + 1]` all ones ([`plain_grains`]):
    /// a copy may skip the wall and mask operations there, which change nothing.
    pub(crate) plain: core::ops::Range<usize>,
}

/// The first run of grains `j` with `bulk[j] = 1` and `keep[j + 1]` all ones (so
/// `j + 1 < stride`), for [`RowIn::plain`].
pub(crate) fn plain_grains(bulk: &[f64], keep: &[f64]) -> core::ops::Range<usize> {
    let ok = |j: usize| bulk[j] == 1.0 && keep.get(j + 1).is_some_and(|k| k.to_bits() == u64::MAX);
    let start = (0..bulk.len()).find(|&j| ok(j)).unwrap_or(0);
    let end = (start..bulk.len()).find(|&j| !ok(j)).unwrap_or(bulk.len());
    start..end.max(start)
}

#[cfg(target_arch = "x86_64")]
/// One call of a register kernel: the row masks, all `stride` long (a multiple of
/// [`LANES`]), and the block of rows it propagates, whose numbers the pass gathered
/// before the call (the kernels are not generic: the wall rule and the row source stay
/// out of them, and the row loop makes no call but the rare rescaling).
pub(crate) struct RowsIn<'a> {
    /// 1 at bulk grains, 0 elsewhere.
    pub(crate) bulk: &'a [f64],
    /// Negative at the left wall grain.
    pub(crate) side: &'a [f64],
    /// Bit masks (all ones or zero) applied to `next_minus`.
    pub(crate) keep: &'a [f64],
    /// The threshold `R_c` (capped at 2).
    pub(crate) rc: f64,
    /// The lattice width `W` (odd and below `stride` with periodic sides).
    pub(crate) width: usize,
    /// Periodic sides: the pass's wrap of the outputs, done in registers.
    pub(crate) periodic: bool,
    /// The block's rows' coefficients, one padded stride a row.
    pub(crate) q: &'a [f64],
}

#[cfg(target_arch = "x86_64")]
/// Where a register kernel takes each row's `wall_q` from: the fraction sent
/// upper-left by a non-bulk grain, `[left side, right side]` (the wall rule's `fl` and
/// `1 - fr`).
pub(crate) enum Fractions<'a> {
    /// Given, one pair a row of the block (the pass asked the wall rule for them).
    Given(Given<'a>),
    /// The crate's [`AnchoringWall`], computed in the row loop.
    Anchoring(Anchoring<'a>),
}

#[cfg(target_arch = "x86_64")]
/// A row's `wall_q` for the register kernels, which are compiled for the two sources
/// of [`Fractions`] only.
pub(crate) trait RowFractions {
    /// The rows of the block.
    fn rows(&self) -> usize;
    /// Row `i` of the block's `wall_q` (its coefficients `q`), or `None` if the wall
    /// rule fails there (no error value: the kernel stops before the row, and the pass
    /// makes the error).
    fn wall_q(&self, i: usize, q: &[f64]) -> Option<[f64; 2]>;
}

#[cfg(target_arch = "x86_64")]
/// Fractions given, one pair a row.
pub(crate) struct Given<'a>(pub(crate) &'a [[f64; 2]]);

#[cfg(target_arch = "x86_64")]
impl RowFractions for Given<'_> {
    #[inline(always)]
    fn rows(&self) -> usize {
        self.0.len()
    }

    #[inline(always)]
    fn wall_q(&self, i: usize, _: &[f64]) -> Option<[f64; 2]> {
        self.0.get(i).copied()
    }
}

#[cfg(target_arch = "x86_64")]
/// The fractions of the crate's [`AnchoringWall`] (its own `wall_fraction`, checked as
/// the pass checks every rule's): computed in the kernel's row loop, where they cost
/// no time of their own beside the loads' arithmetic.
pub(crate) struct Anchoring<'a> {
    /// The block's rows' wall numbers.
    pub(crate) a: &'a [[f64; 2]],
    /// The block's first row.
    pub(crate) first_row: usize,
    /// The lattice's height `H`.
    pub(crate) height: usize,
    /// The lattice's width `W`.
    pub(crate) width: usize,
    /// The walls' jamming ability.
    pub(crate) alpha: f64,
}

#[cfg(target_arch = "x86_64")]
impl RowFractions for Anchoring<'_> {
    #[inline(always)]
    fn rows(&self) -> usize {
        self.a.len()
    }

    #[inline(always)]
    fn wall_q(&self, i: usize, q: &[f64]) -> Option<[f64; 2]> {
        let a = *self.a.get(i)?;
        let row = self.first_row + i;
        let [left, right] = WallGrain::of_row(self.width, row, self.height, self.alpha, q, a);
        let fl = AnchoringWall.wall_fraction(&left);
        let fr = AnchoringWall.wall_fraction(&right);
        (is_fraction(fl) && is_fraction(fr)).then_some([fl, 1.0 - fr])
    }
}

#[cfg(target_arch = "x86_64")]
/// What a register kernel carries from row to row, from one call to the next: the
/// next row's inputs, the pass's lane sums and its rescaling. A call stops early,
/// before a row, when no lane is positive (the rest is never read, nor drawn).
pub(crate) struct RowsState<'a> {
    /// The next row's `plus`, `stride` long.
    pub(crate) plus: &'a mut [f64],
    /// The next row's `minus`, `stride` long.
    pub(crate) minus: &'a mut [f64],
    /// The lane totals of the load entering the next row.
    pub(crate) lanes: [f64; LANES],
    /// The walls' lane sums since the last rescaling.
    pub(crate) wall_lanes: [f64; LANES],
    /// The walls' total before the last rescaling, in true units.
    pub(crate) walls_total: f64,
    /// The pass's exponent: a true load is a stored one times `2^exp`.
    pub(crate) exp: i64,
}

#[cfg(target_arch = "x86_64")]
impl RowsState<'_> {
    /// Whether the load entering the next row is positive: some lane is (the test
    /// of every kernel before a row, `lane != 0` and not NaN).
    #[inline]
    pub(crate) fn carries_load(&self) -> bool {
        self.lanes.iter().any(|&v| v.abs() > 0.0)
    }

    /// Before a kernel rescales a row's inputs by `2^RESCALE_BITS`: adds the walls'
    /// lane sums since the last rescaling (`wall_lanes`, in the units before it) to the
    /// walls' total, and lowers the exponent. Out of line: rare, and the row loops
    /// keep their registers without it.
    #[cold]
    #[inline(never)]
    pub(crate) fn rescale(&mut self, wall_lanes: [f64; LANES]) {
        self.walls_total += scaled(lane_sum(wall_lanes), self.exp);
        self.exp -= i64::from(RESCALE_BITS);
    }
}

/// Panics unless every slice has the row's padded stride.
#[inline(always)]
pub(crate) fn check_lengths(row: &RowIn<'_>, next_plus: &[f64], next_minus: &[f64]) -> usize {
    let stride = row.plus.len();
    assert!(
        stride.is_multiple_of(LANES)
            && [
                row.minus.len(),
                row.q.len(),
                row.bulk.len(),
                row.side.len(),
                row.keep.len(),
                next_plus.len(),
                next_minus.len(),
            ]
            .iter()
            .all(|&n| n == stride),
        "kernel slices of one padded stride"
    );
    stride
}
