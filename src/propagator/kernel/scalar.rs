//! The row kernel in plain Rust: **the definition** of the arching rule as computed
//! (`grain`) and of the kernels' bookkeeping, for every target; every copy for an
//! instruction set gives its bits.

use core::hint::select_unpredictable;

use super::{LANES, RowIn, check_lengths, rule_constant};

/// The row kernel in plain Rust, for any target: the reference every other copy
/// matches bit for bit (see [`RowKernel`](super::RowKernel) for the layout).
pub(crate) fn row(
    row: &RowIn<'_>,
    next_plus: &mut [f64],
    next_minus: &mut [f64],
    lanes: &mut [f64; LANES],
) -> (f64, f64) {
    let stride = check_lengths(row, next_plus, next_minus);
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
            next_plus[j - 1] = left;
        }
        if j + 1 < stride {
            next_minus[j + 1] = f64::from_bits(right.to_bits() & row.keep[j + 1].to_bits());
        }
    }
    next_minus[0] = 0.0;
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
    let w = p + m;
    let (right, left) = if rc > 0.0 {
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
