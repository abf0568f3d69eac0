//! Outside the paper's scene: huge and tiny steps and forces, indices far outside the
//! lattice, analysis settings at 0, 1 and their type's maximum, fits at extreme scales,
//! and errors that name what was wrong. Regression tests of issue 10, items 3, 4 and 8
//! to 12 (each failed on the code before the fix: a wrong number, a panic, an abort or
//! an error naming the wrong thing).

use arching::analysis::critical::{
    self, ChainRun, DriftZeroSearch, ProcessRun, find_drift_zero, measure_process,
    measure_process_sweep, stick_fraction,
};
use arching::analysis::fit::{Point, fit_line, fit_line_unweighted, fit_power_law};
use arching::analysis::mean_field::{mean_field_sweep, p_s, q_s_fresh, stick_autocorrelation};
use arching::analysis::tails::{self, TailRange};
use arching::analysis::{MAX_STEPS, sweep};
use arching::params::{MAX_BYTES, MAX_STEP, MIN_STEP, memory_bytes};
use arching::propagator::{MAX_FORCE, MIN_FORCE};
use arching::{
    DefaultRng, Error, Histogram, Lattice, Observables, Params, Propagator, Side, StickSlipProcess,
};
use rand::SeedableRng;

use crate::common::inputs::FixedWall;

fn small() -> Params {
    Params::builder()
        .with_half_width(3)
        .with_height(4)
        .build()
        .unwrap()
}

// --------------------------------------------------------------- item 3: huge steps

#[test]
fn every_reachable_force_and_time_is_finite() {
    // The bound is what makes it so: k, t < 2^64.
    let top = u64::MAX as f64;
    assert!(top * MAX_STEP <= MAX_FORCE && (top * MAX_STEP).is_finite());
    const { assert!(MIN_STEP >= MIN_FORCE) };
    // The slope F / (t dt) with k <= t is at most dF / dt.
    assert!((MAX_STEP / MIN_STEP).is_finite() && (MIN_STEP / MAX_STEP / top) > 0.0);
    for (df, dt) in [
        (MAX_STEP, MAX_STEP),
        (MAX_STEP, MIN_STEP),
        (MIN_STEP, MAX_STEP),
    ] {
        let params = small()
            .to_builder()
            .with_alpha(0.9)
            .with_force_step(df)
            .with_time_step(dt)
            .build()
            .unwrap();
        let mut p = StickSlipProcess::new(params, 4).unwrap();
        let mut obs = Observables::new();
        p.run_steps(2000, &mut obs).unwrap();
        assert!(p.force().is_finite() && p.time().is_finite());
        // On main, dF = dt = f64::MAX made these inf and the slope NaN after 5 steps.
        assert!(obs.slope.slope().is_finite() && obs.slope.slope() >= 0.0);
        // Every force the process reaches is one the propagator accepts.
        let mut prop = Propagator::new(&params);
        assert!(prop.propagate(p.lattice(), p.force()).is_ok());
    }
    assert!(matches!(
        small().to_builder().with_force_step(f64::MAX).build(),
        Err(Error::ForceStep { .. })
    ));
}

// ----------------------------------------------------------- item 4: subnormal forces

#[test]
fn tiny_forces_conserve_or_are_refused() {
    let mut rng = DefaultRng::seed_from_u64(40);
    for (l, h) in [(1, 1), (3, 4), (10, 30), (30, 200)] {
        let params = Params::builder()
            .with_half_width(l)
            .with_height(h)
            .build()
            .unwrap();
        let mut prop = Propagator::new(&params);
        for _ in 0..20 {
            let lattice = Lattice::uniform(&params, &mut rng).unwrap();
            // On main F = 1e-320 gave a conservation error of 5e-3, and 5e-324 a
            // transmitting configuration with no load anywhere.
            for f in [1e-320, 5e-324, f64::MIN_POSITIVE, MIN_FORCE / 2.0] {
                assert!(matches!(
                    prop.propagate(&lattice, f),
                    Err(Error::Force { value }) if value == f
                ));
            }
            let b = prop.propagate(&lattice, MIN_FORCE).unwrap();
            assert!(b.conservation_error() < 1e-12, "{}", b.conservation_error());
            assert!(b.walls() + b.free_surface() > 0.0);
            assert_eq!(b.transmits(), prop.transmits(&lattice).unwrap());
        }
    }
}

