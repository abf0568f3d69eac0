//! The propagator: pushes the piston's force up one configuration.

use rand::Rng;
use rand_distr::Distribution;

use crate::error::{Error, Result};
use crate::lattice::{Drawing, LANES, Lattice, Side, padded};
use crate::params::Params;
use crate::wall::{AnchoringWall, Boundary, WallGrain, WallRule, checked_fraction};

/// A row whose lane totals (in internal units; see [`Propagator::pass`]) all fall below
/// `2^-RESCALE_BITS` is multiplied by `2^RESCALE_BITS`, exactly, and the row's exponent
/// is lowered to match. Row totals thus stay within `[2^-256, W]`, and a grain's load
/// underflows only if it is below `2^-818` times its row's total.
const RESCALE_BITS: i32 = 256;
/// `2^-RESCALE_BITS`, built from its bit pattern so that it is exact.
const RESCALE_BELOW: f64 = f64::from_bits(((1023 - RESCALE_BITS) as u64) << 52);
/// `2^RESCALE_BITS`, exact.
const RESCALE_BY: f64 = f64::from_bits(((1023 + RESCALE_BITS) as u64) << 52);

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
        let w = 2 * self.half_width + 1;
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
    /// [`Lattice::from_parts`]). Loads too small for an `f64` read 0 here; use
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

