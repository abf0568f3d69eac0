//! The vector loads and stores of fixed-size arrays (x86).

use core::arch::x86_64::{
    __m256d, __m256i, __m512d, __m512i, _mm256_loadu_pd, _mm256_loadu_si256,
    _mm256_maskz_loadu_epi32, _mm256_storeu_pd, _mm256_storeu_si256, _mm512_loadu_pd,
    _mm512_loadu_si512, _mm512_mask_storeu_pd, _mm512_storeu_pd, _mm512_storeu_si512,
};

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