// ------------------------------------------ item 9: indices far outside the lattice

#[test]
fn far_rows_are_outside_not_an_overflow() {
    let params = small();
    let mut rng = DefaultRng::seed_from_u64(9);
    let mut lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let field = Propagator::new(&params).field(&lattice, 1.0).unwrap();
    for n in [5, usize::MAX / 4, usize::MAX / 2, usize::MAX] {
        assert_eq!(lattice.q_row(n), None);
        assert_eq!(lattice.q(0, n), None);
        assert_eq!(lattice.wall_number(Side::Left, n), None);
        assert_eq!(field.load(0, n), None);
        assert_eq!(field.log2_load(0, n), None);
        assert!(!field.is_loaded(0, n));
        assert_eq!(field.row(n).len(), 0);
        assert_eq!(field.wall_load(Side::Right, n), 0.0);
        assert!(matches!(
            lattice.set_q(0, n, 0.5),
            Err(Error::GrainOutside { .. })
        ));
        assert!(matches!(
            lattice.set_wall_number(Side::Left, n, 0.5),
            Err(Error::RowOutside { .. })
        ));
    }
    for i in [isize::MIN, isize::MAX, -4, 4] {
        assert_eq!(field.load(i, 0), None);
        assert_eq!(lattice.q(i, 0), None);
    }
}

// -------------------------------------------------- item 10: one bound on memory

#[test]
fn the_memory_bound_counts_padding_walls_and_scratch() {
    // L = 1, H = 3e6: 240 MB, of which 72 MB are q (on main the cap counted only q).
    assert_eq!(memory_bytes(1, 3_000_000), 240_000_528);
    // A wide lattice: the propagator's scratch alone is 224 MB at L = 2^21.
    let w = (1usize << 22) + 1;
    assert_eq!(
        memory_bytes(1 << 21, 1) - 2 * (8 * (w + 7) + 16),
        56 * (w + 7)
    );
    for (l, h) in [
        (1 << 21, 30),
        (1, 14_000_000),
        (8_000_000, 1),
        (11_000, 11_000),
    ] {
        let r = Params::builder().with_half_width(l).with_height(h).build();
        assert!(
            matches!(r, Err(Error::LatticeTooLarge { bytes, max, .. }) if bytes > max && max == MAX_BYTES)
                || matches!(r, Err(Error::HalfWidth { .. } | Error::Height { .. })),
            "L = {l}, H = {h}: {r:?}"
        );
    }
    for (l, h) in [(1, 13_000_000), (7_000_000, 1), (2_000, 8_000)] {
        let p = Params::builder().with_half_width(l).with_height(h).build();
        assert!(p.is_ok(), "L = {l}, H = {h}");
        assert!(memory_bytes(l, h) <= MAX_BYTES);
    }
}

// ------------------------------------------------ item 11: fits at extreme scales

fn perfect_line(sigma: f64, x_scale: f64) -> Vec<Point> {
    (0..6)
        .map(|j| {
            let x = f64::from(j) * x_scale;
            Point {
                x,
                y: 1.0 + 2.0 * f64::from(j),
                sigma,
            }
        })
        .collect()
}

