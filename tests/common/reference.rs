//! A literal, slow reference propagator, written straight from docs/MODEL.md section 3.
//!
//! It shares nothing with `arching::Propagator` but the lattice's accessors: it walks
//! grain by grain, keeps the two incoming loads of every grain in their own arrays,
//! evaluates the arching rule in the division form of docs/MODEL.md section 3, and applies each wall
//! rule as its own literal rule (it does not call the crate's `WallRule` impls). The
//! optimised propagator must agree with it on random lattices.
//!
//! Shared by the tests (`mod common;`) and by the benches (`#[path]`), so that a speed-up
//! is a ratio measured in one run.

#![allow(dead_code)]

use arching::{Lattice, Side};

/// The side boundaries and wall rule, each stated literally.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RefWall {
    /// docs/MODEL.md section 3: anchored (all into the wall) if `a < alpha`, else the part aimed
    /// outside (`q` left, `1 - q` right) into the wall, the rest inwards.
    Anchoring { alpha: f64 },
    /// The wall takes `mu` of the load, the rest goes inwards.
    Friction { mu: f64 },
    /// Everything goes inwards.
    Reflecting,
    /// No walls: columns `-L` and `+L` are neighbours.
    Periodic,
}

/// The reference field: loads `w[n][j]` (column `j = i + L`), wall takes per row, totals.
#[derive(Debug, Clone)]
pub struct RefField {
    pub loads: Vec<Vec<f64>>,
    pub wall: Vec<[f64; 2]>,
    pub walls_total: f64,
    pub free_surface: f64,
}

/// Propagates `force` through `lattice` with threshold `rc` and wall rule `wall`.
pub fn propagate<D>(lattice: &Lattice<D>, force: f64, rc: f64, wall: RefWall) -> RefField {
    let l = lattice.half_width() as isize;
    let h = lattice.height();
    let width = (2 * l + 1) as usize;
    let periodic = wall == RefWall::Periodic;
    // w_plus[n][j]: load received from the lower-right neighbour (i + 1, n - 1);
    // w_minus[n][j]: load received from the lower-left neighbour (i - 1, n - 1).
    let mut w_plus = vec![vec![0.0f64; width]; h + 1];
    let mut w_minus = vec![vec![0.0f64; width]; h + 1];
    let mut loads = vec![vec![0.0f64; width]; h + 1];
    let mut wall_take = vec![[0.0f64; 2]; h + 1];
    let mut walls_total = 0.0;
    let mut free_surface = 0.0;

    for n in 0..=h {
        for j in 0..width {
            let i = j as isize - l;
            let w = if n == 0 {
                force / width as f64
            } else {
                w_plus[n][j] + w_minus[n][j]
            };
            loads[n][j] = w;
            if w <= 0.0 {
                continue;
            }
            let q = lattice.q(i, n).unwrap();
            let is_wall = !periodic && (i == -l || i == l);
            // (to upper-left, to upper-right, to the wall)
            let (up_left, up_right, to_wall) = if is_wall {
                let side = if i == -l { Side::Left } else { Side::Right };
                let a = lattice.wall_number(side, n).unwrap();
                let outward = if side == Side::Left { q } else { 1.0 - q };
                let wall_part = match wall {
                    RefWall::Anchoring { alpha } => {
                        if a < alpha {
                            w
                        } else {
                            w * outward
                        }
                    }
                    RefWall::Friction { mu } => w * mu,
                    RefWall::Reflecting => 0.0,
                    RefWall::Periodic => unreachable!(),
                };
                let inward = w - wall_part;
                match side {
                    Side::Left => (0.0, inward, wall_part),
                    Side::Right => (inward, 0.0, wall_part),
                }
            } else if n == 0 {
                (w * q, w - w * q, 0.0)
            } else {
                let wp = w_plus[n][j];
                let wm = w_minus[n][j];
                let right_all = (wm - wp) / w >= rc;
                let left_all = (wp - wm) / w >= rc;
                if right_all && !left_all {
                    (0.0, w, 0.0)
                } else if left_all && !right_all {
                    (w, 0.0, 0.0)
                } else {
                    (w * q, w - w * q, 0.0)
                }
            };
            if is_wall {
                let s = if i == -l { 0 } else { 1 };
                wall_take[n][s] = to_wall;
                walls_total += to_wall;
            }
            if n == h {
                free_surface += up_left + up_right;
                continue;
            }
            // Upper-left neighbour (i - 1, n + 1) receives from its lower-right: w_plus.
            let left = if j == 0 {
                periodic.then_some(width - 1)
            } else {
                Some(j - 1)
            };
            if let Some(t) = left {
                w_plus[n + 1][t] += up_left;
            } else {
                assert_eq!(up_left, 0.0, "load sent out through the left wall");
            }
            // Upper-right neighbour (i + 1, n + 1) receives from its lower-left: w_minus.
            let right = if j == width - 1 {
                periodic.then_some(0)
            } else {
                Some(j + 1)
            };
            if let Some(t) = right {
                w_minus[n + 1][t] += up_right;
            } else {
                assert_eq!(up_right, 0.0, "load sent out through the right wall");
            }
        }
    }
    RefField {
        loads,
        wall: wall_take,
        walls_total,
        free_surface,
    }
}
