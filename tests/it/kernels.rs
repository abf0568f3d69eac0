//! Every kernel gives the scalar kernel's bits (docs/MODEL.md section 3), on the edge
//! cases of the arching rule: thresholds across `[0, 2^-40]` and at `2^-54`, where the
//! rule's constant rounds to 1, `R_c = 1` exactly, `R_c > 1` and infinite; exact ties
//! (constant q, hand-built lattices); one-sided inputs; subnormal loads (tiny forces,
//! tiny q); every side rule; widths inside and beyond the register kernel's 64 grains.
//! Run on every kernel this CPU has (`Kernel::available()`).

use arching::{
    AnchoringWall, ConstantQ, DefaultRng, Error, FrictionWall, Kernel, Lattice, Observables,
    Params, PeriodicSides, Propagator, ReflectingWall, StickSlipProcess, UniformQ, WallGrain,
    WallRule,
};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Every bit of a propagation: the balance, whether it transmits, the full field.
fn outcome<W: WallRule + Clone>(
    params: &Params,
    wall: &W,
    lattice: &Lattice,
    force: f64,
    kernel: Kernel,
) -> (Vec<u64>, bool) {
    let mut p = Propagator::with_wall(params, wall.clone())
        .with_kernel(kernel)
        .expect("available kernel");
    assert_eq!(p.kernel(), kernel);
    let b = p.propagate(lattice, force).expect("valid force");
    let mut bits = vec![
        b.applied().to_bits(),
        b.walls().to_bits(),
        b.free_surface().to_bits(),
        u64::from(b.transmits()),
    ];
    let field = p.field(lattice, force).expect("valid force");
    assert_eq!(field.balance(), b, "{kernel}: field and propagate agree");
    for n in 0..=lattice.height() {
        bits.extend(field.row(n).map(f64::to_bits));
        for side in [arching::Side::Left, arching::Side::Right] {
            bits.push(field.wall_load(side, n).to_bits());
        }
    }
    (bits, p.transmits(lattice).expect("drawn lattice"))
}

fn check_every_kernel<W: WallRule + Clone>(
    params: &Params,
    wall: &W,
    lattice: &Lattice,
    force: f64,
    what: &str,
) {
    let want = outcome(params, wall, lattice, force, Kernel::Scalar);
    if force > 0.0 {
        assert_eq!(
            want.1,
            want.0[3] == 1,
            "transmits at any positive force: {what}"
        );
    }
    for kernel in Kernel::available() {
        assert_eq!(
            outcome(params, wall, lattice, force, kernel),
            want,
            "{kernel}: {what}"
        );
    }
}

/// A threshold from the edge cases.
fn threshold(rng: &mut Xoshiro256PlusPlus, trial: usize) -> f64 {
    match trial % 12 {
        0 => 0.0,
        // Uniform on [0, 2^-40].
        1 => rng.random::<f64>() * 2f64.powi(-40),
        // Log-uniform down to the smallest subnormal.
        2 => 2f64.powi(-rng.random_range(40..=1074)),
        3 => 2f64.powi(-54),
        4 => f64::from_bits(2f64.powi(-54).to_bits() + 1),
        5 => 1e-300,
        6 => 1.0,
        7 => 1.0 + f64::EPSILON,
        8 => f64::INFINITY,
        9 => 0.5,
        10 => f64::from_bits(1),
        _ => rng.random::<f64>(),
    }
}

/// A coefficient from the edge cases: exact ties need equal q, subnormal loads need
/// tiny q.
fn coefficient(rng: &mut Xoshiro256PlusPlus, kind: u32) -> f64 {
    match kind {
        0 => rng.random(),
        1 => 0.5,
        2 => [0.0, 0.5, 1.0][rng.random_range(0..3usize)],
        3 => [
            f64::from_bits(1),
            2f64.powi(-1000),
            0.5,
            1.0 - f64::EPSILON / 2.0,
        ][rng.random_range(0..4usize)],
        _ => {
            if rng.random::<f64>() < 0.3 {
                0.5
            } else {
                rng.random()
            }
        }
    }
}

