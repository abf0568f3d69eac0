//! aarch64: the NEON token and vector loads and stores of fixed-size arrays.
//!
//! Every copy for NEON is compiled with `#[target_feature(enable = "neon")]` (its body
//! is then safe Rust) and called through the token, made only after the check that the
//! CPU has NEON (every aarch64 CPU the crate targets does; the check is cached by std).

use core::arch::aarch64::{
    float64x2_t, uint32x4_t, uint64x2_t, vld1q_f64, vld1q_u8, vld1q_u64, vreinterpretq_u8_u64,
    vreinterpretq_u32_u8, vst1q_f64, vst1q_u8, vst1q_u64,
};

use crate::geometry::LANES;
use crate::propagator::kernel::{self, RowIn};
use crate::rng::simd::Block;

/// Proof that this CPU has NEON: made only by [`Neon::new`], after the check, and from
/// the cache of that check (`Simd::detected`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Neon(pub(super) ());

impl Neon {
    /// The token, if this CPU has NEON.
    pub(crate) fn new() -> Option<Self> {
        std::arch::is_aarch64_feature_detected!("neon").then_some(Neon(()))
    }

    /// [`kernel::neon::row`].
    #[inline]
    pub(crate) fn propagate_row(
        self,
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        // SAFETY: the token exists, so this CPU has NEON (`Neon::new`), the only
        // precondition of calling a function compiled with it enabled.
        unsafe { kernel::neon::row(row, next_plus, next_minus, lanes) }
    }

    /// [`crate::rng::simd::fill_neon`].
    #[inline]
    pub(crate) fn fill<O: Block>(self, s: &mut crate::rng::State, out: &mut [O]) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::rng::simd::fill_neon(s, out) }
    }

    /// [`crate::coefficients::simd::neon_rows`].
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
        unsafe { crate::coefficients::simd::neon_rows(bytes, q, stride, width, walls) }
    }

    /// [`crate::coefficients::simd::neon_words`].
    #[inline]
    pub(crate) fn open01_words(self, words: &[[u8; 4]], out: &mut [f64]) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::coefficients::simd::neon_words(words, out) }
    }
}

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
