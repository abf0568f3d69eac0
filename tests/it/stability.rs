//! Numerical stability at extreme sizes and forces, exact support, and the integer
//! counters (issue 5). Every case here runs in `cargo test`; the sizes are the ones the
//! issue asks for (H = 1e5 at L = 10, L = 2000 at b = 1), which the optimised propagator
//! handles in well under a second each.

use crate::common;

use arching::{
    AnchoringWall, DefaultRng, FrictionWall, Lattice, Params, Propagator, ReflectingWall, WallRule,
};
use common::extended;
use common::reference::{self, RefWall};
use rand::SeedableRng;

use crate::common::inputs::lattice_params as params;

/// Conservation and finiteness of a balance.
fn check_balance<W: WallRule>(params: &Params, wall: W, seeds: std::ops::Range<u64>) -> usize {
    let mut transmitting = 0;
    let mut propagator = Propagator::with_wall(params, wall);
    for seed in seeds {
        let mut rng = DefaultRng::seed_from_u64(seed);
        let lattice = Lattice::uniform(params, &mut rng).unwrap();
        let b = propagator.propagate(&lattice, 1.0).unwrap();
        assert!(b.walls().is_finite() && b.free_surface().is_finite());
        assert!(b.walls() >= 0.0 && b.free_surface() >= 0.0);
        assert!(
            b.conservation_error() <= 1e-10,
            "conservation error {} at L = {}, H = {}",
            b.conservation_error(),
            params.half_width(),
            params.height()
        );
        transmitting += usize::from(b.transmits());
    }
    transmitting
}

#[test]
fn deep_lattice_h_1e5_conserves() {
    // L = 10, H = 100,000: 2.1 million grains.
    for (rc, alpha) in [(0.5, 0.0), (2.0, 0.0), (0.5, 0.5), (f64::INFINITY, 1.0)] {
        check_balance(&params(10, 100_000, rc, alpha), AnchoringWall, 0..3);
    }
    check_balance(
        &params(10, 100_000, 2.0, 0.0),
        FrictionWall::new(0.01).unwrap(),
        0..2,
    );
    // Reflecting walls: everything must reach the top, through 1e5 rows.
    let p = params(10, 100_000, 2.0, 0.0);
    assert_eq!(check_balance(&p, ReflectingWall, 0..2), 2);
}

#[test]
fn wide_lattice_l_2000_conserves() {
    // L = 2000, b = 1: 4001 x 4001 = 16 million grains.
    let p = Params::builder()
        .with_half_width(2000)
        .with_aspect_ratio(1.0)
        .build()
        .unwrap();
    assert_eq!(p.grains(), 4001 * 4001);
    check_balance(&p, AnchoringWall, 0..1);
    let off = p.to_builder().with_threshold(2.0).build().unwrap();
    assert_eq!(check_balance(&off, ReflectingWall, 1..2), 1);
}

/// A lattice deep enough that a plain-f64 propagation underflows: the support of our
/// field must equal the extended-exponent oracle's, grain by grain, and so must the
/// loads (compared as log2, since they are far below the smallest double).
#[test]
fn exact_support_where_naive_products_underflow() {
    let mut checked_deep = 0;
    for (seed, (l, h, rc, alpha)) in [
        (3usize, 10_000usize, 2.0, 0.0),
        (3, 3000, 0.5, 0.0),
        (5, 5000, 0.8, 0.1),
        (2, 4000, 2.0, 0.3),
        (3, 9000, 2.0, 0.3),
        (4, 8000, 0.9, 0.3),
        (4, 3000, 1.0, 0.0),
    ]
    .into_iter()
    .enumerate()
    {
        let p = params(l, h, rc, alpha);
        let mut rng = DefaultRng::seed_from_u64(seed as u64 + 100);
        let lattice = Lattice::uniform(&p, &mut rng).unwrap();
        let width = lattice.width() as f64;
        let field = Propagator::new(&p).field(&lattice, width).unwrap();
        let oracle = extended::loads(&lattice, rc, alpha);
        let naive = reference::propagate(&lattice, width, rc, RefWall::Anchoring { alpha });
        let (mut ours, mut exact, mut plain) = (0usize, 0usize, 0usize);
        let mut deepest = f64::INFINITY;
        for (n, (oracle_row, naive_row)) in oracle.iter().zip(&naive.loads).enumerate() {
            for (j, (&e, &plain_load)) in oracle_row.iter().zip(naive_row).enumerate() {
                let i = j as isize - l as isize;
                assert_eq!(
                    field.is_loaded(i, n),
                    !e.is_zero(),
                    "support at ({i}, {n}), case {seed}"
                );
                ours += usize::from(field.is_loaded(i, n));
                exact += usize::from(!e.is_zero());
                plain += usize::from(plain_load > 0.0);
                if !e.is_zero() {
                    let ours_log2 = field.log2_load(i, n).unwrap();
                    assert!(
                        (ours_log2 - e.log2()).abs() <= 1e-9 * e.log2().abs().max(1.0),
                        "log2 load at ({i}, {n}): {ours_log2} vs {}",
                        e.log2()
                    );
                    deepest = deepest.min(e.log2());
                }
            }
        }
        assert_eq!(ours, exact);
        if deepest < -1100.0 {
            // The oracle's loads go below the smallest subnormal: the plain-f64
            // reference must have lost part of the support, which shows this case tests
            // something.
            assert!(
                plain < exact,
                "case {seed}: plain f64 kept the whole support"
            );
            checked_deep += 1;
        }
    }
    assert!(
        checked_deep >= 3,
        "only {checked_deep} cases reached below 2^-1100"
    );
}

