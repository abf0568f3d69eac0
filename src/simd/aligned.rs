//! Buffers of `f64` that start on a cache line, for the kernels' 64-byte loads.
//!
//! A `Vec<f64>` starts wherever the allocator puts it (16-byte aligned in practice), so
//! a kernel's eight-lane loads of a row cross a cache line or not depending on where the
//! buffer landed: the same program ran at two speeds from one run to the next. Rows of
//! these buffers are a multiple of eight `f64` (64 bytes), so with the start aligned
//! every eight-lane load of a row is a single cache line.

use core::ops::{Deref, DerefMut};

/// Eight `f64`, aligned to 64 bytes (a cache line; one AVX-512 vector).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
struct Line([f64; 8]);

/// A buffer of `f64` whose start is 64-byte aligned and whose length is a multiple of
/// eight; it derefs to `[f64]`.
#[derive(Clone, Default, PartialEq)]
pub(crate) struct AlignedF64 {
    lines: Vec<Line>,
}

impl AlignedF64 {
    /// `len` copies of `value`.
    ///
    /// # Panics
    ///
    /// If `len` is not a multiple of 8 (the callers' padded strides always are).
    pub(crate) fn filled(len: usize, value: f64) -> Self {
        assert!(len.is_multiple_of(8), "aligned buffers hold whole lines");
        Self {
            lines: vec![Line([value; 8]); len / 8],
        }
    }

    /// Makes the buffer `len` copies of `value`, reusing its allocation.
    ///
    /// # Panics
    ///
    /// As [`filled`](Self::filled).
    pub(crate) fn reset(&mut self, len: usize, value: f64) {
        assert!(len.is_multiple_of(8), "aligned buffers hold whole lines");
        self.lines.clear();
        self.lines.resize(len / 8, Line([value; 8]));
    }

    /// A copy of `values` (a multiple of 8 long).
    ///
    /// # Panics
    ///
    /// As [`filled`](Self::filled).
    pub(crate) fn from_slice(values: &[f64]) -> Self {
        assert!(
            values.len().is_multiple_of(8),
            "aligned buffers hold whole lines"
        );
        Self {
            lines: values.as_chunks::<8>().0.iter().map(|&c| Line(c)).collect(),
        }
    }
}

/// Shown as the numbers it holds, as a `Vec<f64>` is.
impl core::fmt::Debug for AlignedF64 {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl Deref for AlignedF64 {
    type Target = [f64];

    #[inline]
    fn deref(&self) -> &[f64] {
        // SAFETY: `Line` is `repr(C)` around `[f64; 8]` with size 64 = 8 * 8 (no
        // padding), so `lines` is `8 * lines.len()` consecutive, initialised `f64`,
        // suitably aligned (64 >= 8), borrowed for the lifetime of `&self`.
        unsafe {
            core::slice::from_raw_parts(self.lines.as_ptr().cast::<f64>(), 8 * self.lines.len())
        }
    }
}

impl DerefMut for AlignedF64 {
    #[inline]
    fn deref_mut(&mut self) -> &mut [f64] {
        // SAFETY: as in `deref`, borrowed mutably and uniquely through `&mut self`;
        // every bit pattern is a valid `f64`, so writes cannot break `Line`.
        unsafe {
            core::slice::from_raw_parts_mut(
                self.lines.as_mut_ptr().cast::<f64>(),
                8 * self.lines.len(),
            )
        }
    }
}

/// Saved as a plain sequence of numbers (what a `Vec<f64>` saves).
#[cfg(feature = "serde")]
impl serde::Serialize for AlignedF64 {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        <[f64] as serde::Serialize>::serialize(self, serializer)
    }
}

const _: () = assert!(core::mem::size_of::<Line>() == 64 && core::mem::align_of::<Line>() == 64);

/// The 64 bytes of eight `u64`, in memory order (the vector copies of the generator
/// store their outputs through it).
#[inline]
pub(crate) fn u64s_as_bytes_mut(a: &mut [u64; 8]) -> &mut [u8; 64] {
    // SAFETY: `[u64; 8]` and `[u8; 64]` have the same size, every bit pattern is a
    // valid `u8`, and `u8`'s alignment (1) divides `u64`'s; the borrow of `a` is moved
    // into the result, so the bytes are not aliased.
    unsafe { &mut *a.as_mut_ptr().cast::<[u8; 64]>() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_on_a_cache_line_and_reads_back() {
        for len in [8, 16, 64, 512, 4096] {
            let mut b = AlignedF64::filled(len, 0.5);
            assert_eq!(b.as_ptr() as usize % 64, 0);
            assert_eq!(b.len(), len);
            assert!(b.iter().all(|&x| x == 0.5));
            b[len - 1] = 2.0;
            b.reset(len + 8, 1.0);
            assert_eq!(b.as_ptr() as usize % 64, 0);
            assert!(b.iter().all(|&x| x == 1.0));
            let v: Vec<f64> = (0..len).map(|i| i as f64).collect();
            assert_eq!(&*AlignedF64::from_slice(&v), &v[..]);
        }
    }
}
