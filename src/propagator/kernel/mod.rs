//! The propagation kernels: the arching rule over a row, one copy per instruction set.
//!
//! [`scalar`] is **the definition** of the rule and of the kernels' arithmetic (its
//! `grain`); every other copy ([`avx2`], [`avx512`], [`neon`]) must give its bits on
//! every input, which the tests below and `tests/kernels.rs` check on every path the
//! CPU has, over random rows and the edge cases (R_c = 0, tiny R_c, R_c = 1, R_c > 1,
//! exact ties, one-sided and subnormal loads). The copies are safe Rust compiled with
//! `#[target_feature]`; they are called through the tokens of [`crate::simd`], which
//! hold the crate's only `unsafe`.
//!
//! The copies do the same IEEE operations in the same order: no FMA (Rust never fuses
//! `a * b + c` on its own), selects instead of branches, lane totals in eight fixed
//! accumulators combined in a fixed order ([`lane_sum`](super::lane_sum)).
//!
//! # When the model changes
//!
//! A change to the bulk rule (docs/MODEL.md section 3) is made in these places, and
//! nowhere else:
//! 1. `scalar::grain`, the definition, and its docs;
//! 2. the rule of each copy: `avx2::rule`, `avx512::rule`, `neon::rule` (the same
//!    operations on vectors);
//! 3. [`rule_constant`], if the threshold's constant changes;
//! 4. the literal reference propagator of the tests (`tests/common/reference.rs`),
//!    which must then agree with all of the above.
//!
//! A change to the wall rules is made in `crate::wall` only: the kernels take the wall
//! rule's fraction as data (`wall_q`).

use crate::geometry::LANES;
use crate::simd::Simd;

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
#[cfg(target_arch = "aarch64")]
pub(crate) mod neon;
pub(crate) mod scalar;
#[cfg(test)]
mod tests;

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

/// The row kernel of a path: [`scalar::row`]'s contract, on the path's copy.
///
/// Arguments: the row, then its outputs, already in the next row's input layout:
/// `next_plus[j]` = what grain `j + 1` sends upper-left, `next_minus[j]` = what grain
/// `j - 1` sends upper-right (0 for `j = 0`), masked with `keep`; the lane totals of
/// the bulk grains' loads (lane `l`: columns `j = l mod 8`, chunk by chunk). Returns
/// their [`lane_sum`](super::lane_sum) and what grain 0 sends upper-left (which has no
/// slot).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowKernel(pub(crate) Simd);

impl RowKernel {
    /// One row.
    #[inline]
    pub(crate) fn run(
        self,
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        match self.0 {
            Simd::Scalar => scalar::row(row, next_plus, next_minus, lanes),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2(t) => t.propagate_row(row, next_plus, next_minus, lanes),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512(t) => t.propagate_row(row, next_plus, next_minus, lanes),
            #[cfg(target_arch = "aarch64")]
            Simd::Neon(t) => t.propagate_row(row, next_plus, next_minus, lanes),
        }
    }
}

#[cfg(target_arch = "x86_64")]
/// What [`RowFeed::row`] gives the register kernel for one row.
pub(crate) struct RowStart<'a> {
    /// The row's coefficients, `stride` long.
    pub(crate) q: &'a [f64],
    /// The fraction sent upper-left by a non-bulk grain: `[left side, right side]`.
    pub(crate) wall_q: [f64; 2],
}

#[cfg(target_arch = "x86_64")]
/// The pass's bookkeeping between rows, called by the register kernel.
///
/// The feed is infallible inside the kernels: a failure (a row not drawn, a wall rule
/// out of range) is kept by the feed, which returns `None`, and the kernel stops. No
/// error value lives in the row loop, so the kernel keeps its registers (an error, with
/// its drop glue, in the loop made every row spill to the stack).
pub(crate) trait RowFeed {
    /// Row `n`'s numbers (called only for rows the load reaches), or `None` after a
    /// failure that the feed keeps.
    fn row(&mut self, n: usize) -> Option<RowStart<'_>>;
    /// Before the kernel rescales a row's inputs by `2^RESCALE_BITS`: the walls'
    /// lane sums since the last rescaling, in the units before it.
    fn rescale(&mut self, wall_lanes: [f64; LANES]);
}