#[test]
fn forces_from_1e_minus_300_to_1e300_scale_linearly() {
    let p = params(8, 16, 0.5, 0.85);
    let mut propagator = Propagator::new(&p);
    let mut transmitting = 0;
    for seed in 0..40 {
        let mut rng = DefaultRng::seed_from_u64(seed);
        let lattice = Lattice::uniform(&p, &mut rng).unwrap();
        let unit = propagator.propagate(&lattice, 1.0).unwrap();
        transmitting += usize::from(unit.transmits());
        for exp in (-300..=300).step_by(25) {
            // The decimal literal itself (`10f64.powi(300)` rounds above 1e300).
            let force: f64 = format!("1e{exp}").parse().unwrap();
            let b = propagator.propagate(&lattice, force).unwrap();
            assert_eq!(b.transmits(), unit.transmits());
            for (got, per_unit) in [
                (b.walls(), unit.walls()),
                (b.free_surface(), unit.free_surface()),
            ] {
                assert!(got.is_finite());
                if per_unit > 0.0 {
                    assert!(got > 0.0, "underflow to zero at F = {force:e}");
                    let rel = (got / force - per_unit).abs() / per_unit;
                    assert!(rel <= 1e-12, "nonlinear by {rel:e} at F = {force:e}");
                } else {
                    assert_eq!(got, 0.0);
                }
            }
            assert!(b.conservation_error() <= 1e-12);
        }
    }
    assert!(
        (5..35).contains(&transmitting),
        "need both kinds of configuration: {transmitting}"
    );
}

#[cfg(feature = "serde")]
mod counters {
    use arching::{Error, Params, Phase, StickSlipProcess};

    /// A process with its counters set through a checkpoint (the only way in).
    fn at(alpha: f64, k: u64, t: u64) -> StickSlipProcess {
        let p = Params::builder()
            .with_half_width(5)
            .with_alpha(alpha)
            .build()
            .unwrap();
        let process = StickSlipProcess::new(p, 9).unwrap();
        let mut v = serde_json::to_value(&process).unwrap();
        v["k"] = serde_json::json!(k);
        v["t"] = serde_json::json!(t);
        v["last_return"] = serde_json::json!(t);
        // A state a run reaches: the last step a tested stick (k >= 2, k <= t).
        v["last_tested"] = serde_json::json!("Stick");
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn counters_beyond_2_pow_32() {
        let (k0, t0) = (1u64 << 40, (1u64 << 41) + 3);
        let mut process = at(1.0, k0, t0);
        let mut sticks = 0;
        for _ in 0..1000 {
            let s = process.step().unwrap();
            sticks += u64::from(s.phase == Phase::Stick);
            assert_eq!(s.force, s.k as f64);
        }
        assert_eq!(process.t(), t0 + sticks);
        assert_eq!(process.k(), k0 + sticks - (1000 - sticks));
    }

    /// Steps until the first error; every step before it must be a slip (a stick at
    /// the maximum would be the overflow itself).
    fn first_error(process: &mut StickSlipProcess) -> Error {
        loop {
            match process.step() {
                Ok(s) => assert_eq!(s.phase, Phase::Slip),
                Err(e) => return e,
            }
        }
    }

    #[test]
    fn overflow_is_an_error_not_a_wrap() {
        // alpha = 1 at R_c = 0.5 sticks (practically always): k and t grow.
        // k <= t in every run (a checkpoint with k > t is refused), so k overflows
        // together with t; k is checked first.
        let mut process = at(1.0, u64::MAX, u64::MAX);
        let err = first_error(&mut process);
        assert!(matches!(
            err,
            Error::Overflow {
                counter: "force index k",
                value: u64::MAX
            }
        ));
        assert_eq!(process.k(), u64::MAX, "state unchanged by the failed step");
        let mut process = at(1.0, 5, u64::MAX);
        let err = first_error(&mut process);
        assert!(matches!(
            err,
            Error::Overflow {
                counter: "time index t",
                ..
            }
        ));
        assert_eq!(process.t(), u64::MAX);
    }
}
