//! The row kernel in plain Rust: **the definition** of the arching rule as computed
//! (`grain`) and of the kernels' bookkeeping, for every target; every copy for an
//! instruction set gives its bits.

use core::hint::select_unpredictable;

use super::rows::{RowIn, check_lengths, rule_constant};
use crate::geometry::LANES;

/// The row kernel in plain Rust, for any target: the reference every other copy
/// matches bit for bit (see [`RowKernel`](super::RowKernel) for the layout).
///
/// Written chunk by chunk, eight grains at a time, with the threshold's sign fixed per
/// copy and no branch in the chunk: the compiler vectorises it for the target's baseline
/// (SSE2 on x86-64), while every grain still goes through [`grain`], the definition, and
/// the lane totals are added in the same order as by the grain-by-grain loop.
pub(crate) fn row(
    row: &RowIn<'_>,
    next_plus: &mut [f64],
    next_minus: &mut [f64],
    lanes: &mut [f64; LANES],
) -> (f64, f64) {
    check_lengths(row, next_plus, next_minus);
    if row.rc > 0.0 {
        row_copy::<true>(row, next_plus, next_minus, lanes)
    } else {
        row_copy::<false>(row, next_plus, next_minus, lanes)
    }
}

/// [`row`] for the sign of the threshold.
#[inline(always)]
fn row_copy<const POSITIVE_RC: bool>(
    row: &RowIn<'_>,
    next_plus: &mut [f64],
    next_minus: &mut [f64],
    lanes: &mut [f64; LANES],
) -> (f64, f64) {
    let stride = row.plus.len();
    let c = rule_constant(row.rc);
    let mut acc = [0.0f64; LANES];
    // What the previous chunk's last grain sends upper-right (to slot 8k of
    // `next_minus`), and where its upper-left parts go (slots 8k - 1 ..).
    let mut carry_right = 0.0;
    let mut left0 = 0.0;
    fn chunks(s: &[f64]) -> &[[f64; LANES]] {
        s.as_chunks::<LANES>().0
    }
    let (p, m, q) = (chunks(row.plus), chunks(row.minus), chunks(row.q));
    let (b, sd, kp) = (chunks(row.bulk), chunks(row.side), chunks(row.keep));
    for k in 0..stride / LANES {
        let (p, m, q, b, sd, kp) = (&p[k], &m[k], &q[k], &b[k], &sd[k], &kp[k]);
        let mut left = [0.0f64; LANES];
        let mut right = [0.0f64; LANES];
        let base = k * LANES;
        // A chunk of plain grains (bulk, `keep` all ones after them): `w * 1 = w` and
        // the mask keeps every bit, so both are left out there (the same bits).
        let plain = row.plain.start <= base && base + LANES <= row.plain.end;
        if plain {
            for l in 0..LANES {
                let (lf, rt, w) = grain_for::<POSITIVE_RC>(p[l], m[l], q[l], row.rc, c, false, 0.0);
                acc[l] += w;
                left[l] = lf;
                right[l] = rt;
            }
        } else {
            for l in 0..LANES {
                let qwall = if sd[l] < 0.0 {
                    row.wall_q[0]
                } else {
                    row.wall_q[1]
                };
                let (lf, rt, w) =
                    grain_for::<POSITIVE_RC>(p[l], m[l], q[l], row.rc, c, b[l] == 0.0, qwall);
                acc[l] += w * b[l];
                left[l] = lf;
                right[l] = rt;
            }
        }
        // Grain j's upper-left part goes to slot j - 1 of `next_plus`, its upper-right
        // part to slot j + 1 of `next_minus`, masked by `keep[j + 1]`.
        if k == 0 {
            left0 = left[0];
        } else {
            next_plus[base - 1] = left[0];
        }
        next_plus[base..base + LANES - 1].copy_from_slice(&left[1..]);
        let masked = |x: f64, keep: f64| f64::from_bits(x.to_bits() & keep.to_bits());
        next_minus[base] = if k == 0 {
            0.0
        } else {
            masked(carry_right, kp[0])
        };
        if plain {
            next_minus[base + 1..base + LANES].copy_from_slice(&right[..LANES - 1]);
        } else {
            for l in 1..LANES {
                next_minus[base + l] = masked(right[l - 1], kp[l]);
            }
        }
        carry_right = right[LANES - 1];
    }
    // Grain `stride` does not exist: its slot gets 0.
    next_plus[stride - 1] = 0.0;
    *lanes = acc;
    (crate::propagator::lane_sum(acc), left0)
}

/// One grain: `(upper-left, upper-right, load)` from its inputs `p = w_plus`,
/// `m = w_minus`, its `q`, the threshold and the rule's constant
/// `c = rule_constant(rc)`; a wall grain splits with `qwall`.
///
/// **The definition of the arching rule** (docs/MODEL.md section 3) as the crate
/// computes it, in IEEE double arithmetic, for every copy:
/// - `w = p + m`;
/// - for `R_c > 0`: everything upper-right if `m >= c p`, upper-left if `p >= c m`
///   (the rule `(m - p) / w >= R_c` multiplied through by `w (1 - R_c) > 0`; see
///   [`rule_constant`]); for `R_c = 0`: upper-right if `m - p >= 0`, upper-left if
///   `p - m >= 0`;
/// - a grain meeting exactly one condition sends `w * 1` or `w * 0` that way; one
///   meeting neither **or both** splits with `q`: `w * q` upper-left, `w - w q`
///   upper-right. Both hold at an exact tie for `R_c = 0`, for `0 < R_c <= 2^-54`
///   (where `c` rounds to 1: the exact rule, since two distinct doubles have
///   `(m - p) / (m + p) > 2^-54`), at a tied subnormal load where `c p` rounds back to
///   `p`, and at `w = 0`;
/// - a wall grain (`wall`) splits with the wall rule's fraction `qwall` instead.
#[inline(always)]
pub(crate) fn grain(
    p: f64,
    m: f64,
    q: f64,
    rc: f64,
    c: f64,
    wall: bool,
    qwall: f64,
) -> (f64, f64, f64) {
    if rc > 0.0 {
        grain_for::<true>(p, m, q, rc, c, wall, qwall)
    } else {
        grain_for::<false>(p, m, q, rc, c, wall, qwall)
    }
}

