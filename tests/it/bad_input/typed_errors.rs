//! Construction and erroneous usage: every invalid input gives its own [`Error`]
//! variant, whose message names the parameter and the value; no input makes the builder
//! (or any other checked entry point) panic, and `Ok` comes back exactly for valid
//! values.

use std::cell::Cell;

use arching::params::{
    MAX_BYTES, MAX_GRAINS, MAX_HALF_WIDTH, MAX_HEIGHT, MAX_STEP, MIN_STEP, memory_bytes,
};
use arching::{
    ConstantQ, DefaultRng, Error, ForceTrace, FrictionWall, Lattice, Observables, Params,
    ParamsBuilder, Propagator, StickFraction, StickSlipProcess, UniformQ,
};
use proptest::prelude::*;

use crate::common::inputs::{FixedWall, raw_f64};
use proptest::test_runner::RngSeed;
use rand::SeedableRng;
use rand_distr::Distribution;

/// Asserts that `result` is the error `matches` accepts, and that its message contains
/// every one of `words`.
#[track_caller]
fn assert_error<T: core::fmt::Debug>(
    result: Result<T, Error>,
    matches: impl Fn(&Error) -> bool,
    words: &[&str],
) {
    let err = result.expect_err("an error was expected");
    assert!(matches(&err), "wrong variant: {err:?}");
    let text = err.to_string();
    for w in words {
        assert!(text.contains(w), "message {text:?} does not name {w:?}");
    }
}

fn builder() -> ParamsBuilder {
    Params::builder()
}

#[test]
fn half_width() {
    for l in [0, MAX_HALF_WIDTH + 1, usize::MAX] {
        assert_error(
            builder().with_half_width(l).build(),
            |e| matches!(e, Error::HalfWidth { value, max } if *value == l && *max == MAX_HALF_WIDTH),
            &["half-width", &format!("L = {l}")],
        );
    }
}

#[test]
fn height() {
    for h in [0, MAX_HEIGHT + 1, usize::MAX] {
        assert_error(
            builder().with_half_width(1).with_height(h).build(),
            |e| matches!(e, Error::Height { value, .. } if *value == h),
            &["height", &format!("H = {h}")],
        );
    }
    // From an aspect ratio: a finite b so large that round(2 b L) overflows any height.
    assert_error(
        builder()
            .with_half_width(1)
            .with_aspect_ratio(1e300)
            .build(),
        |e| matches!(e, Error::Height { .. }),
        &["height"],
    );
}

#[test]
fn aspect_ratio() {
    for b in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.2] {
        // With L = 1, b = 0.2 gives round(0.4) = 0 rows above the bottom one.
        let result = builder().with_half_width(1).with_aspect_ratio(b).build();
        assert_error(
            result,
            |e| matches!(e, Error::AspectRatio { value } if value.to_bits() == b.to_bits()),
            &["aspect ratio", &format!("b = {b}")],
        );
    }
    // b = 0.25 with L = 1: round(0.5) = 1 is a valid height.
    assert_eq!(
        builder()
            .with_half_width(1)
            .with_aspect_ratio(0.25)
            .build()
            .unwrap()
            .height(),
        1
    );
}

#[test]
fn lattice_too_large() {
    // 20,001 x 10,001 grains: over 1.6 GB with the padding and the propagator.
    let bytes = memory_bytes(10_000, 10_000);
    assert_eq!(bytes, 10_001 * (20_008 * 8 + 16) + 56 * 20_008);
    assert_error(
        builder()
            .with_half_width(10_000)
            .with_height(10_000)
            .build(),
        |e| matches!(e, Error::LatticeTooLarge { half_width: 10_000, height: 10_000, bytes: b, max } if *b == bytes && *max == MAX_BYTES),
        &["L = 10000, H = 10000", &format!("{bytes} bytes")],
    );
}

#[test]
fn threshold() {
    for rc in [-0.1, -f64::MIN_POSITIVE, f64::NAN, f64::NEG_INFINITY] {
        assert_error(
            builder().with_threshold(rc).build(),
            |e| matches!(e, Error::Threshold { value } if value.to_bits() == rc.to_bits()),
            &["R_c", &format!("{rc}")],
        );
    }
    for rc in [0.0, 0.5, 1.0, 1.5, f64::INFINITY] {
        assert!(builder().with_threshold(rc).build().is_ok(), "R_c = {rc}");
    }
}

