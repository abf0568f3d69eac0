//! The lattice's geometry, with no dependence on any other layer: which grains, which
//! neighbours, which walls, which parity ([`Geometry`]), the two walls, the numbers of
//! a configuration, and the lane width rows are padded to.

use core::fmt;

/// The geometry's accessors on a type that holds `half_width` and `height` (the
/// parameters, a lattice, a load field): [`Geometry`] itself and its sizes, each asked of
/// it.
macro_rules! geometry_accessors {
    () => {
        /// The lattice's geometry: grains, neighbours, walls, parity.
        #[must_use]
        pub fn geometry(&self) -> $crate::Geometry {
            $crate::Geometry::new(self.half_width, self.height)
        }

        /// The half-width `L`: columns run over `i = -L ..= L`.
        #[must_use]
        pub fn half_width(&self) -> usize {
            self.geometry().half_width()
        }

        /// The height `H`: rows run over `n = 0 ..= H`.
        #[must_use]
        pub fn height(&self) -> usize {
            self.geometry().height()
        }

        /// The width `W = 2L + 1` (grains per row).
        #[must_use]
        pub fn width(&self) -> usize {
            self.geometry().width()
        }

        /// The number of rows, `H + 1`.
        #[must_use]
        pub fn rows(&self) -> usize {
            self.geometry().rows()
        }

        /// The number of grains, `(2L + 1)(H + 1)`.
        #[must_use]
        pub fn grains(&self) -> usize {
            self.geometry().grains()
        }

        /// The number of random numbers in a configuration,
        /// `N = (2L + 1)(H + 1) + 2(H + 1)`: one `q` per grain and one wall number per
        /// wall grain.
        #[must_use]
        pub fn random_numbers(&self) -> usize {
            self.geometry().random_numbers()
        }
    };
}
pub(crate) use geometry_accessors;

/// The model's 2D lattice ([docs/MODEL.md section 1](crate::model)): columns
/// `i = -L ..= L`, rows `n = 0 ..= H`, every `(i, n)` a grain, the wall grains at
/// `i = -L` and `i = +L`. A grain passes load to its upper neighbours `(i - 1, n + 1)`
/// and `(i + 1, n + 1)`, so the lattice splits into two sub-lattices of parity
/// `(i + n) mod 2` that never exchange load. Grains are indexed row by row,
/// `n W + (i + L)`. Every layer ([`Params`](crate::Params), [`Lattice`](crate::Lattice),
/// [`LoadField`](crate::LoadField), the noise rules) asks it rather than recomputing
/// `2L + 1`, `i + L` or `n + 1`.
///
/// ```
/// use arching::{Geometry, Params, Side};
///
/// let g = Params::builder().with_half_width(2).with_height(3).build()?.geometry();
/// assert_eq!((g.width(), g.rows(), g.grains(), g.random_numbers()), (5, 4, 20, 28));
/// assert_eq!(g.grain_index(-2, 1), Some(5));
/// assert_eq!(g.grain_at(5), Some((-2, 1)));
/// assert_eq!(g.wall_at(2), Some(Side::Right));
/// // The left wall grain's upper-left neighbour is outside: that part goes into the wall.
/// assert_eq!(g.upper_neighbours(-2, 0), [None, Some((-1, 1))]);
/// // The top row sends its load to the free surface.
/// assert_eq!(g.upper_neighbours(0, 3), [None, None]);
/// assert_eq!(g.parity(-1, 2), 1);
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Geometry {
    half_width: usize,
    height: usize,
}

impl Geometry {
    /// The lattice of half-width `L` and height `H` (the sizes [`Params`](crate::Params)
    /// has checked).
    #[must_use]
    pub const fn new(half_width: usize, height: usize) -> Self {
        Self { half_width, height }
    }

    /// The half-width `L`: columns run over `i = -L ..= L`.
    #[must_use]
    pub const fn half_width(&self) -> usize {
        self.half_width
    }

    /// The height `H`: rows run over `n = 0 ..= H`.
    #[must_use]
    pub const fn height(&self) -> usize {
        self.height
    }

    /// The width `W = 2L + 1` (grains per row).
    #[must_use]
    pub const fn width(&self) -> usize {
        2 * self.half_width + 1
    }

    /// The number of rows, `H + 1`.
    #[must_use]
    pub const fn rows(&self) -> usize {
        self.height + 1
    }

    /// The number of grains, `(2L + 1)(H + 1)`.
    #[must_use]
    pub const fn grains(&self) -> usize {
        self.width() * self.rows()
    }

    /// The number of random numbers in a configuration, `N = (2L + 1)(H + 1) + 2(H + 1)`:
    /// one `q` per grain and one wall number per wall grain.
    #[must_use]
    pub const fn random_numbers(&self) -> usize {
        self.grains() + 2 * self.rows()
    }

    /// The index `j = i + L` of column `i`, or `None` outside.
    #[must_use]
    pub fn column(&self, i: isize) -> Option<usize> {
        let j = usize::try_from(i.checked_add_unsigned(self.half_width)?).ok()?;
        (j < self.width()).then_some(j)
    }

    /// The column `i = j - L` of index `j` (saturating far outside).
    #[must_use]
    pub fn column_i(&self, j: usize) -> isize {
        isize::try_from(j)
            .unwrap_or(isize::MAX)
            .saturating_sub_unsigned(self.half_width)
    }

    /// The row-major index `n W + (i + L)` of grain `(i, n)`, or `None` outside.
    #[must_use]
    pub fn grain_index(&self, i: isize, n: usize) -> Option<usize> {
        let j = self.column(i)?;
        (n <= self.height).then(|| n * self.width() + j)
    }

