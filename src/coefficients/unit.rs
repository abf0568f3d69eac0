//! The conversions of random bits to numbers in the open interval `(0, 1)`: the
//! definition every drawing path of the crate shares.

/// Converts 64 random bits to a double in the open interval `(0, 1)`.
///
/// The top 52 bits `m` give `(m + 1/2) / 2^52`: 2^52 equally likely values from
/// `2^-53` to `1 - 2^-53`, each exactly representable (`m + 1/2` needs 53 significant
/// bits), symmetric about 1/2, so that `1 - u` is computed exactly and maps the set onto
/// itself (mirror symmetry stays exact); never 0 and never 1. This conversion is the
/// crate's own and part of its value-stability promise: it does not change with the
/// version of `rand`.
#[inline]
#[must_use]
pub fn open01(bits: u64) -> f64 {
    const SCALE: f64 = 1.0 / (1u64 << 52) as f64;
    ((bits >> 12) as f64 + 0.5) * SCALE
}

/// Converts a 32-bit word to a double in the open interval `(0, 1)`: `(m + 1/2) / 2^32`.
///
/// 2^32 equally likely values from `2^-33` to `1 - 2^-33`, each exactly representable,
/// symmetric about 1/2 (so `1 - u` is exact and maps the set onto itself), never 0 and
/// never 1. The resolution of the default q law ([`UniformQ`](crate::UniformQ)).
#[inline]
#[must_use]
pub fn open01_u32(m: u32) -> f64 {
    const SCALE: f64 = 1.0 / (1u64 << 32) as f64;
    (f64::from(m) + 0.5) * SCALE
}
