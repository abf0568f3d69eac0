//! aarch64: the NEON token and vector loads and stores of fixed-size arrays.
//!
//! Every copy for NEON is compiled with `#[target_feature(enable = "neon")]` (its body
//! is then safe Rust) and called through the token, made only after the check that the
//! CPU has NEON (every aarch64 CPU the crate targets does; the check is cached by std).

use crate::coefficients::simd::copies as coefficients;
use crate::propagator::kernel::neon;
use crate::propagator::sparse;
use crate::rng::simd::copies as rng;

/// Proof that this CPU has NEON: made only by [`Neon::new`], after the check, and from
/// the cache of that check (`Simd::detected`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Neon(pub(super) ());

token_copies!(
    Neon,
    "NEON",
    neon::row,
    rng::fill_neon,
    coefficients::neon_rows,
    coefficients::neon_words,
    coefficients::neon_order,
    sparse::neon_count
);

impl Neon {
    /// The token, if this CPU has NEON.
    pub(crate) fn new() -> Option<Self> {
        std::arch::is_aarch64_feature_detected!("neon").then_some(Neon(()))
    }
}

pub(crate) mod mem;
