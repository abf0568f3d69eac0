//! The kernels for AVX-512 (F, DQ and VL): [`scalar::row`](super::scalar::row)'s
//! operations eight grains (one chunk) per instruction, the rule written once
//! ([`rule`]), used by the row kernel ([`row`]) and by the register kernel ([`rows`]),
//! which keeps a whole row of up to 64 grains in registers from row to row.

use super::rows::{RowFractions, RowIn, RowsIn, RowsState, check_lengths, rule_constant};
use crate::geometry::LANES;
use crate::simd::x86::mem::{load_pd8, store_pd8};

/// The register kernel for AVX-512 (F and DQ), `C` chunks of eight grains a row:
/// the operations of [`row`] on the same values, over the rows of `block`, but the
/// row's inputs stay in registers from one row to the next, and so do the pass's lane
/// sums; they are loaded from `state` at the start and stored back at the end.
///
/// The wall grains are told apart by data, not by masks: their lanes of the rule's
/// threshold hold `+inf`, so that neither arching condition ever holds there
/// (`-d >= inf` and `d >= inf` are false, and so are comparisons with the NaN of
/// `inf * 0` where there is no load), and their `q` is replaced by the wall rule's
/// fraction. The rule then computes `w * fraction` for them, or `+0` without load:
/// the masked path's bits. Only the bulk-grain mask of the lane totals and the
/// keep mask of the last chunk remain, in the first and last chunks.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub(crate) fn rows<const C: usize, const POSITIVE_RC: bool, F: RowFractions>(
    block: &RowsIn<'_>,
    fractions: &F,
    state: &mut RowsState<'_>,
) -> usize {
    use core::arch::x86_64::{
        __m512d, __mmask8, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_LT_OQ, _CMP_NEQ_OQ, _mm512_add_pd,
        _mm512_alignr_epi64, _mm512_castpd_si512, _mm512_castsi512_pd, _mm512_cmp_pd_mask,
        _mm512_cmpeq_epi64_mask, _mm512_mask_add_pd, _mm512_mask_blend_pd, _mm512_mask_mov_pd,
        _mm512_maskz_mov_pd, _mm512_mul_pd, _mm512_permutexvar_pd, _mm512_set1_epi64,
        _mm512_set1_pd, _mm512_setzero_pd, _mm512_setzero_si512, _mm512_sub_pd,
    };
    let stride = C * LANES;
    let width = block.width;
    assert!(
        [
            state.plus.len(),
            state.minus.len(),
            block.bulk.len(),
            block.side.len(),
            block.keep.len(),
        ]
        .iter()
        .all(|&n| n == stride)
            && block.q.len() == fractions.rows() * stride
            && width >= 1
            && width <= stride
            && (!block.periodic || (width < stride && width % 2 == 1)),
        "register kernel slices of one padded stride"
    );
    // Eight f64 from a slice of eight, or to an array.
    let load = |c: &[f64]| load_pd8(c.try_into().expect("8 f64"));
    let store = |v: __m512d| {
        let mut c = [0.0f64; LANES];
        store_pd8(&mut c, v);
        c
    };
    let store_chunk = |s: &mut [f64], k: usize, v: __m512d| {
        store_pd8(
            (&mut s[k * LANES..(k + 1) * LANES])
                .try_into()
                .expect("8 f64"),
            v,
        );
    };
    let chunk = |s: &[f64], k: usize| load(&s[k * LANES..(k + 1) * LANES]);
    let zero = _mm512_setzero_pd();
    let one = _mm512_set1_pd(1.0);
    // The rule's constant: `c` for `R_c > 0`, the threshold itself (0) otherwise.
    let rcv = _mm512_set1_pd(if POSITIVE_RC {
        rule_constant(block.rc)
    } else {
        block.rc
    });
    let by = _mm512_set1_pd(super::rows::RESCALE_BY);
    let below = _mm512_set1_pd(super::rows::RESCALE_BELOW);
    assert_eq!(
        POSITIVE_RC,
        block.rc > 0.0,
        "the copy for the threshold's sign"
    );
    // [a1, ..., a7, b0] and [a7, b0, ..., b6].
    let shift_down = |a: __m512d, b: __m512d| {
        _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(
            _mm512_castpd_si512(b),
            _mm512_castpd_si512(a),
        ))
    };
    let shift_up = |a: __m512d, b: __m512d| {
        _mm512_castsi512_pd(_mm512_alignr_epi64::<7>(
            _mm512_castpd_si512(b),
            _mm512_castpd_si512(a),
        ))
    };
    let mut p = [zero; C];
    let mut m = [zero; C];
    let mut is_bulk: [__mmask8; C] = [0; C];
    let mut keep: [__mmask8; C] = [0; C];
    let mut rcs = [rcv; C];
    let (mut left_lane, mut right_lane): (__mmask8, __mmask8) = (0, 0);
    for k in 0..C {
        p[k] = chunk(state.plus, k);
        m[k] = chunk(state.minus, k);
        let b = chunk(block.bulk, k);
        let is_wall = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(b, zero);
        is_bulk[k] = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(b, one);
        // `w * bulk` is a masked add only where bulk is exactly 0 or 1.
        assert_eq!(is_wall | is_bulk[k], 0xff, "bulk entries 0 or 1");
        let side = chunk(block.side, k);
        let is_side = !_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(side, zero);
        if k == 0 {
            left_lane = is_side & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(side, zero);
        }
        if k == C - 1 {
            right_lane = is_side & !_mm512_cmp_pd_mask::<_CMP_LT_OQ>(side, zero);
        }
        // The rule never applies at the wall grains (nor in the padding, which
        // carries no load).
        rcs[k] = _mm512_mask_mov_pd(rcv, is_wall, _mm512_set1_pd(f64::INFINITY));
        let kp = _mm512_castpd_si512(chunk(block.keep, k));
        keep[k] = _mm512_cmpeq_epi64_mask(kp, _mm512_set1_epi64(-1));
        // The `and` with the keep bits is a zeroing move only for these two patterns.
        assert_eq!(
            keep[k] | _mm512_cmpeq_epi64_mask(kp, _mm512_setzero_si512()),
            0xff,
            "keep entries all ones or zero"
        );
    }
    // The chunks between the first and the last hold bulk grains only, with
    // nothing to clear; the wall grains are the first chunk's lane 0 and the last
    // chunk's lane `(W - 1) mod 8`.
    let last = (width - 1) % LANES;
    let plain = |k: usize| k > 0 && k + 1 < C;
    let (left_wall, right_wall): (__mmask8, __mmask8) = if block.periodic {
        (0, 0)
    } else {
        (1, 1 << last)
    };
    assert!(
        (0..C).all(|k| !plain(k) || (is_bulk[k] == 0xff && keep[k] == 0xff))
            && left_lane == left_wall
            && right_lane == right_wall,
        "wall grains and padding in the first and last chunks only"
    );
    // With periodic sides, slot `W` of the last chunk passes the wrapped load.
    let wrap = width % LANES;
    let wrap_idx = _mm512_set1_epi64(wrap as i64);
    let mut acc = load(&state.lanes);
    let mut wall_acc = load(&state.wall_lanes);
    let mut done = 0;
    for (i, q) in block.q.chunks_exact(stride).enumerate() {
        if _mm512_cmp_pd_mask::<_CMP_NEQ_OQ>(acc, zero) == 0 {
            // No load beyond this row: the rest is never read (nor drawn).
            break;
        }
        if _mm512_cmp_pd_mask::<_CMP_GE_OQ>(acc, below) == 0 {
            state.rescale(store(wall_acc));
            wall_acc = zero;
            for k in 0..C {
                p[k] = _mm512_mul_pd(p[k], by);
                m[k] = _mm512_mul_pd(m[k], by);
            }
        }
        let Some(wall_q) = fractions.wall_q(i, q) else {
            // The wall rule fails at this row: the pass makes the error.
            break;
        };
        let mut left = [zero; C];
        let mut right = [zero; C];
        acc = zero;
        for k in 0..C {
            let mut qv = chunk(q, k);
            if k == 0 && left_wall != 0 {
                qv = _mm512_mask_mov_pd(qv, left_wall, _mm512_set1_pd(wall_q[0]));
            }
            if k == C - 1 && right_wall != 0 {
                qv = _mm512_mask_mov_pd(qv, right_wall, _mm512_set1_pd(wall_q[1]));
            }
            let rck = if plain(k) { rcv } else { rcs[k] };
            let (w, l) = rule::<POSITIVE_RC>(p[k], m[k], qv, rck, 0, 0, [zero, zero]);
            left[k] = l;
            right[k] = _mm512_sub_pd(w, left[k]);
            // `acc + w * bulk`: w >= 0, so `w * 0` is +0 and adding it changes
            // nothing.
            acc = if plain(k) || is_bulk[k] == 0xff {
                _mm512_add_pd(acc, w)
            } else {
                _mm512_mask_add_pd(acc, is_bulk[k], acc, w)
            };
        }
        // The wall grains: inwards to the lane totals, outwards to the walls' lanes
        // (the pass's `add_wall_parts`).
        acc = _mm512_mask_add_pd(acc, left_wall, acc, right[0]);
        acc = _mm512_mask_add_pd(acc, right_wall, acc, left[C - 1]);
        wall_acc = _mm512_mask_add_pd(wall_acc, left_wall, wall_acc, left[0]);
        wall_acc = _mm512_mask_add_pd(wall_acc, right_wall, wall_acc, right[C - 1]);
        for k in 0..C {
            let next = if k + 1 < C { left[k + 1] } else { zero };
            p[k] = shift_down(left[k], next);
            let prev = if k > 0 { right[k - 1] } else { zero };
            let up = shift_up(prev, right[k]);
            m[k] = if plain(k) || keep[k] == 0xff {
                up
            } else {
                _mm512_maskz_mov_pd(keep[k], up)
            };
        }
        if block.periodic {
            // Column -L and column +L are neighbours: slot `W - 1` of `plus` gets
            // what grain 0 sends upper-left, slot 0 of `minus` what slot `W` got.
            let left0 = _mm512_permutexvar_pd(_mm512_setzero_si512(), left[0]);
            p[C - 1] = _mm512_mask_blend_pd(1 << last, p[C - 1], left0);
            let moved = _mm512_permutexvar_pd(wrap_idx, m[C - 1]);
            m[0] = _mm512_mask_blend_pd(1, m[0], moved);
            m[C - 1] = _mm512_maskz_mov_pd(!(1u8 << wrap), m[C - 1]);
        }
        done = i + 1;
    }
    for k in 0..C {
        store_chunk(state.plus, k, p[k]);
        store_chunk(state.minus, k, m[k]);
    }
    state.lanes = store(acc);
    state.wall_lanes = store(wall_acc);
    done
}

