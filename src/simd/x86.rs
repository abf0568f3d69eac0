//! x86-64: the AVX2 and AVX-512 tokens, the calls of the copies compiled for them, and
//! vector loads and stores of fixed-size arrays.
//!
//! Every copy for AVX-512 is compiled with the one feature set
//! `avx512f,avx512dq,avx512vl` that [`Avx512::new`] checks; every copy for AVX2 with
//! `avx2`. A copy's body is safe Rust: inside a function compiled with a feature, the
//! arithmetic intrinsics of that feature are safe calls.

use core::arch::x86_64::{
    __m256d, __m256i, __m512d, __m512i, _mm256_loadu_pd, _mm256_loadu_si256,
    _mm256_maskz_loadu_epi32, _mm256_storeu_pd, _mm256_storeu_si256, _mm512_loadu_pd,
    _mm512_loadu_si512, _mm512_mask_storeu_pd, _mm512_storeu_pd, _mm512_storeu_si512,
};

use crate::geometry::LANES;
use crate::propagator::kernel::{self, RowFeed, RowIn, RowsIn, RowsOut};
use crate::rng::simd::Block;

/// Proof that this CPU has AVX2: made only by [`Avx2::new`], after the check, and from
/// the cache of that check (`Simd::detected`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Avx2(pub(super) ());

/// Proof that this CPU has AVX-512 F, DQ and VL: made only by [`Avx512::new`], after the
/// check, and from the cache of that check (`Simd::detected`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Avx512(pub(super) ());

impl Avx2 {
    /// The token, if this CPU has AVX2.
    pub(crate) fn new() -> Option<Self> {
        std::arch::is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }

    /// [`kernel::avx2::row`].
    #[inline]
    pub(crate) fn propagate_row(
        self,
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        // SAFETY: the token exists, so this CPU has AVX2 (`Avx2::new`), the only
        // precondition of calling a function compiled with it enabled.
        unsafe { kernel::avx2::row(row, next_plus, next_minus, lanes) }
    }

    /// [`kernel::avx2::rows`]: the threshold's sign `POSITIVE_RC`, buffers of `BUF`.
    #[inline]
    pub(crate) fn propagate_rows<const POSITIVE_RC: bool, const BUF: usize, F: RowFeed>(
        self,
        start: &RowsIn<'_>,
        feed: &mut F,
    ) -> RowsOut {
        // SAFETY: as in `propagate_row`.
        unsafe { kernel::avx2::rows::<POSITIVE_RC, BUF, F>(start, feed) }
    }

    /// [`crate::rng::simd::fill_avx2`].
    #[inline]
    pub(crate) fn fill<O: Block>(self, s: &mut crate::rng::State, out: &mut [O]) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::rng::simd::fill_avx2(s, out) }
    }

    /// [`crate::coefficients::simd::avx2_rows`].
    #[inline]
    pub(crate) fn open01_rows(
        self,
        bytes: &[u8],
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
    ) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::coefficients::simd::avx2_rows(bytes, q, stride, width, walls) }
    }

    /// [`crate::coefficients::simd::avx2_words`].
    #[inline]
    pub(crate) fn open01_words(self, words: &[[u8; 4]], out: &mut [f64]) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::coefficients::simd::avx2_words(words, out) }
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

    /// [`kernel::avx512::row`].
    #[inline]
    pub(crate) fn propagate_row(
        self,
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        // SAFETY: the token exists, so this CPU has AVX-512 F, DQ and VL
        // (`Avx512::new`), the only precondition of calling a function compiled with
        // them enabled.
        unsafe { kernel::avx512::row(row, next_plus, next_minus, lanes) }
    }

    /// [`kernel::avx512::rows`]: `C` chunks a row, the threshold's sign `POSITIVE_RC`.
    #[inline]
    pub(crate) fn propagate_rows<const C: usize, const POSITIVE_RC: bool, F: RowFeed>(
        self,
        start: &RowsIn<'_>,
        feed: &mut F,
    ) -> RowsOut {
        // SAFETY: as in `propagate_row`.
        unsafe { kernel::avx512::rows::<C, POSITIVE_RC, F>(start, feed) }
    }

    /// [`crate::rng::simd::fill_avx512`].
    #[inline]
    pub(crate) fn fill<O: Block>(self, s: &mut crate::rng::State, out: &mut [O]) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::rng::simd::fill_avx512(s, out) }
    }

    /// [`crate::coefficients::simd::avx512_rows`].
    #[inline]
    pub(crate) fn open01_rows(
        self,
        bytes: &[u8],
        q: &mut [f64],
        stride: usize,
        width: usize,
        walls: &mut [[f64; 2]],
    ) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::coefficients::simd::avx512_rows(bytes, q, stride, width, walls) }
    }

    /// [`crate::coefficients::simd::avx512_words`].
    #[inline]
    pub(crate) fn open01_words(self, words: &[[u8; 4]], out: &mut [f64]) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::coefficients::simd::avx512_words(words, out) }
    }
}

