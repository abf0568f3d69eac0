//! Properties of one configuration's force field (docs/MODEL.md section 3 and 7), checked with
//! proptest on random lattices, q laws and wall rules:
//!
//! - conservation: `walls + free_surface = applied` to 1e-12 relative;
//! - no load is negative (or NaN);
//! - linearity in the applied force, with an unchanged support;
//! - mirror symmetry: the mirrored lattice carries the mirror image of the field;
//! - the optimised propagator equals the literal reference propagator of
//!   `tests/common/reference.rs` (loads, wall loads per row, totals, and the exact set of
//!   loaded grains);
//! - the early-exit `transmits` path agrees with `free_surface > 0`.
//!
//! Every property runs 1024 cases from a fixed proptest seed, so a failure reproduces
//! (`PROPTEST_CASES` runs fewer: see `config`).

use crate::common;

use arching::{
    AnchoringWall, ConstantQ, FrictionWall, Lattice, LoadField, Params, PeriodicSides, Propagator,
    ReflectingWall, Side, UniformQ, WallRule,
};
use common::reference::{RefField, RefWall, propagate};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::SeedableRng;
use rand_distr::{Beta, Distribution};

/// The largest height used: keeps each case to at most 81 x 101 grains.
const MAX_H: usize = 100;

/// Relative tolerance of every comparison of loads (relative to the applied force).
const TOL: f64 = 1e-12;

/// Cases per property. Each case is at most a few thousand grains, so 1024 cases of all
/// the properties take about three seconds; 20,000 cases with four other seeds passed
/// when this file was written.
const CASES: u32 = 1024;

/// A fixed seed, so that a failure reproduces; change it locally to explore. `CASES`
/// cases, or the first `PROPTEST_CASES` of the same seed when that variable is set (CI's
/// aarch64 leg, emulated, runs the first 256; the host runs all 1024).
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(CASES);
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(0x5ca1_ab1e),
        ..ProptestConfig::default()
    }
}

/// The q laws under test, as one `Distribution` so that one lattice type serves all.
#[derive(Debug, Clone, Copy)]
enum Law {
    Uniform,
    Beta(Beta<f64>),
    Constant(ConstantQ),
}

impl Distribution<f64> for Law {
    fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match self {
            Law::Uniform => UniformQ.sample(rng),
            Law::Beta(b) => b.sample(rng),
            Law::Constant(c) => c.sample(rng),
        }
    }
}

impl arching::QLaw for Law {}

/// The wall rules under test, each with its literal counterpart in the reference.
#[derive(Debug, Clone, Copy)]
enum Wall {
    Anchoring,
    Friction(f64),
    Reflecting,
    Periodic,
}

impl Wall {
    fn rule(self) -> Box<dyn WallRule> {
        match self {
            Wall::Anchoring => Box::new(AnchoringWall),
            Wall::Friction(mu) => Box::new(FrictionWall::new(mu).unwrap()),
            Wall::Reflecting => Box::new(ReflectingWall),
            Wall::Periodic => Box::new(PeriodicSides),
        }
    }

    fn reference(self, alpha: f64) -> RefWall {
        match self {
            Wall::Anchoring => RefWall::Anchoring { alpha },
            Wall::Friction(mu) => RefWall::Friction { mu },
            Wall::Reflecting => RefWall::Reflecting,
            Wall::Periodic => RefWall::Periodic,
        }
    }
}

/// One random case: geometry, threshold, alpha, law, wall rule, seed and force.
#[derive(Debug, Clone, Copy)]
struct Case {
    half_width: usize,
    height: usize,
    threshold: f64,
    alpha: f64,
    law: Law,
    wall: Wall,
    seed: u64,
    /// The applied force is `W 2^k` when `Some(k)` (the injection `F / W` is then a
    /// power of two and the reference's arithmetic is the optimised one's, scaled
    /// exactly), otherwise `force`.
    dyadic: Option<i32>,
    force: f64,
}

