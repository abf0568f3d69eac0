//! The row kernel for NEON: [`scalar::row`](super::scalar::row)'s operations, two grains
//! per instruction, the rule written once ([`rule`]).

use core::arch::aarch64::{
    float64x2_t, uint64x2_t, vaddq_f64, vandq_u64, vbicq_u64, vbslq_f64, vceqq_f64, vcgeq_f64,
    vcltq_f64, vdupq_n_f64, vdupq_n_u64, veorq_u64, vextq_f64, vgetq_lane_f64, vmulq_f64,
    vnegq_f64, vorrq_u64, vreinterpretq_f64_u64, vreinterpretq_u64_f64, vsubq_f64,
};

use super::rows::{RowIn, check_lengths, rule_constant};
use crate::geometry::LANES;
use crate::simd::aarch64::mem::{load_pd2, store_pd2};

/// The rule's constants for one row.
#[derive(Clone, Copy)]
struct Consts {
    positive: bool,
    rc: float64x2_t,
    c: float64x2_t,
    wall_left: float64x2_t,
    wall_right: float64x2_t,
}

/// The arching rule on two bulk grains, `scalar::grain`'s operations bit for bit: their
/// loads `w` and the fraction `qe` each sends upper-left.
#[target_feature(enable = "neon")]
#[inline]
fn decide(k: &Consts, p: float64x2_t, m: float64x2_t, q: float64x2_t) -> (float64x2_t, uint64x2_t) {
    let w = vaddq_f64(p, m);
    let (right, left): (uint64x2_t, uint64x2_t) = if k.positive {
        // `m >= c p` and `p >= c m` (see `rule_constant`); false for NaN.
        (
            vcgeq_f64(m, vmulq_f64(k.c, p)),
            vcgeq_f64(p, vmulq_f64(k.c, m)),
        )
    } else {
        let d = vsubq_f64(m, p);
        let t = vmulq_f64(k.rc, w);
        (vcgeq_f64(d, t), vcgeq_f64(vnegq_f64(d), t))
    };
    // Split with q unless exactly one condition holds; then q = 1 (left only) or
    // q = 0 (right only, the all-zero bit pattern).
    let one_only = veorq_u64(right, left);
    let one = vdupq_n_u64(1.0f64.to_bits());
    let qe = vorrq_u64(
        vbicq_u64(vreinterpretq_u64_f64(q), one_only),
        vandq_u64(vbicq_u64(left, right), one),
    );
    (w, qe)
}

/// The row kernel (see [`RowKernel`](super::RowKernel) for the layout): vector `v`
/// holds grains `2v` and `2v + 1` (the vectors inside `row.plain` skip the wall
/// operations, which change nothing there), and the lane totals are four vectors of two lanes
/// (lane `j mod 8` in vector `(j / 2) mod 4`), added in the scalar kernel's order.
#[target_feature(enable = "neon")]
pub(crate) fn row(
    row: &RowIn<'_>,
    next_plus: &mut [f64],
    next_minus: &mut [f64],
    lanes: &mut [f64; LANES],
) -> (f64, f64) {
    check_lengths(row, next_plus, next_minus);
    let k = Consts {
        positive: row.rc > 0.0,
        rc: vdupq_n_f64(row.rc),
        c: vdupq_n_f64(rule_constant(row.rc)),
        wall_left: vdupq_n_f64(row.wall_q[0]),
        wall_right: vdupq_n_f64(row.wall_q[1]),
    };
    let (plus, minus, q) = (pairs(row.plus), pairs(row.minus), pairs(row.q));
    let (bulk, side, keep) = (pairs(row.bulk), pairs(row.side), pairs(row.keep));
    fn pairs(s: &[f64]) -> &[[f64; 2]] {
        s.as_chunks::<2>().0
    }
    let np = next_plus.as_chunks_mut::<2>().0;
    let nm = next_minus.as_chunks_mut::<2>().0;
    let zero = vdupq_n_f64(0.0);
    let mut acc = [zero; 4];
    let mut prev_left = zero;
    let mut prev_right = zero;
    let mut left0 = 0.0;
    let plain = row.plain.start.div_ceil(2)..row.plain.end / 2;
    for v in 0..plus.len() {
        let (w, qe) = decide(&k, load_pd2(&plus[v]), load_pd2(&minus[v]), load_pd2(&q[v]));
        let is_plain = plain.contains(&v);
        let (l, x) = if is_plain {
            // Bulk grains: `w * 1` is `w`.
            (vmulq_f64(w, vreinterpretq_f64_u64(qe)), w)
        } else {
            let b = load_pd2(&bulk[v]);
            let is_wall = vceqq_f64(b, vdupq_n_f64(0.0));
            let is_left = vcltq_f64(load_pd2(&side[v]), vdupq_n_f64(0.0));
            let qwall = vbslq_f64(is_left, k.wall_left, k.wall_right);
            let qe = vbslq_f64(is_wall, qwall, vreinterpretq_f64_u64(qe));
            (vmulq_f64(w, qe), vmulq_f64(w, b))
        };
        let r = vsubq_f64(w, l);
        acc[v % 4] = vaddq_f64(acc[v % 4], x);
        if v == 0 {
            left0 = vgetq_lane_f64::<0>(l);
        } else {
            // [left of grain 2v - 1, left of grain 2v] into slots 2v - 2, 2v - 1.
            store_pd2(&mut np[v - 1], vextq_f64::<1>(prev_left, l));
        }
        // [right of grain 2v - 1, right of grain 2v] into slots 2v, 2v + 1.
        let up = vextq_f64::<1>(prev_right, r);
        let kept = vandq_u64(
            vreinterpretq_u64_f64(up),
            vreinterpretq_u64_f64(load_pd2(&keep[v])),
        );
        store_pd2(&mut nm[v], vreinterpretq_f64_u64(kept));
        prev_left = l;
        prev_right = r;
    }
    // Grain `stride` does not exist: its slot gets 0.
    let last = np.len() - 1;
    store_pd2(&mut np[last], vextq_f64::<1>(prev_left, zero));
    let mut a = [0.0f64; LANES];
    for (pair, v) in a.as_chunks_mut::<2>().0.iter_mut().zip(acc) {
        store_pd2(pair, v);
    }
    *lanes = a;
    (super::rows::lane_sum(a), left0)
}