// The loads and stores. Each reads or writes exactly the bytes of the array it is
// given (the unaligned forms need no alignment), and is compiled with the feature of
// its instruction, so it is only callable, without `unsafe`, from copies compiled
// with that feature.

/// Four f64.
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn load_pd4(a: &[f64; 4]) -> __m256d {
    // SAFETY: `a` is 32 readable bytes.
    unsafe { _mm256_loadu_pd(a.as_ptr()) }
}

/// Four f64.
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn store_pd4(a: &mut [f64; 4], v: __m256d) {
    // SAFETY: `a` is 32 writable bytes.
    unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) }
}

/// Four u64.
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn load_u64x4(a: &[u64; 4]) -> __m256i {
    // SAFETY: `a` is 32 readable bytes.
    unsafe { _mm256_loadu_si256(a.as_ptr().cast()) }
}

/// Four u64.
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn store_u64x4(a: &mut [u64; 4], v: __m256i) {
    // SAFETY: `a` is 32 writable bytes.
    unsafe { _mm256_storeu_si256(a.as_mut_ptr().cast(), v) }
}

/// 32 bytes, little-endian lanes (x86's order).
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn store_bytes32(a: &mut [u8; 32], v: __m256i) {
    // SAFETY: `a` is 32 writable bytes.
    unsafe { _mm256_storeu_si256(a.as_mut_ptr().cast(), v) }
}

/// Eight 32-bit words given as little-endian bytes.
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn load_words8(a: &[[u8; 4]; 8]) -> __m256i {
    // SAFETY: `a` is 32 readable bytes.
    unsafe { _mm256_loadu_si256(a.as_ptr().cast()) }
}

/// Up to seven 32-bit words (little-endian bytes), the other lanes zero.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
pub(crate) fn load_words_tail(a: &[[u8; 4]]) -> __m256i {
    assert!(a.len() < 8, "a tail of up to seven words");
    let lanes = (1u8 << a.len()) - 1;
    // SAFETY: the mask selects the `a.len()` words of `a`, 4 bytes each; masked-off
    // lanes are neither read nor fault.
    unsafe { _mm256_maskz_loadu_epi32(lanes, a.as_ptr().cast()) }
}

/// Eight f64.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
pub(crate) fn load_pd8(a: &[f64; 8]) -> __m512d {
    // SAFETY: `a` is 64 readable bytes.
    unsafe { _mm512_loadu_pd(a.as_ptr()) }
}

/// Eight f64.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
pub(crate) fn store_pd8(a: &mut [f64; 8], v: __m512d) {
    // SAFETY: `a` is 64 writable bytes.
    unsafe { _mm512_storeu_pd(a.as_mut_ptr(), v) }
}

/// The first `a.len()` (up to seven) lanes of `v`.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
pub(crate) fn store_pd_tail(a: &mut [f64], v: __m512d) {
    assert!(a.len() < 8, "a tail of up to seven f64");
    let lanes = (1u8 << a.len()) - 1;
    // SAFETY: the mask selects the `a.len()` f64 of `a`; masked-off lanes are neither
    // written nor fault.
    unsafe { _mm512_mask_storeu_pd(a.as_mut_ptr(), lanes, v) }
}

/// Eight u64.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
pub(crate) fn load_u64x8(a: &[u64; 8]) -> __m512i {
    // SAFETY: `a` is 64 readable bytes.
    unsafe { _mm512_loadu_si512(a.as_ptr().cast()) }
}

/// Eight u64.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
pub(crate) fn store_u64x8(a: &mut [u64; 8], v: __m512i) {
    // SAFETY: `a` is 64 writable bytes.
    unsafe { _mm512_storeu_si512(a.as_mut_ptr().cast(), v) }
}

/// 64 bytes, little-endian lanes (x86's order).
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
pub(crate) fn store_bytes64(a: &mut [u8; 64], v: __m512i) {
    // SAFETY: `a` is 64 writable bytes.
    unsafe { _mm512_storeu_si512(a.as_mut_ptr().cast(), v) }
}