#[test]
fn fits_of_a_perfect_line_at_any_scale() {
    let reference = fit_line(&perfect_line(1.0, 1.0)).unwrap();
    // On main every one of these failed: the weights (or x^2) overflowed or underflowed.
    for sigma in [1e-160, 1e-150, 1.0, 1e150, 1e200] {
        for x_scale in [1e-160, 1.0, 1e160] {
            let fit = fit_line(&perfect_line(sigma, x_scale))
                .unwrap_or_else(|e| panic!("sigma {sigma}, x scale {x_scale}: {e}"));
            assert!((fit.slope * x_scale / 2.0 - 1.0).abs() < 1e-12, "{fit:?}");
            assert!((fit.intercept - 1.0).abs() < 1e-12, "{fit:?}");
            assert_eq!(fit.dof, 4);
            // The slope's error scales as sigma / x_scale (where it is representable).
            let se = fit.slope().std_error * x_scale / sigma;
            if fit.var_slope.is_normal() {
                assert!(
                    (se / reference.slope().std_error - 1.0).abs() < 1e-9,
                    "sigma {sigma}, x scale {x_scale}: {se}"
                );
            }
        }
        let xs: Vec<f64> = (0..6).map(|j| f64::from(j) * 1e160).collect();
        let ys: Vec<f64> = (0..6).map(|j| 3.0 - f64::from(j)).collect();
        let u = fit_line_unweighted(&xs, &ys).unwrap();
        assert!((u.slope * 1e160 + 1.0).abs() < 1e-12);
    }
    let pl = fit_power_law(&perfect_line(1e-160, 1.0)[1..]).unwrap();
    assert!(pl.slope.is_finite());
}

// ---------------------------------------------- item 8: every analysis setting checked

#[track_caller]
fn setting<T: core::fmt::Debug>(r: arching::Result<T>, name: &str) {
    match r {
        Err(Error::Setting { name: n, .. }) => assert!(n.contains(name), "{n} is not {name}"),
        other => panic!("expected Error::Setting for {name}, got {other:?}"),
    }
}

fn tiny_run() -> ChainRun {
    ChainRun {
        burn_in: 0,
        steps: 20,
        batch: 10,
        stepping: None,
    }
}

#[test]
fn chain_run_settings() {
    let params = small();
    let run = tiny_run();
    // On main: a multiplication overflow (a panic, or a wrap and a wrong check).
    setting(
        stick_fraction(
            &params,
            &ChainRun {
                batch: u64::MAX,
                ..run
            },
            1,
        ),
        "steps",
    );
    setting(
        stick_fraction(&params, &ChainRun { batch: 0, ..run }, 1),
        "batch",
    );
    for (burn_in, steps) in [
        (u64::MAX, 20),
        (0, u64::MAX),
        (1, MAX_STEPS),
        (MAX_STEPS, 20),
    ] {
        setting(
            stick_fraction(
                &params,
                &ChainRun {
                    burn_in,
                    steps,
                    batch: 10,
                    stepping: None,
                },
                1,
            ),
            "burn-in",
        );
    }
    setting(
        stick_fraction(&params, &ChainRun::for_noise(0.01, u64::MAX), 1),
        "burn-in",
    );
    for steps in [0, 1, 19] {
        setting(
            stick_fraction(&params, &ChainRun { steps, ..run }, 1),
            "steps",
        );
    }
    assert!(
        stick_fraction(
            &params,
            &ChainRun {
                batch: 1,
                steps: 2,
                burn_in: 1,
                stepping: None,
            },
            1
        )
        .is_ok()
    );
}

fn search() -> DriftZeroSearch {
    DriftZeroSearch {
        lower: 0.3,
        upper: 1.0,
        points_per_round: 2,
        rounds: 1,
        tolerance: 0.01,
        min_half_width: 0.05,
        run: tiny_run(),
    }
}

