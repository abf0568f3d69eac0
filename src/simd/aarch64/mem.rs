//! The vector loads and stores of fixed-size arrays (aarch64).

use core::arch::aarch64::{
    float64x2_t, uint32x4_t, uint64x2_t, vld1q_f64, vld1q_u8, vld1q_u64, vreinterpretq_u8_u64,
    vreinterpretq_u32_u8, vst1q_f64, vst1q_u8, vst1q_u64,
};

// The loads and stores. Each reads or writes exactly the bytes of the array it is
// given; NEON's `ld1`/`st1` need no more alignment than the element's, which a Rust
// array of that element has. Each is compiled with NEON, so it is only callable,
// without `unsafe`, from copies compiled with it.

/// Two f64.
#[target_feature(enable = "neon")]
#[inline]
pub(crate) fn load_pd2(a: &[f64; 2]) -> float64x2_t {
    // SAFETY: `a` is 16 readable bytes, aligned for f64.
    unsafe { vld1q_f64(a.as_ptr()) }
}

/// Two f64.
#[target_feature(enable = "neon")]
#[inline]
pub(crate) fn store_pd2(a: &mut [f64; 2], v: float64x2_t) {
    // SAFETY: `a` is 16 writable bytes, aligned for f64.
    unsafe { vst1q_f64(a.as_mut_ptr(), v) }
}

/// Two u64.
#[target_feature(enable = "neon")]
#[inline]
pub(crate) fn load_u64x2(a: &[u64; 2]) -> uint64x2_t {
    // SAFETY: `a` is 16 readable bytes, aligned for u64.
    unsafe { vld1q_u64(a.as_ptr()) }
}

/// Two u64.
#[target_feature(enable = "neon")]
#[inline]
pub(crate) fn store_u64x2(a: &mut [u64; 2], v: uint64x2_t) {
    // SAFETY: `a` is 16 writable bytes, aligned for u64.
    unsafe { vst1q_u64(a.as_mut_ptr(), v) }
}

/// 16 bytes: the two u64 lanes in memory order (little-endian on aarch64 Linux).
#[target_feature(enable = "neon")]
#[inline]
pub(crate) fn store_bytes16(a: &mut [u8; 16], v: uint64x2_t) {
    // SAFETY: `a` is 16 writable bytes.
    unsafe { vst1q_u8(a.as_mut_ptr(), vreinterpretq_u8_u64(v)) }
}

/// Four 32-bit words given as bytes, read in memory order (little-endian words on
/// aarch64 Linux).
#[target_feature(enable = "neon")]
#[inline]
pub(crate) fn load_words4(a: &[[u8; 4]; 4]) -> uint32x4_t {
    // SAFETY: `a` is 16 readable bytes.
    unsafe { vreinterpretq_u32_u8(vld1q_u8(a.as_ptr().cast())) }
}