#[test]
fn alpha() {
    for a in [
        -0.1,
        1.0 + f64::EPSILON,
        f64::NAN,
        f64::INFINITY,
        -f64::INFINITY,
    ] {
        assert_error(
            builder().with_alpha(a).build(),
            |e| matches!(e, Error::Alpha { value } if value.to_bits() == a.to_bits()),
            &["alpha", &format!("alpha = {a}")],
        );
    }
}

#[test]
fn noise() {
    for p in [-0.1, 1.5, f64::NAN, f64::INFINITY] {
        assert_error(
            builder().with_noise(p).build(),
            |e| matches!(e, Error::Noise { value } if value.to_bits() == p.to_bits()),
            &["noise", &format!("p = {p}")],
        );
    }
    // The same check at the lattice's fraction-p redraw.
    let params = builder().with_half_width(2).with_height(2).build().unwrap();
    let mut rng = DefaultRng::seed_from_u64(1);
    let mut lattice = Lattice::uniform(&params, &mut rng).unwrap();
    for p in [-0.5, 2.0, f64::NAN] {
        assert_error(
            lattice.redraw_fraction(p, &mut rng),
            |e| matches!(e, Error::Noise { .. }),
            &["noise", &format!("p = {p}")],
        );
    }
}

#[test]
fn force_and_time_steps() {
    // f64::MAX passed on main, and five steps later the force and time were infinite.
    for x in [
        0.0,
        -0.0,
        -1.0,
        f64::NAN,
        f64::INFINITY,
        f64::MAX,
        1.1e150,
        9e-151,
        5e-324,
    ] {
        assert_error(
            builder().with_force_step(x).build(),
            |e| matches!(e, Error::ForceStep { value } if value.to_bits() == x.to_bits()),
            &["force step", &format!("dF = {x}")],
        );
        assert_error(
            builder().with_time_step(x).build(),
            |e| matches!(e, Error::TimeStep { value } if value.to_bits() == x.to_bits()),
            &["time step", &format!("dt = {x}")],
        );
    }
}

/// A q law that behaves until it is told to produce `bad`.
#[derive(Debug)]
struct Switch {
    bad: f64,
    on: Cell<bool>,
}

impl Distribution<f64> for Switch {
    fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if self.on.get() {
            self.bad
        } else {
            UniformQ.sample(rng)
        }
    }
}

impl arching::QLaw for Switch {}

#[test]
fn coefficient() {
    let params = builder().with_half_width(3).with_height(5).build().unwrap();
    let mut rng = DefaultRng::seed_from_u64(2);
    for bad in [1.5, -0.25, f64::NAN, f64::INFINITY] {
        let word = format!("q = {bad}");
        // At construction.
        let law = Switch {
            bad,
            on: Cell::new(true),
        };
        assert_error(
            Lattice::new(&params, law, &mut rng),
            |e| matches!(e, Error::Coefficient { value } if value.to_bits() == bad.to_bits()),
            &["q law", &word],
        );
        // At a full redraw and at a fraction-p redraw, each on a fully drawn lattice.
        for fraction in [None, Some(0.5)] {
            let law = Switch {
                bad,
                on: Cell::new(false),
            };
            let mut lattice = Lattice::new(&params, law, &mut rng).unwrap();
            lattice.law().on.set(true);
            let result = match fraction {
                None => lattice.redraw_all(&mut rng),
                Some(p) => lattice.redraw_fraction(p, &mut rng),
            };
            assert_error(result, |e| matches!(e, Error::Coefficient { .. }), &[&word]);
        }
        // In a process: at construction, and at the first redraw.
        let law = Switch {
            bad,
            on: Cell::new(true),
        };
        assert!(matches!(
            StickSlipProcess::with_rules(
                params,
                law,
                arching::AnchoringWall,
                DefaultRng::seed_from_u64(3)
            ),
            Err(Error::Coefficient { .. })
        ));
        let law = Switch {
            bad,
            on: Cell::new(false),
        };
        let mut process = StickSlipProcess::with_rules(
            params,
            law,
            arching::AnchoringWall,
            DefaultRng::seed_from_u64(3),
        )
        .unwrap();
        process.lattice().law().on.set(true);
        let failed = (0..100).map(|_| process.step()).find(|r| r.is_err());
        assert!(
            matches!(failed, Some(Err(Error::Coefficient { .. }))),
            "{failed:?}"
        );
        // ConstantQ and the setters check the same way.
        assert_error(
            ConstantQ::new(bad),
            |e| matches!(e, Error::Coefficient { .. }),
            &[&word],
        );
        let mut lattice = Lattice::uniform(&params, &mut rng).unwrap();
        assert_error(
            lattice.set_q(0, 0, bad),
            |e| matches!(e, Error::GrainCoefficient { i: 0, n: 0, .. }),
            &[&format!("q(i = 0, n = 0) = {bad}")],
        );
    }
}