#[test]
fn drift_zero_search_settings() {
    let params = small();
    // On main usize::MAX panicked ("capacity overflow") and 1 << 40 aborted the process
    // (an 8.8 TB allocation), which no caller can catch.
    for m in [0, 1, 4097, 1 << 40, usize::MAX] {
        setting(
            find_drift_zero(
                &params,
                &DriftZeroSearch {
                    points_per_round: m,
                    ..search()
                },
                1,
            ),
            "points per round",
        );
    }
    for rounds in [0, 1 << 20, usize::MAX] {
        setting(
            find_drift_zero(&params, &DriftZeroSearch { rounds, ..search() }, 1),
            "rounds",
        );
    }
    let ok = |r: arching::Result<critical::DriftZero>| {
        assert!(
            matches!(r, Ok(_) | Err(Error::InsufficientData { .. })),
            "{r:?}"
        );
    };
    ok(find_drift_zero(&params, &search(), 1));
    ok(find_drift_zero(
        &params,
        &DriftZeroSearch {
            points_per_round: 4096,
            rounds: 1,
            run: ChainRun {
                burn_in: 0,
                steps: 2,
                batch: 1,
                stepping: None,
            },
            ..search()
        },
        1,
    ));
    for (lower, upper) in [
        (0.0, 1.0),
        (0.0, 0.0),
        (1.0, 1.0),
        (f64::MAX, 1.0),
        (0.5, f64::MAX),
    ] {
        let r = find_drift_zero(
            &params,
            &DriftZeroSearch {
                lower,
                upper,
                ..search()
            },
            1,
        );
        if lower < upper && upper <= 1.0 {
            ok(r);
        } else {
            assert!(matches!(r, Err(Error::AnalysisSetting { .. })), "{r:?}");
        }
    }
    for (tolerance, min_half_width) in [
        (0.0, 1.0),
        (1.0, f64::MAX),
        (f64::MAX, 0.0),
        (f64::NAN, 0.1),
    ] {
        let r = find_drift_zero(
            &params,
            &DriftZeroSearch {
                tolerance,
                min_half_width,
                ..search()
            },
            1,
        );
        if tolerance.is_nan() || min_half_width == 0.0 {
            assert!(matches!(r, Err(Error::AnalysisSetting { .. })), "{r:?}");
        } else {
            ok(r);
        }
    }
}

#[test]
fn process_run_settings() {
    let params = small();
    for (t_end, replicas) in [
        (0, 1),
        (1, 0),
        (u64::MAX, 1),
        (1, usize::MAX),
        (1 << 27, 1 << 27),
    ] {
        let run = ProcessRun { t_end, replicas };
        let r = measure_process(&params, &run, 1);
        assert!(matches!(r, Err(Error::Setting { .. })), "{run:?}: {r:?}");
        let r = measure_process_sweep(&params, &[0.5], &run, 1);
        assert!(matches!(r, Err(Error::Setting { .. })), "{run:?}: {r:?}");
    }
    let one = measure_process(
        &params,
        &ProcessRun {
            t_end: 1,
            replicas: 1,
        },
        1,
    )
    .unwrap();
    assert!(one.slope.std_error.is_nan()); // one replica: no error bar
    assert!(matches!(
        measure_process_sweep(
            &params,
            &[f64::MAX],
            &ProcessRun {
                t_end: 1,
                replicas: 1
            },
            1
        ),
        Err(Error::Alpha { .. })
    ));
}

#[test]
fn mean_field_settings() {
    let params = small();
    for samples in [0, MAX_STEPS + 1, u64::MAX] {
        setting(p_s(&params, samples, 1), "samples");
        // On main: `1000 * samples` overflowed.
        setting(q_s_fresh(&params, 0.5, samples, 1), "samples");
        setting(mean_field_sweep(&params, &[0.5], samples, 1), "samples");
    }
    assert!(p_s(&params, 1, 1).is_ok());
    let q = q_s_fresh(
        &params.to_builder().with_alpha(1.0).build().unwrap(),
        1.0,
        1,
        1,
    );
    assert!(
        matches!(q, Ok(_) | Err(Error::InsufficientData { .. })),
        "{q:?}"
    );
    for noise in [f64::MAX, -0.5, f64::NAN] {
        assert!(matches!(
            q_s_fresh(&params, noise, 1, 1),
            Err(Error::Noise { .. })
        ));
    }
    // Autocorrelation: kept steps bounded, lags below the steps, burn-in bounded.
    setting(
        stick_autocorrelation(&params, 0, u64::MAX, 1, 1),
        "autocorrelation steps",
    );
    setting(
        stick_autocorrelation(&params, 0, 1 << 29, 1, 1),
        "autocorrelation steps",
    );
    setting(
        stick_autocorrelation(&params, 0, 10, usize::MAX, 1),
        "autocorrelation steps",
    );
    setting(
        stick_autocorrelation(&params, 0, 0, 0, 1),
        "autocorrelation steps",
    );
    setting(
        stick_autocorrelation(&params, u64::MAX, 10, 1, 1),
        "burn-in",
    );
    assert_eq!(stick_autocorrelation(&params, 0, 1, 0, 1).unwrap().len(), 1);
}