impl Case {
    fn params(&self) -> Params {
        Params::builder()
            .with_half_width(self.half_width)
            .with_height(self.height)
            .with_threshold(self.threshold)
            .with_alpha(self.alpha)
            .build()
            .unwrap()
    }

    fn width(&self) -> usize {
        2 * self.half_width + 1
    }

    fn force(&self) -> f64 {
        match self.dyadic {
            Some(k) => self.width() as f64 * f64::powi(2.0, k),
            None => self.force,
        }
    }

    fn lattice(&self) -> Lattice<Law> {
        let mut rng = arching::DefaultRng::seed_from_u64(self.seed);
        Lattice::new(&self.params(), self.law, &mut rng).unwrap()
    }

    fn propagator(&self) -> Propagator<Box<dyn WallRule>> {
        Propagator::with_wall(&self.params(), self.wall.rule())
    }

    fn columns(&self) -> impl Iterator<Item = isize> {
        let l = self.half_width as isize;
        -l..=l
    }
}

fn threshold() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.0..=1.5f64,
        1 => Just(0.0),
        1 => Just(0.5),
        1 => Just(1.0),
        1 => 1.0001..=1.5f64,
        1 => Just(f64::INFINITY),
    ]
}

fn alpha() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 0.0..=1.0f64, 1 => Just(0.0), 1 => Just(1.0)]
}

fn law() -> impl Strategy<Value = Law> {
    prop_oneof![
        3 => Just(Law::Uniform),
        3 => (0.3..5.0f64, 0.3..5.0f64).prop_map(|(a, b)| Law::Beta(Beta::new(a, b).unwrap())),
        1 => (0.0..=1.0f64).prop_map(|q| Law::Constant(ConstantQ::new(q).unwrap())),
        1 => prop_oneof![Just(0.0), Just(0.5), Just(1.0)]
            .prop_map(|q| Law::Constant(ConstantQ::new(q).unwrap())),
    ]
}

fn wall() -> impl Strategy<Value = Wall> {
    prop_oneof![
        Just(Wall::Anchoring),
        prop_oneof![0.0..=1.0f64, Just(0.0), Just(1.0)].prop_map(Wall::Friction),
        Just(Wall::Reflecting),
        Just(Wall::Periodic),
    ]
}

prop_compose! {
    fn case()(
        half_width in 1usize..=40,
        b in 0.05..=3.0f64,
        threshold in threshold(),
        alpha in alpha(),
        law in law(),
        wall in wall(),
        seed in any::<u64>(),
        dyadic in prop_oneof![Just(None), (-40i32..=40).prop_map(Some)],
        force in prop_oneof![1e-3..1e3f64, 1e-200..1e-190f64, 1e190..1e200f64],
    ) -> Case {
        let height = ((2.0 * b * half_width as f64).round() as usize).clamp(1, MAX_H);
        Case { half_width, height, threshold, alpha, law, wall, seed, dyadic, force }
    }
}

/// Asserts `|a - b| <= TOL * scale`.
fn close(a: f64, b: f64, scale: f64, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        (a - b).abs() <= TOL * scale,
        "{what}: {a:e} vs {b:e} (difference {:e}, allowed {:e})",
        (a - b).abs(),
        TOL * scale
    );
    Ok(())
}

