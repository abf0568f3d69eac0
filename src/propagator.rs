//! The propagator: pushes the piston's force up one configuration.

use crate::error::{Error, Result};
use crate::lattice::{Lattice, Side};
use crate::params::Params;
use crate::wall::{AnchoringWall, Boundary, WallGrain, WallRule, checked_fraction};

/// A row whose total (in internal units) falls below `2^-RESCALE_BITS` is multiplied by
/// `2^RESCALE_BITS`, exactly, and the row's exponent is lowered to match.
const RESCALE_BITS: i32 = 600;
const RESCALE_BELOW: f64 = 2.4840225670340949e-181; // 2^-600
const RESCALE_BY: f64 = 4.149515568880993e180; // 2^600

/// `x * 2^e`, without intermediate overflow or premature underflow.
fn scale_by_pow2(mut x: f64, mut e: i64) -> f64 {
    const STEP: i64 = 1000;
    let up = f64::powi(2.0, 1000);
    let down = f64::powi(2.0, -1000);
    while e > STEP && x != 0.0 && x.is_finite() {
        x *= up;
        e -= STEP;
    }
    while e < -STEP && x != 0.0 {
        x *= down;
        e += STEP;
    }
    // |e| <= 1000: 2^e is a normal double.
    x * f64::powi(2.0, e as i32)
}

/// Where the applied force went: into the walls or to the free surface.
///
/// # Model
///
/// `applied = walls + free_surface` (MODEL.md 3), exact in exact arithmetic and to
/// rounding here. [`transmits`](Self::transmits) is exact structural information: it is
/// `true` exactly when some grain of the top row sends a positive load upward, even if
/// that load is too small for an `f64` once multiplied by the applied force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceBalance {
    applied: f64,
    /// The per-grain injection `F / W`.
    unit: f64,
    walls: f64,
    /// Free-surface load per unit of injection: `free_mantissa * 2^free_exp`.
    free_mantissa: f64,
    free_exp: i64,
}

impl ForceBalance {
    /// The applied force `F`.
    #[must_use]
    pub fn applied(&self) -> f64 {
        self.applied
    }

    /// `F_w`: all the load that went into either wall.
    #[must_use]
    pub fn walls(&self) -> f64 {
        self.walls
    }

    /// `F_fs`: the load that reached the free surface.
    #[must_use]
    pub fn free_surface(&self) -> f64 {
        scale_by_pow2(self.unit * self.free_mantissa, self.free_exp)
    }

    /// `F_fs / F`, the transmitted fraction of a configuration (independent of `F`);
    /// 0 when `F = 0`.
    #[must_use]
    pub fn transmitted_fraction(&self) -> f64 {
        if self.applied == 0.0 {
            0.0
        } else {
            self.free_surface() / self.applied
        }
    }

    /// Whether any load reached the free surface (`F_fs > 0`): the configuration slips.
    #[must_use]
    pub fn transmits(&self) -> bool {
        self.applied > 0.0 && self.free_mantissa > 0.0
    }

    /// The relative conservation error `|F - F_w - F_fs| / F` (0 when `F = 0`).
    #[must_use]
    pub fn conservation_error(&self) -> f64 {
        if self.applied == 0.0 {
            0.0
        } else {
            (self.applied - self.walls - self.free_surface()).abs() / self.applied
        }
    }
}

/// The full load field of one configuration: every `w(i, n)`, the load each wall took
/// in each row, and the balance.
///
/// Loads are stored per row as mantissas with a common power-of-two exponent, so a
/// positive load is never rounded to zero: [`is_loaded`](Self::is_loaded) is exact even
/// where [`load`](Self::load) underflows.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadField {
    half_width: usize,
    height: usize,
    /// `F / W`.
    unit: f64,
    mantissa: Vec<f64>,
    wall: Vec<[f64; 2]>,
    row_exp: Vec<i64>,
    balance: ForceBalance,
}

impl LoadField {
    /// The half-width `L`.
    #[must_use]
    pub fn half_width(&self) -> usize {
        self.half_width
    }