#[test]
fn every_kernel_gives_the_scalar_bits_on_the_edge_cases() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2026);
    for trial in 0..360 {
        let rc = threshold(&mut rng, trial);
        // Widths 3..=81: padded strides 8..=88, inside and beyond 64 grains.
        let half_width = 1 + (trial / 12) % 40;
        let height = match trial % 5 {
            0 => 2 * half_width,
            1 => rng.random_range(1..8usize),
            // Deep and narrow: rescaled rows, loads far below their row's total.
            2 if half_width < 4 => rng.random_range(500..2000usize),
            _ => rng.random_range(1..120usize),
        };
        let alpha = [0.0, 0.5, 0.85, 1.0][trial % 4];
        let params = Params::builder()
            .with_half_width(half_width)
            .with_height(height)
            .with_threshold(rc)
            .with_alpha(alpha)
            .build()
            .expect("valid parameters");
        let width = 2 * half_width + 1;
        let kind = rng.random_range(0..5u32);
        let q: Vec<f64> = (0..width * (height + 1))
            .map(|_| coefficient(&mut rng, kind))
            .collect();
        let walls: Vec<[f64; 2]> = (0..=height)
            .map(|_| {
                if kind == 1 {
                    [0.5, 0.5]
                } else {
                    [rng.random(), rng.random()]
                }
            })
            .collect();
        let lattice = Lattice::from_parts(&params, UniformQ, q, walls).expect("valid lattice");
        // The smallest positive force the propagator accepts (`MIN_FORCE`, 1e-300) and a
        // few times it: tiny loads once scaled by F / W, subnormal after a few splits by
        // the edge laws' tiny q.
        let force = [
            1.0,
            61.0,
            arching::propagator::MIN_FORCE,
            3e-300,
            1e300,
            0.0,
        ][trial % 6];
        let what = format!("trial {trial}, R_c = {rc:e}, L = {half_width}, H = {height}");
        check_every_kernel(&params, &AnchoringWall, &lattice, force, &what);
        check_every_kernel(&params, &ReflectingWall, &lattice, force, &what);
        check_every_kernel(&params, &PeriodicSides, &lattice, force, &what);
        let friction = FrictionWall::new(0.3).expect("valid mu");
        check_every_kernel(&params, &friction, &lattice, force, &what);
    }
}

/// Hand-built ties: q = 1/2 everywhere, every tiny threshold, every width of the
/// register kernel; the field is mirror-symmetric on every kernel.
#[test]
fn exact_ties_split_on_every_kernel() {
    for half_width in 1..=31 {
        for rc in [
            0.0,
            f64::from_bits(1),
            1e-300,
            2f64.powi(-54),
            2f64.powi(-40),
        ] {
            let params = Params::builder()
                .with_half_width(half_width)
                .with_height(2 * half_width)
                .with_threshold(rc)
                .build()
                .expect("valid parameters");
            let width = 2 * half_width + 1;
            let q = vec![0.5; width * (2 * half_width + 1)];
            let walls = vec![[0.5, 0.5]; 2 * half_width + 1];
            let law = ConstantQ::new(0.5).expect("valid q");
            let lattice = Lattice::from_parts(&params, law, q, walls).expect("valid lattice");
            for kernel in Kernel::available() {
                let mut p = Propagator::with_wall(&params, ReflectingWall)
                    .with_kernel(kernel)
                    .expect("available");
                let field = p.field(&lattice, 1.0).expect("valid force");
                for n in 0..=lattice.height() {
                    let row: Vec<f64> = field.row(n).collect();
                    let mirrored: Vec<f64> = row.iter().rev().copied().collect();
                    assert_eq!(row, mirrored, "{kernel}, L = {half_width}, R_c = {rc:e}");
                }
            }
        }
    }
}

/// Whole processes: the same trajectory on every kernel, at the paper's point, at a
/// tiny threshold with constant q, and with the rule off.
#[test]
fn every_kernel_runs_the_same_process() {
    for (rc, constant) in [
        (0.5, false),
        (1e-300, true),
        (0.0, true),
        (f64::INFINITY, false),
    ] {
        let run = |kernel: Kernel| {
            let params = Params::builder()
                .with_half_width(8)
                .with_alpha(0.6)
                .with_threshold(rc)
                .build()
                .expect("valid parameters");
            let mut obs = Observables::new();
            let rng = DefaultRng::seed_from_u64(5);
            let state = if constant {
                let law = ConstantQ::new(0.5).expect("valid q");
                let mut process = StickSlipProcess::with_rules(params, law, AnchoringWall, rng)
                    .and_then(|p| p.with_kernel(kernel))
                    .expect("valid process");
                process.run_steps(3000, &mut obs).expect("runs");
                (process.k(), process.t())
            } else {
                let mut process = StickSlipProcess::with_rng(params, rng)
                    .and_then(|p| p.with_kernel(kernel))
                    .expect("valid process");
                process.run_steps(3000, &mut obs).expect("runs");
                (process.k(), process.t())
            };
            (state, obs.returns.count())
        };
        let want = run(Kernel::Scalar);
        for kernel in Kernel::available() {
            assert_eq!(run(kernel), want, "{kernel}, R_c = {rc:e}");
        }
    }
}

/// A rule that anchors like the paper's walls below row `bad` and answers 2, which is
/// not a fraction, from row `bad` up: the pass fails exactly when the load reaches row
/// `bad`.
#[derive(Debug, Clone)]
struct FailsFrom(usize);

impl WallRule for FailsFrom {
    fn wall_fraction(&self, grain: &WallGrain) -> f64 {
        if grain.row >= self.0 {
            2.0
        } else {
            AnchoringWall.wall_fraction(grain)
        }
    }
}

/// The paper's anchoring rule written out by a user: the register kernels take its
/// fractions from the pass, block by block, where they compute the crate's own
/// `AnchoringWall` in their row loop.
#[derive(Debug, Clone)]
struct UserAnchoring;

impl WallRule for UserAnchoring {
    fn wall_fraction(&self, grain: &WallGrain) -> f64 {
        if grain.a < grain.alpha {
            1.0
        } else {
            grain.outward()
        }
    }
}

