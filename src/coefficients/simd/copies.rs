//! The copies of the word-to-coefficient conversion, one per instruction set (called
//! through the tokens of [`crate::simd`]).

use crate::coefficients::unit::open01;

/// `open01` of the two little-endian outputs in `b` (16 bytes).
pub(crate) fn wall_pair(b: &[u8]) -> [f64; 2] {
    let word = |k: usize| {
        let w: [u8; 8] = b[8 * k..8 * k + 8].try_into().expect("8 bytes");
        open01(u64::from_le_bytes(w))
    };
    [word(0), word(1)]
}

/// `out[i] = open01_u32(words[i])` (little-endian words) for every `i < out.len()`.
#[inline(always)]
fn body(words: &[[u8; 4]], out: &mut [f64]) {
    assert!(words.len() >= out.len(), "a word per coefficient");
    for (q, word) in out.iter_mut().zip(words) {
        // `open01_u32(m)` without a u32 -> f64 instruction: `2^52 + m` by its bits,
        // minus `2^52 - 1/2`, then times `2^-32`, both exact.
        let m = u32::from_le_bytes(*word);
        let big = f64::from_bits(0x4330_0000_0000_0000 | u64::from(m));
        *q = (big - (4_503_599_627_370_496.0 - 0.5)) * (1.0 / 4_294_967_296.0);
    }
}

/// The plain-Rust copy.
pub(super) fn scalar_words(words: &[[u8; 4]], out: &mut [f64]) {
    body(words, out);
}

/// AVX2: the body, compiled with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) fn avx2_words(words: &[[u8; 4]], out: &mut [f64]) {
    body(words, out);
}

/// AVX-512: eight words at a time by `vcvtudq2pd` and one fused multiply-add,
/// `m 2^-32 + 2^-33`, whose exact value is a double, so the one rounding changes
/// nothing. The last one to seven words take one masked load and store.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
pub(crate) fn avx512_words(words: &[[u8; 4]], out: &mut [f64]) {
    use crate::simd::x86::mem::{load_words_tail, load_words8, store_pd_tail, store_pd8};
    use core::arch::x86_64::{_mm512_cvtepu32_pd, _mm512_fmadd_pd, _mm512_set1_pd};
    assert!(words.len() >= out.len(), "a word per coefficient");
    let scale = _mm512_set1_pd(1.0 / 4_294_967_296.0);
    let half = _mm512_set1_pd(0.5 / 4_294_967_296.0);
    let (outs, out_tail) = out.as_chunks_mut::<8>();
    let (ins, _) = words.as_chunks::<8>();
    for (o, w) in outs.iter_mut().zip(ins) {
        let q = _mm512_fmadd_pd(_mm512_cvtepu32_pd(load_words8(w)), scale, half);
        store_pd8(o, q);
    }
    if !out_tail.is_empty() {
        let done = 8 * outs.len();
        let w = &words[done..done + out_tail.len()];
        let q = _mm512_fmadd_pd(_mm512_cvtepu32_pd(load_words_tail(w)), scale, half);
        store_pd_tail(out_tail, q);
    }
}

/// NEON: four words at a time, widened to 64 bits, converted exactly, then
/// `m 2^-32 + 2^-33` by an exact multiplication and an exact addition; the last
/// one to three words by the body.
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
pub(crate) fn neon_words(words: &[[u8; 4]], out: &mut [f64]) {
    use crate::simd::aarch64::mem::{load_words4, store_pd2};
    use core::arch::aarch64::{
        vaddq_f64, vcvtq_f64_u64, vdupq_n_f64, vget_low_u32, vmovl_high_u32, vmovl_u32, vmulq_f64,
    };
    assert!(words.len() >= out.len(), "a word per coefficient");
    let scale = vdupq_n_f64(1.0 / 4_294_967_296.0);
    let half = vdupq_n_f64(0.5 / 4_294_967_296.0);
    let (outs, out_tail) = out.as_chunks_mut::<4>();
    let (ins, _) = words.as_chunks::<4>();
    for (o, w) in outs.iter_mut().zip(ins) {
        let m = load_words4(w);
        let lo = vcvtq_f64_u64(vmovl_u32(vget_low_u32(m)));
        let hi = vcvtq_f64_u64(vmovl_high_u32(m));
        let (o_lo, o_hi) = o.as_chunks_mut::<2>().0.split_at_mut(1);
        store_pd2(&mut o_lo[0], vaddq_f64(vmulq_f64(lo, scale), half));
        store_pd2(&mut o_hi[0], vaddq_f64(vmulq_f64(hi, scale), half));
    }
    let done = 4 * outs.len();
    body(&words[done..], out_tail);
}

/// The rows of one group drawn by `UniformQ::fill_rows` from `bytes`: row `r`'s
/// coefficients `q[r * stride..r * stride + width]` from its `4 width` bytes (in
/// pieces of eight), its wall numbers from the 16 bytes after its `8 ceil(width /
/// 2)`.
#[inline(always)]
fn rows_body(
    bytes: &[u8],
    q: &mut [f64],
    stride: usize,
    width: usize,
    walls: &mut [[f64; 2]],
    convert: impl Fn(&[[u8; 4]], &mut [f64]),
) {
    let q_bytes = 8 * width.div_ceil(2);
    for ((row, wall), b) in q
        .chunks_exact_mut(stride)
        .zip(walls)
        .zip(bytes.chunks_exact(q_bytes + 16))
    {
        convert(b.as_chunks::<4>().0, &mut row[..width]);
        *wall = wall_pair(&b[q_bytes..]);
    }
}