#[test]
fn sweep_index_ranges() {
    let pts = [1u8, 2];
    // On main the index after the last overflowed (a panic, or a wrap to seed 0's).
    setting(
        sweep::run_range(&pts, u64::MAX, 0, |i, _, _| Ok(i)),
        "first point index",
    );
    assert_eq!(
        sweep::run_range(&pts[..1], u64::MAX, 0, |i, _, _| Ok(i)).unwrap(),
        vec![u64::MAX]
    );
    assert_eq!(
        sweep::run_range(&pts, u64::MAX - 1, 0, |i, _, _| Ok(i)).unwrap(),
        vec![u64::MAX - 1, u64::MAX]
    );
    assert!(
        sweep::run_range(&pts[..0], u64::MAX, 0, |i, _, _| Ok(i))
            .unwrap()
            .is_empty()
    );
    assert_eq!(
        sweep::run(&pts, u64::MAX, |i, _, _| Ok(i)).unwrap(),
        vec![0, 1]
    );
}

#[test]
fn tail_settings() {
    let mut h = Histogram::new();
    for v in [1, 2, 3, 5, 8, 13, 21, 34, 55, 89, 144, u64::MAX] {
        h.add(v);
    }
    for (min, max) in [
        (0, None),
        (1, Some(0)),
        (u64::MAX, None),
        (u64::MAX, Some(u64::MAX)),
        (1, Some(u64::MAX)),
        (1, None),
    ] {
        let range = TailRange { min, max };
        let p = tails::power_law_tail(&h, range);
        assert!(
            matches!(
                p,
                Ok(_) | Err(Error::Setting { .. } | Error::InsufficientData { .. })
            ),
            "{range:?}: {p:?}"
        );
        let e = tails::exponential_tail(&h, range);
        assert!(
            matches!(e, Ok(_) | Err(Error::InsufficientData { .. })),
            "{range:?}: {e:?}"
        );
    }
    for x in [0, 1, 10_000, 10_001, u64::MAX] {
        let s = tails::random_walk_survival(x);
        assert!((0.0..=1.0).contains(&s), "{x}: {s}");
    }
}

// -------------------------------------------- item 12: errors that name the right thing

#[test]
fn errors_name_what_was_wrong() {
    let params = small();
    let mut rng = DefaultRng::seed_from_u64(12);
    let mut lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let text = |e: Error| e.to_string();
    // On main: "jamming ability alpha = 1.5".
    let e = text(lattice.set_wall_number(Side::Left, 0, 1.5).unwrap_err());
    assert!(
        e.contains("wall number a(Left, n = 0) = 1.5") && !e.contains("alpha"),
        "{e}"
    );
    // On main: "grain (i, n) = 0".
    let e = text(lattice.set_q(100, 0, 0.5).unwrap_err());
    assert!(e.contains("(100, 0)") && e.contains("-3 <= i <= 3"), "{e}");
    // On main: "height H = 99".
    let e = text(lattice.set_wall_number(Side::Left, 99, 0.5).unwrap_err());
    assert!(
        e.contains("row n = 99") && e.contains("H = 4") && !e.contains("height H = 99"),
        "{e}"
    );
    let e = text(lattice.set_q(-1, 2, 7.0).unwrap_err());
    assert!(e.contains("q(i = -1, n = 2) = 7"), "{e}");
    // A row not drawn yet has its own variant (on main: the catch-all `Setting`).
    lattice.redraw_all_lazy();
    assert!(matches!(
        lattice.set_q(0, 0, 0.5),
        Err(Error::RowNotDrawn { row: 0, drawn: 0 })
    ));
    assert!(matches!(
        Propagator::new(&params).propagate(&lattice, 1.0),
        Err(Error::RowNotDrawn { row: 0, drawn: 0 })
    ));
    // A misbehaving wall rule: which side and row (on main: neither).
    let lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let e = Propagator::with_wall(&params, FixedWall(2.0))
        .propagate(&lattice, 1.0)
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::WallFraction {
                value: 2.0,
                side: Side::Left,
                row: 0
            }
        ),
        "{e:?}"
    );
    assert!(text(e).contains("Left wall grain of row n = 0"));
    // "needs at least 1 usable brackets" read badly.
    let e = text(fit_line(&[]).unwrap_err());
    assert!(
        e.contains("0 usable") && e.contains("at least 2 needed"),
        "{e}"
    );
}