    /// The height `H`.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The balance of the configuration.
    #[must_use]
    pub fn balance(&self) -> ForceBalance {
        self.balance
    }

    fn index(&self, i: isize, n: usize) -> Option<usize> {
        let j = usize::try_from(i.checked_add_unsigned(self.half_width)?).ok()?;
        let w = 2 * self.half_width + 1;
        (j < w && n <= self.height).then_some(n * w + j)
    }

    /// The load `w(i, n)` carried by grain `(i, n)`, or `None` outside the lattice.
    #[must_use]
    pub fn load(&self, i: isize, n: usize) -> Option<f64> {
        let k = self.index(i, n)?;
        Some(scale_by_pow2(self.unit * self.mantissa[k], self.row_exp[n]))
    }

    /// Whether grain `(i, n)` carries a positive load (exact; `false` outside).
    #[must_use]
    pub fn is_loaded(&self, i: isize, n: usize) -> bool {
        self.index(i, n)
            .is_some_and(|k| self.unit > 0.0 && self.mantissa[k] > 0.0)
    }

    /// The loads of row `n`, from `i = -L` to `+L` (empty if `n > H`).
    #[must_use]
    pub fn row(&self, n: usize) -> Vec<f64> {
        let w = 2 * self.half_width + 1;
        if n > self.height {
            return Vec::new();
        }
        self.mantissa[n * w..(n + 1) * w]
            .iter()
            .map(|&m| scale_by_pow2(self.unit * m, self.row_exp[n]))
            .collect()
    }

    /// The load that wall `side` took from the wall grain of row `n` (0 if `n > H`).
    #[must_use]
    pub fn wall_load(&self, side: Side, n: usize) -> f64 {
        let s = match side {
            Side::Left => 0,
            Side::Right => 1,
        };
        self.wall.get(n).map_or(0.0, |pair| {
            scale_by_pow2(self.unit * pair[s], self.row_exp[n])
        })
    }
}

/// Pushes the applied force up a [`Lattice`] and reports where it goes.
///
/// # Model
///
/// MODEL.md section 3. The piston loads every bottom grain with `F / (2L + 1)`. Row by
/// row, each grain with load `w` sends the fraction `q` upper-left and `1 - q`
/// upper-right, except:
/// - a **bulk grain above row 0** fed `w_plus` from its lower-right and `w_minus` from
///   its lower-left neighbour sends everything upper-right if
///   `(w_minus - w_plus) / w >= R_c` and everything upper-left if
///   `(w_plus - w_minus) / w >= R_c` (the arching rule; when both hold, only at
///   `R_c = 0` with equal inputs, it splits with `q`);
/// - a **wall grain** gives the fraction chosen by the [`WallRule`] to the wall and the
///   rest to its interior neighbour (the arching rule does not act there).
///
/// What leaves the top row upward reaches the free surface.
///
/// # Implementation
///
/// One pass per row over two padded row buffers, the arching rule as branch-free
/// selects; the inequalities are evaluated as `w_minus - w_plus >= R_c w`, which is the
/// rule multiplied through by `w > 0`. The propagation is done at unit injection and
/// scaled by `F / W` at the end, so `F_fs` is exactly linear in `F` up to one rounding.
/// A row whose total drops below `2^-600` is rescaled by `2^600` (exact) and its
/// exponent kept, so deep lattices neither underflow nor lose the support of the load.
/// Propagation stops at the first row that carries no load. Scratch buffers live in
/// the propagator and are reused: no allocation per call once the lattice shape is
/// known.
///
/// # Example
///
/// ```
/// use arching::{Lattice, Params, Propagator};
/// use rand::SeedableRng;
///
/// let params = Params::builder().with_alpha(0.85).build()?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
/// let lattice = Lattice::uniform(&params, &mut rng)?;
/// let mut propagator = Propagator::new(&params);
/// let balance = propagator.propagate(&lattice, 61.0)?;
/// assert!(balance.conservation_error() < 1e-12);
/// assert_eq!(balance.transmits(), propagator.transmits(&lattice)?);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Force`] for a negative, infinite or NaN force; [`Error::WallFraction`] if
/// the wall rule returns a fraction outside `[0, 1]`.
#[derive(Debug, Clone)]
pub struct Propagator<W = AnchoringWall> {
    wall: W,
    alpha: f64,
    /// `min(R_c, 2)`: any value above 1 switches the rule off, and 2 avoids `inf * 0`.
    threshold: f64,
    scratch: Scratch,
}

