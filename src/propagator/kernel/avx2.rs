//! The row kernel for AVX2: [`scalar::row`](super::scalar::row)'s operations, four
//! grains per instruction, the rule written once (`decide`).

use super::{LANES, RowFeed, RowIn, RowsIn, RowsOut, check_lengths, rule_constant};
use crate::error::Result;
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

/// The most padded grains a row the AVX2 register kernel ([`rows`]) takes.
pub(crate) const ROWS_MAX_STRIDE: usize = 256;

/// The register kernel for AVX2: rows `1..start.n_rows` with the operations of [`row`]
/// on the same values, in the same order, and the pass's per-row bookkeeping (the lane
/// totals, the stop when no lane is positive, the rescaling below `2^-RESCALE_BITS`,
/// the walls' parts) done inline, with no call and no dispatch between rows.
///
/// Sixteen ymm registers cannot hold a row of 64 grains, so the row stays in L1: two
/// buffers on the stack, `plus` one slot to the right (`pb[1 + j]` is `plus[j]`) so
/// that grain `j`'s upper-left part goes to `pb[j]`, an aligned store, and its
/// upper-right part to `mb[j + 1]`. Both are updated in place: the upper-left parts
/// land on inputs already read, and the upper-right parts of vector `v` overwrite
/// vector `v + 1`'s first input, which is loaded before the store. Slot `pb[0]`
/// receives what grain 0 sends upper-left (used by periodic sides), and `mb[stride]`
/// what the last grain sends upper-right (cleared by the keep mask, never read).
#[target_feature(enable = "avx2")]
pub(crate) fn rows<const POSITIVE_RC: bool, F: RowFeed>(
    start: &RowsIn<'_>,
    feed: &mut F,
) -> Result<RowsOut> {
    use core::arch::x86_64::{
        __m256d, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_LT_OQ, _CMP_NEQ_OQ, _mm256_add_pd, _mm256_and_pd,
        _mm256_andnot_pd, _mm256_cmp_pd, _mm256_movemask_pd, _mm256_mul_pd, _mm256_or_pd,
        _mm256_set1_pd, _mm256_setzero_pd, _mm256_sub_pd, _mm256_xor_pd,
    };
    const V: usize = 4;
    const BUF: usize = ROWS_MAX_STRIDE + 2 * V;
    let stride = start.plus.len();
    let width = start.width;
    assert!(
        stride.is_multiple_of(LANES)
            && (LANES..=ROWS_MAX_STRIDE).contains(&stride)
            && [
                start.minus.len(),
                start.bulk.len(),
                start.side.len(),
                start.keep.len(),
            ]
            .iter()
            .all(|&n| n == stride)
            && width >= 1
            && width <= stride
            && (!start.periodic || (width < stride && width % 2 == 1)),
        "register kernel slices of one padded stride"
    );
    assert_eq!(
        POSITIVE_RC,
        start.rc > 0.0,
        "the copy for the threshold's sign"
    );
    let at = |s: &[f64], j: usize| load_pd4(s[j..j + V].try_into().expect("4 f64"));
    let put = |s: &mut [f64], j: usize, v: __m256d| {
        store_pd4((&mut s[j..j + V]).try_into().expect("4 f64"), v)
    };
    let lane = |v: __m256d, i: usize| {
        let mut a = [0.0f64; V];
        store_pd4(&mut a, v);
        a[i]
    };
    let zero = _mm256_setzero_pd();
    let one = _mm256_set1_pd(1.0);
    let sign = _mm256_set1_pd(-0.0);
    let cv = _mm256_set1_pd(if POSITIVE_RC {
        rule_constant(start.rc)
    } else {
        start.rc
    });
    let by = _mm256_set1_pd(crate::propagator::RESCALE_BY);
    let below = _mm256_set1_pd(crate::propagator::RESCALE_BELOW);
    let select = |mask: __m256d, a: __m256d, b: __m256d| {
        _mm256_or_pd(_mm256_and_pd(mask, a), _mm256_andnot_pd(mask, b))
    };
    // `row`'s `decide`, the constant fixed by the threshold's sign.
    let decide = |p: __m256d, m: __m256d, qv: __m256d| {
        let w = _mm256_add_pd(p, m);
        let (right_all, left_all) = if POSITIVE_RC {
            (
                _mm256_cmp_pd::<_CMP_GE_OQ>(m, _mm256_mul_pd(cv, p)),
                _mm256_cmp_pd::<_CMP_GE_OQ>(p, _mm256_mul_pd(cv, m)),
            )
        } else {
            let d = _mm256_sub_pd(m, p);
            let t = _mm256_mul_pd(cv, w);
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
        (w, qe)
    };
    // The row in L1 (see above), and the keep masks of `next_minus` (slot `stride`
    // has none: zero).
    let mut pb = [0.0f64; BUF];
    let mut mb = [0.0f64; BUF];
    let mut kb = [0.0f64; BUF];
    pb[1..=stride].copy_from_slice(start.plus);
    mb[..stride].copy_from_slice(start.minus);
    kb[..stride].copy_from_slice(start.keep);
    // Vectors of bulk grains whose `keep[j + 1]` is all ones: no wall or mask
    // operations there.
    let plain_grains = super::plain_grains(start.bulk, start.keep);
    let plain = plain_grains.start.div_ceil(V)..plain_grains.end / V;
    let n_vec = stride / V;
    // The wall grains: grain 0 (lane 0 of vector 0) and grain `W - 1` (lane `last % 4`
    // of vector `wall_v`, lane `last` of the lane totals).
    let last = (width - 1) % LANES;
    let wall_v = (width - 1) / V;
    let lane_mask = |i: usize| {
        let mut a = [0.0f64; V];
        a[i] = f64::from_bits(u64::MAX);
        load_pd4(&a)
    };
    let (left_mask, right_mask) = if start.periodic {
        (zero, zero)
    } else {
        (lane_mask(0), lane_mask(last % V))
    };
    let mut acc = [at(&start.lanes, 0), at(&start.lanes, V)];
    let mut wall_acc = [at(&start.wall_lanes, 0), at(&start.wall_lanes, V)];
    for n in 1..start.n_rows {
        let positive = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NEQ_OQ>(acc[0], zero))
            | _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NEQ_OQ>(acc[1], zero));
        if positive == 0 {
            // No load beyond this row: the rest is never read (nor drawn).
            break;
        }
        let above = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GE_OQ>(acc[0], below))
            | _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GE_OQ>(acc[1], below));
        if above == 0 {
            let mut w = [0.0f64; LANES];
            put(&mut w, 0, wall_acc[0]);
            put(&mut w, V, wall_acc[1]);
            feed.rescale(w);
            wall_acc = [zero; 2];
            for j in (0..BUF).step_by(V) {
                let (p, m) = (at(&pb, j), at(&mb, j));
                put(&mut pb, j, _mm256_mul_pd(p, by));
                put(&mut mb, j, _mm256_mul_pd(m, by));
            }
        }
        let row = feed.row(n)?;
        let q = row.q;
        assert_eq!(q.len(), stride);
        let (wall_left, wall_right) =
            (_mm256_set1_pd(row.wall_q[0]), _mm256_set1_pd(row.wall_q[1]));
        acc = [zero; 2];
        // Vector 0's and vector `wall_v`'s outputs, for the walls' parts.
        let mut first = (zero, zero);
        let mut at_wall = (zero, zero);
        let mut m_next = at(&mb, 0);
        for v in 0..n_vec {
            let j = V * v;
            let p = at(&pb, j + 1);
            let m = m_next;
            if v + 1 < n_vec {
                m_next = at(&mb, j + V);
            }
            let (w, qe) = decide(p, m, at(q, j));
            let is_plain = plain.contains(&v);
            let (left, x) = if is_plain {
                (_mm256_mul_pd(w, qe), w)
            } else {
                let bv = at(start.bulk, j);
                let is_wall = _mm256_cmp_pd::<_CMP_EQ_OQ>(bv, zero);
                let is_left = _mm256_cmp_pd::<_CMP_LT_OQ>(at(start.side, j), zero);
                let qe = select(is_wall, select(is_left, wall_left, wall_right), qe);
                (_mm256_mul_pd(w, qe), _mm256_mul_pd(w, bv))
            };
            let right = _mm256_sub_pd(w, left);
            acc[v % 2] = _mm256_add_pd(acc[v % 2], x);
            if v == 0 {
                first = (left, right);
            }
            if v == wall_v {
                at_wall = (left, right);
            }
            put(&mut pb, j, left);
            let right = if is_plain {
                right
            } else {
                _mm256_and_pd(right, at(&kb, j + 1))
            };
            put(&mut mb, j + 1, right);
        }
        // The pass's `add_wall_parts`: inwards to the lane totals, outwards to the
        // walls' lanes (zero masks with periodic sides).
        acc[0] = _mm256_add_pd(acc[0], _mm256_and_pd(first.1, left_mask));
        let r = last / V;
        acc[r] = _mm256_add_pd(acc[r], _mm256_and_pd(at_wall.0, right_mask));
        wall_acc[0] = _mm256_add_pd(wall_acc[0], _mm256_and_pd(first.0, left_mask));
        wall_acc[r] = _mm256_add_pd(wall_acc[r], _mm256_and_pd(at_wall.1, right_mask));
        if start.periodic {
            // Column -L and column +L are neighbours.
            pb[width] = lane(first.0, 0);
            mb[0] = mb[width];
            mb[width] = 0.0;
        } else {
            // `next_plus[stride - 1]` and `next_minus[0]` are 0 (never written).
            debug_assert!(pb[stride] == 0.0 && mb[0] == 0.0);
        }
    }
    let mut out = RowsOut {
        lanes: [0.0; LANES],
        wall_lanes: [0.0; LANES],
    };
    put(&mut out.lanes, 0, acc[0]);
    put(&mut out.lanes, V, acc[1]);
    put(&mut out.wall_lanes, 0, wall_acc[0]);
    put(&mut out.wall_lanes, V, wall_acc[1]);
    Ok(out)
}