#[cfg(feature = "serde")]
#[test]
fn io_errors_keep_their_path_and_source() {
    use arching::analysis::shard::{self, SavedSweep, Shard};
    use std::error::Error as _;
    let dir = std::env::temp_dir().join(format!("arching-no-such-dir-{}", std::process::id()));
    let path = dir.join("results.jsonl");
    let sweep = SavedSweep::new(&[1.0f64], 0, &()).unwrap();
    let err = shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, _| Ok(x)).unwrap_err();
    let Error::Io { path: p, source } = &err else {
        panic!("{err:?}")
    };
    assert_eq!(p, &path);
    assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
    let src = err.source().expect("the OS error is the source");
    assert_eq!(src.to_string(), source.get_ref().to_string());
    assert!(err.to_string().contains("results.jsonl"));
    assert_eq!(err.clone(), err);
}

/// The support's promise and its exact bound (docs/MODEL.md section 3, "Where it
/// holds"): a part of at least `2^-818` times its row's total load stays positive; a
/// part below the smallest double in the row's units is lost. Both sides, on a lattice
/// where one grain of row 2 is fed by a single chain of two small `q` (periodic sides,
/// the rule off, every other load steered away from it).
#[test]
fn the_support_holds_down_to_its_stated_bound() {
    use arching::{Lattice, PeriodicSides, Propagator, UniformQ};
    let params = Params::builder()
        .with_half_width(2)
        .with_height(2)
        .with_threshold(2.0)
        .build()
        .unwrap();
    // Columns j = 0..5 (i = j - 2); row 0 carries 1 per grain (unit injection).
    let field = |tiny: f64| {
        let mut q = vec![0.5; 15];
        // Row 0: grain j = 2 sends `tiny` upper-left to j = 1; j = 0 sends all left
        // (to j = 4, across the periodic side), so j = 1 of row 1 gets only `tiny`.
        q[2] = tiny;
        q[0] = 1.0;
        // Row 1: j = 1 sends `tiny * tiny` upper-left to j = 0; j = 4 sends all left
        // (to j = 3), so j = 0 of row 2 gets only `tiny^2`.
        q[5 + 1] = tiny;
        q[5 + 4] = 1.0;
        let lattice = Lattice::from_parts(&params, UniformQ, q, vec![[0.5; 2]; 3]).unwrap();
        Propagator::with_wall(&params, PeriodicSides)
            .field(&lattice, 5.0)
            .unwrap()
    };
    // tiny^2 = 2^-818 of the unit: kept (row 2's total is about 5 units).
    let kept = field(2f64.powi(-409));
    assert!(kept.is_loaded(-1, 1) && kept.is_loaded(-2, 2));
    assert_eq!(kept.log2_load(-2, 2), Some(-818.0));
    // tiny^2 = 2^-1074, the smallest double: still kept.
    let edge = field(2f64.powi(-537));
    assert!(edge.is_loaded(-2, 2));
    // tiny^2 = 2^-1076 is below the smallest double in the row's units: lost (the
    // exact load is positive). This is the side of the bound the docs warn about.
    let lost = field(2f64.powi(-538));
    assert!(lost.is_loaded(-1, 1) && !lost.is_loaded(-2, 2));
}