/// Double-buffered row outputs. For row `n`, `lo[j]` is what grain `j` sends
/// upper-left and `ro[j + 1]` what it sends upper-right, so row `n + 1` reads its
/// inputs as `w_plus = lo[1..=W]` and `w_minus = ro[0..W]`. The slots `lo[0]` and
/// `ro[W]` receive what the left and right wall grains give to their walls; `lo[W]`
/// and `ro[0]` stay 0 (or hold the wrapped loads with periodic sides).
#[derive(Debug, Clone, Default)]
struct Scratch {
    lo: Vec<f64>,
    ro: Vec<f64>,
    lo_next: Vec<f64>,
    ro_next: Vec<f64>,
}

impl Scratch {
    fn reset(&mut self, width: usize) {
        for b in [
            &mut self.lo,
            &mut self.ro,
            &mut self.lo_next,
            &mut self.ro_next,
        ] {
            b.clear();
            b.resize(width + 1, 0.0);
        }
    }
}

/// What a propagation pass found, in internal units.
struct Pass {
    walls: f64,
    free_mantissa: f64,
    free_exp: i64,
}

/// Receives each row's loads during a pass (for [`LoadField`]).
struct Recorder<'a> {
    mantissa: &'a mut [f64],
    wall: &'a mut [[f64; 2]],
    row_exp: &'a mut [i64],
}

impl Propagator<AnchoringWall> {
    /// A propagator with the paper's anchoring walls, for the `R_c` and `alpha` of
    /// `params`.
    #[must_use]
    pub fn new(params: &Params) -> Self {
        Self::with_wall(params, AnchoringWall)
    }
}

impl<W: WallRule> Propagator<W> {
    /// A propagator with the wall rule `wall`, for the `R_c` and `alpha` of `params`.
    #[must_use]
    pub fn with_wall(params: &Params, wall: W) -> Self {
        Self {
            wall,
            alpha: params.alpha(),
            threshold: params.threshold().min(2.0),
            scratch: Scratch::default(),
        }
    }

    /// The wall rule.
    #[must_use]
    pub fn wall(&self) -> &W {
        &self.wall
    }

    /// Changes `alpha` (the lattice and scratch stay as they are).
    ///
    /// # Errors
    ///
    /// [`Error::Alpha`] if `alpha` is outside `[0, 1]`.
    pub fn set_alpha(&mut self, alpha: f64) -> Result<()> {
        if !(0.0..=1.0).contains(&alpha) {
            return Err(Error::Alpha { value: alpha });
        }
        self.alpha = alpha;
        Ok(())
    }

    /// The balance of `lattice` under the applied force `force`.
    ///
    /// # Errors
    ///
    /// [`Error::Force`] if `force` is negative, infinite or NaN; [`Error::WallFraction`]
    /// for a misbehaving wall rule.
    pub fn propagate<D>(&mut self, lattice: &Lattice<D>, force: f64) -> Result<ForceBalance> {
        check_force(force)?;
        let pass = self.pass(lattice, None)?;
        Ok(self.balance(lattice, force, &pass))
    }

    /// Whether `lattice` transmits any load to the free surface under a positive force
    /// (by linearity this does not depend on the force). Stops at the first row that
    /// carries no load.
    ///
    /// # Errors
    ///
    /// [`Error::WallFraction`] for a misbehaving wall rule.
    pub fn transmits<D>(&mut self, lattice: &Lattice<D>) -> Result<bool> {
        Ok(self.pass(lattice, None)?.free_mantissa > 0.0)
    }

