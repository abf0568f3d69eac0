//! The lattice: geometry plus one configuration of random numbers.

use rand::Rng;
use rand_distr::Distribution;

use crate::coefficients::{self, UniformQ, open01};
use crate::error::{Error, Result};
use crate::params::Params;

/// One of the two walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The wall at `i = -L`.
    Left,
    /// The wall at `i = +L`.
    Right,
}

impl Side {
    /// The other wall (the image under the mirror `i -> -i`).
    #[must_use]
    pub fn mirror(self) -> Self {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// The lattice geometry and one configuration of its random numbers.
///
/// # Model
///
/// Columns `i = -L ..= L`, rows `n = 0 ..= H`; every site is a grain, and the grains at
/// `i = +-L` (every row, top and bottom included) are wall grains. The configuration is
/// one coefficient `q(i, n)` per grain, drawn from the q law `D` (uniform on (0, 1) by
/// default), and one wall number `a(side, n)`, uniform on (0, 1), per wall grain:
/// `N = (2L + 1)(H + 1) + 2(H + 1)` numbers in all (MODEL.md sections 1 and 2).
///
/// The numbers are indexed in a fixed order, which fixes the random stream: the `q` of
/// row 0 from `i = -L` to `+L`, then row 1, ..., row `H`; then the wall numbers
/// `a(left, 0), a(right, 0), a(left, 1), ...`.
///
/// # Example
///
/// ```
/// use arching::{Lattice, Params, Side};
/// use rand::SeedableRng;
///
/// let params = Params::builder().with_half_width(5).with_height(8).build()?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
/// let mut lattice = Lattice::uniform(&params, &mut rng)?;
/// assert_eq!(lattice.random_numbers(), 11 * 9 + 2 * 9);
/// let q = lattice.q(-5, 0).unwrap();
/// assert!(q > 0.0 && q < 1.0);
/// lattice.redraw_fraction(0.1, &mut rng)?; // each number with probability 0.1
/// assert!(lattice.wall_number(Side::Right, 8).is_some());
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// Every draw checks the q law's values: one outside `[0, 1]` gives
/// [`Error::Coefficient`] and leaves the lattice holding the numbers drawn so far.
#[derive(Debug, Clone, PartialEq)]
pub struct Lattice<D = UniformQ> {
    half_width: usize,
    height: usize,
    law: D,
    /// `q(i, n)` at `n * W + (i + L)`.
    q: Vec<f64>,
    /// `a(side, n)` at `[n][side]`.
    walls: Vec<[f64; 2]>,
}

impl Lattice<UniformQ> {
    /// A lattice with the paper's uniform q law and a fresh configuration.
    ///
    /// # Errors
    ///
    /// None in practice (the uniform law stays in (0, 1)); the `Result` is the one of
    /// [`Lattice::new`].
    pub fn uniform<R: Rng + ?Sized>(params: &Params, rng: &mut R) -> Result<Self> {
        Self::new(params, UniformQ, rng)
    }
}

impl<D: Distribution<f64>> Lattice<D> {
    /// A lattice of the geometry of `params` whose `q` follow `law`, with a fresh
    /// configuration drawn from `rng`.
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if `law` produces a value outside `[0, 1]`.
    pub fn new<R: Rng + ?Sized>(params: &Params, law: D, rng: &mut R) -> Result<Self> {
        let mut lattice = Self {
            half_width: params.half_width(),
            height: params.height(),
            law,
            q: vec![0.5; params.grains()],
            walls: vec![[0.5; 2]; params.rows()],
        };
        lattice.redraw_all(rng)?;
        Ok(lattice)
    }

    /// A lattice with a given configuration: `q` row by row (`n * W + (i + L)`) and the
    /// wall numbers `[a(left, n), a(right, n)]` row by row. For tests, pictures and
    /// hand-made configurations.
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if the lengths do not match the geometry of `params`;
    /// [`Error::Coefficient`] for a `q` outside `[0, 1]`; [`Error::Alpha`] for a wall
    /// number outside `[0, 1]` (it is compared with `alpha`).
    pub fn from_parts(params: &Params, law: D, q: Vec<f64>, walls: Vec<[f64; 2]>) -> Result<Self> {
        if q.len() != params.grains() {
            return Err(Error::Setting {
                name: "number of q coefficients",
                value: q.len() as u64,
                allowed: "exactly (2L + 1)(H + 1)",
            });
        }
        if walls.len() != params.rows() {
            return Err(Error::Setting {
                name: "number of wall-number pairs",
                value: walls.len() as u64,
                allowed: "exactly H + 1",
            });
        }
        for &v in &q {
            coefficients::check(v)?;
        }
        for &v in walls.iter().flatten() {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::Alpha { value: v });
            }
        }
        Ok(Self {
            half_width: params.half_width(),
            height: params.height(),
            law,
            q,
            walls,
        })
    }

