//! Every copy of the row kernel gives the scalar definition's bits.

use super::*;
use crate::simd::{Kernel, Simd};
use rand::{RngExt, SeedableRng};

/// A row's six inputs, owned, for the tests that make random rows.
pub(super) struct Inputs {
    pub(super) plus: Vec<f64>,
    pub(super) minus: Vec<f64>,
    pub(super) q: Vec<f64>,
    pub(super) bulk: Vec<f64>,
    pub(super) side: Vec<f64>,
    pub(super) keep: Vec<f64>,
}

impl Inputs {
    /// A pass's layout: bulk grains between the wall grains `0` and `width - 1`, then
    /// padding (`keep` zero), so that whole chunks are plain.
    pub(super) fn pass_layout(&mut self, width: usize) {
        self.bulk.fill(0.0);
        self.keep.fill(0.0);
        if width > 2 {
            self.bulk[1..width - 1].fill(1.0);
        }
        self.keep[..width].fill(f64::from_bits(u64::MAX));
    }

    /// The row these inputs make with threshold `rc` and wall numbers `wall_q`.
    pub(super) fn row(&self, rc: f64, wall_q: [f64; 2]) -> RowIn<'_> {
        RowIn {
            plus: &self.plus,
            minus: &self.minus,
            q: &self.q,
            bulk: &self.bulk,
            side: &self.side,
            keep: &self.keep,
            rc,
            wall_q,
            plain: plain_grains(&self.bulk, &self.keep),
        }
    }
}

/// `2^-54` is the last threshold whose constant rounds to 1, and for it and
/// every smaller one the tests with `c = 1` are the exact rule.
#[test]
fn tiny_thresholds_have_the_constant_one() {
    assert_eq!(TINY_THRESHOLD, 2f64.powi(-54));
    assert_eq!(rule_constant(TINY_THRESHOLD), 1.0);
    assert_eq!(rule_constant(f64::from_bits(1)), 1.0);
    let above = f64::from_bits(TINY_THRESHOLD.to_bits() + 1);
    assert!(rule_constant(above) > 1.0);
    // The smallest ratio (m - p) / (m + p) of two distinct doubles, at
    // m = 1, p = 1 - 2^-53, exceeds 2^-54: 2^54 (m - p) > m + p, all exact.
    let (m, p) = (1.0f64, 1.0 - f64::EPSILON / 2.0);
    assert_eq!((m - p) * 2f64.powi(54), 2.0);
    assert!(2.0 - m > p);
}

/// Rows with zeros, equal inputs, one-sided inputs and random loads, for every
/// threshold regime.
#[test]
fn every_copy_gives_the_same_bits() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    let stride = 64;
    for trial in 0..2000 {
        let mut inputs = Inputs {
            plus: vec![0.0; stride],
            minus: vec![0.0; stride],
            q: vec![0.5; stride],
            bulk: vec![0.0; stride],
            side: vec![0.0; stride],
            keep: vec![0.0; stride],
        };
        for j in 0..stride {
            inputs.side[j] = [-1.0, 0.0, 1.0][rng.random_range(0..3usize)];
            if rng.random::<bool>() {
                inputs.keep[j] = f64::from_bits(u64::MAX);
            }
            let kind: u32 = rng.random_range(0..5);
            let x: f64 = rng.random::<f64>() * 2f64.powi(-rng.random_range(0..1100));
            let y: f64 = rng.random();
            (inputs.plus[j], inputs.minus[j]) = match kind {
                0 => (0.0, 0.0),
                1 => (x, 0.0),
                2 => (0.0, x),
                3 => (x, x),
                _ => (x, y),
            };
            inputs.q[j] = rng.random();
            inputs.bulk[j] = f64::from(u8::from(rng.random::<bool>()));
        }
        if trial % 3 == 0 {
            // Copies take their plain path on the inner vectors.
            inputs.pass_layout(rng.random_range(1..=stride));
        }
        let rc = [
            0.0,
            0.25,
            0.5,
            1.0,
            2.0,
            1e-300,
            TINY_THRESHOLD,
            TINY_THRESHOLD * (1.0 + f64::EPSILON),
            2f64.powi(-40),
            f64::from_bits(1),
        ][trial % 10];
        let (mut p1, mut m1) = (vec![0.0; stride], vec![0.0; stride]);
        let row = inputs.row(rc, [rng.random(), rng.random()]);
        let plus = &inputs.plus;
        let minus = &inputs.minus;
        let mut lanes1 = [0.0; LANES];
        let r1 = scalar::row(&row, &mut p1, &mut m1, &mut lanes1);
        // The shifted layout: next_plus[j] is grain j + 1's left output.
        for j in 0..stride - 1 {
            let w = plus[j + 1] + minus[j + 1];
            assert!(p1[j] <= w && p1[j] >= 0.0);
        }
        for kernel in Kernel::available() {
            let name = kernel.name();
            let kernel = RowKernel(Simd::new(kernel).expect("available"));
            let (mut p2, mut m2) = (vec![0.0; stride], vec![0.0; stride]);
            let mut lanes2 = [0.0; LANES];
            let r2 = kernel.run(&row, &mut p2, &mut m2, &mut lanes2);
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