#[cfg(target_arch = "x86_64")]
/// The register kernel's inputs: row 1's inputs and the row masks, all `stride`
/// long (a multiple of [`LANES`]), and the pass's sums after row 0.
pub(crate) struct RowsIn<'a> {
    /// Row 1's `plus`.
    pub(crate) plus: &'a [f64],
    /// Row 1's `minus`.
    pub(crate) minus: &'a [f64],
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
    /// Rows `1..n_rows` are propagated.
    pub(crate) n_rows: usize,
    /// The lane totals of the load entering row 1.
    pub(crate) lanes: [f64; LANES],
    /// The walls' lane sums of row 0.
    pub(crate) wall_lanes: [f64; LANES],
}

#[cfg(target_arch = "x86_64")]
/// What the register kernel leaves: the lane totals of the load the last row
/// propagated sends on (all zero if the load died out), and the walls' lane sums
/// since the last rescaling.
pub(crate) struct RowsOut {
    pub(crate) lanes: [f64; LANES],
    pub(crate) wall_lanes: [f64; LANES],
}

#[cfg(target_arch = "x86_64")]
/// The register kernel: rows `1..n_rows` with the row kept close (in registers with
/// AVX-512, up to 64 padded grains a row; in L1 with AVX2, up to
/// [`avx2::ROWS_MAX_STRIDE`]), the per-row bookkeeping of the pass done inline; the
/// same results, bit for bit, as the row kernel called once per row by the pass.
#[derive(Debug, Clone, Copy)]
pub(crate) enum RowsKernel {
    /// [`avx512::rows`], with the chunks of [`LANES`] grains a row, 1 to 8.
    Avx512(crate::simd::x86::Avx512, usize),
    /// [`avx2::rows`].
    Avx2(crate::simd::x86::Avx2),
}

#[cfg(target_arch = "x86_64")]
impl RowsKernel {
    /// The register kernel of a path for a padded stride, if there is one.
    #[inline]
    pub(crate) fn new(simd: Simd, stride: usize) -> Option<Self> {
        if !stride.is_multiple_of(LANES) {
            return None;
        }
        match simd {
            Simd::Avx512(token) if (1..=8).contains(&(stride / LANES)) => {
                Some(RowsKernel::Avx512(token, stride / LANES))
            }
            Simd::Avx2(token) if (LANES..=avx2::ROWS_MAX_STRIDE).contains(&stride) => {
                Some(RowsKernel::Avx2(token))
            }
            _ => None,
        }
    }

    /// Rows `1..start.n_rows`.
    #[inline]
    pub(crate) fn run<F: RowFeed>(self, start: &RowsIn<'_>, feed: &mut F) -> RowsOut {
        let (t, chunks) = match self {
            RowsKernel::Avx2(t) => {
                // The smallest buffers that hold the row (`avx2::ROWS_BUFFERS`).
                const B: [usize; 3] = avx2::ROWS_BUFFERS;
                let need = start.plus.len() + 2 * 4;
                return match (start.rc > 0.0, need) {
                    (true, n) if n <= B[0] => t.propagate_rows::<true, { B[0] }, F>(start, feed),
                    (true, n) if n <= B[1] => t.propagate_rows::<true, { B[1] }, F>(start, feed),
                    (true, _) => t.propagate_rows::<true, { B[2] }, F>(start, feed),
                    (false, n) if n <= B[0] => t.propagate_rows::<false, { B[0] }, F>(start, feed),
                    (false, n) if n <= B[1] => t.propagate_rows::<false, { B[1] }, F>(start, feed),
                    (false, _) => t.propagate_rows::<false, { B[2] }, F>(start, feed),
                };
            }
            RowsKernel::Avx512(t, chunks) => (t, chunks),
        };
        macro_rules! chunks {
            ($($c:literal)*) => {
                match (chunks, start.rc > 0.0) {
                    $(
                        ($c, true) => t.propagate_rows::<$c, true, F>(start, feed),
                        ($c, false) => t.propagate_rows::<$c, false, F>(start, feed),
                    )*
                    _ => unreachable!("1 to 8 chunks (`RowsKernel::new`)"),
                }
            };
        }
        chunks!(1 2 3 4 5 6 7 8)
    }
}

/// Panics unless every slice has the row's padded stride.
#[inline(always)]
fn check_lengths(row: &RowIn<'_>, next_plus: &[f64], next_minus: &[f64]) -> usize {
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
