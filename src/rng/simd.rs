//! The copies of the generator's step loop, one per instruction set.
//!
//! Each copy does [`fill_baseline`]'s 64-bit additions, xors,
//! shifts and rotations, one lane per vector element, so every copy gives the same
//! outputs (tested). The copies are safe Rust compiled with `#[target_feature]`, called
//! through the tokens of [`crate::simd`].

use super::lanes::{Block, LANES, State};
use crate::simd::Simd;

/// `out` as whole steps.
pub(super) fn steps(out: &mut [u64]) -> &mut [[u64; LANES]] {
    let (steps, rest) = out.as_chunks_mut::<LANES>();
    assert!(rest.is_empty(), "whole steps of {LANES} lanes");
    steps
}

/// The step loop on a path: `out.len()` steps, into blocks of eight `u64` or of their
/// 64 little-endian bytes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fill(pub(crate) Simd);

impl Fill {
    /// The fastest path of this CPU.
    #[inline]
    pub(super) fn detected() -> Self {
        Fill(Simd::detected())
    }

    /// `out.len()` steps.
    #[inline]
    pub(super) fn run<O: Block>(self, s: &mut State, out: &mut [O]) {
        match self.0 {
            Simd::Scalar => fill_baseline(s, out),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2(t) => t.fill(s, out),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512(t) => t.fill(s, out),
            #[cfg(target_arch = "aarch64")]
            Simd::Neon(t) => t.fill(s, out),
        }
    }
}

/// `out.len()` steps of all lanes, step `t`'s outputs in `out[t]`: plain Rust over arrays
/// of 8 lanes (which the compiler may vectorise for the baseline CPU).
pub(super) fn fill_baseline<O: Block>(s: &mut State, out: &mut [O]) {
    let [mut s0, mut s1, mut s2, mut s3] = *s;
    for chunk in out {
        let mut r = [0u64; LANES];
        for l in 0..LANES {
            r[l] = s0[l]
                .wrapping_add(s3[l])
                .rotate_left(23)
                .wrapping_add(s0[l]);
            let t = s1[l] << 17;
            s2[l] ^= s0[l];
            s3[l] ^= s1[l];
            s1[l] ^= s2[l];
            s0[l] ^= s3[l];
            s2[l] ^= t;
            s3[l] = s3[l].rotate_left(45);
        }
        chunk.set(&r);
    }
    *s = [s0, s1, s2, s3];
}

pub(crate) mod copies;