#[test]
fn friction() {
    for mu in [-0.1, 1.1, f64::NAN, f64::INFINITY] {
        assert_error(
            FrictionWall::new(mu),
            |e| matches!(e, Error::Friction { value } if value.to_bits() == mu.to_bits()),
            &["friction", &format!("mu = {mu}")],
        );
    }
    assert_eq!(FrictionWall::new(0.0).unwrap().mu(), 0.0);
    assert_eq!(FrictionWall::new(1.0).unwrap().mu(), 1.0);
}

/// A user rule returning a fixed fraction, valid or not.
#[test]
fn wall_fraction() {
    let params = builder().with_half_width(4).with_height(6).build().unwrap();
    let mut rng = DefaultRng::seed_from_u64(4);
    let lattice = Lattice::uniform(&params, &mut rng).unwrap();
    for f in [1.5, -0.5, f64::NAN, f64::INFINITY] {
        let mut p = Propagator::with_wall(&params, FixedWall(f));
        let word = format!("fraction {f}");
        let is_it = |e: &Error| matches!(e, Error::WallFraction { value, .. } if value.to_bits() == f.to_bits());
        assert_error(p.propagate(&lattice, 1.0), is_it, &["wall rule", &word]);
        assert_error(p.field(&lattice, 1.0), is_it, &[&word]);
        assert_error(p.transmits(&lattice), is_it, &[&word]);
        // In a process, the first tested step fails.
        let mut process = StickSlipProcess::with_rules(
            params,
            UniformQ,
            FixedWall(f),
            DefaultRng::seed_from_u64(5),
        )
        .unwrap();
        assert!(process.step().is_ok(), "the step at k = 0 does not look");
        assert!(matches!(process.step(), Err(Error::WallFraction { .. })));
    }
    // The ends of the range are fine.
    for f in [0.0, 1.0] {
        assert!(
            Propagator::with_wall(&params, FixedWall(f))
                .propagate(&lattice, 1.0)
                .is_ok()
        );
    }
}

#[test]
fn force() {
    let params = builder().with_half_width(4).with_height(6).build().unwrap();
    let mut rng = DefaultRng::seed_from_u64(6);
    let lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let mut p = Propagator::new(&params);
    for f in [
        -1.0,
        -f64::MIN_POSITIVE,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        let is_it =
            |e: &Error| matches!(e, Error::Force { value } if value.to_bits() == f.to_bits());
        let word = format!("F = {f}");
        assert_error(p.propagate(&lattice, f), is_it, &["force", &word]);
        assert_error(p.field(&lattice, f), is_it, &["force", &word]);
    }
    for f in [0.0, -0.0, 1e-300, 1.0, 1e300] {
        assert!(p.propagate(&lattice, f).is_ok(), "F = {f}");
    }
    // Positive forces below 1e-300 (subnormal ones included) are refused.
    for f in [9.9e-301, f64::MIN_POSITIVE, 1e-320, 5e-324] {
        assert!(
            matches!(p.propagate(&lattice, f), Err(Error::Force { .. })),
            "F = {f}"
        );
    }
    // Above 1e300 a finite force is either accepted or refused with Error::Force (the
    // upper end of the allowed range is being moved from f64::MAX to 1e300).
    for f in [1e301, f64::MAX] {
        let r = p.propagate(&lattice, f);
        assert!(
            matches!(r, Ok(_) | Err(Error::Force { .. })),
            "F = {f}: {r:?}"
        );
    }
}

#[test]
fn settings() {
    assert_error(
        ForceTrace::new(0),
        |e| matches!(e, Error::Setting { value: 0, .. }),
        &["decimation", "= 0"],
    );
    assert_error(
        StickFraction::new(0),
        |e| matches!(e, Error::Setting { value: 0, .. }),
        &["batch", "= 0"],
    );
    assert_error(
        Observables::new().with_trace(0),
        |e| matches!(e, Error::Setting { .. }),
        &["decimation"],
    );
    assert_error(
        Observables::new().with_batch(0),
        |e| matches!(e, Error::Setting { .. }),
        &["batch"],
    );
    assert!(ForceTrace::new(1).is_ok() && StickFraction::new(1).is_ok());
}

