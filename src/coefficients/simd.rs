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
use copies::{scalar_order, scalar_rows, scalar_words};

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

/// One block of values of rank `rank` among `n` uniform variates each (the copies'
/// `order_body`), on the detected path.
#[inline]
pub(crate) fn order_block(n: usize, rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
    order_on(Simd::detected(), n, rank, words, out);
}

/// [`order_block`] on `simd`.
#[inline]
fn order_on(simd: Simd, n: usize, rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
    match simd {
        Simd::Scalar => scalar_order(n, rank, words, out),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2(t) => t.order(n, rank, words, out),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512(t) => t.order(n, rank, words, out),
        #[cfg(target_arch = "aarch64")]
        Simd::Neon(t) => t.order(n, rank, words, out),
    }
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

    /// Every path's order statistics are the definition's bits, for every count and
    /// rank, on blocks of every length, ties (equal words) included; and the
    /// definition is the `rank`-th smallest of the `n` variates.
    #[test]
    fn every_order_copy_gives_the_same_bits() {
        use super::copies::{ORDER_BLOCK, ORDER_MAX, open01_bits};
        let words: Vec<[u8; 8]> = (0..(ORDER_MAX * ORDER_BLOCK) as u64)
            .map(|k| {
                // Every fifth word repeats an earlier one: exact ties.
                let k = if k % 5 == 4 { k / 2 } else { k };
                k.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    .rotate_left((k % 64) as u32)
                    .to_le_bytes()
            })
            .collect();
        for n in 1..=ORDER_MAX {
            for rank in 0..n {
                for len in [0, 1, 7, 8, 9, 65, ORDER_BLOCK] {
                    let words = &words[..n * len];
                    let mut want = vec![0.0; len];
                    super::scalar_order(n, rank, words, &mut want);
                    for (i, &v) in want.iter().enumerate() {
                        let mut u: Vec<f64> = (0..n)
                            .map(|k| open01_bits(u64::from_le_bytes(words[k * len + i])))
                            .collect();
                        u.sort_by(f64::total_cmp);
                        assert_eq!(v.to_bits(), u[rank].to_bits(), "n {n}, rank {rank}");
                    }
                    for kernel in Kernel::available() {
                        let simd = Simd::new(kernel).expect("available");
                        let mut got = vec![-1.0; len];
                        super::order_on(simd, n, rank, words, &mut got);
                        assert_eq!(got, want, "{kernel}, n {n}, rank {rank}, length {len}");
                    }
                }
            }
        }
    }
}
