//! The row kernel for AVX2: [`scalar::row`](super::scalar::row)'s operations, four
//! grains per instruction, the rule written once (`decide`).

use super::{LANES, RowIn, check_lengths, rule_constant};
use crate::simd::x86::{load_pd4, store_pd4};

/// The row kernel (see [`RowKernel`](super::RowKernel) for the layout). Vector `v` holds
/// grains `4v..4v + 4`; its outputs go out by stores offset by one grain (grain `j`'s
/// upper-left part to slot `j - 1` of `next_plus`, its upper-right part to slot `j + 1`
/// of `next_minus`), which tile the rows without shuffles. The vectors inside
/// `row.plain` (bulk grains whose `keep` is all ones) skip the wall and mask
/// operations, which there change nothing.
#[target_feature(enable = "avx2")]
pub(crate) fn row(
    row: &RowIn<'_>,
    next_plus: &mut [f64],
    next_minus: &mut [f64],
    lanes: &mut [f64; LANES],
) -> (f64, f64) {
    use core::arch::x86_64::{
        __m256d, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_LT_OQ, _mm256_add_pd, _mm256_and_pd,
        _mm256_andnot_pd, _mm256_cmp_pd, _mm256_mul_pd, _mm256_or_pd, _mm256_set1_pd,
        _mm256_setzero_pd, _mm256_sub_pd, _mm256_xor_pd,
    };
    const V: usize = 4;
    let stride = check_lengths(row, next_plus, next_minus);
    // Four f64 at grain `j` of a row (bounds checked by the slice).
    let at = |s: &[f64], j: usize| load_pd4(s[j..j + V].try_into().expect("4 f64"));
    let put = |s: &mut [f64], j: usize, v: __m256d| {
        store_pd4((&mut s[j..j + V]).try_into().expect("4 f64"), v)
    };
    let rcv = _mm256_set1_pd(row.rc);
    let positive = row.rc > 0.0;
    let cv = _mm256_set1_pd(rule_constant(row.rc));
    let one = _mm256_set1_pd(1.0);
    let zero = _mm256_setzero_pd();
    let sign = _mm256_set1_pd(-0.0);
    let (wall_left, wall_right) = (_mm256_set1_pd(row.wall_q[0]), _mm256_set1_pd(row.wall_q[1]));
    // `mask ? a : b` for all-ones/zero masks.
    let select = |mask: __m256d, a: __m256d, b: __m256d| {
        _mm256_or_pd(_mm256_and_pd(mask, a), _mm256_andnot_pd(mask, b))
    };
    // The arching rule on four bulk grains: their loads `w` and the fraction `qe` each
    // sends upper-left (`scalar::grain`, bit for bit).
    let decide = |p: __m256d, m: __m256d, qv: __m256d| {
        let w = _mm256_add_pd(p, m);
        let (right_all, left_all) = if positive {
            // `m >= c p` and `p >= c m` (see `rule_constant`).
            (
                _mm256_cmp_pd::<_CMP_GE_OQ>(m, _mm256_mul_pd(cv, p)),
                _mm256_cmp_pd::<_CMP_GE_OQ>(p, _mm256_mul_pd(cv, m)),
            )
        } else {
            let d = _mm256_sub_pd(m, p);
            let t = _mm256_mul_pd(rcv, w);
            (
                _mm256_cmp_pd::<_CMP_GE_OQ>(d, t),
                _mm256_cmp_pd::<_CMP_GE_OQ>(_mm256_xor_pd(d, sign), t),
            )
        };
        // Split with q unless exactly one condition holds; then q = 1 (left only) or
        // q = 0 (right only, the all-zero bit pattern).
        let one_only = _mm256_xor_pd(right_all, left_all);
        let qe = _mm256_or_pd(
            _mm256_andnot_pd(one_only, qv),
            _mm256_and_pd(_mm256_andnot_pd(right_all, left_all), one),
        );
        (w, qe)
    };
    let plain = row.plain.start.div_ceil(V)..row.plain.end / V;
    let mut acc = [zero; 2];
    let mut left0 = 0.0;
    let last = stride / V - 1;
    for v in 0..=last {
        let j = V * v;
        let (w, qe) = decide(at(row.plus, j), at(row.minus, j), at(row.q, j));
        let is_plain = plain.contains(&v);
        let (left, x) = if is_plain {
            // Bulk grains: `w * 1` is `w`.
            (_mm256_mul_pd(w, qe), w)
        } else {
            let bv = at(row.bulk, j);
            let is_wall = _mm256_cmp_pd::<_CMP_EQ_OQ>(bv, zero);
            let is_left = _mm256_cmp_pd::<_CMP_LT_OQ>(at(row.side, j), zero);
            let qe = select(is_wall, select(is_left, wall_left, wall_right), qe);
            (_mm256_mul_pd(w, qe), _mm256_mul_pd(w, bv))
        };
        let right = _mm256_sub_pd(w, left);
        acc[v % 2] = _mm256_add_pd(acc[v % 2], x);
        if v == 0 {
            // Grain 0's upper-left part has no slot: it is returned.
            let mut first = [0.0f64; V];
            store_pd4(&mut first, left);
            left0 = first[0];
            next_plus[..V - 1].copy_from_slice(&first[1..]);
        } else {
            put(next_plus, j - 1, left);
        }
        if v < last {
            let right = if is_plain {
                // `keep` is all ones there.
                right
            } else {
                _mm256_and_pd(right, at(row.keep, j + 1))
            };
            put(next_minus, j + 1, right);
        } else {
            // The last grain's upper-right part has no slot.
            let mut out = [0.0f64; V];
            store_pd4(&mut out, right);
            for (k, r) in out[..V - 1].iter().enumerate() {
                let slot = j + 1 + k;
                next_minus[slot] = f64::from_bits(r.to_bits() & row.keep[slot].to_bits());
            }
        }
    }
    next_minus[0] = 0.0;
    next_plus[stride - 1] = 0.0;
    let mut a = [0.0f64; LANES];
    for (half, v) in a.as_chunks_mut::<V>().0.iter_mut().zip(acc) {
        store_pd4(half, v);
    }
    *lanes = a;
    (crate::propagator::lane_sum(a), left0)
}
