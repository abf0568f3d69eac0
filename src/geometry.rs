//! The geometry facts every layer needs, with no dependence on any of them: the two
//! walls, the numbers of a configuration, and the lane width rows are padded to.

use core::fmt;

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
