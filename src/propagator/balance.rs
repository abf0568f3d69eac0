//! Where the force goes: [`ForceBalance`] (applied, walls, free surface) and the full
//! [`LoadField`] of one configuration, as the propagator reports them ([docs/MODEL.md
//! section 3](crate::model)).
//!
//! Loads are stored as mantissas with one power-of-two exponent per row (the rows'
//! rescaling, see [`Propagator`](super::Propagator)), so that a load below the smallest
//! double is still told apart from zero; the accessors scale them back.

use crate::geometry::Side;

/// `x * 2^e`, without intermediate overflow or premature underflow.
pub(super) fn scale_by_pow2(mut x: f64, mut e: i64) -> f64 {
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

/// `x * 2^exp` for a pass's exponent (`exp <= 0`).
#[inline]
pub(super) fn scaled(x: f64, exp: i64) -> f64 {
    if exp == 0 { x } else { scale_by_pow2(x, exp) }
}

/// Where the applied force went: into the walls or to the free surface.
///
/// # Model
///
/// `applied = walls + free_surface` ([docs/MODEL.md section 3](crate::model)), exact in exact arithmetic and to
/// rounding here. [`transmits`](Self::transmits) is exact structural information: it is
/// `true` exactly when some grain of the top row sends a positive load upward, even if
/// that load is too small for an `f64` once multiplied by the applied force.
///
/// # Example
///
/// ```
/// use arching::{Lattice, Params, Propagator};
/// use arching::rand::SeedableRng;
///
/// let params = Params::builder().with_half_width(10).with_alpha(0.9).build()?;
/// let lattice = Lattice::uniform(&params, &mut arching::DefaultRng::seed_from_u64(4))?;
/// let balance = Propagator::new(&params).propagate(&lattice, 2.0)?;
/// assert!(balance.conservation_error() < 1e-12);
/// assert_eq!(balance.transmits(), balance.free_surface() > 0.0);
/// println!("{balance:.3}"); // F = 2.000, F_w = ..., F_fs = ... (sticks or slips)
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceBalance {
    pub(super) applied: f64,
    /// The per-grain injection `F / W`.
    pub(super) unit: f64,
    pub(super) walls: f64,
    /// Free-surface load per unit of injection: `free_mantissa * 2^free_exp`.
    pub(super) free_mantissa: f64,
    pub(super) free_exp: i64,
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

/// `F = 1, F_w = 0.75, F_fs = 0.25 (slips)`: the applied force, the walls' share and
/// the free surface's, and whether the configuration slips (`F_fs > 0`) or sticks.
impl core::fmt::Display for ForceBalance {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let phase = if self.transmits() { "slips" } else { "sticks" };
        match f.precision() {
            Some(d) => write!(
                f,
                "F = {:.*}, F_w = {:.*}, F_fs = {:.*} ({phase})",
                d,
                self.applied,
                d,
                self.walls,
                d,
                self.free_surface()
            ),
            None => write!(
                f,
                "F = {}, F_w = {}, F_fs = {} ({phase})",
                self.applied,
                self.walls,
                self.free_surface()
            ),
        }
    }
}

/// The full load field of one configuration: every `w(i, n)`, the load each wall took
/// in each row, and the balance.
///
/// Loads are stored per row as mantissas with a common power-of-two exponent, so a
/// positive load is never rounded to zero: [`is_loaded`](Self::is_loaded) is exact even
/// where [`load`](Self::load) underflows.
///
/// # Layout
///
/// Grain `(i, n)` is column `i = -L ..= L`, row `n = 0 ..= H`. [`row`](Self::row)`(n)`
/// yields row `n` from `i = -L` to `+L`; [`loads`](Self::loads) is every row in one
/// vector, `w(i, n)` at index `n (2L + 1) + (i + L)`; [`wall_loads`](Self::wall_loads)
/// has one `[left, right]` pair per row. No padding appears in any of them.
///
/// # Example
///
/// ```
/// use arching::{Lattice, Params, Propagator, Side};
/// use arching::rand::SeedableRng;
///
/// let params = Params::builder().with_half_width(6).with_alpha(0.9).build()?;
/// let lattice = Lattice::uniform(&params, &mut arching::DefaultRng::seed_from_u64(1))?;
/// let field = Propagator::new(&params).field(&lattice, 1.0)?;
/// let loads = field.loads();
/// let w = params.width();
/// assert_eq!(loads.len(), params.grains());
/// assert_eq!(Some(loads[2 * w + 6]), field.load(0, 2)); // w(0, 2)
/// // What the walls took, row by row, adds up to F_w.
/// let walls: f64 = field.wall_loads().iter().map(|[l, r]| l + r).sum();
/// assert!((walls - field.balance().walls()).abs() < 1e-12);
/// assert_eq!(field.wall_load(Side::Left, 0), field.wall_loads()[0][0]);
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LoadField {
    pub(super) half_width: usize,
    pub(super) height: usize,
    /// `F / W`.
    pub(super) unit: f64,
    pub(super) mantissa: Vec<f64>,
    pub(super) wall: Vec<[f64; 2]>,
    pub(super) row_exp: Vec<i64>,
    pub(super) balance: ForceBalance,
}

impl LoadField {
    crate::geometry::geometry_accessors!();

    /// The balance of the configuration.
    #[must_use]
    pub fn balance(&self) -> ForceBalance {
        self.balance
    }

    fn index(&self, i: isize, n: usize) -> Option<usize> {
        self.geometry().grain_index(i, n)
    }

    /// The load `w(i, n)` carried by grain `(i, n)`, or `None` outside the lattice.
    #[must_use]
    pub fn load(&self, i: isize, n: usize) -> Option<f64> {
        let k = self.index(i, n)?;
        Some(scale_by_pow2(self.unit * self.mantissa[k], self.row_exp[n]))
    }

    /// `log2 w(i, n)`, exact in range where [`load`](Self::load) would underflow
    /// (`-inf` for an unloaded grain; `None` outside the lattice). For log-scale
    /// pictures of the field and for checks on deep lattices.
    #[must_use]
    pub fn log2_load(&self, i: isize, n: usize) -> Option<f64> {
        let k = self.index(i, n)?;
        let m = self.unit * self.mantissa[k];
        Some(if m > 0.0 {
            m.log2() + self.row_exp[n] as f64
        } else {
            f64::NEG_INFINITY
        })
    }

    /// Whether grain `(i, n)` carries a positive load (exact; `false` outside).
    #[must_use]
    pub fn is_loaded(&self, i: isize, n: usize) -> bool {
        self.index(i, n)
            .is_some_and(|k| self.unit > 0.0 && self.mantissa[k] > 0.0)
    }

    /// The loads of row `n`, from `i = -L` to `+L` (empty if `n > H`), without
    /// allocating.
    ///
    /// ```
    /// use arching::{Lattice, Params, Propagator};
    /// use arching::rand::SeedableRng;
    ///
    /// let params = Params::builder().with_half_width(4).build()?;
    /// let lattice = Lattice::uniform(&params, &mut arching::DefaultRng::seed_from_u64(1))?;
    /// let field = Propagator::new(&params).field(&lattice, 9.0)?;
    /// // The piston loads each of the 9 bottom grains with F / W = 1.
    /// assert!(field.row(0).all(|w| w == 1.0));
    /// assert_eq!(field.row(0).len(), 9);
    /// # Ok::<(), arching::Error>(())
    /// ```
    pub fn row(&self, n: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        let w = self.width();
        let (range, exp) = if n > self.height {
            (0..0, 0)
        } else {
            (n * w..(n + 1) * w, self.row_exp[n])
        };
        let unit = self.unit;
        self.mantissa[range]
            .iter()
            .map(move |&m| scale_by_pow2(unit * m, exp))
    }

    /// Every load `w(i, n)` in one flat vector of `(2L + 1)(H + 1)` values, row by row:
    /// `w(i, n)` at index `n (2L + 1) + (i + L)` (the layout of
    /// [`Lattice::from_parts`](crate::Lattice::from_parts)). Loads too small for an `f64` read 0 here; use
    /// [`is_loaded`](Self::is_loaded) or [`log2_load`](Self::log2_load) for the exact
    /// support.
    #[must_use]
    pub fn loads(&self) -> Vec<f64> {
        (0..=self.height).flat_map(|n| self.row(n)).collect()
    }

    /// The load each wall took, row by row: entry `n` is `[left, right]` for row `n`
    /// (`H + 1` entries).
    #[must_use]
    pub fn wall_loads(&self) -> Vec<[f64; 2]> {
        (0..=self.height)
            .map(|n| {
                [
                    self.wall_load(Side::Left, n),
                    self.wall_load(Side::Right, n),
                ]
            })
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

impl LoadField {
    /// Each grain's load over the mean load of the loaded grains, `w(i, n) / w_mean`,
    /// row by row as in [`loads`](Self::loads) (0 for an unloaded grain), and the number
    /// of loaded grains. Exact where [`loads`](Self::loads) would underflow: the ratio
    /// is formed before the row's binary exponent is applied, and reads 0 only when the
    /// ratio itself is below the smallest `f64`.
    pub(crate) fn relative_loads(&self, out: &mut Vec<f64>) -> usize {
        let w = self.width();
        out.clear();
        let rows = self.mantissa.chunks_exact(w).zip(&self.row_exp);
        let top = rows
            .clone()
            .filter(|(row, _)| row.iter().any(|&m| m > 0.0))
            .map(|(_, &e)| e)
            .max();
        let Some(top) = top.filter(|_| self.unit > 0.0) else {
            out.resize(self.mantissa.len(), 0.0);
            return 0;
        };
        let mut loaded = 0usize;
        let mut sum = 0.0;
        for (row, &e) in rows.clone() {
            let mut s = 0.0;
            for &m in row {
                loaded += usize::from(m > 0.0);
                s += m;
            }
            sum += scale_by_pow2(s, e - top);
        }
        let mean = sum / loaded as f64;
        for (row, &e) in rows {
            out.extend(row.iter().map(|&m| scale_by_pow2(m / mean, e - top)));
        }
        loaded
    }
}