    /// The full load field of `lattice` under `force`: every `w(i, n)` and the wall load
    /// per row. Allocates the field; use [`propagate`](Self::propagate) in hot loops.
    ///
    /// # Errors
    ///
    /// As [`propagate`](Self::propagate).
    pub fn field<D>(&mut self, lattice: &Lattice<D>, force: f64) -> Result<LoadField> {
        check_force(force)?;
        let mut mantissa = vec![0.0; lattice.grains()];
        let mut wall = vec![[0.0; 2]; lattice.rows()];
        let mut row_exp = vec![0; lattice.rows()];
        let pass = self.pass(
            lattice,
            Some(Recorder {
                mantissa: &mut mantissa,
                wall: &mut wall,
                row_exp: &mut row_exp,
            }),
        )?;
        let balance = self.balance(lattice, force, &pass);
        Ok(LoadField {
            half_width: lattice.half_width(),
            height: lattice.height(),
            unit: force / lattice.width() as f64,
            mantissa,
            wall,
            row_exp,
            balance,
        })
    }

    fn balance<D>(&self, lattice: &Lattice<D>, force: f64, pass: &Pass) -> ForceBalance {
        let unit = force / lattice.width() as f64;
        ForceBalance {
            applied: force,
            unit,
            walls: unit * pass.walls,
            free_mantissa: pass.free_mantissa,
            free_exp: pass.free_exp,
        }
    }

    /// One pass at unit injection per bottom grain.
    fn pass<D>(&mut self, lattice: &Lattice<D>, mut rec: Option<Recorder<'_>>) -> Result<Pass> {
        let width = lattice.width();
        let periodic = self.wall.boundary() == Boundary::Periodic;
        let rc = self.threshold;
        let walls = WallSplitter {
            rule: &self.wall,
            alpha: self.alpha,
        };
        let s = &mut self.scratch;
        s.reset(width);
        let q_all = lattice.q_all();

        // Row 0: every grain carries 1 and splits with its q (nothing below it).
        let q0 = &q_all[..width];
        for (j, &q) in q0.iter().enumerate() {
            s.lo_next[j] = q;
            s.ro_next[j + 1] = 1.0 - q;
        }
        let mut walls_total = 0.0;
        let mut exp: i64 = 0; // true load = stored * 2^exp
        if let Some(r) = rec.as_mut() {
            r.mantissa[..width].fill(1.0);
        }
        let take = if periodic {
            [0.0, 0.0]
        } else {
            walls.split(lattice, 0, 1.0, 1.0, &mut s.lo_next, &mut s.ro_next)?
        };
        if let Some(r) = rec.as_mut() {
            r.wall[0] = take;
        }
        walls_total += take[0] + take[1];

        for n in 1..lattice.rows() {
            core::mem::swap(&mut s.lo, &mut s.lo_next);
            core::mem::swap(&mut s.ro, &mut s.ro_next);
            if periodic {
                s.lo[width] = s.lo[0];
                s.ro[0] = s.ro[width];
            } else {
                s.lo[width] = 0.0;
                s.ro[0] = 0.0;
            }
            // Inputs of row n: w_plus = lo[1..=W], w_minus = ro[0..W].
            let q = &q_all[n * width..(n + 1) * width];
            let plus = &s.lo[1..=width];
            let minus = &s.ro[..width];
            let (lo_out, ro_out) = (&mut s.lo_next[..width], &mut s.ro_next[1..=width]);
            let bulk = if periodic { 0..width } else { 1..width - 1 };
            let total = arching_row(
                &plus[bulk.clone()],
                &minus[bulk.clone()],
                &q[bulk.clone()],
                &mut lo_out[bulk.clone()],
                &mut ro_out[bulk],
                rc,
            );
            let (wl, wr) = (plus[0] + minus[0], plus[width - 1] + minus[width - 1]);
            let total = if periodic { total } else { total + wl + wr };
            if let Some(r) = rec.as_mut() {
                for (m, (&p, &mi)) in r.mantissa[n * width..(n + 1) * width]
                    .iter_mut()
                    .zip(plus.iter().zip(minus))
                {
                    *m = p + mi;
                }
                r.row_exp[n] = exp;
            }
            let take = if periodic {
                [0.0, 0.0]
            } else {
                walls.split(lattice, n, wl, wr, &mut s.lo_next, &mut s.ro_next)?
            };
            if let Some(r) = rec.as_mut() {
                r.wall[n] = take;
            }
            walls_total += scale_by_pow2(take[0] + take[1], exp);
            if total == 0.0 {
                // No load beyond this row.
                return Ok(Pass {
                    walls: walls_total,
                    free_mantissa: 0.0,
                    free_exp: 0,
                });
            }
            if total < RESCALE_BELOW {
                for v in s.lo_next.iter_mut().chain(s.ro_next.iter_mut()) {
                    *v *= RESCALE_BY;
                }
                exp -= i64::from(RESCALE_BITS);
            }
        }
        // What the top row sends upward, apart from what its wall grains give the walls.
        let free: f64 = if periodic {
            s.lo_next[..width].iter().sum::<f64>() + s.ro_next[1..=width].iter().sum::<f64>()
        } else {
            s.lo_next[1..width].iter().sum::<f64>() + s.ro_next[1..width].iter().sum::<f64>()
        };
        Ok(Pass {
            walls: walls_total,
            free_mantissa: free,
            free_exp: exp,
        })
    }
}