/// The arching rule on one chunk of eight grains with inputs `p` (from the lower
/// right) and `m` (from the lower left): returns the loads `w = p + m` and what each
/// grain sends upper-left (the rest, `w - left`, goes upper-right). Lanes in `wall`
/// split with `walls[0]` (those in `is_left`) or `walls[1]`, the others by the rule
/// with their `q`. The operations of the baseline's `grain`, bit for bit.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
#[inline]
#[allow(clippy::too_many_arguments)]
fn rule<const POSITIVE_RC: bool>(
    p: core::arch::x86_64::__m512d,
    m: core::arch::x86_64::__m512d,
    qv: core::arch::x86_64::__m512d,
    rcv: core::arch::x86_64::__m512d,
    wall: core::arch::x86_64::__mmask8,
    is_left: core::arch::x86_64::__mmask8,
    walls: [core::arch::x86_64::__m512d; 2],
) -> (core::arch::x86_64::__m512d, core::arch::x86_64::__m512d) {
    use core::arch::x86_64::{
        _CMP_GE_OQ, _CMP_NGE_UQ, _mm512_add_pd, _mm512_cmp_pd_mask, _mm512_mask_blend_pd,
        _mm512_mask_cmp_pd_mask, _mm512_mask_mov_pd, _mm512_mask_mul_pd, _mm512_maskz_mul_pd,
        _mm512_mul_pd, _mm512_set1_pd, _mm512_setzero_pd, _mm512_sub_pd, _mm512_xor_pd,
    };
    let w = _mm512_add_pd(p, m);
    let [wall_left, wall_right] = walls;
    let left = if POSITIVE_RC {
        // R_c > 0, `rcv` the rule's constant c (`rule_constant`): everything goes
        // upper-right where `m >= c p` only, upper-left where `p >= c m` only, and
        // a grain meeting both or neither splits with q. Both hold at w = 0, and at
        // a tie `m = p` where `c p` rounds to `p` (c = 1 for `R_c <= 2^-54`, or a
        // subnormal load with c close to 1). So `w q`, zeroed where the load goes
        // right only, and `w` where it goes left only: the products `w * 0` (+0,
        // as w >= 0) and `w * 1` of the baseline. `not_right` is "not m >= c p",
        // true for the NaN of `inf * 0` (lanes where c is infinite).
        //
        // Without wall lanes, the two masks select the result directly: `w q` where
        // `not_right` (+0 elsewhere), then, where `left_all`, `w` times 1 (left only)
        // or `q` (both). No operation on the masks themselves: on AMD's Zen 5 the
        // `kor`/`kand` of the masks made propagation 1.12x slower.
        let not_right = _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(m, _mm512_mul_pd(rcv, p));
        let left_all = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(p, _mm512_mul_pd(rcv, m));
        if wall == 0 {
            let v = _mm512_mask_mov_pd(qv, not_right, _mm512_set1_pd(1.0));
            let l = _mm512_maskz_mul_pd(not_right, w, qv);
            _mm512_mask_mul_pd(l, left_all, w, v)
        } else {
            let split = not_right | left_all;
            let left_only = not_right & left_all;
            let qwall = _mm512_mask_blend_pd(is_left, wall_right, wall_left);
            let qv = _mm512_mask_blend_pd(wall, qv, qwall);
            let l = _mm512_maskz_mul_pd(split | wall, w, qv);
            _mm512_mask_mov_pd(l, left_only & !wall, w)
        }
    } else {
        let d = _mm512_sub_pd(m, p);
        let t = _mm512_mul_pd(rcv, w);
        let neg_d = _mm512_xor_pd(d, _mm512_set1_pd(-0.0));
        let left_all = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(neg_d, t);
        let right_all = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(d, t);
        let both = _mm512_mask_cmp_pd_mask::<_CMP_GE_OQ>(right_all, neg_d, t);
        let qe = _mm512_mask_blend_pd(left_all, qv, _mm512_set1_pd(1.0));
        let qe = _mm512_mask_blend_pd(right_all, qe, _mm512_setzero_pd());
        let qe = _mm512_mask_blend_pd(both, qe, qv);
        let qe = if wall == 0 {
            qe
        } else {
            let qwall = _mm512_mask_blend_pd(is_left, wall_right, wall_left);
            _mm512_mask_blend_pd(wall, qe, qwall)
        };
        _mm512_mul_pd(w, qe)
    };
    (w, left)
}