/// Pushes the applied force up a [`Lattice`] and reports where it goes.
///
/// # Model
///
/// [docs/MODEL.md section 3](crate::model). The piston loads every bottom grain with `F / (2L + 1)`. Row by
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
/// One pass per row over two row buffers padded to a multiple of 8 grains (the padding
/// carries no load, so the kernel has no edge cases); the arching rule is branch-free
/// selects. For `R_c > 0` it is evaluated as `w_minus >= c w_plus` (everything
/// upper-right) and `w_plus >= c w_minus` (upper-left) with `c = (1 + R_c) / (1 - R_c)`,
/// which is the rule multiplied through by `w (1 - R_c) > 0` (for `R_c = 1`, `c` is the
/// largest double; for `R_c > 1`, where the rule is off, infinity); for `R_c = 0` as
/// `w_minus - w_plus >= 0`. The kernel runs over every grain of the row, wall grains
/// included, with the wall rule's fraction in place of `q` there.
///
/// The kernel is plain, safe Rust that LLVM vectorises for the baseline target; on
/// x86-64 a copy compiled for AVX2 is chosen at run time when the CPU has it. Both
/// copies do the same IEEE operations in the same order (no fast-math, no FMA
/// contraction: Rust never fuses `a * b + c` on its own; the row sums use eight
/// fixed accumulators, combined in a fixed order), so results are bit-identical
/// whichever copy runs; a test checks this. With AVX-512 and rows of up to 64 padded
/// grains, a register copy keeps the whole row in registers from row to row, with the
/// pass's per-row bookkeeping (the lane totals that decide the early exit and the
/// rescaling, the walls' sums) in registers too (bit-identical; tested).
///
/// The propagation is done at unit injection and scaled by `F / W` at the end, so
/// `F_fs` is exactly linear in `F` up to one rounding. A row whose total drops below
/// `2^-600` is rescaled by `2^600` (exact) and its exponent kept, so deep lattices
/// neither underflow nor lose the support of the load. Propagation stops at the first
/// row that carries no load, and that row's numbers are not read, which is what makes
/// lazy drawing ([`transmits_drawing`](Self::transmits_drawing)) possible. Scratch
/// buffers live in the propagator and are reused: no allocation per call once the
/// lattice shape is known.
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
///
/// // Lazy drawing: redraw everything in distribution, draw rows only as reached.
/// let mut lattice = lattice;
/// lattice.redraw_all_lazy();
/// let slips = propagator.transmits_drawing(&mut lattice, &mut rng)?;
/// assert!(slips || lattice.drawn_rows() <= lattice.rows());
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Force`] for a negative, infinite or NaN force; [`Error::WallFraction`] if
/// the wall rule returns a fraction outside `[0, 1]`; [`Error::Setting`] if the load
/// reaches a row of the lattice that is not drawn yet (only after
/// [`Lattice::redraw_all_lazy`]; the `_drawing` methods draw such rows instead).
#[derive(Debug, Clone)]
pub struct Propagator<W = AnchoringWall> {
    wall: W,
    alpha: f64,
    /// `min(R_c, 2)`: any value above 1 switches the rule off, and 2 avoids `inf * 0`.
    threshold: f64,
    scratch: Scratch,
}

/// Double-buffered row inputs, `stride` slots each: `plus[j]` is what grain `j`
/// receives from its lower-right neighbour, `minus[j]` from its lower-left one; the
/// kernel writes the next row's `next_plus`, `next_minus` directly. The padding
/// `W..stride` carries no load; what the wall grains give their walls is counted
/// apart.
#[derive(Debug, Clone, Default)]
struct Scratch {
    width: usize,
    periodic: bool,
    plus: Vec<f64>,
    minus: Vec<f64>,
    next_plus: Vec<f64>,
    next_minus: Vec<f64>,
    /// 1 at bulk grains, 0 at wall grains and in the padding: the kernel's row sum
    /// counts bulk grains only, which decides exactly whether the next row has load,
    /// and the kernel splits the non-bulk grains with the wall rule's fractions.
    bulk: Vec<f64>,
    /// -1 at the left wall grain, +1 at the right one, 0 elsewhere (all 0 with
    /// periodic sides): which wall fraction a non-bulk grain uses.
    side: Vec<f64>,
    /// All-ones bit patterns where the next row's `next_minus` may carry load, zero
    /// elsewhere: the kernel clears, in registers, what the right wall grain aims
    /// outside the lattice.
    keep: Vec<f64>,
}

impl Scratch {
    fn reset(&mut self, width: usize, periodic: bool) {
        let stride = padded(width);
        if self.width != width || self.periodic != periodic || self.bulk.len() != stride {
            self.width = width;
            self.periodic = periodic;
            self.bulk.clear();
            self.bulk.resize(stride, 0.0);
            let bulk = if periodic { 0..width } else { 1..width - 1 };
            self.bulk[bulk].fill(1.0);
            self.side.clear();
            self.side.resize(stride, 0.0);
            let ones = f64::from_bits(u64::MAX);
            self.keep.clear();
            if periodic {
                // The wrapped load passes through slot W; the pass moves it to slot 0.
                self.keep.resize(stride, ones);
            } else {
                self.side[0] = -1.0;
                self.side[width - 1] = 1.0;
                self.keep.resize(stride, 0.0);
                self.keep[..width].fill(ones);
            }
        }
        for b in [
            &mut self.plus,
            &mut self.minus,
            &mut self.next_plus,
            &mut self.next_minus,
        ] {
            b.clear();
            b.resize(stride, 0.0);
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

/// Where a pass gets each row's numbers: a drawn lattice, or a lattice whose rows are
/// drawn as the pass reaches them.
trait RowSource {
    /// Row `n` of `q` with its padding, and the row's wall numbers.
    fn row(&mut self, n: usize) -> Result<(&[f64], [f64; 2])>;
}

/// Rows of a lattice as they are; a row not drawn yet is an error.
struct AsDrawn<'a, D>(&'a Lattice<D>);

impl<D> RowSource for AsDrawn<'_, D> {
    #[inline]
    fn row(&mut self, n: usize) -> Result<(&[f64], [f64; 2])> {
        let drawn = self.0.drawn_rows();
        self.0.padded_row(n).ok_or(Error::Setting {
            name: "drawn rows of the lattice",
            value: drawn as u64,
            allowed: "every row the load reaches drawn (use a `_drawing` method or \
                      `Lattice::draw_rows` after `redraw_all_lazy`)",
        })
    }
}

/// Rows drawn at once by lazy drawing when propagation reaches a row not drawn yet.
const LAZY_ROWS: usize = 8;

/// Rows of a lattice, drawn from `rng` when first reached (lazy drawing), in blocks of
/// [`LAZY_ROWS`].
struct DrawingRows<'a, D, R: ?Sized> {
    lattice: &'a mut Lattice<D>,
    rng: &'a mut R,
}

impl<D: Distribution<f64> + 'static, R: Rng + ?Sized> DrawingRows<'_, D, R> {
    /// Draws rows up to `n + LAZY_ROWS` (out of line: the register kernel's row loop
    /// keeps its registers when the row is drawn already).
    #[cold]
    #[inline(never)]
    fn draw_from(&mut self, n: usize) -> Result<()> {
        self.lattice.draw_rows(n + LAZY_ROWS, self.rng)
    }
}

impl<D: Distribution<f64> + 'static, R: Rng + ?Sized> RowSource for DrawingRows<'_, D, R> {
    #[inline]
    fn row(&mut self, n: usize) -> Result<(&[f64], [f64; 2])> {
        if n >= self.lattice.drawn_rows() {
            // Rows are drawn `LAZY_ROWS` at a time: a number drawn early that nobody
            // reads is as fresh as one drawn later, and one call of the generator per
            // block of rows costs less than one per row.
            self.draw_from(n)?;
        }
        // Drawn just above; `padded_row` only fails for n > H, which a pass never asks.
        self.lattice.padded_row(n).ok_or(Error::Height {
            value: n,
            max: self.lattice.height(),
        })
    }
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
    /// for a misbehaving wall rule; [`Error::Setting`] if the load reaches a row not
    /// drawn yet.
    pub fn propagate<D>(&mut self, lattice: &Lattice<D>, force: f64) -> Result<ForceBalance> {
        check_force(force)?;
        let width = lattice.width();
        let pass = self.pass(width, lattice.rows(), AsDrawn(lattice), None)?;
        Ok(balance(width, force, &pass))
    }

    /// As [`propagate`](Self::propagate), drawing from `rng` each row not drawn yet
    /// that the load reaches (lazy drawing; see [`Lattice`]'s `# Lazy drawing`).
    ///
    /// # Errors
    ///
    /// As [`propagate`](Self::propagate), and [`Error::Coefficient`] if the q law
    /// produces a value outside `[0, 1]`.
    pub fn propagate_drawing<D, R>(
        &mut self,
        lattice: &mut Lattice<D>,
        force: f64,
        rng: &mut R,
    ) -> Result<ForceBalance>
    where
        D: Distribution<f64> + 'static,
        R: Rng + ?Sized,
    {
        check_force(force)?;
        let width = lattice.width();
        let n_rows = lattice.rows();
        let pass = self.pass(width, n_rows, DrawingRows { lattice, rng }, None)?;
        Ok(balance(width, force, &pass))
    }

    /// Whether `lattice` transmits any load to the free surface under a positive force
    /// (by linearity this does not depend on the force). Stops at the first row that
    /// carries no load.
    ///
    /// # Errors
    ///
    /// [`Error::WallFraction`] for a misbehaving wall rule; [`Error::Setting`] if the
    /// load reaches a row not drawn yet.
    pub fn transmits<D>(&mut self, lattice: &Lattice<D>) -> Result<bool> {
        let width = lattice.width();
        Ok(self
            .pass(width, lattice.rows(), AsDrawn(lattice), None)?
            .free_mantissa
            > 0.0)
    }

    /// As [`transmits`](Self::transmits), drawing from `rng` each row not drawn yet
    /// that the load reaches, eight rows at a time: the rows more than seven above the
    /// first row without load stay not drawn (lazy drawing; see [`Lattice`]'s
    /// `# Lazy drawing`).
    ///
    /// # Errors
    ///
    /// As [`transmits`](Self::transmits), and [`Error::Coefficient`] if the q law
    /// produces a value outside `[0, 1]`.
    pub fn transmits_drawing<D, R>(&mut self, lattice: &mut Lattice<D>, rng: &mut R) -> Result<bool>
    where
        D: Distribution<f64> + 'static,
        R: Rng + ?Sized,
    {
        let width = lattice.width();
        let n_rows = lattice.rows();
        Ok(self
            .pass(width, n_rows, DrawingRows { lattice, rng }, None)?
            .free_mantissa
            > 0.0)
    }

    /// Whether `lattice` transmits, drawing as `drawing` says: with [`Drawing::Lazy`]
    /// as [`transmits_drawing`](Self::transmits_drawing); with [`Drawing::Eager`] every
    /// row not drawn yet is drawn first, then as [`transmits`](Self::transmits).
    ///
    /// # Errors
    ///
    /// As [`transmits_drawing`](Self::transmits_drawing).
    pub fn transmits_with<D, R>(
        &mut self,
        lattice: &mut Lattice<D>,
        drawing: Drawing,
        rng: &mut R,
    ) -> Result<bool>
    where
        D: Distribution<f64> + 'static,
        R: Rng + ?Sized,
    {
        match drawing {
            Drawing::Lazy => self.transmits_drawing(lattice, rng),
            Drawing::Eager => {
                lattice.draw_rows(lattice.rows(), rng)?;
                self.transmits(lattice)
            }
        }
    }

    /// The full load field of `lattice` under `force`: every `w(i, n)` and the wall load
    /// per row. Allocates the field; use [`propagate`](Self::propagate) in hot loops.
    ///
    /// # Errors
    ///
    /// As [`propagate`](Self::propagate).
    pub fn field<D>(&mut self, lattice: &Lattice<D>, force: f64) -> Result<LoadField> {
        check_force(force)?;
        let width = lattice.width();
        let mut mantissa = vec![0.0; lattice.grains()];
        let mut wall = vec![[0.0; 2]; lattice.rows()];
        let mut row_exp = vec![0; lattice.rows()];
        let pass = self.pass(
            width,
            lattice.rows(),
            AsDrawn(lattice),
            Some(Recorder {
                mantissa: &mut mantissa,
                wall: &mut wall,
                row_exp: &mut row_exp,
            }),
        )?;
        let balance = balance(width, force, &pass);
        Ok(LoadField {
            half_width: lattice.half_width(),
            height: lattice.height(),
            unit: force / width as f64,
            mantissa,
            wall,
            row_exp,
            balance,
        })
    }

    /// One pass at unit injection per bottom grain, over the `n_rows` rows of `rows`.
    ///
    /// # Bookkeeping
    ///
    /// Every kernel keeps the same sums, in the same order, so that all give the same
    /// bits. The load entering the next row is kept in [`LANES`] *lane totals*: lane
    /// `l` sums the loads of the bulk grains in columns `j = l (mod LANES)`, chunk by
    /// chunk, then adds what the left wall grain sends inwards (lane 0) and what the
    /// right one does (lane `(W - 1) mod LANES`). A row is propagated only if some lane
    /// is positive (a sum of loads is zero exactly when every load is), and its inputs
    /// are rescaled first if every lane is below `2^-RESCALE_BITS`. What the wall grains
    /// give their walls is summed the same way, lane 0 and lane `(W - 1) mod LANES`,
    /// and added to the pass's wall total, times `2^exp`, before each rescaling and at
    /// the end. The free-surface load is the top row's lane totals, summed by
    /// [`lane_sum`].
    fn pass<S: RowSource>(
        &mut self,
        width: usize,
        n_rows: usize,
        mut rows: S,
        mut rec: Option<Recorder<'_>>,
    ) -> Result<Pass> {
        let periodic = self.wall.boundary() == Boundary::Periodic;
        let rc = self.threshold;
        let walls = WallSplitter {
            rule: &self.wall,
            alpha: self.alpha,
            height: n_rows.saturating_sub(1),
        };
        let s = &mut self.scratch;
        s.reset(width, periodic);
        let stride = s.bulk.len();
        let kernel = kernel::select();
        // The lanes of the two wall grains.
        let last = (width - 1) % LANES;

        // Row 0: every grain carries 1 and splits with its q (nothing below it).
        let (q0, a0) = rows.row(0)?;
        for (j, &q) in q0[..width].iter().enumerate() {
            if j > 0 {
                s.next_plus[j - 1] = q;
            }
            s.next_minus[j + 1] = 1.0 - q;
        }
        if periodic {
            s.next_plus[width - 1] = q0[0];
            s.next_minus[0] = s.next_minus[width];
            s.next_minus[width] = 0.0;
        }
        if let Some(r) = rec.as_mut() {
            r.mantissa[..width].fill(1.0);
        }
        // The lane totals of the load entering the next row, and the walls' lane sums.
        let mut lanes = [0.0f64; LANES];
        for j in 0..width {
            if periodic || (j > 0 && j + 1 < width) {
                lanes[j % LANES] += 1.0;
            }
        }
        let mut wall_lanes = [0.0f64; LANES];
        if !periodic {
            let (take, inward) = walls.split(
                width,
                0,
                q0,
                a0,
                [1.0, 1.0],
                &mut s.next_plus,
                &mut s.next_minus,
            )?;
            if let Some(r) = rec.as_mut() {
                r.wall[0] = take;
            }
            add_wall_parts(&mut lanes, &mut wall_lanes, last, take, inward);
        }
        let mut walls_total = 0.0;
        let mut exp: i64 = 0; // true load = stored * 2^exp
        // A sum of the lane totals, for the checks between rows.
        let mut total = lane_sum(lanes);

        if rec.is_none()
            && let Some(rows_kernel) = kernel::select_rows(stride)
        {
            // The whole row in registers from row 1 up; the same arithmetic, in the
            // same order.
            let mut feed = Feed {
                rows,
                walls: &walls,
                width,
                periodic,
                stride,
                exp,
                walls_total,
            };
            let start = kernel::RowsIn {
                plus: &s.next_plus,
                minus: &s.next_minus,
                bulk: &s.bulk,
                side: &s.side,
                keep: &s.keep,
                rc,
                width,
                periodic,
                n_rows,
                lanes,
                wall_lanes,
            };
            let end = rows_kernel(&start, &mut feed)?;
            let walls_total = feed.walls_total + scaled(lane_sum(end.wall_lanes), feed.exp);
            return Ok(Pass::new(walls_total, lane_sum(end.lanes), feed.exp));
        }

        for n in 1..n_rows {
            // `total` is a sum of the lanes (>= 0): it is 0 exactly when every lane is,
            // and below 16 times the threshold when every lane is below it.
            if total == 0.0 {
                // No load beyond this row: the rest is never read (nor drawn).
                break;
            }
            if total < 16.0 * RESCALE_BELOW && lanes.iter().all(|&v| v < RESCALE_BELOW) {
                walls_total += scaled(lane_sum(wall_lanes), exp);
                wall_lanes = [0.0; LANES];
                for v in s.next_plus.iter_mut().chain(s.next_minus.iter_mut()) {
                    *v *= RESCALE_BY;
                }
                exp -= i64::from(RESCALE_BITS);
            }
            core::mem::swap(&mut s.plus, &mut s.next_plus);
            core::mem::swap(&mut s.minus, &mut s.next_minus);
            let (q, a) = rows.row(n)?;
            // The wall rule's fractions (they do not depend on the loads): the kernel
            // splits the left wall grain with `fl` (to the wall) and the right one with
            // `1 - fr` (inwards).
            let [fl, fr] = if periodic {
                [0.5, 0.5]
            } else {
                walls.fractions(width, n, q, a)?
            };
            let row_in = kernel::RowIn {
                plus: &s.plus,
                minus: &s.minus,
                q: &q[..stride],
                bulk: &s.bulk,
                side: &s.side,
                keep: &s.keep,
                rc,
                wall_q: [fl, 1.0 - fr],
            };
            let (bulk_total, left0) =
                kernel(&row_in, &mut s.next_plus, &mut s.next_minus, &mut lanes);
            total = bulk_total;
            if periodic {
                // Column -L and column +L are neighbours.
                s.next_plus[width - 1] = left0;
                s.next_minus[0] = s.next_minus[width];
                s.next_minus[width] = 0.0;
            }
            if let Some(r) = rec.as_mut() {
                let plus = &s.plus[..width];
                let minus = &s.minus[..width];
                for (m, (&p, &mi)) in r.mantissa[n * width..(n + 1) * width]
                    .iter_mut()
                    .zip(plus.iter().zip(minus))
                {
                    *m = p + mi;
                }
                r.row_exp[n] = exp;
            }
            if !periodic {
                let wl = s.plus[0] + s.minus[0];
                let wr = s.plus[width - 1] + s.minus[width - 1];
                // The kernel's arithmetic for the two wall grains, repeated for the
                // totals (bit-identical to what it stored).
                let tl = wl * fl;
                let ir = wr * (1.0 - fr);
                let (take, inward) = ([tl, wr - ir], [wl - tl, ir]);
                if let Some(r) = rec.as_mut() {
                    r.wall[n] = take;
                }
                add_wall_parts(&mut lanes, &mut wall_lanes, last, take, inward);
                total += inward[0] + inward[1];
            }
        }
        // What the top row sends upward, apart from what its wall grains give the walls.
        walls_total += scaled(lane_sum(wall_lanes), exp);
        Ok(Pass::new(walls_total, lane_sum(lanes), exp))
    }
}

