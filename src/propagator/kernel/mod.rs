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
pub(crate) mod rows;
pub(crate) mod scalar;
#[cfg(test)]
mod tests;

pub(crate) use rows::*;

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
/// The register kernel: a block of rows with the row kept close (in registers with
/// AVX-512, up to 64 padded grains a row; in L1 with AVX2, up to
/// [`avx2::ROWS_MAX_STRIDE`]), the per-row bookkeeping of the pass done inline; the
/// same results, bit for bit, as the row kernel called once per row by the pass. The
/// pass gathers each block's rows and wall fractions first (`Propagator::pass`).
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

    /// The rows of `block`, from and back to `state`, with the wall fractions of
    /// `fractions`; returns the rows propagated (fewer than the block's if the load
    /// dies out, or if the wall rule fails at the next row). Not generic and not
    /// inlined: every copy of the register kernels is compiled once, in this crate,
    /// whatever the pass's row source, q law and wall rule.
    #[inline(never)]
    pub(crate) fn run(
        self,
        block: &RowsIn<'_>,
        fractions: &Fractions<'_>,
        state: &mut RowsState<'_>,
    ) -> usize {
        match fractions {
            Fractions::Given(f) => self.run_with(block, f, state),
            Fractions::Anchoring(f) => self.run_with(block, f, state),
        }
    }

    /// [`run`](Self::run) with the fractions of `F`.
    #[inline(always)]
    fn run_with<F: RowFractions>(
        self,
        block: &RowsIn<'_>,
        fractions: &F,
        state: &mut RowsState<'_>,
    ) -> usize {
        let (t, chunks) = match self {
            RowsKernel::Avx2(t) => {
                // The smallest buffers that hold the row (`avx2::ROWS_BUFFERS`).
                const B: [usize; 3] = avx2::ROWS_BUFFERS;
                let need = state.plus.len() + 2 * 4;
                let (f, s) = (fractions, state);
                return match (block.rc > 0.0, need) {
                    (true, n) if n <= B[0] => t.propagate_rows::<true, { B[0] }, F>(block, f, s),
                    (true, n) if n <= B[1] => t.propagate_rows::<true, { B[1] }, F>(block, f, s),
                    (true, _) => t.propagate_rows::<true, { B[2] }, F>(block, f, s),
                    (false, n) if n <= B[0] => t.propagate_rows::<false, { B[0] }, F>(block, f, s),
                    (false, n) if n <= B[1] => t.propagate_rows::<false, { B[1] }, F>(block, f, s),
                    (false, _) => t.propagate_rows::<false, { B[2] }, F>(block, f, s),
                };
            }
            RowsKernel::Avx512(t, chunks) => (t, chunks),
        };
        macro_rules! chunks {
            ($($c:literal)*) => {
                match (chunks, block.rc > 0.0) {
                    $(
                        ($c, true) => t.propagate_rows::<$c, true, F>(block, fractions, state),
                        ($c, false) => t.propagate_rows::<$c, false, F>(block, fractions, state),
                    )*
                    _ => unreachable!("1 to 8 chunks (`RowsKernel::new`)"),
                }
            };
        }
        chunks!(1 2 3 4 5 6 7 8)
    }
}