/// [`grain`] for the sign of the threshold, `POSITIVE_RC == (rc > 0)`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn grain_for<const POSITIVE_RC: bool>(
    p: f64,
    m: f64,
    q: f64,
    rc: f64,
    c: f64,
    wall: bool,
    qwall: f64,
) -> (f64, f64, f64) {
    debug_assert_eq!(POSITIVE_RC, rc > 0.0);
    let w = p + m;
    let (right, left) = if POSITIVE_RC {
        // `(m - p) / w >= R_c` as `m >= c p` (see `rule_constant`); false for NaN.
        (m >= c * p, p >= c * m)
    } else {
        let d = m - p;
        let t = rc * w;
        (d >= t, -d >= t)
    };
    // Split with q unless exactly one condition holds (MODEL.md 3); then q = 1
    // (left only) or q = 0 (right only). Selects, not branches: the conditions follow
    // the loads, which no branch predictor can guess.
    // On the bit patterns: integer selects become conditional moves.
    let one_way = select_unpredictable(left, 1.0, 0.0);
    let qe = select_unpredictable(right == left, q, one_way);
    let qe = if wall { qwall } else { qe };
    let l = w * qe;
    (l, w - l, w)
}

#[cfg(test)]
mod tests {
    //! The chunked loop against the grain-by-grain loop it replaced.

    use super::super::tests::Inputs;
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The grain-by-grain loop: every grain through `grain`, outputs shifted one by one.
    fn literal(
        row: &RowIn<'_>,
        np: &mut [f64],
        nm: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        let stride = row.plus.len();
        let c = rule_constant(row.rc);
        let mut acc = [0.0f64; LANES];
        let mut left0 = 0.0;
        for j in 0..stride {
            let (p, m, b) = (row.plus[j], row.minus[j], row.bulk[j]);
            let qwall = if row.side[j] < 0.0 {
                row.wall_q[0]
            } else {
                row.wall_q[1]
            };
            let (left, right, w) = grain(p, m, row.q[j], row.rc, c, b == 0.0, qwall);
            acc[j % LANES] += w * b;
            if j == 0 {
                left0 = left;
            } else {
                np[j - 1] = left;
            }
            if j + 1 < stride {
                nm[j + 1] = f64::from_bits(right.to_bits() & row.keep[j + 1].to_bits());
            }
        }
        nm[0] = 0.0;
        np[stride - 1] = 0.0;
        *lanes = acc;
        (crate::propagator::lane_sum(acc), left0)
    }

    #[test]
    fn chunked_loop_gives_the_literal_bits() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(21);
        for trial in 0..3000 {
            let stride = LANES * (1 + trial % 5);
            let pick = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| match rng.random_range(0..4u32)
            {
                0 => 0.0,
                1 => 1.0,
                2 => rng.random::<f64>() * 2f64.powi(-rng.random_range(0..1100)),
                _ => rng.random(),
            };
            let plus: Vec<f64> = (0..stride).map(|_| pick(&mut rng)).collect();
            let minus: Vec<f64> = (0..stride)
                .map(|j| {
                    if rng.random::<bool>() {
                        plus[j]
                    } else {
                        pick(&mut rng)
                    }
                })
                .collect();
            let q: Vec<f64> = (0..stride).map(|_| rng.random()).collect();
            let bulk: Vec<f64> = (0..stride)
                .map(|_| f64::from(u8::from(rng.random::<bool>())))
                .collect();
            let side: Vec<f64> = (0..stride)
                .map(|_| [-1.0, 0.0, 1.0][rng.random_range(0..3usize)])
                .collect();
            let ones = f64::from_bits(u64::MAX);
            let keep: Vec<f64> = (0..stride)
                .map(|_| if rng.random::<bool>() { ones } else { 0.0 })
                .collect();
            let mut inputs = Inputs {
                plus,
                minus,
                q,
                bulk,
                side,
                keep,
            };
            if trial % 2 == 0 {
                // Whole chunks plain, the wall grains at both ends.
                let width = rng.random_range(1..=stride);
                inputs.pass_layout(width);
                inputs.side.fill(0.0);
                inputs.side[0] = -1.0;
                inputs.side[width - 1] = 1.0;
            }
            let rc = [0.0, 0.5, 1.0, 2.0, 1e-300, 0.25][trial % 6];
            let row = inputs.row(rc, [rng.random(), rng.random()]);
            let (mut p1, mut m1, mut l1) = (vec![7.0; stride], vec![7.0; stride], [0.0; LANES]);
            let (mut p2, mut m2, mut l2) = (vec![9.0; stride], vec![9.0; stride], [0.0; LANES]);
            let a = literal(&row, &mut p1, &mut m1, &mut l1);
            let b = super::row(&row, &mut p2, &mut m2, &mut l2);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                (a.0.to_bits(), a.1.to_bits()),
                (b.0.to_bits(), b.1.to_bits()),
                "trial {trial}"
            );
            assert_eq!(bits(&p1), bits(&p2), "trial {trial}");
            assert_eq!(bits(&m1), bits(&m2), "trial {trial}");
            assert_eq!(bits(&l1), bits(&l2), "trial {trial}");
        }
    }
}