/// What a lazily drawn pass does on `kernel`: its result (or error), how many rows it
/// drew, where it left the generator, and the balance of the lattice drawn whole.
fn lazy_outcome<W: WallRule>(
    params: &Params,
    wall: W,
    undrawn: &Lattice,
    rng: &DefaultRng,
    kernel: Kernel,
) -> String {
    let mut p = Propagator::with_wall(params, wall)
        .with_kernel(kernel)
        .expect("available kernel");
    let (mut lattice, mut rng) = (undrawn.clone(), rng.clone());
    let transmits = p.transmits((&mut lattice, &mut rng));
    let drawn = lattice.drawn_rows();
    let next = rng.random::<u64>();
    lattice
        .draw_rows(lattice.height() + 1, &mut rng)
        .expect("valid law");
    let balance = p
        .propagate(&lattice, 1.0)
        .map(|b| [b.walls(), b.free_surface()].map(f64::to_bits));
    format!("{transmits:?} {drawn} {next} {balance:?}")
}

/// The register kernels run a pass in blocks of rows (at most 64, and no further than
/// the rows drawn): across block ends, with lazy drawing and with wall rules that fail
/// above the load or where it is, every kernel draws the same rows, leaves the
/// generator in the same state, and gives the same bits and the same errors as the
/// scalar kernel row by row; the crate's anchoring rule, computed in the kernels' row
/// loop, gives the bits of the same rule asked by the pass (a user's copy, a boxed
/// one). `L = 1` with `alpha = 1` is a load that dies out after row 1.
#[test]
fn register_blocks_draw_fail_and_round_as_the_row_loop() {
    for (half_width, heights) in [
        (1, &[1, 8, 9, 70][..]),
        (5, &[7, 63, 64, 65, 66, 129][..]),
        (31, &[8, 65, 200][..]),
        (60, &[9, 64, 130][..]),
    ] {
        for &height in heights {
            for alpha in [0.5, 1.0] {
                let params = Params::builder()
                    .with_half_width(half_width)
                    .with_height(height)
                    .with_alpha(alpha)
                    .build()
                    .expect("valid parameters");
                let mut rng = DefaultRng::seed_from_u64((half_width * 1000 + height) as u64);
                let mut undrawn = Lattice::uniform(&params, &mut rng).expect("valid lattice");
                undrawn.redraw_all_lazy();
                let what = format!("L = {half_width}, H = {height}, alpha = {alpha}");
                let each = |kernel: Kernel| {
                    let mut runs = vec![
                        lazy_outcome(&params, AnchoringWall, &undrawn, &rng, kernel),
                        lazy_outcome(&params, ReflectingWall, &undrawn, &rng, kernel),
                        lazy_outcome(&params, PeriodicSides, &undrawn, &rng, kernel),
                    ];
                    for bad in [1, 2, 3, 9, 64, 65, height] {
                        runs.push(lazy_outcome(
                            &params,
                            FailsFrom(bad),
                            &undrawn,
                            &rng,
                            kernel,
                        ));
                    }
                    let boxed: Box<dyn WallRule> = Box::new(AnchoringWall);
                    let by_ref: &dyn WallRule = &AnchoringWall;
                    for same in [
                        lazy_outcome(&params, UserAnchoring, &undrawn, &rng, kernel),
                        lazy_outcome(&params, boxed, &undrawn, &rng, kernel),
                        lazy_outcome(&params, by_ref, &undrawn, &rng, kernel),
                    ] {
                        assert_eq!(same, runs[0], "{kernel}, the anchoring rule: {what}");
                    }
                    runs
                };
                let want = each(Kernel::Scalar);
                if half_width == 1 && height == 70 && alpha == 1.0 {
                    // The load dies out after row 1: only the eight rows drawn with row 0
                    // (lazy drawing draws eight at a time), and a rule failing from row 2
                    // up is never asked.
                    assert!(want[0].starts_with("Ok(false) 8 "), "{}", want[0]);
                    assert!(want[4].starts_with("Ok(false) 8 "), "{}", want[4]);
                    assert!(want[3].starts_with("Err(WallFraction"), "{}", want[3]);
                }
                for kernel in Kernel::available() {
                    assert_eq!(each(kernel), want, "{kernel}: {what}");
                }
            }
        }
    }
}

/// A kernel this CPU cannot run is a typed error naming it; the detected one is
/// available and the default.
#[test]
fn an_unavailable_kernel_is_refused() {
    let params = Params::builder().build().expect("defaults");
    assert_eq!(Propagator::new(&params).kernel(), Kernel::detected());
    assert!(Kernel::detected().is_available());
    for kernel in Kernel::ALL {
        let result = Propagator::new(&params).with_kernel(kernel);
        if kernel.is_available() {
            assert_eq!(result.expect("available").kernel(), kernel);
        } else {
            let err = result.expect_err("unavailable");
            assert!(matches!(err, Error::Kernel { kernel: k, .. } if k == kernel));
            assert!(err.to_string().contains(kernel.name()), "{err}");
        }
    }
}
