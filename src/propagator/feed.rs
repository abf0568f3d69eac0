//! The pieces of a pass: the totals it finds, the blocks of rows the register kernels
//! run (their rows and wall fractions), the wall rule's split of the wall grains, and
//! the sums of the lanes.

use super::*;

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

/// Rows a register-kernel call propagates at most: the pass asks a wall rule other
/// than [`AnchoringWall`] for their fractions before the call.
#[cfg(target_arch = "x86_64")]
const BLOCK_ROWS: usize = 64;

/// Rows `1..n_rows` of a pass by the register kernel, from `state` (row 1's inputs and
/// the sums after row 0), in blocks: the rows the source has drawn from the first row
/// the load reaches, at most [`BLOCK_ROWS`]. The crate's [`AnchoringWall`] is computed
/// in the kernel's row loop; any other rule is asked for a block's fractions before
/// the kernel runs it. A source that draws as it goes draws a row when the load
/// reaches it, as in the row loop, and a wall rule's failure counts only at a row the
/// load reaches: the same rows drawn, the same errors and the same bits as the row
/// kernel row by row.
#[cfg(target_arch = "x86_64")]
#[inline(never)]
pub(super) fn register_rows<S: RowSource, W: WallRule>(
    kernel: kernel::RowsKernel,
    rows: &mut S,
    walls: &WallSplitter<'_, W>,
    masks: [&[f64]; 3],
    wall_q: &mut Vec<[f64; 2]>,
    (rc, width, n_rows, periodic): (f64, usize, usize, bool),
    state: &mut kernel::RowsState<'_>,
) -> Result<()> {
    let [bulk, side, keep] = masks;
    let stride = bulk.len();
    let anchoring = !periodic && crate::wall::is_anchoring_wall(walls.rule);
    wall_q.resize(BLOCK_ROWS, [0.0; 2]);
    let mut n = 1;
    while n < n_rows && state.carries_load() {
        // The load reaches row `n`: drawn now by a source that draws as it goes (or an
        // error for a row not drawn).
        rows.row(n)?;
        let (q, a) = rows.drawn(n);
        let most = a.len().min(BLOCK_ROWS).min(n_rows - n);
        assert!(most > 0, "row {n} was drawn just above");
        let (len, fractions) = if anchoring {
            let fractions = kernel::Anchoring {
                a: &a[..most],
                first_row: n,
                height: walls.height,
                width,
                alpha: walls.alpha,
            };
            (most, kernel::Fractions::Anchoring(fractions))
        } else {
            let mut len = 0;
            while len < most {
                let row = &q[len * stride..(len + 1) * stride];
                wall_q[len] = if periodic {
                    [0.5, 0.5]
                } else {
                    match walls.fractions(width, n + len, row, a[len]) {
                        Ok([fl, fr]) => [fl, 1.0 - fr],
                        // At the block's first row the load is there: the pass fails.
                        Err(e) if len == 0 => return Err(e),
                        // Further up it may never get there: the block ends before it,
                        // and the next one starts with it.
                        Err(_) => break,
                    }
                };
                len += 1;
            }
            (len, kernel::Fractions::Given(kernel::Given(&wall_q[..len])))
        };
        let block = kernel::RowsIn {
            bulk,
            side,
            keep,
            rc,
            width,
            periodic,
            q: &q[..len * stride],
        };
        let done = kernel.run(&block, &fractions, state);
        if done < len && state.carries_load() {
            // The kernel stopped before a row the load reaches, where the anchoring
            // rule failed: its error.
            let row = &q[done * stride..(done + 1) * stride];
            let e = walls.fractions(width, n + done, row, a[done]);
            return Err(e.expect_err("the kernel stops only where the wall rule fails"));
        }
        n += len;
    }
    Ok(())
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
        let [left, right] = WallGrain::of_row(width, n, self.height, self.alpha, q, a);
        let fl = checked_fraction(self.rule, &left)?;
        let fr = checked_fraction(self.rule, &right)?;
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
