//! The instruction sets the crate has fast copies for, detected once: the crate's only
//! `unsafe`.
//!
//! Five hot loops have copies for several instruction sets: propagation
//! (`propagator::kernel`), the generator's bulk fill (`rng::simd`), the conversion
//! of random words to coefficients and the order statistics of the Beta laws
//! (`coefficients::simd`), and the count of loaded grains that tells sparse stepping
//! when to go grain by grain (`propagator::sparse`). Every copy gives the bits of
//! the plain-Rust one, which is the definition (tested on every path the CPU has).
//!
//! # Design
//!
//! - The CPU is asked once per process ([`Kernel::detected`], cached in an atomic);
//!   no call re-runs a feature ladder.
//! - An instruction set is handed to a copy as a *token* (the crate-internal `Simd`): a
//!   value that can only be made after the check that the CPU has the instruction set
//!   (the models are pulp's `Arch` and multiversion's cached dispatcher). A copy compiled with
//!   `#[target_feature]` is safe Rust inside (its arithmetic intrinsics are safe there);
//!   calling it needs `unsafe`, done here, once per copy, by a method of the token,
//!   whose existence is the whole safety argument.
//! - Vector loads and stores take fixed-size arrays (`&[f64; 4]`, `&mut [u64; 8]`,
//!   ...), so the bounds are in the types: these helpers are the only other `unsafe`.
//! - [`Kernel`] names a path for users: [`Propagator::with_kernel`] runs propagation on
//!   the one chosen (for benches, tests, and checking a result on another path), and
//!   refuses one the CPU does not have with [`Error::Kernel`].
//!
//! [`Propagator::with_kernel`]: crate::Propagator::with_kernel
//! [`Error::Kernel`]: crate::Error::Kernel

// Only this module and its children may use `unsafe` (see the crate root).
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU8, Ordering};

use crate::error::{Error, Result};

/// The calls of a token's copies: the row kernel, the generator's bulk fill, the two
/// conversions of random words to coefficients, the order-statistic block of the Beta
/// laws and the count of loaded slots of sparse stepping. Each is an `unsafe` call
/// whose only precondition, that this CPU has the instruction set the copy is compiled
/// for, is the token's existence.
macro_rules! token_copies {
    ($token:ident, $isa:literal, $row:path, $fill:path, $rows:path, $words:path, $order:path,
     $count:path) => {
        impl $token {
            #[doc = concat!("The row kernel compiled for ", $isa, ".")]
            #[inline]
            pub(crate) fn propagate_row(
                self,
                row: &$crate::propagator::kernel::rows::RowIn<'_>,
                next_plus: &mut [f64],
                next_minus: &mut [f64],
                lanes: &mut [f64; $crate::geometry::LANES],
            ) -> (f64, f64) {
                // SAFETY: the token exists, so this CPU has the instruction set the copy
                // is compiled for.
                unsafe { $row(row, next_plus, next_minus, lanes) }
            }

            #[doc = concat!("The generator's bulk fill compiled for ", $isa, ".")]
            #[inline]
            pub(crate) fn fill<O: $crate::rng::lanes::Block>(
                self,
                s: &mut $crate::rng::lanes::State,
                out: &mut [O],
            ) {
                // SAFETY: as in `propagate_row`.
                unsafe { $fill(s, out) }
            }

            #[doc = concat!("Random bytes to the coefficients of rows, compiled for ", $isa, ".")]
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
                unsafe { $rows(bytes, q, stride, width, walls) }
            }

            #[doc = concat!("Random words to coefficients, compiled for ", $isa, ".")]
            #[inline]
            pub(crate) fn open01_words(self, words: &[[u8; 4]], out: &mut [f64]) {
                // SAFETY: as in `propagate_row`.
                unsafe { $words(words, out) }
            }

            #[doc = concat!("One block of order statistics of uniform variates, compiled for ", $isa, ".")]
            #[inline]
            pub(crate) fn order(self, n: usize, rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
                // SAFETY: as in `propagate_row`.
                unsafe { $order(n, rank, words, out) }
            }

            #[doc = concat!("The count of loaded slots of sparse stepping, compiled for ", $isa, ".")]
            #[inline]
            pub(crate) fn count_loaded(self, plus: &[f64], minus: &[f64]) -> usize {
                // SAFETY: as in `propagate_row`.
                unsafe { $count(plus, minus) }
            }
        }
    };
}

#[cfg(target_arch = "aarch64")]
pub(crate) mod aarch64;
pub(crate) mod aligned;
pub(crate) mod path;

pub use path::Kernel;
#[cfg(target_arch = "x86_64")]
pub(crate) mod x86;

impl Kernel {
    /// Every path the crate has, the fastest last.
    pub const ALL: [Kernel; 4] = [Kernel::Scalar, Kernel::Neon, Kernel::Avx2, Kernel::Avx512];

    /// The fastest path this CPU has (asked once per process, then cached).
    #[must_use]
    pub fn detected() -> Kernel {
        Simd::detected().kernel()
    }

