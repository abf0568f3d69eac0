//! The row kernel for AVX2: [`scalar::row`](super::scalar::row)'s operations, four
//! grains per instruction, the rule written once (`decide`).

use super::rows::{RowFractions, RowIn, RowsIn, RowsState, check_lengths, rule_constant};
use crate::geometry::LANES;
use crate::simd::x86::mem::{load_pd4, store_pd4};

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
    (super::rows::lane_sum(a), left0)
}

/// The most padded grains a row the AVX2 register kernel ([`rows`]) takes.
pub(crate) const ROWS_MAX_STRIDE: usize = 256;

/// The buffer lengths of [`rows`] (its `BUF`), for padded strides up to 64, 128 and
/// [`ROWS_MAX_STRIDE`] grains: the stride and two vectors (the layout's shifted
/// slot, rounded up to whole vectors). A small lattice clears small buffers.
pub(crate) const ROWS_BUFFERS: [usize; 3] = [64 + 8, 128 + 8, ROWS_MAX_STRIDE + 8];

/// One row's inputs in the register kernel's layout (see [`rows`]), aligned to a
/// vector so that the stores of `p` and the loads of `m` are aligned.
#[repr(C, align(32))]
struct Buffers<const BUF: usize> {
    /// `p[1 + j]` is `plus[j]`.
    p: [f64; BUF],
    /// `m[j]` is `minus[j]`.
    m: [f64; BUF],
}

impl<const BUF: usize> Buffers<BUF> {
    const ZERO: Self = Buffers {
        p: [0.0; BUF],
        m: [0.0; BUF],
    };
}

/// The four f64 of a slice from index `j` on.
#[inline(always)]
fn four(s: &[f64], j: usize) -> &[f64; 4] {
    s[j..j + 4].try_into().expect("4 f64")
}

/// The four f64 of a slice from index `j` on, to write.
#[inline(always)]
fn four_mut(s: &mut [f64], j: usize) -> &mut [f64; 4] {
    (&mut s[j..j + 4]).try_into().expect("4 f64")
}

/// The whole vectors of four f64 of a slice.
#[inline(always)]
fn vectors(s: &[f64]) -> &[[f64; 4]] {
    s.as_chunks::<4>().0
}

/// The two vectors of eight f64.
#[inline(always)]
fn halves(a: &[f64; 8]) -> (&[f64; 4], &[f64; 4]) {
    let (lo, hi) = a.split_at(4);
    (lo.try_into().expect("4 f64"), hi.try_into().expect("4 f64"))
}

/// The two vectors of eight f64, to write.
#[inline(always)]
fn halves_mut(a: &mut [f64; 8]) -> (&mut [f64; 4], &mut [f64; 4]) {
    let (lo, hi) = a.split_at_mut(4);
    (lo.try_into().expect("4 f64"), hi.try_into().expect("4 f64"))
}

