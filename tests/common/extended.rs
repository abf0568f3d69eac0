//! An exact-support oracle: the literal propagation rules of docs/MODEL.md section 3 with every load
//! held as its own extended float (an `f64` mantissa and an `i64` exponent per grain),
//! so no load underflows on any lattice this crate can allocate. Anchoring walls only.

#![allow(dead_code)]

use arching::{Lattice, Side};

/// `m * 2^e` with `m` in `[0.5, 1)` (or `m = 0`): a double with an unbounded exponent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ext {
    m: f64,
    e: i64,
}

fn pow2(mut x: f64, mut e: i64) -> f64 {
    while e > 1000 {
        x *= f64::powi(2.0, 1000);
        e -= 1000;
    }
    while e < -1000 {
        x *= f64::powi(2.0, -1000);
        e += 1000;
    }
    x * f64::powi(2.0, e as i32)
}

impl Ext {
    pub const ZERO: Ext = Ext { m: 0.0, e: 0 };

    /// Normalises `m * 2^e` (`m` finite, any magnitude representable as an f64).
    fn new(mut m: f64, mut e: i64) -> Ext {
        if m == 0.0 {
            return Ext::ZERO;
        }
        // Bring subnormal mantissas into the normal range first.
        if m.abs() < f64::MIN_POSITIVE {
            m *= f64::powi(2.0, 100);
            e -= 100;
        }
        let bits = m.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as i64 - 1022;
        let mant = f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52));
        Ext {
            m: mant,
            e: e + exp,
        }
    }

    pub fn from_f64(x: f64) -> Ext {
        Ext::new(x, 0)
    }

    pub fn is_zero(self) -> bool {
        self.m == 0.0
    }

    pub fn to_f64(self) -> f64 {
        pow2(self.m, self.e)
    }

    /// `log2` of the value (`-inf` for zero).
    pub fn log2(self) -> f64 {
        if self.m == 0.0 {
            f64::NEG_INFINITY
        } else {
            self.m.abs().log2() + self.e as f64
        }
    }

    pub fn scale(self, q: f64) -> Ext {
        Ext::new(self.m * q, self.e)
    }

    pub fn add(self, other: Ext) -> Ext {
        if self.is_zero() {
            return other;
        }
        if other.is_zero() {
            return self;
        }
        let (big, small) = if self.e >= other.e {
            (self, other)
        } else {
            (other, self)
        };
        Ext::new(big.m + pow2(small.m, small.e - big.e), big.e)
    }

    pub fn sub(self, other: Ext) -> Ext {
        self.add(Ext {
            m: -other.m,
            e: other.e,
        })
    }

    /// `self / other` as a double (`other` nonzero).
    pub fn ratio(self, other: Ext) -> f64 {
        pow2(self.m / other.m, self.e - other.e)
    }
}

/// Loads `w[n][j]` of the configuration under unit injection per bottom grain.
pub fn loads<D>(lattice: &Lattice<D>, rc: f64, alpha: f64) -> Vec<Vec<Ext>> {
    let l = lattice.half_width() as isize;
    let width = lattice.width();
    let h = lattice.height();
    let mut plus = vec![Ext::ZERO; width];
    let mut minus = vec![Ext::ZERO; width];
    let mut out = Vec::with_capacity(h + 1);
    for n in 0..=h {
        let mut next_plus = vec![Ext::ZERO; width];
        let mut next_minus = vec![Ext::ZERO; width];
        let mut row = Vec::with_capacity(width);
        for j in 0..width {
            let i = j as isize - l;
            let w = if n == 0 {
                Ext::from_f64(1.0)
            } else {
                plus[j].add(minus[j])
            };
            row.push(w);
            if w.is_zero() {
                continue;
            }
            let q = lattice.q(i, n).unwrap();
            let (left, right) = if i == -l || i == l {
                let side = if i == -l { Side::Left } else { Side::Right };
                let anchored = lattice.wall_number(side, n).unwrap() < alpha;
                let outward = if side == Side::Left { q } else { 1.0 - q };
                let inward = if anchored {
                    Ext::ZERO
                } else {
                    w.sub(w.scale(outward))
                };
                match side {
                    Side::Left => (Ext::ZERO, inward),
                    Side::Right => (inward, Ext::ZERO),
                }
            } else {
                let (wp, wm) = (plus[j], minus[j]);
                let right_all = n > 0 && wm.sub(wp).ratio(w) >= rc;
                let left_all = n > 0 && wp.sub(wm).ratio(w) >= rc;
                if right_all && !left_all {
                    (Ext::ZERO, w)
                } else if left_all && !right_all {
                    (w, Ext::ZERO)
                } else {
                    (w.scale(q), w.sub(w.scale(q)))
                }
            };
            if j > 0 {
                next_plus[j - 1] = left;
            }
            if j + 1 < width {
                next_minus[j + 1] = right;
            }
        }
        out.push(row);
        plus = next_plus;
        minus = next_minus;
    }
    out
}