    /// Redraws all `N` numbers (what a slip does).
    ///
    /// # Errors
    ///
    /// [`Error::Coefficient`] if the q law produces a value outside `[0, 1]`.
    pub fn redraw_all<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<()> {
        for q in &mut self.q {
            *q = coefficients::draw(&self.law, rng)?;
        }
        for a in self.walls.iter_mut().flatten() {
            *a = open01(rng.next_u64());
        }
        Ok(())
    }

    /// Redraws each of the `N` numbers independently with probability `p` (what a stick
    /// does), in expected `O(p N)` time.
    ///
    /// # Model
    ///
    /// The indices redrawn are found by geometric skipping: the gap `G` to the next
    /// redrawn number has `P(G >= g) = (1 - p)^g`, and is drawn as `floor(E / lambda)`
    /// with `E = -ln U` exponential and `lambda = -ln(1 - p)`, which has exactly that
    /// law. For each redrawn index one gap and one new value are drawn, in index order.
    /// `p = 0` draws nothing; `p = 1` is [`redraw_all`](Self::redraw_all).
    ///
    /// # Errors
    ///
    /// [`Error::Noise`] if `p` is outside `[0, 1]`; [`Error::Coefficient`] if the q law
    /// produces a value outside `[0, 1]`.
    pub fn redraw_fraction<R: Rng + ?Sized>(&mut self, p: f64, rng: &mut R) -> Result<()> {
        if !(0.0..=1.0).contains(&p) {
            return Err(Error::Noise { value: p });
        }
        if p == 0.0 {
            return Ok(());
        }
        if p == 1.0 {
            return self.redraw_all(rng);
        }
        let inv_lambda = -1.0 / (-p).ln_1p();
        let grains = self.q.len();
        let total = grains + 2 * self.walls.len();
        let mut index = 0usize;
        loop {
            let gap = -open01(rng.next_u64()).ln() * inv_lambda;
            // `as` saturates; a gap past the end ends the sweep.
            let gap = gap as usize;
            index = match index.checked_add(gap) {
                Some(i) if i < total => i,
                _ => return Ok(()),
            };
            if index < grains {
                self.q[index] = coefficients::draw(&self.law, rng)?;
            } else {
                let w = index - grains;
                self.walls[w / 2][w % 2] = open01(rng.next_u64());
            }
            index += 1;
        }
    }

    /// The mirror image: `i -> -i`, `q -> 1 - q`, the two walls swapped (MODEL.md 7).
    #[must_use]
    pub fn mirrored(&self) -> Self
    where
        D: Clone,
    {
        let w = self.width();
        let mut q = Vec::with_capacity(self.q.len());
        for row in self.q.chunks_exact(w) {
            q.extend(row.iter().rev().map(|&v| 1.0 - v));
        }
        Self {
            half_width: self.half_width,
            height: self.height,
            law: self.law.clone(),
            q,
            walls: self.walls.iter().map(|&[l, r]| [r, l]).collect(),
        }
    }
}

impl<D> Lattice<D> {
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

    /// The width `W = 2L + 1`.
    #[must_use]
    pub fn width(&self) -> usize {
        2 * self.half_width + 1
    }