/// The register kernel for AVX2: the rows of `block` with the operations of [`row`]
/// on the same values, in the same order, and the pass's per-row bookkeeping (the lane
/// totals, the stop when no lane is positive, the rescaling below `2^-RESCALE_BITS`,
/// the walls' parts) done inline, with no call and no dispatch between rows; it starts
/// from `state` and leaves the next row's inputs and the sums there. `BUF` is one of
/// [`ROWS_BUFFERS`], at least the stride and two vectors.
///
/// Sixteen ymm registers cannot hold a row of 64 grains, so the row stays in L1: two
/// pairs of buffers on the stack ([`Buffers`]), one read and one written by each row,
/// which swap roles between rows. `plus` is kept one slot to the right (`p[1 + j]` is
/// `plus[j]`), so that grain `j`'s upper-left part goes to `p[j]` of the next row's
/// buffers, an aligned store, and its upper-right part to `m[j + 1]`. Slot `p[0]`
/// receives what grain 0 sends upper-left (used by periodic sides), and `m[stride]`
/// what the last grain sends upper-right (cleared by the keep mask, never read).
///
/// Each row runs in three parts, in the order of the grains (which is the order of
/// the lane totals' additions): vector 0 and any vectors before the plain run, with
/// the wall and mask operations; the plain run (the first run of vectors of bulk
/// grains whose `keep[j + 1]` is all ones), two vectors at a time with none of them,
/// 11 vector operations a vector; the vectors after it. Vector 0 and the right wall
/// grain's vector are never in the plain run: the walls' parts come from them. The
/// lane totals stay in registers throughout, and no part checks bounds per vector.
#[target_feature(enable = "avx2")]
pub(crate) fn rows<const POSITIVE_RC: bool, const BUF: usize, F: RowFractions>(
    block: &RowsIn<'_>,
    fractions: &F,
    state: &mut RowsState<'_>,
) -> usize {
    use core::arch::x86_64::{
        __m256d, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_LT_OQ, _CMP_NEQ_OQ, _mm256_add_pd, _mm256_and_pd,
        _mm256_andnot_pd, _mm256_blendv_pd, _mm256_castpd_si256, _mm256_castsi256_pd,
        _mm256_cmp_pd, _mm256_cmpeq_epi64, _mm256_movemask_pd, _mm256_mul_pd, _mm256_or_pd,
        _mm256_set1_epi64x, _mm256_set1_pd, _mm256_setzero_pd, _mm256_sub_pd, _mm256_xor_pd,
    };
    const V: usize = 4;
    let stride = state.plus.len();
    let width = block.width;
    assert!(
        stride.is_multiple_of(LANES)
            && stride >= LANES
            && stride + 2 * V <= BUF
            && BUF.is_multiple_of(V)
            && [
                state.minus.len(),
                block.bulk.len(),
                block.side.len(),
                block.keep.len(),
            ]
            .iter()
            .all(|&n| n == stride)
            && width >= 1
            && width <= stride
            && block.q.len() == fractions.rows() * stride
            && (!block.periodic || (width < stride && width % 2 == 1)),
        "register kernel slices of one padded stride"
    );
    assert_eq!(
        POSITIVE_RC,
        block.rc > 0.0,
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
        rule_constant(block.rc)
    } else {
        block.rc
    });
    let by = _mm256_set1_pd(super::rows::RESCALE_BY);
    let below = _mm256_set1_pd(super::rows::RESCALE_BELOW);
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
        // `row`'s fraction by one blend: `q` unless exactly one condition holds, then
        // 1 (left only) or 0 (right only); the masks are all ones or zero, so the
        // blend takes the bits of `row`'s and/or form.
        let one_only = _mm256_xor_pd(right_all, left_all);
        let qe = _mm256_blendv_pd(qv, _mm256_and_pd(left_all, one), one_only);
        (w, qe)
    };
    // Row 1's inputs, and the keep masks of `next_minus` (slot `stride` has none:
    // zero).
    let mut a = Buffers::<BUF>::ZERO;
    let mut b = Buffers::<BUF>::ZERO;
    let mut kb = [0.0f64; BUF];
    a.p[1..=stride].copy_from_slice(state.plus);
    a.m[..stride].copy_from_slice(state.minus);
    kb[..stride].copy_from_slice(block.keep);
    let n_vec = stride / V;
    // The wall grains: grain 0 (lane 0 of vector 0) and grain `W - 1` (lane `last % 4`
    // of vector `wall_v`, lane `last` of the lane totals).
    let last = (width - 1) % LANES;
    let wall_v = (width - 1) / V;
    // The plain run: the first run of vectors of plain grains (bulk grains whose
    // `keep[j + 1]` is all ones), neither vector 0 nor `wall_v`.
    let all_ones = _mm256_set1_epi64x(-1);
    let is_plain = |v: usize| {
        let j = V * v;
        let bulk = _mm256_cmp_pd::<_CMP_EQ_OQ>(at(block.bulk, j), one);
        let keep = _mm256_cmpeq_epi64(_mm256_castpd_si256(at(&kb, j + 1)), all_ones);
        _mm256_movemask_pd(_mm256_and_pd(bulk, _mm256_castsi256_pd(keep))) == 0b1111
    };
    let plain = match (1..wall_v).find(|&v| is_plain(v)) {
        Some(s) => s..(s..wall_v).find(|&v| !is_plain(v)).unwrap_or(wall_v),
        None => 1..1,
    };
    let lane_mask = |i: usize| {
        let mut a = [0.0f64; V];
        a[i] = f64::from_bits(u64::MAX);
        load_pd4(&a)
    };
    let (left_mask, right_mask) = if block.periodic {
        (zero, zero)
    } else {
        (lane_mask(0), lane_mask(last % V))
    };
    // The lane totals `(acc[v % 2], acc[(v + 1) % 2])` of a vector `v`, and back:
    // selects, so that the totals stay in registers.
    let pair = |acc: [__m256d; 2], v: usize| {
        if v.is_multiple_of(2) {
            (acc[0], acc[1])
        } else {
            (acc[1], acc[0])
        }
    };
    let unpair = |(this, next): (__m256d, __m256d), v: usize| {
        if v.is_multiple_of(2) {
            [this, next]
        } else {
            [next, this]
        }
    };
    // A vector outside the plain run from its inputs (`plus`, `minus`, `q`, `bulk`,
    // `side`, the keep mask of its upper-right outputs): `row`'s operations with the
    // walls and the mask, its outputs stored, its load added to the lane totals `$acc`
    // (vector `v`'s, `acc[v % 2]`). Evaluates to its two outputs (the upper-right one
    // before the mask). A macro, so that each of its three uses is inlined.
    macro_rules! general {
        ([$p:expr, $m:expr, $q:expr, $bulk:expr, $side:expr, $keep:expr],
         [$out_p:expr, $out_m:expr], $walls:expr, $acc:expr) => {{
            let (w, qe) = decide(load_pd4($p), load_pd4($m), load_pd4($q));
            let bv = load_pd4($bulk);
            let is_wall = _mm256_cmp_pd::<_CMP_EQ_OQ>(bv, zero);
            let is_left = _mm256_cmp_pd::<_CMP_LT_OQ>(load_pd4($side), zero);
            let qe = select(is_wall, select(is_left, $walls.0, $walls.1), qe);
            let left = _mm256_mul_pd(w, qe);
            let right = _mm256_sub_pd(w, left);
            $acc = _mm256_add_pd($acc, _mm256_mul_pd(w, bv));
            store_pd4($out_p, left);
            store_pd4($out_m, _mm256_and_pd(right, load_pd4($keep)));
            (left, right)
        }};
    }
    // Vector `v` outside the plain run, by index.
    macro_rules! general_at {
        ($v:expr, $src:expr, $dst:expr, $q:expr, $walls:expr, $acc:expr) => {{
            let j = V * $v;
            general!(
                [
                    four(&$src.p, j + 1),
                    four(&$src.m, j),
                    four($q, j),
                    four(block.bulk, j),
                    four(block.side, j),
                    four(&kb, j + 1)
                ],
                [four_mut(&mut $dst.p, j), four_mut(&mut $dst.m, j + 1)],
                $walls,
                $acc
            )
        }};
    }
    // One vector of the plain run: bulk grains (`w * 1` is `w`), `keep` all ones.
    let plain_vector = |p: &[f64; V], m: &[f64; V], q: &[f64; V], acc: &mut __m256d| {
        let (w, qe) = decide(load_pd4(p), load_pd4(m), load_pd4(q));
        let left = _mm256_mul_pd(w, qe);
        *acc = _mm256_add_pd(*acc, w);
        (left, _mm256_sub_pd(w, left))
    };
    // The plain run, two vectors at a time.
    let plain_run = |src: &Buffers<BUF>, dst: &mut Buffers<BUF>, q: &[f64], acc: [__m256d; 2]| {
        let (s, e) = (V * plain.start, V * plain.end);
        let (mut this, mut next) = pair(acc, plain.start);
        let (p_in, p_rest) = src.p[s + 1..e + 1].as_chunks::<8>();
        let (m_in, m_rest) = src.m[s..e].as_chunks::<8>();
        let (q_in, q_rest) = q[s..e].as_chunks::<8>();
        let Buffers { p: dp, m: dm } = dst;
        let (p_out, p_out_rest) = dp[s..e].as_chunks_mut::<8>();
        let (m_out, m_out_rest) = dm[s + 1..e + 1].as_chunks_mut::<8>();
        for ((((p, m), q), po), mo) in p_in
            .iter()
            .zip(m_in)
            .zip(q_in)
            .zip(p_out.iter_mut())
            .zip(m_out.iter_mut())
        {
            let ((p0, p1), (m0, m1), (q0, q1)) = (halves(p), halves(m), halves(q));
            let (l0, r0) = plain_vector(p0, m0, q0, &mut this);
            let (l1, r1) = plain_vector(p1, m1, q1, &mut next);
            let ((po0, po1), (mo0, mo1)) = (halves_mut(po), halves_mut(mo));
            store_pd4(po0, l0);
            store_pd4(po1, l1);
            store_pd4(mo0, r0);
            store_pd4(mo1, r1);
        }
        if let (Some(p), Some(m), Some(q), Some(po), Some(mo)) = (
            p_rest.first_chunk::<V>(),
            m_rest.first_chunk::<V>(),
            q_rest.first_chunk::<V>(),
            p_out_rest.first_chunk_mut::<V>(),
            m_out_rest.first_chunk_mut::<V>(),
        ) {
            // An odd number of vectors: the last one.
            let (l, r) = plain_vector(p, m, q, &mut this);
            store_pd4(po, l);
            store_pd4(mo, r);
            core::mem::swap(&mut this, &mut next);
        }
        unpair((this, next), plain.end)
    };
    let (mut src, mut dst) = (&mut a, &mut b);
    let mut acc = [at(&state.lanes, 0), at(&state.lanes, V)];
    let mut wall_acc = [at(&state.wall_lanes, 0), at(&state.wall_lanes, V)];
    let mut done = 0;
    for (i, q) in block.q.chunks_exact(stride).enumerate() {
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
            state.rescale(w);
            wall_acc = [zero; 2];
            for x in src
                .p
                .as_chunks_mut::<V>()
                .0
                .iter_mut()
                .chain(src.m.as_chunks_mut::<V>().0)
            {
                store_pd4(x, _mm256_mul_pd(load_pd4(x), by));
            }
        }
        let Some(wall_q) = fractions.wall_q(i, q) else {
            // The wall rule fails at this row: the pass makes the error.
            break;
        };
        let walls = (_mm256_set1_pd(wall_q[0]), _mm256_set1_pd(wall_q[1]));
        // The row in the order of the grains (the order of the lane totals' additions):
        // vector 0, the vectors before the plain run (none in a pass's layout), the
        // plain run, the vectors after it; vector 0's and vector `wall_v`'s outputs,
        // for the walls' parts.
        let mut lanes = [zero; 2];
        let first = general_at!(0, src, dst, q, walls, lanes[0]);
        // (Vector 0 is the right wall grain's too when W <= 4.)
        let mut at_wall = first;
        for v in 1..plain.start {
            let (mut this, next) = pair(lanes, v);
            let out = general_at!(v, src, dst, q, walls, this);
            lanes = unpair((this, next), v);
            if v == wall_v {
                at_wall = out;
            }
        }
        lanes = plain_run(src, dst, q, lanes);
        // The vectors after the plain run, by slices of one length (no bounds checks).
        let (e, n) = (V * plain.end, n_vec - plain.end);
        let (p_in, m_in, q_in) = (
            &vectors(&src.p[e + 1..])[..n],
            &vectors(&src.m[e..])[..n],
            &vectors(&q[e..])[..n],
        );
        let (bulk, side, keep) = (
            &vectors(&block.bulk[e..])[..n],
            &vectors(&block.side[e..])[..n],
            &vectors(&kb[e + 1..])[..n],
        );
        let Buffers { p: dp, m: dm } = &mut *dst;
        let (p_out, m_out) = (
            &mut dp[e..].as_chunks_mut::<V>().0[..n],
            &mut dm[e + 1..].as_chunks_mut::<V>().0[..n],
        );
        let (mut this, mut next) = pair(lanes, plain.end);
        for k in 0..n {
            let out = general!(
                [&p_in[k], &m_in[k], &q_in[k], &bulk[k], &side[k], &keep[k]],
                [&mut p_out[k], &mut m_out[k]],
                walls,
                this
            );
            core::mem::swap(&mut this, &mut next);
            if plain.end + k == wall_v {
                at_wall = out;
            }
        }
        acc = unpair((this, next), n_vec);
        // The pass's `add_wall_parts`: inwards to the lane totals, outwards to the
        // walls' lanes (zero masks with periodic sides).
        acc[0] = _mm256_add_pd(acc[0], _mm256_and_pd(first.1, left_mask));
        wall_acc[0] = _mm256_add_pd(wall_acc[0], _mm256_and_pd(first.0, left_mask));
        if last < V {
            acc[0] = _mm256_add_pd(acc[0], _mm256_and_pd(at_wall.0, right_mask));
            wall_acc[0] = _mm256_add_pd(wall_acc[0], _mm256_and_pd(at_wall.1, right_mask));
        } else {
            acc[1] = _mm256_add_pd(acc[1], _mm256_and_pd(at_wall.0, right_mask));
            wall_acc[1] = _mm256_add_pd(wall_acc[1], _mm256_and_pd(at_wall.1, right_mask));
        }
        if block.periodic {
            // Column -L and column +L are neighbours.
            dst.p[width] = lane(first.0, 0);
            dst.m[0] = dst.m[width];
            dst.m[width] = 0.0;
        } else {
            // `next_plus[stride - 1]` and `next_minus[0]` are 0 (never written).
            debug_assert!(dst.p[stride] == 0.0 && dst.m[0] == 0.0);
        }
        core::mem::swap(&mut src, &mut dst);
        done = i + 1;
    }
    // The next row's inputs, back in the pass's layout (`plus` one slot to the left).
    state.plus.copy_from_slice(&src.p[1..=stride]);
    state.minus.copy_from_slice(&src.m[..stride]);
    put(&mut state.lanes, 0, acc[0]);
    put(&mut state.lanes, V, acc[1]);
    put(&mut state.wall_lanes, 0, wall_acc[0]);
    put(&mut state.wall_lanes, V, wall_acc[1]);
    done
}