/// The loads of a field and of the reference agree to `TOL * F` and have the same
/// support, grain by grain and wall by wall.
fn agrees_with_reference(case: &Case, f: &LoadField, r: &RefField) -> Result<(), TestCaseError> {
    let force = case.force();
    let b = f.balance();
    close(b.free_surface(), r.free_surface, force, "free surface")?;
    close(b.walls(), r.walls_total, force, "walls")?;
    prop_assert_eq!(
        b.transmits(),
        r.free_surface > 0.0,
        "transmits vs reference"
    );
    for n in 0..=case.height {
        for (j, i) in case.columns().enumerate() {
            let (w, rw) = (f.load(i, n).unwrap(), r.loads[n][j]);
            close(w, rw, force, &format!("load ({i}, {n})"))?;
            prop_assert_eq!(
                f.is_loaded(i, n),
                rw > 0.0,
                "support at ({}, {}): load {:e}, reference {:e}",
                i,
                n,
                w,
                rw
            );
        }
        for (s, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let (w, rw) = (f.wall_load(side, n), r.wall[n][s]);
            close(w, rw, force, &format!("wall {side:?} row {n}"))?;
            prop_assert_eq!(w > 0.0, rw > 0.0, "wall {:?} row {} support", side, n);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    /// docs/MODEL.md section 3: `F = F_w + F_fs`, to rounding, through both entry points.
    #[test]
    fn walls_plus_free_surface_is_applied(case in case()) {
        let lattice = case.lattice();
        let mut p = case.propagator();
        let force = case.force();
        let b = p.propagate(&lattice, force).unwrap();
        prop_assert_eq!(b.applied(), force);
        close(b.walls() + b.free_surface(), force, force, "walls + free surface")?;
        prop_assert!(b.conservation_error() <= TOL);
        let fb = p.field(&lattice, force).unwrap().balance();
        prop_assert_eq!(fb, b);
        if matches!(case.wall, Wall::Periodic | Wall::Reflecting) {
            prop_assert_eq!(b.walls(), 0.0);
        }
    }

    /// No load, wall load or total is negative or NaN.
    #[test]
    fn no_load_is_negative(case in case()) {
        let lattice = case.lattice();
        let f = case.propagator().field(&lattice, case.force()).unwrap();
        for n in 0..=case.height {
            for w in f.row(n) {
                prop_assert!(w >= 0.0, "row {}: load {}", n, w);
            }
            for side in [Side::Left, Side::Right] {
                let w = f.wall_load(side, n);
                prop_assert!(w >= 0.0, "wall {:?} row {}: {}", side, n, w);
            }
        }
        let b = f.balance();
        prop_assert!(b.walls() >= 0.0 && b.free_surface() >= 0.0);
        prop_assert!((0.0..=1.0 + TOL).contains(&b.transmitted_fraction()));
    }

    /// docs/MODEL.md section 3: propagation is linear, `F_fs(c F) = c F_fs(F)`; so are the wall load
    /// and every grain's load, and the support does not depend on `F > 0`.
    #[test]
    fn linear_in_the_applied_force(case in case(), c in prop_oneof![1e-3..1e3f64, Just(2.0), Just(1e-100)]) {
        let lattice = case.lattice();
        let mut p = case.propagator();
        let force = case.force();
        let f1 = p.field(&lattice, force).unwrap();
        let fc = p.field(&lattice, c * force).unwrap();
        let (b1, bc) = (f1.balance(), fc.balance());
        close(bc.free_surface(), c * b1.free_surface(), c * force, "free surface")?;
        close(bc.walls(), c * b1.walls(), c * force, "walls")?;
        prop_assert_eq!(bc.transmits(), b1.transmits());
        for n in 0..=case.height {
            for i in case.columns() {
                let (w1, wc) = (f1.load(i, n).unwrap(), fc.load(i, n).unwrap());
                close(wc, c * w1, c * force, &format!("load ({i}, {n})"))?;
                prop_assert_eq!(fc.is_loaded(i, n), f1.is_loaded(i, n));
            }
        }
        // Zero force: nothing anywhere, nothing transmitted.
        let b0 = p.propagate(&lattice, 0.0).unwrap();
        prop_assert_eq!((b0.walls(), b0.free_surface(), b0.transmits()), (0.0, 0.0, false));
    }

    /// docs/MODEL.md section 7: `i -> -i`, `q -> 1 - q`, walls swapped maps the field onto its mirror
    /// image. Every rule here is mirror-symmetric (the anchoring wall through the
    /// swapped wall numbers, the others trivially).
    #[test]
    fn mirror_symmetry(case in case()) {
        let lattice = case.lattice();
        let mirror = lattice.mirrored();
        let mut p = case.propagator();
        let force = case.force();
        let f = p.field(&lattice, force).unwrap();
        let m = p.field(&mirror, force).unwrap();
        close(m.balance().free_surface(), f.balance().free_surface(), force, "free surface")?;
        close(m.balance().walls(), f.balance().walls(), force, "walls")?;
        // `1 - q` is rounded: it is faithful to the support (0 and 1 are fixed, nothing
        // else maps onto them) unless some q is within an ulp of 0 or 1, which a Beta law
        // with a small shape parameter can produce. The support is compared only then.
        let faithful = (0..=case.height).all(|n| {
            case.columns().all(|i| {
                let q = lattice.q(i, n).unwrap();
                let q1 = 1.0 - q;
                (q == 0.0) == (q1 == 1.0) && (q == 1.0) == (q1 == 0.0)
            })
        });
        prop_assert_eq!(m.balance().transmits(), f.balance().transmits());
        for n in 0..=case.height {
            for i in case.columns() {
                close(m.load(-i, n).unwrap(), f.load(i, n).unwrap(), force, &format!("load ({i}, {n})"))?;
                if faithful {
                    prop_assert_eq!(m.is_loaded(-i, n), f.is_loaded(i, n), "support ({}, {})", i, n);
                }
            }
            close(m.wall_load(Side::Left, n), f.wall_load(Side::Right, n), force, "left <- right")?;
            close(m.wall_load(Side::Right, n), f.wall_load(Side::Left, n), force, "right <- left")?;
        }
    }

    /// The optimised propagator equals the literal reference propagator, at a force
    /// `F = W 2^k`. The reference works at the injection `F / W`; when that is a power of
    /// two its arithmetic is the optimised one's scaled exactly, so even exact ties of
    /// the arching rule (`(w_plus - w_minus) / w = R_c` exactly, which constant q laws
    /// produce) are decided alike. At other forces the reference rounds such a tie
    /// either way; see the next property.
    #[test]
    fn optimised_equals_reference(case in case()) {
        let case = Case { dyadic: Some(case.dyadic.unwrap_or(0)), ..case };
        let lattice = case.lattice();
        let force = case.force();
        let f = case.propagator().field(&lattice, force).unwrap();
        let r = propagate(&lattice, force, case.threshold, case.wall.reference(case.alpha));
        agrees_with_reference(&case, &f, &r)?;
    }

    /// The same at any force, for the continuous q laws (uniform, Beta), where an exact
    /// tie of the arching rule has probability zero.
    #[test]
    fn optimised_equals_reference_at_any_force(case in case()) {
        let law = match case.law {
            Law::Constant(_) => Law::Uniform,
            law => law,
        };
        let case = Case { law, dyadic: None, ..case };
        let lattice = case.lattice();
        let force = case.force();
        let f = case.propagator().field(&lattice, force).unwrap();
        let r = propagate(&lattice, force, case.threshold, case.wall.reference(case.alpha));
        agrees_with_reference(&case, &f, &r)?;
    }

    /// The early-exit path agrees with the full propagation: `transmits` is
    /// `free_surface > 0` (the forces here are far from underflow).
    #[test]
    fn transmits_agrees_with_free_surface(case in case()) {
        let lattice = case.lattice();
        let mut p = case.propagator();
        let b = p.propagate(&lattice, case.force()).unwrap();
        let t = p.transmits(&lattice).unwrap();
        prop_assert_eq!(t, b.free_surface() > 0.0);
        prop_assert_eq!(t, b.transmits());
        // The scratch buffers are reused: asking twice, or after another lattice, gives
        // the same answer.
        let other = Case { seed: case.seed ^ 1, ..case }.lattice();
        let _ = p.transmits(&other).unwrap();
        prop_assert_eq!(p.transmits(&lattice).unwrap(), t);
    }
}
