//! Inputs shared by the tests: awkward floats for property tests, a wall rule that
//! returns a fixed fraction, and the parameters most tests build.

use arching::{Params, WallGrain, WallRule};
use proptest::prelude::*;

/// Any f64 at all, with the awkward values over-represented: NaN of both signs, the
/// infinities, signed zeros, 1 and just above it, the smallest normal and subnormal,
/// a quarter of the smallest normal, the largest and 1e300.
pub fn raw_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => any::<f64>(),
        4 => -2.0..3.0f64,
        1 => Just(f64::NAN),
        1 => Just(-f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1.0),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(f64::MIN_POSITIVE / 4.0),
        1 => Just(5e-324),
        1 => Just(1.0 + f64::EPSILON),
        1 => Just(1e300),
    ]
}

/// A wall rule that sends the fraction it holds into the wall, whatever the grain (an
/// invalid fraction tests the rule's check).
#[derive(Debug, Clone, Copy)]
pub struct FixedWall(pub f64);

impl WallRule for FixedWall {
    fn wall_fraction(&self, _grain: &WallGrain) -> f64 {
        self.0
    }
}

/// Parameters of half-width `l`, height `h`, threshold `rc` and jamming ability
/// `alpha` (the others at their defaults).
pub fn lattice_params(l: usize, h: usize, rc: f64, alpha: f64) -> Params {
    Params::builder()
        .with_half_width(l)
        .with_height(h)
        .with_threshold(rc)
        .with_alpha(alpha)
        .build()
        .expect("valid parameters")
}