#[cfg(test)]
mod tests {
    //! The register kernel against the scalar kernel on every buffer size.

    use crate::propagator::MIN_FORCE;
    use crate::{
        AnchoringWall, FrictionWall, Kernel, Lattice, Params, PeriodicSides, Propagator,
        ReflectingWall, UniformQ, WallRule,
    };
    use rand::{RngExt, SeedableRng};

    /// The bits of a propagation (`propagate`, the register kernel's path) and whether
    /// the lattice transmits.
    fn outcome<W: WallRule + Clone>(
        params: &Params,
        wall: &W,
        lattice: &Lattice,
        force: f64,
        kernel: Kernel,
    ) -> [u64; 4] {
        let mut p = Propagator::with_wall(params, wall.clone())
            .with_kernel(kernel)
            .expect("available kernel");
        let b = p.propagate(lattice, force).expect("valid force");
        let transmits = p.transmits(lattice).expect("drawn lattice");
        [
            b.walls().to_bits(),
            b.free_surface().to_bits(),
            u64::from(b.transmits()),
            u64::from(transmits),
        ]
    }

    /// Widths up to the kernel's largest stride (L = 127, 256 padded grains), in all
    /// three buffer sizes, every side rule, thresholds 0, tiny, 1/2 and 1, forces from
    /// the smallest (rescaled rows) to the largest, random and tied coefficients.
    #[test]
    fn the_register_kernel_gives_the_scalar_bits_on_every_buffer_size() {
        if !Kernel::available().any(|k| k == Kernel::Avx2) {
            return;
        }
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(18);
        let friction = FrictionWall::new(0.3).expect("valid mu");
        let sizes = [
            1usize, 2, 3, 4, 5, 27, 28, 31, 32, 33, 60, 63, 64, 65, 100, 126, 127,
        ];
        for (trial, &half_width) in sizes.iter().cycle().take(4 * sizes.len()).enumerate() {
            let rc = [0.0, 0.5, 2f64.powi(-54), 1.0][trial % 4];
            let height = match trial % 3 {
                0 => 2 * half_width,
                1 => rng.random_range(1..40usize),
                _ => rng.random_range(200..600usize),
            };
            let params = Params::builder()
                .with_half_width(half_width)
                .with_height(height)
                .with_threshold(rc)
                .with_alpha([0.0, 0.85][trial % 2])
                .build()
                .expect("valid parameters");
            let width = 2 * half_width + 1;
            // Random coefficients, or ties everywhere.
            let tied = trial % 5 == 4;
            let q: Vec<f64> = (0..width * (height + 1))
                .map(|_| if tied { 0.5 } else { rng.random() })
                .collect();
            let walls: Vec<[f64; 2]> = (0..=height)
                .map(|_| {
                    if tied {
                        [0.5, 0.5]
                    } else {
                        [rng.random(), rng.random()]
                    }
                })
                .collect();
            let lattice = Lattice::from_parts(&params, UniformQ, q, walls).expect("valid lattice");
            let force = [1.0, MIN_FORCE, 1e300][trial % 3];
            let what = format!("L = {half_width}, H = {height}, R_c = {rc:e}, F = {force:e}");
            let same = |wall: &dyn Fn(Kernel) -> [u64; 4], name: &str| {
                assert_eq!(wall(Kernel::Avx2), wall(Kernel::Scalar), "{what}, {name}");
            };
            same(
                &|k| outcome(&params, &AnchoringWall, &lattice, force, k),
                "anchoring",
            );
            same(
                &|k| outcome(&params, &ReflectingWall, &lattice, force, k),
                "reflecting",
            );
            same(
                &|k| outcome(&params, &PeriodicSides, &lattice, force, k),
                "periodic",
            );
            same(
                &|k| outcome(&params, &friction, &lattice, force, k),
                "friction",
            );
        }
    }
}
