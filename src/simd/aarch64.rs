//! aarch64: the NEON token and vector loads and stores of fixed-size arrays.
//!
//! Every copy for NEON is compiled with `#[target_feature(enable = "neon")]` (its body
//! is then safe Rust) and called through the token, made only after the check that the
//! CPU has NEON (every aarch64 CPU the crate targets does; the check is cached by std).

use crate::geometry::LANES;
use crate::propagator::kernel::neon;
use crate::propagator::kernel::rows::RowIn;
use crate::rng::lanes::Block;

/// Proof that this CPU has NEON: made only by [`Neon::new`], after the check, and from
/// the cache of that check (`Simd::detected`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Neon(pub(super) ());

impl Neon {
    /// The token, if this CPU has NEON.
    pub(crate) fn new() -> Option<Self> {
        std::arch::is_aarch64_feature_detected!("neon").then_some(Neon(()))
    }

    /// [`neon::row`].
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
        unsafe { neon::row(row, next_plus, next_minus, lanes) }
    }

    /// [`crate::rng::simd::copies::fill_neon`].
    #[inline]
    pub(crate) fn fill<O: Block>(self, s: &mut crate::rng::lanes::State, out: &mut [O]) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::rng::simd::copies::fill_neon(s, out) }
    }

    /// [`crate::coefficients::simd::copies::neon_rows`].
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
        unsafe { crate::coefficients::simd::copies::neon_rows(bytes, q, stride, width, walls) }
    }

    /// [`crate::coefficients::simd::copies::neon_words`].
    #[inline]
    pub(crate) fn open01_words(self, words: &[[u8; 4]], out: &mut [f64]) {
        // SAFETY: as in `propagate_row`.
        unsafe { crate::coefficients::simd::copies::neon_words(words, out) }
    }
}

pub(crate) mod mem;
