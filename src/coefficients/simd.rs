//! The conversion of 32-bit words to coefficients, one copy per instruction set, chosen
//! by the path [`crate::simd`] detected.
//!
//! The plain-Rust `body` is the definition: an integer `or`, then an exact subtraction
//! and an exact multiplication. The AVX2 copy is the same body compiled with AVX2; the
//! AVX-512 and NEON copies convert the words with vector instructions and compute
//! `m 2^-32 + 2^-33`, whose exact value is a double, so every rounding changes nothing:
//! every copy gives the same bits (tested on every path the CPU has).

pub(crate) mod copies;

use crate::simd::Simd;
use copies::{scalar_rows, scalar_words};

/// [`open01_words`] over a group of rows and their wall numbers, on one path for
/// the group.
#[inline]
pub(super) fn open01_rows(
    bytes: &[u8],
    q: &mut [f64],
    stride: usize,
    width: usize,
    walls: &mut [[f64; 2]],
) {
    match Simd::detected() {
        Simd::Scalar => scalar_rows(bytes, q, stride, width, walls),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2(t) => t.open01_rows(bytes, q, stride, width, walls),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512(t) => t.open01_rows(bytes, q, stride, width, walls),
        #[cfg(target_arch = "aarch64")]
        Simd::Neon(t) => t.open01_rows(bytes, q, stride, width, walls),
    }
}

/// `out[i] = open01_u32(words[i])` on `simd`.
#[inline]
fn words_on(simd: Simd, words: &[[u8; 4]], out: &mut [f64]) {
    match simd {
        Simd::Scalar => scalar_words(words, out),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2(t) => t.open01_words(words, out),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512(t) => t.open01_words(words, out),
        #[cfg(target_arch = "aarch64")]
        Simd::Neon(t) => t.open01_words(words, out),
    }
}

/// `out[i] = open01_u32(words[i])` on the detected path.
#[inline]
pub(super) fn open01_words(words: &[[u8; 4]], out: &mut [f64]) {
    words_on(Simd::detected(), words, out);
}

#[cfg(test)]
mod tests {
    use crate::simd::{Kernel, Simd};

    /// Every path gives the definition's bits, and writes nothing past the slice.
    #[test]
    fn every_copy_gives_the_same_bits() {
        let words: Vec<[u8; 4]> = (0..1000u32)
            .map(|k| {
                k.wrapping_mul(0x9E37_79B9)
                    .rotate_left(k % 32)
                    .to_le_bytes()
            })
            .chain([[0; 4], [255; 4], [0, 0, 0, 128], [255, 255, 255, 127]])
            .collect();
        for len in [0, 1, 3, 4, 5, 7, 8, 9, 61, 64, 1004] {
            let mut want = vec![0.0; len];
            super::scalar_words(&words, &mut want);
            for (k, w) in want.iter().enumerate() {
                assert_eq!(*w, super::super::open01_u32(u32::from_le_bytes(words[k])));
            }
            for kernel in Kernel::available() {
                let simd = Simd::new(kernel).expect("available");
                let mut padded = vec![-1.0; len + 8];
                super::words_on(simd, &words[..len], &mut padded[..len]);
                assert_eq!(padded[..len], want[..], "{kernel}, length {len}");
                assert!(padded[len..].iter().all(|&v| v == -1.0), "{kernel}, {len}");
            }
        }
    }
}
