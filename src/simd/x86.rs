//! x86-64: the AVX2 and AVX-512 tokens, the calls of the copies compiled for them, and
//! vector loads and stores of fixed-size arrays.
//!
//! Every copy for AVX-512 is compiled with the one feature set
//! `avx512f,avx512dq,avx512vl` that [`Avx512::new`] checks; every copy for AVX2 with
//! `avx2`. A copy's body is safe Rust: inside a function compiled with a feature, the
//! arithmetic intrinsics of that feature are safe calls.

use crate::coefficients::simd::copies as coefficients;
use crate::propagator::kernel::avx2;
use crate::propagator::kernel::avx512;
use crate::propagator::kernel::rows::{RowFractions, RowsIn, RowsState};
use crate::propagator::sparse;
use crate::rng::simd::copies as rng;

/// Proof that this CPU has AVX2: made only by [`Avx2::new`], after the check, and from
/// the cache of that check (`Simd::detected`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Avx2(pub(super) ());

/// Proof that this CPU has AVX-512 F, DQ and VL: made only by [`Avx512::new`], after the
/// check, and from the cache of that check (`Simd::detected`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Avx512(pub(super) ());

token_copies!(
    Avx2,
    "AVX2",
    avx2::row,
    rng::fill_avx2,
    coefficients::avx2_rows,
    coefficients::avx2_words,
    coefficients::avx2_order,
    sparse::avx2_count
);

token_copies!(
    Avx512,
    "AVX-512 F, DQ and VL",
    avx512::row,
    rng::fill_avx512,
    coefficients::avx512_rows,
    coefficients::avx512_words,
    coefficients::avx512_order,
    sparse::avx512_count
);

impl Avx2 {
    /// The token, if this CPU has AVX2.
    pub(crate) fn new() -> Option<Self> {
        std::arch::is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }

    /// [`avx2::rows`]: the threshold's sign `POSITIVE_RC`, buffers of `BUF`.
    #[inline]
    pub(crate) fn propagate_rows<const POSITIVE_RC: bool, const BUF: usize, F: RowFractions>(
        self,
        block: &RowsIn<'_>,
        fractions: &F,
        state: &mut RowsState<'_>,
    ) -> usize {
        // SAFETY: the token exists, so this CPU has AVX2 (`Avx2::new`), the only
        // precondition of calling a function compiled with it enabled.
        unsafe { avx2::rows::<POSITIVE_RC, BUF, F>(block, fractions, state) }
    }
}

impl Avx512 {
    /// The token, if this CPU has AVX-512 F, DQ and VL.
    pub(crate) fn new() -> Option<Self> {
        (std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl"))
        .then_some(Avx512(()))
    }

    /// [`avx512::rows`]: `C` chunks a row, the threshold's sign `POSITIVE_RC`.
    #[inline]
    pub(crate) fn propagate_rows<const C: usize, const POSITIVE_RC: bool, F: RowFractions>(
        self,
        block: &RowsIn<'_>,
        fractions: &F,
        state: &mut RowsState<'_>,
    ) -> usize {
        // SAFETY: the token exists, so this CPU has AVX-512 F, DQ and VL
        // (`Avx512::new`), the only precondition of calling a function compiled with
        // them enabled.
        unsafe { avx512::rows::<C, POSITIVE_RC, F>(block, fractions, state) }
    }
}

pub(crate) mod mem;