/// The sum of the lane totals of a pass, in the order of every kernel:
/// `((a0 + a4) + (a2 + a6)) + ((a1 + a5) + (a3 + a7))`.
#[inline]
fn lane_sum(a: [f64; LANES]) -> f64 {
    let a = [a[0] + a[4], a[1] + a[5], a[2] + a[6], a[3] + a[7]];
    (a[0] + a[2]) + (a[1] + a[3])
}

/// `x * 2^exp` for a pass's exponent (`exp <= 0`).
#[inline]
fn scaled(x: f64, exp: i64) -> f64 {
    if exp == 0 { x } else { scale_by_pow2(x, exp) }
}

/// Adds the parts of a row's two wall grains to the pass's lane sums: what they send
/// inwards to the lane totals of the next row, what they give the walls to the walls'
/// lanes; the left wall grain in lane 0, the right one in lane `last`.
#[inline]
fn add_wall_parts(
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
    fn new(walls: f64, free_mantissa: f64, exp: i64) -> Self {
        Pass {
            walls,
            free_mantissa,
            free_exp: if free_mantissa == 0.0 { 0 } else { exp },
        }
    }
}

/// The per-row bookkeeping of [`Propagator::pass`] for the register kernel: the row's
/// numbers and wall fractions, and the walls' total across rescalings.
struct Feed<'a, S, W> {
    rows: S,
    walls: &'a WallSplitter<'a, W>,
    width: usize,
    periodic: bool,
    stride: usize,
    exp: i64,
    walls_total: f64,
}