    /// Whether this CPU can run the path.
    #[must_use]
    pub fn is_available(self) -> bool {
        Simd::new(self).is_some()
    }

    /// The paths this CPU can run, [`Kernel::Scalar`] first, the detected one last.
    pub fn available() -> impl Iterator<Item = Kernel> {
        Kernel::ALL.into_iter().filter(|k| k.is_available())
    }

    /// A short name: `"scalar"`, `"avx2"`, `"avx512"` or `"neon"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
            Kernel::Neon => "neon",
        }
    }
}

impl core::fmt::Display for Kernel {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// A path as a token: each variant but `Scalar` holds the proof that the CPU has its
/// instruction set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Simd {
    /// No instruction set beyond the target's baseline.
    Scalar,
    /// AVX2.
    #[cfg(target_arch = "x86_64")]
    Avx2(x86::Avx2),
    /// AVX-512 F, DQ and VL.
    #[cfg(target_arch = "x86_64")]
    Avx512(x86::Avx512),
    /// NEON.
    #[cfg(target_arch = "aarch64")]
    Neon(aarch64::Neon),
}

/// The detected path as [`Kernel::ALL`]'s index plus one; 0 before the first ask.
static DETECTED: AtomicU8 = AtomicU8::new(0);

impl Simd {
    /// The token of `kernel`, if this CPU has its instruction set.
    pub(crate) fn new(kernel: Kernel) -> Option<Simd> {
        match kernel {
            Kernel::Scalar => Some(Simd::Scalar),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => x86::Avx2::new().map(Simd::Avx2),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => x86::Avx512::new().map(Simd::Avx512),
            #[cfg(target_arch = "aarch64")]
            Kernel::Neon => aarch64::Neon::new().map(Simd::Neon),
            #[allow(unreachable_patterns)]
            _ => None,
        }
    }

    /// The token of `kernel`.
    ///
    /// # Errors
    ///
    /// [`Error::Kernel`] if this CPU does not have its instruction set.
    pub(crate) fn try_new(kernel: Kernel) -> Result<Simd> {
        Simd::new(kernel).ok_or(Error::Kernel {
            kernel,
            detected: Kernel::detected(),
        })
    }

    /// The fastest path this CPU has, detected on the first call and cached: later calls
    /// are one atomic load, and make the token without asking the CPU again.
    #[inline]
    pub(crate) fn detected() -> Simd {
        match DETECTED.load(Ordering::Relaxed) {
            0 => {
                let fastest = Kernel::ALL
                    .into_iter()
                    .rev()
                    .find_map(Simd::new)
                    .expect("the scalar path is always available");
                let index = Kernel::ALL
                    .iter()
                    .position(|&k| k == fastest.kernel())
                    .expect("a listed kernel");
                // Any thread storing this stores the same value.
                DETECTED.store(index as u8 + 1, Ordering::Relaxed);
                fastest
            }
            i => Simd::cached(Kernel::ALL[usize::from(i - 1)]),
        }
    }

    /// The token of `kernel`, which [`detected`](Self::detected) found on this CPU (the
    /// only caller: `DETECTED` holds a path only after `Simd::new` made its token).
    #[inline]
    fn cached(kernel: Kernel) -> Simd {
        match kernel {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => Simd::Avx2(x86::Avx2(())),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => Simd::Avx512(x86::Avx512(())),
            #[cfg(target_arch = "aarch64")]
            Kernel::Neon => Simd::Neon(aarch64::Neon(())),
            _ => Simd::Scalar,
        }
    }

    /// The path's name for users.
    pub(crate) fn kernel(self) -> Kernel {
        match self {
            Simd::Scalar => Kernel::Scalar,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2(_) => Kernel::Avx2,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512(_) => Kernel::Avx512,
            #[cfg(target_arch = "aarch64")]
            Simd::Neon(_) => Kernel::Neon,
        }
    }
}

impl Default for Simd {
    fn default() -> Self {
        Simd::detected()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_is_cached_and_available() {
        let first = Kernel::detected();
        assert!(first.is_available());
        assert_eq!(Kernel::detected(), first);
        assert_eq!(Kernel::available().last(), Some(first));
        assert_eq!(Kernel::available().next(), Some(Kernel::Scalar));
        for k in Kernel::ALL {
            assert_eq!(
                Simd::new(k).map(Simd::kernel),
                k.is_available().then_some(k)
            );
        }
        #[cfg(target_arch = "aarch64")]
        assert_eq!(first, Kernel::Neon);
        #[cfg(not(target_arch = "x86_64"))]
        assert!(!Kernel::Avx2.is_available() && !Kernel::Avx512.is_available());
        #[cfg(not(target_arch = "aarch64"))]
        assert!(!Kernel::Neon.is_available());
    }

    #[test]
    fn an_unavailable_path_is_a_typed_error() {
        for k in Kernel::ALL.into_iter().filter(|k| !k.is_available()) {
            let err = Simd::try_new(k).unwrap_err();
            assert!(matches!(err, Error::Kernel { kernel, .. } if kernel == k));
            assert!(err.to_string().contains(k.name()));
        }
    }
}
