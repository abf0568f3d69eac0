//! The row kernel for AVX2: [`scalar::row`](super::scalar::row)'s operations, four
//! grains per instruction.

use super::{LANES, RowIn, check_lengths, rule_constant};
use crate::simd::x86::{load_pd4, store_pd4};

/// The kernel for AVX2: the baseline's operations, four grains per instruction,
/// with the one-grain shift of the outputs done by a blend and a permute in
/// registers.
#[target_feature(enable = "avx2")]
pub(crate) fn row(
    row: &RowIn<'_>,
    next_plus: &mut [f64],
    next_minus: &mut [f64],
    lanes: &mut [f64; LANES],
) -> (f64, f64) {
    use core::arch::x86_64::{
        __m256d, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_LT_OQ, _mm256_add_pd, _mm256_and_pd,
        _mm256_andnot_pd, _mm256_blend_pd, _mm256_cmp_pd, _mm256_mul_pd, _mm256_or_pd,
        _mm256_permute4x64_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_sub_pd, _mm256_xor_pd,
    };
    const V: usize = 4;
    check_lengths(row, next_plus, next_minus);
    // Four f64 from or to a slice of four (the checks are on lengths the compiler
    // knows, and vanish).
    let load = |c: &[f64]| load_pd4(c.try_into().expect("4 f64"));
    let store = |c: &mut [f64], v: __m256d| store_pd4(c.try_into().expect("4 f64"), v);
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
    // One grain's rule on four grains: (upper-left, upper-right, w * bulk).
    let rule = |p: __m256d, m: __m256d, qv: __m256d, bv: __m256d, sv: __m256d| {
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
        let one_only = _mm256_xor_pd(right_all, left_all);
        let qe = _mm256_or_pd(
            _mm256_andnot_pd(one_only, qv),
            _mm256_and_pd(_mm256_andnot_pd(right_all, left_all), one),
        );
        let is_wall = _mm256_cmp_pd::<_CMP_EQ_OQ>(bv, zero);
        let is_left = _mm256_cmp_pd::<_CMP_LT_OQ>(sv, zero);
        let qe = select(is_wall, select(is_left, wall_left, wall_right), qe);
        let left = _mm256_mul_pd(w, qe);
        (left, _mm256_sub_pd(w, left), _mm256_mul_pd(w, bv))
    };
    // [a1, a2, a3, b0] and [a3, b0, b1, b2].
    let shift_down = |a: __m256d, b: __m256d| {
        _mm256_permute4x64_pd::<0b00_11_10_01>(_mm256_blend_pd::<0b0001>(a, b))
    };
    let shift_up = |a: __m256d, b: __m256d| {
        _mm256_permute4x64_pd::<0b10_01_00_11>(_mm256_blend_pd::<0b1000>(b, a))
    };
    let (mut acc0, mut acc1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    let mut prev_left: __m256d = _mm256_setzero_pd();
    let mut prev_right: __m256d = _mm256_setzero_pd();
    let mut left0 = 0.0;
    let mut np_prev: Option<&mut [f64]> = None;
    for (((((((p, m), qc), b), sd), kp), np), nm) in row
        .plus
        .chunks_exact(LANES)
        .zip(row.minus.chunks_exact(LANES))
        .zip(row.q.chunks_exact(LANES))
        .zip(row.bulk.chunks_exact(LANES))
        .zip(row.side.chunks_exact(LANES))
        .zip(row.keep.chunks_exact(LANES))
        .zip(next_plus.chunks_exact_mut(LANES))
        .zip(next_minus.chunks_exact_mut(LANES))
    {
        let (l_lo, r_lo, x_lo) = rule(
            load(&p[..V]),
            load(&m[..V]),
            load(&qc[..V]),
            load(&b[..V]),
            load(&sd[..V]),
        );
        let (l_hi, r_hi, x_hi) = rule(
            load(&p[V..]),
            load(&m[V..]),
            load(&qc[V..]),
            load(&b[V..]),
            load(&sd[V..]),
        );
        acc0 = _mm256_add_pd(acc0, x_lo);
        acc1 = _mm256_add_pd(acc1, x_hi);
        match np_prev.take() {
            None => {
                let mut first = [0.0f64; V];
                store(&mut first, l_lo);
                left0 = first[0];
            }
            // The upper half of the previous chunk.
            Some(prev) => store(prev, shift_down(prev_left, l_lo)),
        }
        let (np_lo, np_hi) = np.split_at_mut(V);
        let (nm_lo, nm_hi) = nm.split_at_mut(V);
        store(np_lo, shift_down(l_lo, l_hi));
        store(
            nm_lo,
            _mm256_and_pd(shift_up(prev_right, r_lo), load(&kp[..V])),
        );
        store(nm_hi, _mm256_and_pd(shift_up(r_lo, r_hi), load(&kp[V..])));
        np_prev = Some(np_hi);
        prev_left = l_hi;
        prev_right = r_hi;
    }
    if let Some(prev) = np_prev {
        // Grain `stride` does not exist: its slot gets 0.
        store(prev, shift_down(prev_left, _mm256_setzero_pd()));
    }
    let mut a = [0.0f64; LANES];
    let (lo, hi) = a.split_at_mut(V);
    store(lo, acc0);
    store(hi, acc1);
    *lanes = a;
    (crate::propagator::lane_sum(a), left0)
}