pub(super) fn scalar_rows(
    b: &[u8],
    q: &mut [f64],
    stride: usize,
    width: usize,
    w: &mut [[f64; 2]],
) {
    rows_body(b, q, stride, width, w, body);
}

/// AVX2: the rows' body, compiled with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) fn avx2_rows(b: &[u8], q: &mut [f64], stride: usize, width: usize, w: &mut [[f64; 2]]) {
    rows_body(b, q, stride, width, w, body);
}

/// AVX-512: the rows' body around [`avx512_words`], all compiled with AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub(crate) fn avx512_rows(
    b: &[u8],
    q: &mut [f64],
    stride: usize,
    width: usize,
    w: &mut [[f64; 2]],
) {
    rows_body(b, q, stride, width, w, |words, out| {
        avx512_words(words, out)
    });
}

/// NEON: the rows' body around [`neon_words`].
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
pub(crate) fn neon_rows(b: &[u8], q: &mut [f64], stride: usize, width: usize, w: &mut [[f64; 2]]) {
    rows_body(b, q, stride, width, w, |words, out| neon_words(words, out));
}

/// Values of one block of an order-statistic fill (`laws::fill_order_statistic`).
pub(crate) const ORDER_BLOCK: usize = 128;
/// The most uniform variates an order statistic sorts.
pub(crate) const ORDER_MAX: usize = 8;

/// [`open01`](crate::coefficients::open01) with integer operations and one subtraction,
/// which vectorise on every target (a 64-bit integer to double conversion does not
/// before AVX-512): `1 + m 2^-52` from the bit pattern, minus `1 - 2^-53`, is
/// `(m + 1/2) 2^-52` exactly (Sterbenz).
#[inline(always)]
pub(crate) fn open01_bits(bits: u64) -> f64 {
    const ONE_MINUS_HALF_ULP: f64 = 1.0 - f64::EPSILON / 2.0;
    f64::from_bits(0x3ff0_0000_0000_0000 | (bits >> 12)) - ONE_MINUS_HALF_ULP
}

/// One block of `out.len() <= ORDER_BLOCK` values of rank `rank` among `N` uniform
/// variates each: value `i`'s variates are word `i` of the `N` columns of `out.len()`
/// words in `words`, sorted by an odd-even transposition network in registers, one
/// loop over the values (which the compiler vectorises; nothing is stored but the
/// result). Each compare-exchange is a comparison and two selects (`x < y`): the bits
/// of `min`/`max` on these values (never NaN, never a signed zero; a tie gives equal
/// values either way), with no NaN handling for the compiler to add.
#[inline(always)]
fn order_body<const N: usize>(rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
    let len = out.len();
    assert!(len <= ORDER_BLOCK && words.len() >= N * len && rank < N);
    let cols: [&[[u8; 8]]; N] = core::array::from_fn(|k| &words[k * len..(k + 1) * len]);
    for (i, o) in out.iter_mut().enumerate() {
        let mut u: [f64; N] = core::array::from_fn(|k| open01_bits(u64::from_le_bytes(cols[k][i])));
        for round in 0..N {
            let mut k = round % 2;
            while k + 1 < N {
                let (x, y) = (u[k], u[k + 1]);
                let less = x < y;
                u[k] = if less { x } else { y };
                u[k + 1] = if less { y } else { x };
                k += 2;
            }
        }
        let mut value = u[0];
        for (k, &v) in u.iter().enumerate().skip(1) {
            if k == rank {
                value = v;
            }
        }
        *o = value;
    }
}

/// [`order_body`] for `n` variates a value (1 to [`ORDER_MAX`]).
#[inline(always)]
fn order_any(n: usize, rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
    match n {
        1 => order_body::<1>(rank, words, out),
        2 => order_body::<2>(rank, words, out),
        3 => order_body::<3>(rank, words, out),
        4 => order_body::<4>(rank, words, out),
        5 => order_body::<5>(rank, words, out),
        6 => order_body::<6>(rank, words, out),
        7 => order_body::<7>(rank, words, out),
        _ => order_body::<8>(rank, words, out),
    }
}

/// The plain-Rust copy of the order-statistic block: the definition.
pub(crate) fn scalar_order(n: usize, rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
    order_any(n, rank, words, out);
}

/// AVX2: the order-statistic block, compiled with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) fn avx2_order(n: usize, rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
    order_any(n, rank, words, out);
}

/// AVX-512: the order-statistic block, compiled with AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub(crate) fn avx512_order(n: usize, rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
    order_any(n, rank, words, out);
}

/// NEON: the order-statistic block, compiled with NEON.
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
pub(crate) fn neon_order(n: usize, rank: usize, words: &[[u8; 8]], out: &mut [f64]) {
    order_any(n, rank, words, out);
}
