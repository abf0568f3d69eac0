//! The pieces of a pass: the totals it finds, the row feed of the kernels (which
//! rescales and splits the wall grains), and the sums of the lanes.

use super::*;

/// `x * 2^exp` for a pass's exponent (`exp <= 0`).
#[inline]
pub(super) fn scaled(x: f64, exp: i64) -> f64 {
    if exp == 0 { x } else { scale_by_pow2(x, exp) }
}

/// Adds the parts of a row's two wall grains to the pass's lane sums: what they send
/// inwards to the lane totals of the next row, what they give the walls to the walls'
/// lanes; the left wall grain in lane 0, the right one in lane `last`.
#[inline]
pub(super) fn add_wall_parts(
    lanes: &mut [f64; LANES],
    wall_lanes: &mut [f64; LANES],
    last: usize,
    take: [f64; 2],
    inward: [f64; 2],
) {
    lanes[0] += inward[0];
    lanes[last] += inward[1];
    wall_lanes[0] += take[0];
    wall_lanes[last] += take[1];
}

impl Pass {
    pub(super) fn new(walls: f64, free_mantissa: f64, exp: i64) -> Self {
        Pass {
            walls,
            free_mantissa,
            free_exp: if free_mantissa == 0.0 { 0 } else { exp },
        }
    }
}

#[cfg(target_arch = "x86_64")]
/// The per-row bookkeeping of [`Propagator::pass`] for the register kernel: the row's
/// numbers and wall fractions, and the walls' total across rescalings.
pub(super) struct Feed<'a, S, W> {
    pub(super) rows: S,
    pub(super) walls: &'a WallSplitter<'a, W>,
    pub(super) width: usize,
    pub(super) periodic: bool,
    pub(super) stride: usize,
    pub(super) exp: i64,
    pub(super) walls_total: f64,
    /// The first failure, which stopped the kernel.
    pub(super) error: Option<Error>,
}

/// Keeps `e` as the feed's failure (out of line: the kernel's row loop holds no error).
#[cfg(target_arch = "x86_64")]
#[cold]
#[inline(never)]
pub(super) fn keep_error(slot: &mut Option<Error>, e: Error) {
    *slot = Some(e);
}

#[cfg(target_arch = "x86_64")]
impl<S: RowSource, W: WallRule> kernel::RowFeed for Feed<'_, S, W> {
    #[inline(always)]
    fn row(&mut self, n: usize) -> Option<kernel::RowStart<'_>> {
        let Feed {
            rows,
            walls,
            width,
            periodic,
            stride,
            error,
            ..
        } = self;
        let (q, a) = match rows.row(n) {
            Ok(row) => row,
            Err(e) => {
                keep_error(error, e);
                return None;
            }
        };
        let [fl, fr] = if *periodic {
            [0.5, 0.5]
        } else {
            match walls.fractions(*width, n, q, a) {
                Ok(f) => f,
                Err(e) => {
                    keep_error(error, e);
                    return None;
                }
            }
        };
        Some(kernel::RowStart {
            q: &q[..*stride],
            wall_q: [fl, 1.0 - fr],
        })
    }

    #[cold]
    fn rescale(&mut self, wall_lanes: [f64; LANES]) {
        self.walls_total += scaled(lane_sum(wall_lanes), self.exp);
        self.exp -= i64::from(RESCALE_BITS);
    }
}

pub(super) fn balance(width: usize, force: f64, pass: &Pass) -> ForceBalance {
    let unit = force / width as f64;
    ForceBalance {
        applied: force,
        unit,
        walls: unit * pass.walls,
        free_mantissa: pass.free_mantissa,
        free_exp: pass.free_exp,
    }
}

/// Applies a wall rule to the two wall grains of a row.
pub(super) struct WallSplitter<'a, W> {
    pub(super) rule: &'a W,
    pub(super) alpha: f64,
    /// The lattice's height `H`, passed on to the rule.
    pub(super) height: usize,
}

impl<W: WallRule> WallSplitter<'_, W> {
    /// The wall rule's fractions `[fl, fr]` for the two wall grains of row `n`.
    #[inline]
    pub(super) fn fractions(
        &self,
        width: usize,
        n: usize,
        q: &[f64],
        a: [f64; 2],
    ) -> Result<[f64; 2]> {
        let fl = checked_fraction(
            self.rule,
            &WallGrain {
                side: Side::Left,
                row: n,
                height: self.height,
                a: a[0],
                q: q[0],
                alpha: self.alpha,
            },
        )?;
        let fr = checked_fraction(
            self.rule,
            &WallGrain {
                side: Side::Right,
                row: n,
                height: self.height,
                a: a[1],
                q: q[width - 1],
                alpha: self.alpha,
            },
        )?;
        Ok([fl, fr])
    }

    /// The wall rule's fraction for the wall grain of `side` (0 left, 1 right) of row
    /// `n`, with wall number `a` and coefficient `q`.
    #[inline]
    pub(super) fn fraction(&self, side: usize, n: usize, a: f64, q: f64) -> Result<f64> {
        checked_fraction(
            self.rule,
            &WallGrain {
                side: if side == 0 { Side::Left } else { Side::Right },
                row: n,
                height: self.height,
                a,
                q,
                alpha: self.alpha,
            },
        )
    }

    /// Splits the loads `[wl, wr]` of the two wall grains of row `n` (coefficients `q`,
    /// wall numbers `a`): the rest goes to the interior neighbours of the next row
    /// (`next_minus[1]`, `next_plus[W - 2]`), and `next_minus[W]`, where the kernel put
    /// what the right wall grain aims outside, is cleared. Returns the two walls' parts
    /// and the two inward parts. Used for row 0; the kernel does the same for the rows
    /// above.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(super) fn split(
        &self,
        width: usize,
        n: usize,
        q: &[f64],
        a: [f64; 2],
        [wl, wr]: [f64; 2],
        next_plus: &mut [f64],
        next_minus: &mut [f64],
    ) -> Result<([f64; 2], [f64; 2])> {
        let [fl, fr] = self.fractions(width, n, q, a)?;
        // The kernel's arithmetic: the left wall grain's part aimed at the wall is
        // `w fl`, the right wall grain's part aimed inwards is `w (1 - fr)`.
        let tl = wl * fl;
        let il = wl - tl;
        next_minus[1] = il;
        let ir = wr * (1.0 - fr);
        let tr = wr - ir;
        next_plus[width - 2] = ir;
        next_minus[width] = 0.0;
        Ok(([tl, tr], [il, ir]))
    }
}