    /// The grain `(i, n)` of row-major index `k`, or `None` past the last grain.
    #[must_use]
    pub fn grain_at(&self, k: usize) -> Option<(isize, usize)> {
        (k < self.grains()).then(|| (self.column_i(k % self.width()), k / self.width()))
    }

    /// The wall whose grains are in column `i`, if any.
    #[must_use]
    pub fn wall_at(&self, i: isize) -> Option<Side> {
        let l = isize::try_from(self.half_width).ok()?;
        if i == -l {
            Some(Side::Left)
        } else if i == l {
            Some(Side::Right)
        } else {
            None
        }
    }

    /// The column of the wall grains of `side`: `-L` or `+L`.
    #[must_use]
    pub fn wall_column(&self, side: Side) -> isize {
        let l = isize::try_from(self.half_width).unwrap_or(isize::MAX);
        match side {
            Side::Left => -l,
            Side::Right => l,
        }
    }

    /// The upper-left and upper-right neighbours of grain `(i, n)`, `(i - 1, n + 1)`
    /// and `(i + 1, n + 1)`, each `None` where it is outside the lattice (into a wall,
    /// or past the top row, where load reaches the free surface).
    #[must_use]
    pub fn upper_neighbours(&self, i: isize, n: usize) -> [Option<(isize, usize)>; 2] {
        let up = n.checked_add(1).filter(|&m| m <= self.height);
        let at = |di: isize| {
            let m = up?;
            let c = i.checked_add(di)?;
            self.column(c).map(|_| (c, m))
        };
        [at(-1), at(1)]
    }

    /// The sub-lattice of grain `(i, n)`: `(i + n) mod 2` (0 or 1). Load never passes
    /// from one sub-lattice to the other.
    #[must_use]
    pub fn parity(&self, i: isize, n: usize) -> usize {
        ((i.rem_euclid(2) as usize) + n % 2) % 2
    }
}

/// One of the two walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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

    /// `0` for the left wall, `1` for the right one (the order of the wall numbers).
    pub(crate) fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// The propagator's vector width in `f64` lanes: rows are padded to a multiple of it so
/// that the kernel runs without edge cases.
pub(crate) const LANES: usize = 8;

/// `W` rounded up to a multiple of [`LANES`].
pub(crate) const fn padded(width: usize) -> usize {
    width.div_ceil(LANES) * LANES
}

/// One random number of the configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Number {
    /// The coefficient `q(i, n)` of grain `(i, n)` (wall grains `i = +-L` included).
    Grain {
        /// The column, `-L ..= L`.
        i: isize,
        /// The row, `0 ..= H`.
        n: usize,
    },
    /// The wall number `a(side, n)` of the wall grain of row `n`.
    Wall {
        /// Which wall.
        side: Side,
        /// The row, `0 ..= H`.
        n: usize,
    },
}

impl Number {
    /// The row `n` of the number.
    #[must_use]
    pub fn row(self) -> usize {
        match self {
            Number::Grain { n, .. } | Number::Wall { n, .. } => n,
        }
    }

    /// Whether this is a wall number `a(side, n)`.
    #[must_use]
    pub fn is_wall_number(self) -> bool {
        matches!(self, Number::Wall { .. })
    }
}

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Number::Grain { i, n } => write!(f, "q(i = {i}, n = {n})"),
            Number::Wall { side, n } => write!(f, "a({side:?}, n = {n})"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Geometry, Side};

    #[test]
    fn indices_walls_neighbours_and_parity_agree_with_the_model() {
        for (l, h) in [(1, 1), (2, 3), (5, 0), (7, 13)] {
            let g = Geometry::new(l, h);
            let li = l as isize;
            assert_eq!(g.width(), 2 * l + 1);
            assert_eq!(g.random_numbers(), (2 * l + 3) * (h + 1));
            // Every grain has one index, row by row, and back.
            let mut k = 0;
            for n in 0..=h {
                for i in -li..=li {
                    assert_eq!(g.grain_index(i, n), Some(k));
                    assert_eq!(g.grain_at(k), Some((i, n)));
                    k += 1;
                }
            }
            assert_eq!(k, g.grains());
            assert_eq!(g.grain_at(k), None);
            assert_eq!(g.grain_index(li + 1, 0), None);
            assert_eq!(g.grain_index(-li - 1, 0), None);
            assert_eq!(g.grain_index(0, h + 1), None);
            assert_eq!(g.grain_index(isize::MIN, 0), None);
            // The walls.
            assert_eq!(g.wall_at(-li), Some(Side::Left));
            assert_eq!(g.wall_at(li), Some(Side::Right));
            assert_eq!(g.wall_at(0).is_some(), l == 0);
            assert_eq!(g.wall_column(Side::Left), -li);
            // Neighbours: (i -+ 1, n + 1) inside, none past a wall or the top row, and
            // the same parity (the sub-lattices never exchange load).
            for n in 0..=h {
                for i in -li..=li {
                    let [left, right] = g.upper_neighbours(i, n);
                    assert_eq!(left, (n < h && i > -li).then_some((i - 1, n + 1)));
                    assert_eq!(right, (n < h && i < li).then_some((i + 1, n + 1)));
                    for (c, m) in [left, right].into_iter().flatten() {
                        assert_eq!(g.parity(c, m), g.parity(i, n));
                    }
                }
            }
        }
        assert_eq!(Geometry::new(3, 3).parity(-3, 0), 1);
        assert_eq!(Geometry::new(3, 3).parity(-3, 1), 0);
    }
}