#[test]
fn other_checked_setters() {
    let params = builder().with_half_width(2).with_height(3).build().unwrap();
    let mut rng = DefaultRng::seed_from_u64(7);
    let mut lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let mut p = Propagator::new(&params);
    assert_error(
        p.set_alpha(1.5),
        |e| matches!(e, Error::Alpha { .. }),
        &["alpha = 1.5"],
    );
    assert!(p.set_alpha(0.25).is_ok());
    assert_error(
        lattice.set_wall_number(arching::Side::Left, 0, -0.5),
        |e| matches!(e, Error::WallNumber { row: 0, .. }),
        &["wall number", "-0.5"],
    );
    assert!(matches!(
        lattice.set_wall_number(arching::Side::Left, 4, 0.5),
        Err(Error::RowOutside { row: 4, height: 3 })
    ));
    assert!(matches!(
        lattice.set_q(3, 0, 0.5),
        Err(Error::GrainOutside { i: 3, n: 0, .. })
    ));
    assert!(matches!(
        Lattice::from_parts(&params, UniformQ, vec![0.5; 3], vec![[0.5; 2]; 4]),
        Err(Error::PartsLength {
            len: 3,
            expected: 20,
            ..
        })
    ));
}

// ---------------------------------------------------------------------------------------
// Arbitrary inputs never make the builder panic, and it accepts exactly the valid ones.

fn raw_usize() -> impl Strategy<Value = usize> {
    prop_oneof![
        4 => 0usize..200,
        2 => any::<usize>(),
        1 => Just(0),
        1 => Just(usize::MAX),
        1 => Just(MAX_HALF_WIDTH),
        1 => Just(MAX_HALF_WIDTH + 1),
        1 => Just(MAX_HEIGHT),
        1 => Just(MAX_HEIGHT + 1),
        1 => 1usize..20_000,
    ]
}

/// How the height is given.
#[derive(Debug, Clone, Copy)]
enum Shape {
    Default,
    Height(usize),
    AspectRatio(f64),
}

fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        1 => Just(Shape::Default),
        2 => raw_usize().prop_map(Shape::Height),
        2 => raw_f64().prop_map(Shape::AspectRatio),
        1 => (0.0..10.0f64).prop_map(Shape::AspectRatio),
    ]
}

/// Which invalid value the builder must report first (its documented order: `L`, `H` or
/// `b`, lattice size, `R_c`, `alpha`, `p`, `dF`, `dt`), or `None` if all are valid; with
/// the height that results.
fn first_invalid(
    l: Option<usize>,
    shape: Shape,
    rc: f64,
    alpha: f64,
    p: f64,
    df: f64,
    dt: f64,
) -> Result<usize, &'static str> {
    let l = l.unwrap_or(30);
    if l == 0 || l > MAX_HALF_WIDTH {
        return Err("L");
    }
    let h = match shape {
        Shape::Default | Shape::AspectRatio(_) => {
            let b = if let Shape::AspectRatio(b) = shape {
                b
            } else {
                1.0
            };
            if !(b.is_finite() && b > 0.0) {
                return Err("b");
            }
            // docs/MODEL.md section 1: H = round(2 b L).
            let h = (2.0 * b * l as f64).round();
            if h < 1.0 {
                return Err("b");
            }
            if h > MAX_HEIGHT as f64 {
                return Err("H");
            }
            h as usize
        }
        Shape::Height(h) => h,
    };
    if h == 0 || h > MAX_HEIGHT {
        return Err("H");
    }
    if memory_bytes(l, h) > MAX_BYTES {
        return Err("size");
    }
    if rc.is_nan() || rc < 0.0 {
        return Err("R_c");
    }
    if !(0.0..=1.0).contains(&alpha) {
        return Err("alpha");
    }
    if !(0.0..=1.0).contains(&p) {
        return Err("p");
    }
    if !(MIN_STEP..=MAX_STEP).contains(&df) {
        return Err("dF");
    }
    if !(MIN_STEP..=MAX_STEP).contains(&dt) {
        return Err("dt");
    }
    Ok(h)
}

