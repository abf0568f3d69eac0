//! Unit tests of `propagator`.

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
    let run = |kernel: Kernel| {
        let mut on = Propagator::with_wall(params, wall.clone())
            .with_kernel(kernel)
            .expect("available");
        let balance = on.propagate(lattice, force).map(|b| bits(&b));
        (balance, on.transmits(lattice).ok())
    };
    let want = run(Kernel::Scalar);
    for kernel in Kernel::available() {
        assert_eq!(
            run(kernel),
            want,
            "{kernel}, L = {}, H = {}",
            lattice.half_width(),
            lattice.height()
        );
    }
}

/// Every path (the register kernel where the CPU and width allow it) gives the
/// scalar path's bits, on random lattices of many widths, with ties, one-sided
/// inputs, early exits, rescaled deep lattices and every side rule.
#[test]
fn every_path_gives_the_scalar_bits() {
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
        let rc = [0.0, 0.25, 0.5, 1.0, 2.0, 0.7, 1e-300, 2f64.powi(-54)][trial % 8];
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