    /// The number of rows `H + 1`.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.height + 1
    }

    /// The number of grains `(2L + 1)(H + 1)`.
    #[must_use]
    pub fn grains(&self) -> usize {
        self.q.len()
    }

    /// The number of random numbers `N = (2L + 1)(H + 1) + 2(H + 1)`.
    #[must_use]
    pub fn random_numbers(&self) -> usize {
        self.q.len() + 2 * self.walls.len()
    }

    /// The q law.
    #[must_use]
    pub fn law(&self) -> &D {
        &self.law
    }

    /// `q(i, n)`, or `None` outside the lattice.
    #[must_use]
    pub fn q(&self, i: isize, n: usize) -> Option<f64> {
        let j = self.column(i)?;
        (n <= self.height).then(|| self.q[n * self.width() + j])
    }

    /// The coefficients of row `n`, from `i = -L` to `+L`.
    ///
    /// # Panics
    ///
    /// If `n > H`.
    #[must_use]
    pub fn q_row(&self, n: usize) -> &[f64] {
        let w = self.width();
        &self.q[n * w..(n + 1) * w]
    }

    /// The wall number `a(side, n)`, or `None` if `n > H`.
    #[must_use]
    pub fn wall_number(&self, side: Side, n: usize) -> Option<f64> {
        self.walls.get(n).map(|pair| pair[side.index()])
    }

    /// Sets `q(i, n)`.
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] outside the lattice, [`Error::Coefficient`] for a value outside
    /// `[0, 1]`.
    pub fn set_q(&mut self, i: isize, n: usize, q: f64) -> Result<()> {
        let j = self
            .column(i)
            .filter(|_| n <= self.height)
            .ok_or(Error::Setting {
                name: "grain (i, n)",
                value: n as u64,
                allowed: "-L <= i <= L and 0 <= n <= H",
            })?;
        let w = self.width();
        self.q[n * w + j] = coefficients::check(q)?;
        Ok(())
    }

    /// Sets the wall number `a(side, n)`.
    ///
    /// # Errors
    ///
    /// [`Error::Height`] if `n > H`, [`Error::Alpha`] for a value outside `[0, 1]`.
    pub fn set_wall_number(&mut self, side: Side, n: usize, a: f64) -> Result<()> {
        if !(0.0..=1.0).contains(&a) {
            return Err(Error::Alpha { value: a });
        }
        let max = self.height;
        let pair = self
            .walls
            .get_mut(n)
            .ok_or(Error::Height { value: n, max })?;
        pair[side.index()] = a;
        Ok(())
    }

    /// The column index `j = i + L` of column `i`, if inside.
    fn column(&self, i: isize) -> Option<usize> {
        let j = i.checked_add_unsigned(self.half_width)?;
        usize::try_from(j).ok().filter(|&j| j < self.width())
    }

    /// All coefficients, row by row.
    pub(crate) fn q_all(&self) -> &[f64] {
        &self.q
    }

    /// The wall numbers `[left, right]` of row `n`.
    pub(crate) fn wall_pair(&self, n: usize) -> [f64; 2] {
        self.walls[n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn params() -> Params {
        Params::builder()
            .with_half_width(3)
            .with_height(4)
            .build()
            .unwrap()
    }

    #[test]
    fn fraction_zero_changes_nothing_and_one_changes_all() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut l = Lattice::uniform(&params(), &mut rng).unwrap();
        let before = l.clone();
        l.redraw_fraction(0.0, &mut rng).unwrap();
        assert_eq!(l, before);
        l.redraw_fraction(1.0, &mut rng).unwrap();
        assert!(l.q.iter().zip(&before.q).all(|(a, b)| a != b));
        assert!(l.redraw_fraction(1.5, &mut rng).is_err());
        assert!(l.redraw_fraction(f64::NAN, &mut rng).is_err());
    }

    #[test]
    fn mirror_is_an_involution() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let l = Lattice::uniform(&params(), &mut rng).unwrap();
        let m = l.mirrored();
        assert_eq!(m.q(3, 2).unwrap(), 1.0 - l.q(-3, 2).unwrap());
        assert_eq!(m.wall_number(Side::Left, 1), l.wall_number(Side::Right, 1));
        // 1 - (1 - q) == q for q = (m + 1/2) 2^-53, so mirroring twice is exact.
        assert_eq!(m.mirrored(), l);
    }

    #[test]
    fn accessors_refuse_outside() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut l = Lattice::uniform(&params(), &mut rng).unwrap();
        assert_eq!(l.q(4, 0), None);
        assert_eq!(l.q(-4, 0), None);
        assert_eq!(l.q(0, 5), None);
        assert!(l.set_q(0, 5, 0.5).is_err());
        assert!(l.set_q(0, 0, 1.5).is_err());
        assert!(l.set_wall_number(Side::Left, 9, 0.5).is_err());
        l.set_q(-3, 4, 0.25).unwrap();
        assert_eq!(l.q(-3, 4), Some(0.25));
    }
}