fn variant_name(e: &Error) -> &'static str {
    match e {
        Error::HalfWidth { .. } => "L",
        Error::Height { .. } => "H",
        Error::AspectRatio { .. } => "b",
        Error::LatticeTooLarge { .. } => "size",
        Error::Threshold { .. } => "R_c",
        Error::Alpha { .. } => "alpha",
        Error::Noise { .. } => "p",
        Error::ForceStep { .. } => "dF",
        Error::TimeStep { .. } => "dt",
        _ => "other",
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 10_000,
        rng_seed: RngSeed::Fixed(0x000e_7702),
        ..ProptestConfig::default()
    })]

    /// `build()` never panics, returns `Ok` exactly for valid values (with those values),
    /// and otherwise the variant of the first invalid one.
    #[test]
    fn builder_accepts_exactly_the_valid_values(
        l in prop_oneof![Just(None), raw_usize().prop_map(Some)],
        shape in shape(),
        rc in raw_f64(),
        alpha in prop_oneof![raw_f64(), 0.0..=1.0f64],
        p in prop_oneof![raw_f64(), 0.0..=1.0f64],
        df in raw_f64(),
        dt in raw_f64(),
    ) {
        let mut b = Params::builder();
        if let Some(l) = l {
            b = b.with_half_width(l);
        }
        b = match shape {
            Shape::Default => b,
            Shape::Height(h) => b.with_height(h),
            Shape::AspectRatio(r) => b.with_aspect_ratio(r),
        };
        let b = b
            .with_threshold(rc)
            .with_alpha(alpha)
            .with_noise(p)
            .with_force_step(df)
            .with_time_step(dt);
        let result = std::panic::catch_unwind(|| b.build());
        prop_assert!(result.is_ok(), "build() panicked");
        let result = result.unwrap();
        match (first_invalid(l, shape, rc, alpha, p, df, dt), result) {
            (Ok(h), Ok(params)) => {
                prop_assert_eq!(params.half_width(), l.unwrap_or(30));
                prop_assert_eq!(params.height(), h);
                prop_assert_eq!(params.threshold().to_bits(), rc.to_bits());
                prop_assert_eq!(params.alpha().to_bits(), alpha.to_bits());
                prop_assert_eq!(params.noise().to_bits(), p.to_bits());
                prop_assert_eq!(params.force_step(), df);
                prop_assert_eq!(params.time_step(), dt);
                prop_assert!(params.grains() <= MAX_GRAINS);
                // A valid value survives the round trip through the builder.
                prop_assert_eq!(params.to_builder().build(), Ok(params));
            }
            (Err(expected), Err(e)) => {
                prop_assert_eq!(variant_name(&e), expected, "{}", e);
                prop_assert!(!e.to_string().is_empty());
            }
            (expected, got) => {
                prop_assert!(false, "expected {:?}, got {:?}", expected, got);
            }
        }
    }

    /// The other checked constructors and entry points: `Ok` exactly for valid values,
    /// never a panic.
    #[test]
    fn other_entry_points_accept_exactly_the_valid_values(x in raw_f64(), k in any::<u64>()) {
        let in_unit = (0.0..=1.0).contains(&x);
        prop_assert_eq!(FrictionWall::new(x).is_ok(), in_unit);
        prop_assert_eq!(ConstantQ::new(x).is_ok(), in_unit);
        prop_assert_eq!(ForceTrace::new(k % 3).is_ok(), k % 3 != 0);
        prop_assert_eq!(StickFraction::new(k % 3).is_ok(), k % 3 != 0);

        let params = Params::builder().with_half_width(2).with_height(3).build().unwrap();
        let mut rng = DefaultRng::seed_from_u64(k);
        let mut lattice = Lattice::uniform(&params, &mut rng).unwrap();
        let mut p = Propagator::new(&params);
        // Forces: valid at 0 and in [1e-300, 1e300], invalid if negative, NaN, infinite
        // or positive below 1e-300; in between, either (see `force` above), but never
        // another error.
        let valid_force = x == 0.0 || (1e-300..=1e300).contains(&x);
        let invalid_force = !(x.is_finite() && x >= 0.0) || (x > 0.0 && x < 1e-300);
        for ok in [p.propagate(&lattice, x).is_ok(), p.field(&lattice, x).is_ok()] {
            prop_assert!(!valid_force || ok, "F = {} refused", x);
            prop_assert!(!invalid_force || !ok, "F = {} accepted", x);
        }
        if let Err(e) = p.propagate(&lattice, x) {
            prop_assert!(matches!(e, Error::Force { .. }), "{:?}", e);
        }
        prop_assert_eq!(lattice.redraw_fraction(x, &mut rng).is_ok(), in_unit);
        prop_assert_eq!(p.set_alpha(x).is_ok(), in_unit);
        prop_assert_eq!(lattice.set_q(0, 0, x).is_ok(), in_unit);
        prop_assert_eq!(lattice.set_wall_number(arching::Side::Right, 3, x).is_ok(), in_unit);
    }
}