/// Applies a wall rule to the two wall grains of a row.
struct WallSplitter<'a, W> {
    rule: &'a W,
    alpha: f64,
}

impl<W: WallRule> WallSplitter<'_, W> {
    /// Splits the loads `wl` and `wr` of the two wall grains of row `n`: the walls'
    /// parts go to `lo[0]` and `ro[W]`, the rest to the interior neighbours. Returns the
    /// two walls' parts.
    fn split<D>(
        &self,
        lattice: &Lattice<D>,
        n: usize,
        wl: f64,
        wr: f64,
        lo: &mut [f64],
        ro: &mut [f64],
    ) -> Result<[f64; 2]> {
        let width = lattice.width();
        let [al, ar] = lattice.wall_pair(n);
        let q = lattice.q_row(n);
        let fl = checked_fraction(
            self.rule,
            &WallGrain {
                side: Side::Left,
                row: n,
                a: al,
                q: q[0],
                alpha: self.alpha,
            },
        )?;
        let fr = checked_fraction(
            self.rule,
            &WallGrain {
                side: Side::Right,
                row: n,
                a: ar,
                q: q[width - 1],
                alpha: self.alpha,
            },
        )?;
        let tl = wl * fl;
        lo[0] = tl;
        ro[1] = wl - tl;
        let tr = wr * fr;
        ro[width] = tr;
        lo[width - 1] = wr - tr;
        Ok([tl, tr])
    }
}

fn check_force(force: f64) -> Result<()> {
    if force.is_finite() && force >= 0.0 {
        Ok(())
    } else {
        Err(Error::Force { value: force })
    }
}

/// The arching rule over a run of bulk grains: returns the total load of the run.
#[inline]
fn arching_row(
    plus: &[f64],
    minus: &[f64],
    q: &[f64],
    lo: &mut [f64],
    ro: &mut [f64],
    rc: f64,
) -> f64 {
    let mut total = 0.0;
    for ((((&p, &m), &q), l), r) in plus.iter().zip(minus).zip(q).zip(lo).zip(ro) {
        let w = p + m;
        let d = m - p;
        let t = rc * w;
        let right_all = d >= t;
        let left_all = -d >= t;
        let qe = if right_all == left_all {
            q
        } else if right_all {
            0.0
        } else {
            1.0
        };
        let left = w * qe;
        *l = left;
        *r = w - left;
        total += w;
    }
    total
}