impl<S: RowSource, W: WallRule> kernel::RowFeed for Feed<'_, S, W> {
    #[inline(always)]
    fn row(&mut self, n: usize) -> Result<kernel::RowStart<'_>> {
        let (q, a) = self.rows.row(n)?;
        let [fl, fr] = if self.periodic {
            [0.5, 0.5]
        } else {
            self.walls.fractions(self.width, n, q, a)?
        };
        Ok(kernel::RowStart {
            q: &q[..self.stride],
            wall_q: [fl, 1.0 - fr],
        })
    }

    #[cold]
    fn rescale(&mut self, wall_lanes: [f64; LANES]) {
        self.walls_total += scaled(lane_sum(wall_lanes), self.exp);
        self.exp -= i64::from(RESCALE_BITS);
    }
}

fn balance(width: usize, force: f64, pass: &Pass) -> ForceBalance {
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
struct WallSplitter<'a, W> {
    rule: &'a W,
    alpha: f64,
    /// The lattice's height `H`, passed on to the rule.
    height: usize,
}

impl<W: WallRule> WallSplitter<'_, W> {
    /// The wall rule's fractions `[fl, fr]` for the two wall grains of row `n`.
    #[inline]
    fn fractions(&self, width: usize, n: usize, q: &[f64], a: [f64; 2]) -> Result<[f64; 2]> {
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

    /// Splits the loads `[wl, wr]` of the two wall grains of row `n` (coefficients `q`,
    /// wall numbers `a`): the rest goes to the interior neighbours of the next row
    /// (`next_minus[1]`, `next_plus[W - 2]`), and `next_minus[W]`, where the kernel put
    /// what the right wall grain aims outside, is cleared. Returns the two walls' parts
    /// and the two inward parts. Used for row 0; the kernel does the same for the rows
    /// above.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn split(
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

/// The largest applied force: `1e300` leaves room for rounding in the totals, which
/// could otherwise overflow to infinity just below `f64::MAX`.
pub const MAX_FORCE: f64 = 1e300;

fn check_force(force: f64) -> Result<()> {
    if (0.0..=MAX_FORCE).contains(&force) {
        Ok(())
    } else {
        Err(Error::Force { value: force })
    }
}

/// The row kernel and its run-time dispatch: the crate's only `unsafe`, audited here.
///
/// The kernel's body is one `#[inline(always)]` function of plain, safe Rust, compiled
/// twice: for the baseline target, and (on x86-64) with AVX2 enabled. The one `unsafe`
/// block calls the AVX2 copy, and only after `is_x86_feature_detected!("avx2")` has
/// confirmed at run time that the CPU has AVX2, which is the whole safety condition of
/// calling a `#[target_feature(enable = "avx2")]` function. FMA is not enabled, and LLVM
/// does not fuse multiplies and adds without fast-math flags, which Rust never sets; the
/// two copies therefore do the same IEEE operations in the same order and give
/// bit-identical results (tested below).
#[allow(unsafe_code)]
pub(crate) mod kernel {
    use crate::error::Result;
    use crate::lattice::LANES;

    /// The arching rule's constant for `R_c > 0`. A bulk grain with inputs `p` (from
    /// the lower right) and `m` (from the lower left) sends everything upper-right when
    /// `(m - p) / (m + p) >= R_c`, that is when `m (1 - R_c) >= p (1 + R_c)`: every
    /// kernel tests `m >= c p` (and `p >= c m` for upper-left) with
    /// `c = (1 + R_c) / (1 - R_c)`, two multiplications and no subtraction. For
    /// `R_c = 1`, `c` is the largest double (only a grain fed from one side, up to
    /// ratios of inputs below `2^-1024`), for `R_c > 1` infinity (the rule is off: `inf
    /// * p` exceeds any load, and `inf * 0` is NaN, for which the tests are false).
    #[inline]
    pub(crate) fn rule_constant(rc: f64) -> f64 {
        if rc < 1.0 {
            (1.0 + rc) / (1.0 - rc)
        } else if rc == 1.0 {
            f64::MAX
        } else {
            f64::INFINITY
        }
    }

    /// One row's inputs. All slices are `stride` long, a multiple of [`LANES`].
    pub(crate) struct RowIn<'a> {
        /// `plus[j]`: what grain `j` receives from its lower-right neighbour.
        pub(crate) plus: &'a [f64],
        /// `minus[j]`: what grain `j` receives from its lower-left neighbour.
        pub(crate) minus: &'a [f64],
        /// The row's coefficients.
        pub(crate) q: &'a [f64],
        /// 1 at bulk grains (the arching rule applies), 0 elsewhere.
        pub(crate) bulk: &'a [f64],
        /// Negative at the left wall grain: which of `wall_q` a non-bulk grain uses.
        pub(crate) side: &'a [f64],
        /// Bit masks (all ones or zero) applied to `next_minus`.
        pub(crate) keep: &'a [f64],
        /// The threshold `R_c` (capped at 2).
        pub(crate) rc: f64,
        /// The fraction sent upper-left by a non-bulk grain: `[left side, right side]`.
        pub(crate) wall_q: [f64; 2],
    }

    /// The arching rule over a padded row of `stride` grains, the non-bulk grains split
    /// with `wall_q`. Outputs, already in the next row's input layout: `next_plus[j]`
    /// = what grain `j + 1` sends upper-left, `next_minus[j]` = what grain `j - 1` sends
    /// upper-right (0 for `j = 0`), masked with `keep`. Writes the lane totals of the
    /// bulk grains' loads (lane `l`: columns `j = l mod 8`, chunk by chunk) to the last
    /// argument, and returns their [`lane_sum`](super::lane_sum) and what grain 0 sends
    /// upper-left (which has no slot).
    pub(crate) type Kernel =
        fn(&RowIn<'_>, &mut [f64], &mut [f64], &mut [f64; LANES]) -> (f64, f64);

    /// The kernel for this CPU.
    #[inline]
    pub(crate) fn select() -> Kernel {
        #[cfg(test)]
        if tests::BASELINE_ONLY.get() {
            return baseline;
        }
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                return |row, next_plus, next_minus, lanes| {
                    // SAFETY: the CPU has AVX-512F and AVX-512DQ (checked just above),
                    // the only precondition of calling a function compiled with them.
                    unsafe { avx512(row, next_plus, next_minus, lanes) }
                };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return |row, next_plus, next_minus, lanes| {
                    // SAFETY: the CPU has AVX2 (checked just above), the only
                    // precondition of calling a function compiled with it enabled.
                    unsafe { avx2(row, next_plus, next_minus, lanes) }
                };
            }
        }
        baseline
    }

    /// What [`RowFeed::row`] gives the register kernel for one row.
    pub(crate) struct RowStart<'a> {
        /// The row's coefficients, `stride` long.
        pub(crate) q: &'a [f64],
        /// The fraction sent upper-left by a non-bulk grain: `[left side, right side]`.
        pub(crate) wall_q: [f64; 2],
    }

    /// The pass's bookkeeping between rows, called by the register kernel.
    pub(crate) trait RowFeed {
        /// Row `n`'s numbers (called only for rows the load reaches).
        fn row(&mut self, n: usize) -> Result<RowStart<'_>>;
        /// Before the kernel rescales a row's inputs by `2^RESCALE_BITS`: the walls'
        /// lane sums since the last rescaling, in the units before it.
        fn rescale(&mut self, wall_lanes: [f64; LANES]);
    }

    /// The register kernel's inputs: row 1's inputs and the row masks, all `stride`
    /// long (a multiple of [`LANES`]), and the pass's sums after row 0.
    pub(crate) struct RowsIn<'a> {
        /// Row 1's `plus`.
        pub(crate) plus: &'a [f64],
        /// Row 1's `minus`.
        pub(crate) minus: &'a [f64],
        /// 1 at bulk grains, 0 elsewhere.
        pub(crate) bulk: &'a [f64],
        /// Negative at the left wall grain.
        pub(crate) side: &'a [f64],
        /// Bit masks (all ones or zero) applied to `next_minus`.
        pub(crate) keep: &'a [f64],
        /// The threshold `R_c` (capped at 2).
        pub(crate) rc: f64,
        /// The lattice width `W` (odd and below `stride` with periodic sides).
        pub(crate) width: usize,
        /// Periodic sides: the pass's wrap of the outputs, done in registers.
        pub(crate) periodic: bool,
        /// Rows `1..n_rows` are propagated.
        pub(crate) n_rows: usize,
        /// The lane totals of the load entering row 1.
        pub(crate) lanes: [f64; LANES],
        /// The walls' lane sums of row 0.
        pub(crate) wall_lanes: [f64; LANES],
    }

    /// What the register kernel leaves: the lane totals of the load the last row
    /// propagated sends on (all zero if the load died out), and the walls' lane sums
    /// since the last rescaling.
    pub(crate) struct RowsOut {
        pub(crate) lanes: [f64; LANES],
        pub(crate) wall_lanes: [f64; LANES],
    }

    /// Rows `1..n_rows` with the whole row kept in registers, the per-row bookkeeping
    /// of the pass done in registers too: the same results, bit for bit, as the row
    /// kernel called once per row by the pass.
    pub(crate) type RowsKernel<F> = fn(&RowsIn<'_>, &mut F) -> Result<RowsOut>;

    /// The register kernel for this CPU and a padded stride, if there is one (AVX-512
    /// F and DQ, up to 64 grains a row).
    #[inline]
    pub(crate) fn select_rows<F: RowFeed>(stride: usize) -> Option<RowsKernel<F>> {
        #[cfg(test)]
        if tests::BASELINE_ONLY.get() {
            return None;
        }
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                macro_rules! chunks {
                    ($($c:literal)*) => {
                        match stride / LANES {
                            $($c if stride % LANES == 0 => Some(|start, feed| {
                                // SAFETY: the CPU has AVX-512F and AVX-512DQ (checked
                                // just above), the only precondition of calling a
                                // function compiled with them.
                                unsafe {
                                    if start.rc > 0.0 {
                                        rows512::<$c, true, F>(start, feed)
                                    } else {
                                        rows512::<$c, false, F>(start, feed)
                                    }
                                }
                            }),)*
                            _ => None,
                        }
                    };
                }
                return chunks!(1 2 3 4 5 6 7 8);
            }
        }
        let _ = stride;
        None
    }

    /// The register kernel for AVX-512 (F and DQ), `C` chunks of eight grains a row:
    /// the operations of [`avx512`] on the same values, but the row's inputs stay in
    /// registers from one row to the next, and so do the pass's lane sums.
    ///
    /// The wall grains are told apart by data, not by masks: their lanes of the rule's
    /// threshold hold `+inf`, so that neither arching condition ever holds there
    /// (`-d >= inf` and `d >= inf` are false, and so are comparisons with the NaN of
    /// `inf * 0` where there is no load), and their `q` is replaced by the wall rule's
    /// fraction. The rule then computes `w * fraction` for them, or `+0` without load:
    /// the masked path's bits. Only the bulk-grain mask of the lane totals and the
    /// keep mask of the last chunk remain, in the first and last chunks.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn rows512<const C: usize, const POSITIVE_RC: bool, F: RowFeed>(
        start: &RowsIn<'_>,
        feed: &mut F,
    ) -> Result<RowsOut> {
        use core::arch::x86_64::{
            __m512d, __mmask8, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_LT_OQ, _CMP_NEQ_OQ, _mm512_add_pd,
            _mm512_alignr_epi64, _mm512_castpd_si512, _mm512_castsi512_pd, _mm512_cmp_pd_mask,
            _mm512_cmpeq_epi64_mask, _mm512_loadu_pd, _mm512_mask_add_pd, _mm512_mask_blend_pd,
            _mm512_mask_mov_pd, _mm512_maskz_mov_pd, _mm512_mul_pd, _mm512_permutexvar_pd,
            _mm512_set1_epi64, _mm512_set1_pd, _mm512_setzero_pd, _mm512_setzero_si512,
            _mm512_storeu_pd, _mm512_sub_pd,
        };
        let stride = C * LANES;
        let width = start.width;
        assert!(
            [
                start.plus.len(),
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
        // The only memory accesses: 8 f64 from or to a slice checked to hold exactly 8.
        let load = |c: &[f64]| {
            assert_eq!(c.len(), LANES);
            // SAFETY: `c` holds 8 f64, so the 64 bytes read are in bounds; the
            // unaligned load needs no alignment.
            unsafe { _mm512_loadu_pd(c.as_ptr()) }
        };
        let store = |v: __m512d| {
            let mut c = [0.0f64; LANES];
            // SAFETY: `c` holds 8 f64, so the 64 bytes written are in bounds; the
            // unaligned store needs no alignment.
            unsafe { _mm512_storeu_pd(c.as_mut_ptr(), v) };
            c
        };
        let chunk = |s: &[f64], k: usize| load(&s[k * LANES..(k + 1) * LANES]);
        let zero = _mm512_setzero_pd();
        let one = _mm512_set1_pd(1.0);
        // The rule's constant: `c` for `R_c > 0`, the threshold itself (0) otherwise.
        let rcv = _mm512_set1_pd(if POSITIVE_RC {
            rule_constant(start.rc)
        } else {
            start.rc
        });
        let by = _mm512_set1_pd(super::RESCALE_BY);
        let below = _mm512_set1_pd(super::RESCALE_BELOW);
        assert_eq!(
            POSITIVE_RC,
            start.rc > 0.0,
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
            p[k] = chunk(start.plus, k);
            m[k] = chunk(start.minus, k);
            let b = chunk(start.bulk, k);
            let is_wall = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(b, zero);
            is_bulk[k] = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(b, one);
            // `w * bulk` is a masked add only where bulk is exactly 0 or 1.
            assert_eq!(is_wall | is_bulk[k], 0xff, "bulk entries 0 or 1");
            let side = chunk(start.side, k);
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
            let kp = _mm512_castpd_si512(chunk(start.keep, k));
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
        let (left_wall, right_wall): (__mmask8, __mmask8) = if start.periodic {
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
        let mut acc = load(&start.lanes);
        let mut wall_acc = load(&start.wall_lanes);
        for n in 1..start.n_rows {
            if _mm512_cmp_pd_mask::<_CMP_NEQ_OQ>(acc, zero) == 0 {
                // No load beyond this row: the rest is never read (nor drawn).
                break;
            }
            if _mm512_cmp_pd_mask::<_CMP_GE_OQ>(acc, below) == 0 {
                feed.rescale(store(wall_acc));
                wall_acc = zero;
                for k in 0..C {
                    p[k] = _mm512_mul_pd(p[k], by);
                    m[k] = _mm512_mul_pd(m[k], by);
                }
            }
            let row = feed.row(n)?;
            assert_eq!(row.q.len(), stride);
            let mut left = [zero; C];
            let mut right = [zero; C];
            acc = zero;
            for k in 0..C {
                let mut qv = chunk(row.q, k);
                if k == 0 && left_wall != 0 {
                    qv = _mm512_mask_mov_pd(qv, left_wall, _mm512_set1_pd(row.wall_q[0]));
                }
                if k == C - 1 && right_wall != 0 {
                    qv = _mm512_mask_mov_pd(qv, right_wall, _mm512_set1_pd(row.wall_q[1]));
                }
                let rck = if plain(k) { rcv } else { rcs[k] };
                let (w, l) = rule512::<POSITIVE_RC>(p[k], m[k], qv, rck, 0, 0, [zero, zero]);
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
            if start.periodic {
                // Column -L and column +L are neighbours: slot `W - 1` of `plus` gets
                // what grain 0 sends upper-left, slot 0 of `minus` what slot `W` got.
                let left0 = _mm512_permutexvar_pd(_mm512_setzero_si512(), left[0]);
                p[C - 1] = _mm512_mask_blend_pd(1 << last, p[C - 1], left0);
                let moved = _mm512_permutexvar_pd(wrap_idx, m[C - 1]);
                m[0] = _mm512_mask_blend_pd(1, m[0], moved);
                m[C - 1] = _mm512_maskz_mov_pd(!(1u8 << wrap), m[C - 1]);
            }
        }
        Ok(RowsOut {
            lanes: store(acc),
            wall_lanes: store(wall_acc),
        })
    }

    /// The arching rule on one chunk of eight grains with inputs `p` (from the lower
    /// right) and `m` (from the lower left): returns the loads `w = p + m` and what each
    /// grain sends upper-left (the rest, `w - left`, goes upper-right). Lanes in `wall`
    /// split with `walls[0]` (those in `is_left`) or `walls[1]`, the others by the rule
    /// with their `q`. The operations of the baseline's `grain`, bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq")]
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn rule512<const POSITIVE_RC: bool>(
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
            _mm512_mask_cmp_pd_mask, _mm512_mask_mov_pd, _mm512_maskz_mul_pd, _mm512_mul_pd,
            _mm512_set1_pd, _mm512_setzero_pd, _mm512_sub_pd, _mm512_xor_pd,
        };
        let w = _mm512_add_pd(p, m);
        let [wall_left, wall_right] = walls;
        let left = if POSITIVE_RC {
            // R_c > 0, `rcv` the rule's constant c (`rule_constant`): everything goes
            // upper-right where `m >= c p`, upper-left where `p >= c m`. Both hold only
            // where w = 0, and there every choice of q sends +0 both ways. So `w q`,
            // zeroed where the load goes right only, and `w` where it goes left only: the
            // products `w * 0` (+0, as w >= 0) and `w * 1` of the baseline. `not_right`
            // is "not m >= c p", true for the NaN of `inf * 0` (lanes where c is
            // infinite).
            let not_right = _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(m, _mm512_mul_pd(rcv, p));
            let left_all = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(p, _mm512_mul_pd(rcv, m));
            if wall == 0 {
                let l = _mm512_maskz_mul_pd(not_right, w, qv);
                _mm512_mask_mov_pd(l, left_all, w)
            } else {
                let qwall = _mm512_mask_blend_pd(is_left, wall_right, wall_left);
                let qv = _mm512_mask_blend_pd(wall, qv, qwall);
                let l = _mm512_maskz_mul_pd(not_right | wall, w, qv);
                _mm512_mask_mov_pd(l, left_all & !wall, w)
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

    /// Panics unless every slice has the row's padded stride.
    #[inline(always)]
    fn check_lengths(row: &RowIn<'_>, next_plus: &[f64], next_minus: &[f64]) -> usize {
        let stride = row.plus.len();
        assert!(
            stride.is_multiple_of(LANES)
                && [
                    row.minus.len(),
                    row.q.len(),
                    row.bulk.len(),
                    row.side.len(),
                    row.keep.len(),
                    next_plus.len(),
                    next_minus.len(),
                ]
                .iter()
                .all(|&n| n == stride),
            "kernel slices of one padded stride"
        );
        stride
    }

    /// The kernel for AVX-512 (F and DQ): the baseline's operations, eight grains (one
    /// chunk) per instruction, the one-grain shift of the outputs done by `valignq`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq")]
    pub(crate) fn avx512(
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        if row.rc > 0.0 {
            avx512_rows::<true>(row, next_plus, next_minus, lanes)
        } else {
            avx512_rows::<false>(row, next_plus, next_minus, lanes)
        }
    }

    /// [`avx512`] for the sign of the threshold (the rule is [`rule512`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn avx512_rows<const POSITIVE_RC: bool>(
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        use core::arch::x86_64::{
            __m512d, _CMP_EQ_OQ, _CMP_LT_OQ, _mm512_add_pd, _mm512_alignr_epi64, _mm512_and_pd,
            _mm512_castpd_si512, _mm512_castsi512_pd, _mm512_cmp_pd_mask, _mm512_loadu_pd,
            _mm512_mul_pd, _mm512_set1_pd, _mm512_setzero_pd, _mm512_storeu_pd, _mm512_sub_pd,
        };
        check_lengths(row, next_plus, next_minus);
        // The only memory accesses: 8 f64 from or to a slice checked to hold exactly 8.
        let load = |c: &[f64]| {
            assert_eq!(c.len(), LANES);
            // SAFETY: `c` holds 8 f64, so the 64 bytes read are in bounds; the
            // unaligned load needs no alignment.
            unsafe { _mm512_loadu_pd(c.as_ptr()) }
        };
        let store = |c: &mut [f64], v: __m512d| {
            assert_eq!(c.len(), LANES);
            // SAFETY: `c` holds 8 f64, so the 64 bytes written are in bounds; the
            // unaligned store needs no alignment.
            unsafe { _mm512_storeu_pd(c.as_mut_ptr(), v) }
        };
        let rcv = _mm512_set1_pd(if POSITIVE_RC {
            rule_constant(row.rc)
        } else {
            row.rc
        });
        let zero = _mm512_setzero_pd();
        let (wall_left, wall_right) =
            (_mm512_set1_pd(row.wall_q[0]), _mm512_set1_pd(row.wall_q[1]));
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
        for (((((((p, m), qc), b), sd), kp), np), nm) in row
            .plus
            .chunks_exact(LANES)
            .zip(row.minus.chunks_exact(LANES))
            .zip(row.q.chunks_exact(LANES))
            .zip(row.bulk.chunks_exact(LANES))
            .zip(row.side.chunks_exact(LANES))
            .zip(row.keep.chunks_exact(LANES))
            .zip(next_plus.chunks_exact_mut(LANES))
            .zip(next_minus.chunks_exact_mut(LANES))
        {
            let bv = load(b);
            let is_wall = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(bv, zero);
            let is_left = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(load(sd), zero);
            let (w, left) = rule512::<POSITIVE_RC>(
                load(p),
                load(m),
                load(qc),
                rcv,
                is_wall,
                is_left,
                [wall_left, wall_right],
            );
            let right = _mm512_sub_pd(w, left);
            acc = _mm512_add_pd(acc, _mm512_mul_pd(w, bv));
            match np_prev.take() {
                None => {
                    let mut first = [0.0f64; LANES];
                    store(&mut first, left);
                    left0 = first[0];
                }
                Some(prev) => store(prev, shift_down(prev_left, left)),
            }
            store(nm, _mm512_and_pd(shift_up(prev_right, right), load(kp)));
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
        (super::lane_sum(a), left0)
    }

    /// The kernel for AVX2: the baseline's operations, four grains per instruction,
    /// with the one-grain shift of the outputs done by a blend and a permute in
    /// registers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(crate) fn avx2(
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        use core::arch::x86_64::{
            __m256d, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_LT_OQ, _mm256_add_pd, _mm256_and_pd,
            _mm256_andnot_pd, _mm256_blend_pd, _mm256_cmp_pd, _mm256_loadu_pd, _mm256_mul_pd,
            _mm256_or_pd, _mm256_permute4x64_pd, _mm256_set1_pd, _mm256_setzero_pd,
            _mm256_storeu_pd, _mm256_sub_pd, _mm256_xor_pd,
        };
        const V: usize = 4;
        check_lengths(row, next_plus, next_minus);
        // The only memory accesses: 4 f64 from or to a slice checked to hold exactly 4
        // (the checks are on lengths the compiler knows, and vanish).
        let load = |c: &[f64]| {
            assert_eq!(c.len(), V);
            // SAFETY: `c` holds 4 f64, so the 32 bytes read are in bounds; the
            // unaligned load needs no alignment.
            unsafe { _mm256_loadu_pd(c.as_ptr()) }
        };
        let store = |c: &mut [f64], v: __m256d| {
            assert_eq!(c.len(), V);
            // SAFETY: `c` holds 4 f64, so the 32 bytes written are in bounds; the
            // unaligned store needs no alignment.
            unsafe { _mm256_storeu_pd(c.as_mut_ptr(), v) }
        };
        let rcv = _mm256_set1_pd(row.rc);
        let positive = row.rc > 0.0;
        let cv = _mm256_set1_pd(rule_constant(row.rc));
        let one = _mm256_set1_pd(1.0);
        let zero = _mm256_setzero_pd();
        let sign = _mm256_set1_pd(-0.0);
        let (wall_left, wall_right) =
            (_mm256_set1_pd(row.wall_q[0]), _mm256_set1_pd(row.wall_q[1]));
        // `mask ? a : b` for all-ones/zero masks.
        let select = |mask: __m256d, a: __m256d, b: __m256d| {
            _mm256_or_pd(_mm256_and_pd(mask, a), _mm256_andnot_pd(mask, b))
        };
        // One grain's rule on four grains: (upper-left, upper-right, w * bulk).
        let rule = |p: __m256d, m: __m256d, qv: __m256d, bv: __m256d, sv: __m256d| {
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
            let one_only = _mm256_xor_pd(right_all, left_all);
            let qe = _mm256_or_pd(
                _mm256_andnot_pd(one_only, qv),
                _mm256_and_pd(_mm256_andnot_pd(right_all, left_all), one),
            );
            let is_wall = _mm256_cmp_pd::<_CMP_EQ_OQ>(bv, zero);
            let is_left = _mm256_cmp_pd::<_CMP_LT_OQ>(sv, zero);
            let qe = select(is_wall, select(is_left, wall_left, wall_right), qe);
            let left = _mm256_mul_pd(w, qe);
            (left, _mm256_sub_pd(w, left), _mm256_mul_pd(w, bv))
        };
        // [a1, a2, a3, b0] and [a3, b0, b1, b2].
        let shift_down = |a: __m256d, b: __m256d| {
            _mm256_permute4x64_pd::<0b00_11_10_01>(_mm256_blend_pd::<0b0001>(a, b))
        };
        let shift_up = |a: __m256d, b: __m256d| {
            _mm256_permute4x64_pd::<0b10_01_00_11>(_mm256_blend_pd::<0b1000>(b, a))
        };
        let (mut acc0, mut acc1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        let mut prev_left: __m256d = _mm256_setzero_pd();
        let mut prev_right: __m256d = _mm256_setzero_pd();
        let mut left0 = 0.0;
        let mut np_prev: Option<&mut [f64]> = None;
        for (((((((p, m), qc), b), sd), kp), np), nm) in row
            .plus
            .chunks_exact(LANES)
            .zip(row.minus.chunks_exact(LANES))
            .zip(row.q.chunks_exact(LANES))
            .zip(row.bulk.chunks_exact(LANES))
            .zip(row.side.chunks_exact(LANES))
            .zip(row.keep.chunks_exact(LANES))
            .zip(next_plus.chunks_exact_mut(LANES))
            .zip(next_minus.chunks_exact_mut(LANES))
        {
            let (l_lo, r_lo, x_lo) = rule(
                load(&p[..V]),
                load(&m[..V]),
                load(&qc[..V]),
                load(&b[..V]),
                load(&sd[..V]),
            );
            let (l_hi, r_hi, x_hi) = rule(
                load(&p[V..]),
                load(&m[V..]),
                load(&qc[V..]),
                load(&b[V..]),
                load(&sd[V..]),
            );
            acc0 = _mm256_add_pd(acc0, x_lo);
            acc1 = _mm256_add_pd(acc1, x_hi);
            match np_prev.take() {
                None => {
                    let mut first = [0.0f64; V];
                    store(&mut first, l_lo);
                    left0 = first[0];
                }
                // The upper half of the previous chunk.
                Some(prev) => store(prev, shift_down(prev_left, l_lo)),
            }
            let (np_lo, np_hi) = np.split_at_mut(V);
            let (nm_lo, nm_hi) = nm.split_at_mut(V);
            store(np_lo, shift_down(l_lo, l_hi));
            store(
                nm_lo,
                _mm256_and_pd(shift_up(prev_right, r_lo), load(&kp[..V])),
            );
            store(nm_hi, _mm256_and_pd(shift_up(r_lo, r_hi), load(&kp[V..])));
            np_prev = Some(np_hi);
            prev_left = l_hi;
            prev_right = r_hi;
        }
        if let Some(prev) = np_prev {
            // Grain `stride` does not exist: its slot gets 0.
            store(prev, shift_down(prev_left, _mm256_setzero_pd()));
        }
        let mut a = [0.0f64; LANES];
        let (lo, hi) = a.split_at_mut(V);
        store(lo, acc0);
        store(hi, acc1);
        *lanes = a;
        (super::lane_sum(a), left0)
    }

    /// The kernel, compiled for the baseline target: the reference for the other
    /// copies.
    pub(crate) fn baseline(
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
        (super::lane_sum(acc), left0)
    }

    /// The bit pattern of `1.0`.
    const ONE_BITS: u64 = 0x3ff0_0000_0000_0000;

    /// One grain: `(upper-left, upper-right, load)` from its inputs `p = w_plus`,
    /// `m = w_minus`, its `q`, the threshold and the rule's constant
    /// `c = rule_constant(rc)`; a wall grain splits with `qwall`.
    #[inline(always)]
    fn grain(p: f64, m: f64, q: f64, rc: f64, c: f64, wall: bool, qwall: f64) -> (f64, f64, f64) {
        let w = p + m;
        let (right, left) = if rc > 0.0 {
            // `(m - p) / w >= R_c` as `m >= c p` (see `rule_constant`); false for NaN.
            (m >= c * p, p >= c * m)
        } else {
            let d = m - p;
            let t = rc * w;
            (d >= t, -d >= t)
        };
        // All-ones masks of the two conditions.
        let right_all = 0u64.wrapping_sub(u64::from(right));
        let left_all = 0u64.wrapping_sub(u64::from(left));
        // Split with q unless exactly one condition holds (MODEL.md 3); then q = 1
        // (left only) or q = 0 (right only, the all-zero bit pattern).
        let split = !(right_all ^ left_all);
        let qe = f64::from_bits((q.to_bits() & split) | (ONE_BITS & left_all & !right_all));
        let qe = if wall { qwall } else { qe };
        let l = w * qe;
        (l, w - l, w)
    }

    /// The AVX2 kernel behind a check, for the tests.
    #[cfg(all(test, target_arch = "x86_64"))]
    fn avx2_checked(
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        assert!(std::arch::is_x86_feature_detected!("avx2"));
        // SAFETY: the CPU has AVX2 (asserted just above).
        unsafe { avx2(row, next_plus, next_minus, lanes) }
    }

    /// The AVX-512 kernel behind a check, for the tests.
    #[cfg(all(test, target_arch = "x86_64"))]
    fn avx512_checked(
        row: &RowIn<'_>,
        next_plus: &mut [f64],
        next_minus: &mut [f64],
        lanes: &mut [f64; LANES],
    ) -> (f64, f64) {
        assert!(
            std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
        );
        // SAFETY: the CPU has AVX-512F and DQ (asserted just above).
        unsafe { avx512(row, next_plus, next_minus, lanes) }
    }

    #[cfg(test)]
    pub(crate) mod tests {
        use super::*;
        use rand::{RngExt, SeedableRng};

        std::thread_local! {
            /// Makes [`select`] return the baseline kernel and [`select_rows`] nothing,
            /// on this thread: the pass then runs the reference path.
            pub(crate) static BASELINE_ONLY: core::cell::Cell<bool> =
                const { core::cell::Cell::new(false) };
        }

        /// Rows with zeros, equal inputs, one-sided inputs and random loads, for every
        /// threshold regime.
        #[test]
        fn every_copy_gives_the_same_bits() {
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
            let stride = 64;
            for trial in 0..2000 {
                let mut plus = vec![0.0; stride];
                let mut minus = vec![0.0; stride];
                let mut q = vec![0.5; stride];
                let mut bulk = vec![0.0; stride];
                let mut side = vec![0.0; stride];
                let mut keep = vec![0.0; stride];
                for j in 0..stride {
                    side[j] = [-1.0, 0.0, 1.0][rng.random_range(0..3usize)];
                    if rng.random::<bool>() {
                        keep[j] = f64::from_bits(u64::MAX);
                    }
                    let kind: u32 = rng.random_range(0..5);
                    let x: f64 = rng.random::<f64>() * 2f64.powi(-rng.random_range(0..1100));
                    let y: f64 = rng.random();
                    (plus[j], minus[j]) = match kind {
                        0 => (0.0, 0.0),
                        1 => (x, 0.0),
                        2 => (0.0, x),
                        3 => (x, x),
                        _ => (x, y),
                    };
                    q[j] = rng.random();
                    bulk[j] = f64::from(u8::from(rng.random::<bool>()));
                }
                let rc = [0.0, 0.25, 0.5, 1.0, 2.0][trial % 5];
                let (mut p1, mut m1) = (vec![0.0; stride], vec![0.0; stride]);
                let row = RowIn {
                    plus: &plus,
                    minus: &minus,
                    q: &q,
                    bulk: &bulk,
                    side: &side,
                    keep: &keep,
                    rc,
                    wall_q: [rng.random(), rng.random()],
                };
                let mut lanes1 = [0.0; LANES];
                let r1 = baseline(&row, &mut p1, &mut m1, &mut lanes1);
                // The shifted layout: next_plus[j] is grain j + 1's left output.
                for j in 0..stride - 1 {
                    let w = plus[j + 1] + minus[j + 1];
                    assert!(p1[j] <= w && p1[j] >= 0.0);
                }
                #[cfg(target_arch = "x86_64")]
                for (name, kernel, present) in [
                    ("selected", select(), true),
                    (
                        "avx2",
                        avx2_checked as Kernel,
                        std::arch::is_x86_feature_detected!("avx2"),
                    ),
                    (
                        "avx512",
                        avx512_checked as Kernel,
                        std::arch::is_x86_feature_detected!("avx512f")
                            && std::arch::is_x86_feature_detected!("avx512dq"),
                    ),
                ] {
                    if !present {
                        continue;
                    }
                    let (mut p2, mut m2) = (vec![0.0; stride], vec![0.0; stride]);
                    let mut lanes2 = [0.0; LANES];
                    let r2 = kernel(&row, &mut p2, &mut m2, &mut lanes2);
                    for l in 0..LANES {
                        assert_eq!(lanes1[l].to_bits(), lanes2[l].to_bits(), "{name} lane {l}");
                    }
                    assert_eq!(r1.0.to_bits(), r2.0.to_bits(), "{name} total");
                    assert_eq!(r1.1.to_bits(), r2.1.to_bits(), "{name} left0");
                    for j in 0..stride {
                        assert_eq!(p1[j].to_bits(), p2[j].to_bits(), "{name} plus {j}");
                        assert_eq!(m1[j].to_bits(), m2[j].to_bits(), "{name} minus {j}");
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wall::{FrictionWall, PeriodicSides, ReflectingWall};
    use rand::{RngExt, SeedableRng};

    /// Every bit a pass reports.
    fn bits(b: &ForceBalance) -> [u64; 5] {
        [
            b.applied.to_bits(),
            b.unit.to_bits(),
            b.walls.to_bits(),
            b.free_mantissa.to_bits(),
            b.free_exp as u64,
        ]
    }

    fn check<W: WallRule + Clone>(params: &Params, wall: W, lattice: &Lattice, force: f64) {
        let mut fast = Propagator::with_wall(params, wall.clone());
        let got = fast.propagate(lattice, force).map(|b| bits(&b));
        let slips = fast.transmits(lattice).ok();
        kernel::tests::BASELINE_ONLY.set(true);
        let mut slow = Propagator::with_wall(params, wall);
        let want = slow.propagate(lattice, force).map(|b| bits(&b));
        let want_slips = slow.transmits(lattice).ok();
        kernel::tests::BASELINE_ONLY.set(false);
        assert_eq!(
            got,
            want,
            "L = {}, H = {}",
            lattice.half_width(),
            lattice.height()
        );
        assert_eq!(slips, want_slips);
    }

    /// The dispatched pass (the register kernel where the CPU and width allow it) gives
    /// the baseline path's bits, on random lattices of many widths, with ties, one-sided
    /// inputs, early exits, rescaled deep lattices and every side rule.
    #[test]
    fn dispatched_pass_gives_the_baseline_bits() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        for trial in 0..800 {
            let deep = trial % 8 == 2;
            // Deep, narrow lattices: the row totals fall below the rescaling threshold.
            let half_width = if deep { 1 + trial % 3 } else { 1 + trial % 40 };
            let height = match trial % 4 {
                0 => 2 * half_width,
                1 => 1 + rng.random_range(0..6usize),
                2 if deep => 1500 + rng.random_range(0..3000usize),
                2 => 300 + rng.random_range(0..600usize),
                _ => rng.random_range(1..100usize),
            };
            let rc = [0.0, 0.25, 0.5, 1.0, 2.0, 0.7][trial % 6];
            let alpha = [0.0, 0.3, 0.85, 1.0][(trial / 6) % 4];
            let params = Params::builder()
                .with_half_width(half_width)
                .with_height(height)
                .with_threshold(rc)
                .with_alpha(alpha)
                .build()
                .expect("valid parameters");
            let width = 2 * half_width + 1;
            let grains = width * (height + 1);
            let kind = rng.random_range(0..4u32);
            let q: Vec<f64> = (0..grains)
                .map(|_| match kind {
                    0 => rng.random(),
                    1 => [0.0, 0.5, 1.0][rng.random_range(0..3usize)],
                    2 => {
                        if rng.random::<f64>() < 0.2 {
                            [0.0, 1.0][rng.random_range(0..2usize)]
                        } else {
                            rng.random()
                        }
                    }
                    _ => 0.5,
                })
                .collect();
            let walls: Vec<[f64; 2]> = (0..=height).map(|_| [rng.random(), rng.random()]).collect();
            let lattice = Lattice::from_parts(&params, crate::coefficients::UniformQ, q, walls)
                .expect("valid lattice");
            let force = [1.0, 61.0, 1e-300, 1e300][trial % 4];
            check(&params, AnchoringWall, &lattice, force);
            check(&params, PeriodicSides, &lattice, force);
            check(&params, ReflectingWall, &lattice, force);
            check(
                &params,
                FrictionWall::new(0.3).expect("valid mu"),
                &lattice,
                force,
            );
        }
    }
}