/// The kernel for AVX-512 (F and DQ): the baseline's operations, eight grains (one
/// chunk) per instruction, the one-grain shift of the outputs done by `valignq`.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub(crate) fn row(
    row: &RowIn<'_>,
    next_plus: &mut [f64],
    next_minus: &mut [f64],
    lanes: &mut [f64; LANES],
) -> (f64, f64) {
    if row.rc > 0.0 {
        row_copy::<true>(row, next_plus, next_minus, lanes)
    } else {
        row_copy::<false>(row, next_plus, next_minus, lanes)
    }
}

/// [`row`] for the sign of the threshold (the rule is [`rule`]).
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
fn row_copy<const POSITIVE_RC: bool>(
    row: &RowIn<'_>,
    next_plus: &mut [f64],
    next_minus: &mut [f64],
    lanes: &mut [f64; LANES],
) -> (f64, f64) {
    use core::arch::x86_64::{
        __m512d, _CMP_EQ_OQ, _CMP_LT_OQ, _mm512_add_pd, _mm512_alignr_epi64, _mm512_and_pd,
        _mm512_castpd_si512, _mm512_castsi512_pd, _mm512_cmp_pd_mask, _mm512_mul_pd,
        _mm512_set1_pd, _mm512_setzero_pd, _mm512_sub_pd,
    };
    check_lengths(row, next_plus, next_minus);
    // Eight f64 from or to a slice of eight.
    let load = |c: &[f64]| load_pd8(c.try_into().expect("8 f64"));
    let store = |c: &mut [f64], v: __m512d| store_pd8(c.try_into().expect("8 f64"), v);
    let rcv = _mm512_set1_pd(if POSITIVE_RC {
        rule_constant(row.rc)
    } else {
        row.rc
    });
    let zero = _mm512_setzero_pd();
    let (wall_left, wall_right) = (_mm512_set1_pd(row.wall_q[0]), _mm512_set1_pd(row.wall_q[1]));
    // [a1, ..., a7, b0] and [a7, b0, ..., b6].
    let shift_down = |a: __m512d, b: __m512d| {
        _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(
            _mm512_castpd_si512(b),
            _mm512_castpd_si512(a),
        ))
    };
    let shift_up = |a: __m512d, b: __m512d| {
        _mm512_castsi512_pd(_mm512_alignr_epi64::<7>(
            _mm512_castpd_si512(b),
            _mm512_castpd_si512(a),
        ))
    };
    let mut acc = _mm512_setzero_pd();
    let mut prev_left = _mm512_setzero_pd();
    let mut prev_right = _mm512_setzero_pd();
    let mut left0 = 0.0;
    let mut np_prev: Option<&mut [f64]> = None;
    // Chunk `k` is plain when its grains are bulk grains (`w * 1` is `w`) and its
    // `keep` lanes, which take the parts of grains `8k - 1..8k + 7`, are all ones:
    // grains `8k - 1..8k + 8` inside `row.plain`. There the wall and mask operations
    // change nothing, and are skipped.
    let plain = |k: usize| k > 0 && row.plain.start < k * LANES && (k + 1) * LANES <= row.plain.end;
    for (k, (((((((p, m), qc), b), sd), kp), np), nm)) in row
        .plus
        .chunks_exact(LANES)
        .zip(row.minus.chunks_exact(LANES))
        .zip(row.q.chunks_exact(LANES))
        .zip(row.bulk.chunks_exact(LANES))
        .zip(row.side.chunks_exact(LANES))
        .zip(row.keep.chunks_exact(LANES))
        .zip(next_plus.chunks_exact_mut(LANES))
        .zip(next_minus.chunks_exact_mut(LANES))
        .enumerate()
    {
        let is_plain = plain(k);
        let (w, left) = if is_plain {
            rule::<POSITIVE_RC>(load(p), load(m), load(qc), rcv, 0, 0, [zero, zero])
        } else {
            let is_wall = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(load(b), zero);
            let is_left = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(load(sd), zero);
            rule::<POSITIVE_RC>(
                load(p),
                load(m),
                load(qc),
                rcv,
                is_wall,
                is_left,
                [wall_left, wall_right],
            )
        };
        let right = _mm512_sub_pd(w, left);
        acc = if is_plain {
            _mm512_add_pd(acc, w)
        } else {
            _mm512_add_pd(acc, _mm512_mul_pd(w, load(b)))
        };
        match np_prev.take() {
            None => {
                let mut first = [0.0f64; LANES];
                store(&mut first, left);
                left0 = first[0];
            }
            Some(prev) => store(prev, shift_down(prev_left, left)),
        }
        let up = shift_up(prev_right, right);
        store(
            nm,
            if is_plain {
                up
            } else {
                _mm512_and_pd(up, load(kp))
            },
        );
        np_prev = Some(np);
        prev_left = left;
        prev_right = right;
    }
    if let Some(prev) = np_prev {
        // Grain `stride` does not exist: its slot gets 0.
        store(prev, shift_down(prev_left, zero));
    }
    let mut a = [0.0f64; LANES];
    store(&mut a, acc);
    *lanes = a;
    (super::rows::lane_sum(a), left0)
}
