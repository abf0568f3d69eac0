//! The resolution of the default q law: 32 random bits per coefficient
//! ([`UniformQ`](arching::UniformQ)) against 52 bits, on the same configurations.
//!
//! Each configuration is drawn once as 64-bit words; its 52-bit version uses
//! `open01(word)`, its 32-bit version `open01_u32(word >> 32)`, the grid cell of the
//! 52-bit value (the two differ by less than `2^-33`). A stick or slip probability can
//! differ between the two laws by at most the fraction of configurations whose outcome
//! differs, which is counted here directly at the paper's critical point.

use arching::coefficients::{open01, open01_u32};
use arching::{Lattice, Params, Propagator, UniformQ};
use rand::{Rng, SeedableRng};

/// Configurations compared.
const CONFIGURATIONS: u64 = 100_000;

#[test]
fn thirty_two_bit_coefficients_give_the_same_outcomes() {
    let params = Params::builder()
        .with_alpha(0.838)
        .build()
        .expect("the paper's critical point");
    let mut propagator = Propagator::new(&params);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(32);
    let (mut slips, mut differ) = (0u64, 0u64);
    let mut max_change = 0.0f64;
    for _ in 0..CONFIGURATIONS {
        let words: Vec<u64> = (0..params.grains()).map(|_| rng.next_u64()).collect();
        let walls: Vec<[f64; 2]> = (0..params.rows())
            .map(|_| [open01(rng.next_u64()), open01(rng.next_u64())])
            .collect();
        let fine: Vec<f64> = words.iter().map(|&x| open01(x)).collect();
        let coarse: Vec<f64> = words
            .iter()
            .map(|&x| open01_u32((x >> 32) as u32))
            .collect();
        let fine = Lattice::from_parts(&params, UniformQ, fine, walls.clone()).unwrap();
        let coarse = Lattice::from_parts(&params, UniformQ, coarse, walls).unwrap();
        let a = propagator.propagate(&fine, 1.0).unwrap();
        let b = propagator.propagate(&coarse, 1.0).unwrap();
        slips += u64::from(a.transmits());
        differ += u64::from(a.transmits() != b.transmits());
        max_change = max_change.max((a.free_surface() - b.free_surface()).abs());
    }
    println!(
        "{CONFIGURATIONS} configurations: {slips} slip, {differ} differ between 32 and 52 \
         bits; largest change of F_fs / F: {max_change:e}"
    );
    // Zero differences in n configurations bounds the bias at 3 / n = 3e-5 (95%). A law
    // change that mattered at the level of the paper's error bars (1e-3) would give ~100
    // here.
    assert_eq!(
        differ, 0,
        "outcomes that depend on the bits beyond the 32nd"
    );
    // The transmitted fraction moves with the q, each by less than 2^-33 = 1.2e-10:
    // measured 9.5e-11 at most, bounded here at ten times that.
    assert!(max_change < 1e-9, "F_fs moved by {max_change}");
    // Not a vacuous comparison: at the critical point most fresh configurations slip
    // (p_s = 0.835 in BENCHMARKS.md) and many stick, so both outcomes are tested.
    assert!(slips > CONFIGURATIONS / 2 && slips < CONFIGURATIONS * 99 / 100);
}
