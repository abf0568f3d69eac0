//! The estimators of `arching::analysis` on synthetic data with known answers, the
//! thread-count independence of sweeps, and `q_s(1) = p_s` on the model.
//!
//! Tolerances are four standard errors, where the standard error is the estimator's own
//! (so a test fails about once in 16,000 runs by chance if the errors are right), or
//! derived from the sample size where stated.

use arching::analysis::critical::{
    ChainRun, DriftPoint, DriftZeroSearch, drift_zero_fit, find_drift_zero, stick_fraction,
};
use arching::analysis::fit::{Point, fit_line, fit_line_unweighted, fit_power_law};
use arching::analysis::mean_field::{p_s, q_s_fresh};
use arching::analysis::sweep::{self, point_seed};
use arching::analysis::tails::{TailRange, exponential_tail, power_law_tail, random_walk_survival};
use arching::{DefaultRng, Error, Histogram, Params, Phase, StickFraction};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

fn within(value: f64, truth: f64, se: f64, k: f64) -> bool {
    (value - truth).abs() <= k * se
}

// ---------------------------------------------------------------- sweeps

fn cheap_sweep() -> Vec<f64> {
    let alphas: Vec<f64> = (0..8).map(|j| 0.5 + 0.06 * j as f64).collect();
    let run = ChainRun {
        burn_in: 100,
        steps: 2000,
        batch: 100,
        stepping: None,
    };
    sweep::run(&alphas, 2026, |_, &alpha, seed| {
        let p = Params::builder()
            .with_half_width(5)
            .with_alpha(alpha)
            .with_noise(0.1)
            .build()?;
        Ok(stick_fraction(&p, &run, seed)?.stick_fraction.value)
    })
    .unwrap()
}

#[cfg(feature = "parallel")]
#[test]
fn sweep_is_identical_on_1_2_and_4_threads() {
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(cheap_sweep)
    };
    let one = on(1);
    assert_eq!(one, on(2));
    assert_eq!(one, on(4));
    // and equal to the ambient pool
    assert_eq!(one, cheap_sweep());
}

#[test]
fn sweep_shards_reproduce_the_whole() {
    let xs: Vec<u64> = (0..10).collect();
    let f = |index: u64, x: &u64, seed: u64| Ok((index, *x, seed));
    let whole = sweep::run(&xs, 5, f).unwrap();
    let mut shards = sweep::run_range(&xs[..4], 0, 5, f).unwrap();
    shards.extend(sweep::run_range(&xs[4..], 4, 5, f).unwrap());
    assert_eq!(whole, shards);
    for (j, &(index, x, seed)) in whole.iter().enumerate() {
        assert_eq!(
            (index, x, seed),
            (j as u64, j as u64, point_seed(5, j as u64))
        );
    }
    let mut seeds: Vec<u64> = (0..10_000).map(|j| point_seed(1, j)).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), 10_000);
}

#[test]
fn sweep_reports_the_first_error_in_point_order() {
    let xs = [0u64, 1, 2, 3];
    let err = sweep::run(&xs, 0, |_, &x, _| {
        if x >= 2 {
            Err(Error::Setting {
                name: "x",
                value: x,
                allowed: "< 2",
            })
        } else {
            Ok(x)
        }
    })
    .unwrap_err();
    assert!(matches!(err, Error::Setting { value: 2, .. }));
}

// ---------------------------------------------------------------- fits

#[test]
fn line_fit_recovers_slope_and_calibrated_errors() {
    // y = 1.5 - 3 x + N(0, 0.2): 400 independent data sets of 12 points.
    let (a, b, s) = (1.5, -3.0, 0.2);
    let mut rng = DefaultRng::seed_from_u64(1);
    let reps = 400;
    let (mut z2_w, mut z2_u, mut z2_root) = (0.0, 0.0, 0.0);
    for _ in 0..reps {
        let pts: Vec<Point> = (0..12)
            .map(|j| {
                let x = 0.1 * j as f64;
                let e: f64 = StandardNormal.sample(&mut rng);
                Point {
                    x,
                    y: a + b * x + s * e,
                    sigma: s,
                }
            })
            .collect();
        let w = fit_line(&pts).unwrap();
        z2_w += ((w.slope - b) / w.slope().std_error).powi(2);
        let root = w.root().unwrap();
        z2_root += ((root.value - 0.5) / root.std_error).powi(2);
        let xs: Vec<f64> = pts.iter().map(|p| p.x).collect();
        let ys: Vec<f64> = pts.iter().map(|p| p.y).collect();
        let u = fit_line_unweighted(&xs, &ys).unwrap();
        z2_u += ((u.intercept - a) / u.intercept().std_error).powi(2);
        assert_eq!(w.dof, 10);
    }
    // Calibrated errors: a Gaussian z has E z^2 = 1, Var z^2 = 2, so over 400 sets the
    // mean of z^2 has standard error sqrt(2/400) = 0.07 (0.3 is over four of them). The
    // unweighted fit estimates sigma from 10 degrees of freedom, so its z is Student-t
    // with 10 dof: E t^2 = 10/8, Var t^2 = 300/48 - (10/8)^2 = 4.69, standard error of
    // the mean 0.108 (tolerance 0.45).
    for (name, z2, expected, tol) in [
        ("weighted slope", z2_w, 1.0, 0.3),
        ("unweighted intercept", z2_u, 1.25, 0.45),
        ("root", z2_root, 1.0, 0.3),
    ] {
        let m = z2 / reps as f64;
        assert!((m - expected).abs() < tol, "{name}: mean z^2 = {m}");
    }
}

#[test]
fn power_law_fit_and_bad_input() {
    let pts: Vec<Point> = [1.0f64, 3.0, 9.0]
        .iter()
        .map(|&x| Point {
            x,
            y: 2.0 * x.powf(0.5),
            sigma: 0.01,
        })
        .collect();
    let f = fit_power_law(&pts).unwrap();
    assert!((f.slope - 0.5).abs() < 1e-12);
    assert!((f.intercept.exp() - 2.0).abs() < 1e-12);
    assert!(matches!(
        fit_line(&pts[..1]),
        Err(Error::InsufficientData { got: 1, .. })
    ));
    let same_x = [Point {
        x: 1.0,
        y: 0.0,
        sigma: 1.0,
    }; 3];
    assert!(fit_line(&same_x).is_err());
    assert!(fit_line_unweighted(&[1.0, 2.0], &[1.0]).is_err());
}

// ---------------------------------------------------------------- drift zero

/// A two-state Markov chain: stick -> slip with probability `q`, slip -> slip with `p`.
fn two_state(pi: f64, p_slip_slip: f64, steps: u64, batch: u64, seed: u64) -> StickFraction {
    // Stationary stick fraction (1 - p) / (1 - p + q) = pi.
    let q = (1.0 - p_slip_slip) * (1.0 - pi) / pi;
    let mut rng = DefaultRng::seed_from_u64(seed);
    let mut acc = StickFraction::new(batch).unwrap();
    let mut stick = rng.random_bool(pi);
    for _ in 0..steps {
        acc.record(if stick { Phase::Stick } else { Phase::Slip });
        let slip_next = if stick {
            rng.random_bool(q)
        } else {
            rng.random_bool(p_slip_slip)
        };
        stick = !slip_next;
    }
    acc
}

#[test]
fn batch_means_error_matches_the_exact_markov_variance() {
    let (pi, pss) = (0.4, 0.8);
    let q = (1.0 - pss) * (1.0 - pi) / pi;
    let lambda = 1.0 - q - (1.0 - pss); // second eigenvalue
    let n = 400_000;
    let acc = two_state(pi, pss, n, 4000, 7);
    let exact_se = (pi * (1.0 - pi) * (1.0 + lambda) / (1.0 - lambda) / n as f64).sqrt();
    let e = acc.estimate();
    assert!(within(e.value, pi, exact_se, 4.0), "{e} vs {pi}");
    // 100 batches: the batch-means error is itself uncertain by ~1/sqrt(2 * 99) = 7 %.
    let ratio = e.std_error / exact_se;
    assert!(
        (ratio - 1.0).abs() < 0.3,
        "batch-means se / exact = {ratio}"
    );
}

#[test]
fn drift_zero_of_a_chain_with_known_drift() {
    // pi_J(alpha) = 1/2 + 3 (alpha - 0.84): the drift vanishes at alpha = 0.84.
    let points: Vec<DriftPoint> = (0..7)
        .map(|j| {
            let alpha = 0.82 + 0.006 * j as f64;
            let pi = 0.5 + 3.0 * (alpha - 0.84);
            let acc = two_state(pi, 0.7, 100_000, 2000, 100 + j);
            DriftPoint {
                alpha,
                stick_fraction: acc.estimate(),
                steps: acc.steps(),
            }
        })
        .collect();
    let est = drift_zero_fit(&points).unwrap();
    let a = est.alpha_c;
    assert!(within(a.value, 0.84, a.std_error, 4.0), "alpha_c = {a}");
    assert!(a.std_error < 0.003, "alpha_c = {a}");
    assert!(within(est.fit.slope, 3.0, est.fit.slope().std_error, 4.0));
}

#[test]
fn drift_zero_search_settings_are_validated() {
    let params = Params::builder().with_half_width(4).build().unwrap();
    let ok = DriftZeroSearch {
        lower: 0.2,
        upper: 0.9,
        points_per_round: 3,
        rounds: 1,
        tolerance: 0.01,
        min_half_width: 0.05,
        run: ChainRun {
            burn_in: 0,
            steps: 200,
            batch: 50,
            stepping: None,
        },
    };
    let bad = DriftZeroSearch { upper: 0.1, ..ok };
    assert!(matches!(
        find_drift_zero(&params, &bad, 1),
        Err(Error::AnalysisSetting { value, .. }) if value == 0.1
    ));
    let bad = DriftZeroSearch {
        points_per_round: 1,
        ..ok
    };
    assert!(matches!(
        find_drift_zero(&params, &bad, 1),
        Err(Error::Setting { .. })
    ));
    let bad = DriftZeroSearch {
        run: ChainRun {
            burn_in: 0,
            steps: 10,
            batch: 50,
            stepping: None,
        },
        ..ok
    };
    assert!(matches!(
        find_drift_zero(&params, &bad, 1),
        Err(Error::Setting { .. })
    ));
}

// ---------------------------------------------------------------- tails

#[test]
fn tail_exponent_of_an_exact_random_walk() {
    // Reflected simple random walk: an excursion's return time tau counts its up-steps.
    // P(tau >= x) = C(2x - 2, x - 1) / 4^(x - 1) ~ (pi x)^(-1/2).
    let cap = 20_000u64;
    let mut rng = DefaultRng::seed_from_u64(3);
    let mut hist = Histogram::new();
    let excursions = 40_000u64;
    for _ in 0..excursions {
        let (mut height, mut ups) = (1u64, 1u64); // the first step is up
        while height > 0 && ups <= cap {
            if rng.random_bool(0.5) {
                height += 1;
                ups += 1;
            } else {
                height -= 1;
            }
        }
        hist.add(ups); // ups > cap marks a censored excursion, outside the fit range
    }
    // The empirical survival agrees with the exact law (binomial error).
    for x in [1u64, 2, 5, 30] {
        let s = hist.count_at_least(x) as f64 / excursions as f64;
        let exact = random_walk_survival(x);
        let se = (exact * (1.0 - exact) / excursions as f64)
            .sqrt()
            .max(1e-12);
        assert!(within(s, exact, se, 4.0), "P(tau >= {x}) = {s} vs {exact}");
    }
    let g = power_law_tail(
        &hist,
        TailRange {
            min: 30,
            max: Some(10_000),
        },
    )
    .unwrap();
    assert!(within(g.value, 0.5, g.std_error, 4.0), "gamma = {g}");
    assert!(g.std_error < 0.03);
}

#[test]
fn exponential_tail_rate_of_geometric_samples() {
    let lambda = 0.3f64;
    let mut rng = DefaultRng::seed_from_u64(4);
    let mut hist = Histogram::new();
    for _ in 0..50_000 {
        // Geometric on {1, 2, ...} with P(X >= x) = exp(-lambda (x - 1)).
        let u: f64 = rng.random();
        hist.add(1 + ((1.0 - u).ln() / -lambda).floor() as u64);
    }
    for min in [1u64, 5] {
        let r = exponential_tail(&hist, TailRange { min, max: None }).unwrap();
        assert!(within(r.value, lambda, r.std_error, 4.0), "min {min}: {r}");
    }
    assert!(matches!(
        power_law_tail(&hist, TailRange { min: 0, max: None }),
        Err(Error::Setting { .. })
    ));
    assert!(matches!(
        exponential_tail(&Histogram::new(), TailRange { min: 0, max: None }),
        Err(Error::InsufficientData { .. })
    ));
}

// ---------------------------------------------------------------- mean field

#[test]
fn q_s_of_a_full_redraw_is_p_s() {
    let params = Params::builder()
        .with_half_width(10)
        .with_alpha(0.85)
        .build()
        .unwrap();
    let n = 4000;
    let ps = p_s(&params, n, 11).unwrap();
    let qs1 = q_s_fresh(&params, 1.0, n, 12).unwrap();
    let se = ps.std_error.hypot(qs1.std_error);
    assert!(ps.value > 0.05 && ps.value < 0.95, "p_s = {ps}");
    assert!(
        within(qs1.value, ps.value, se, 4.0),
        "q_s(1) = {qs1}, p_s = {ps}"
    );
    let qs0 = q_s_fresh(&params, 0.0, 200, 13).unwrap();
    assert_eq!(qs0.value, 0.0);
    assert!(matches!(
        q_s_fresh(&params, 1.5, 10, 1),
        Err(Error::Noise { .. })
    ));
}

/// A fit never returns a root its points do not support: the nearly flat stick
/// fractions that once gave alpha_c = -2.92 from points in [0, 1] are refused, and so is
/// an extrapolation of 1/<tau> or <s> more than twice the points' span away.
#[test]
fn fits_refuse_roots_their_points_do_not_support() {
    use arching::analysis::critical::{DriftPoint, drift_zero_fit};
    use arching::{Error, Estimate};
    let flat: Vec<DriftPoint> = [(0.2, 0.3002), (0.4, 0.3003), (0.6, 0.3001), (0.8, 0.3004)]
        .iter()
        .map(|&(alpha, pi)| DriftPoint {
            alpha,
            stick_fraction: Estimate::new(pi, 0.0005),
            steps: 10_000,
        })
        .collect();
    match drift_zero_fit(&flat) {
        Err(Error::Unsupported {
            value,
            lower,
            upper,
            ..
        }) => {
            assert_eq!((lower, upper), (0.2, 0.8));
            assert!(!(lower..=upper).contains(&value), "{value}");
        }
        other => panic!("{other:?}"),
    }
    // A crossing inside the points is an estimate.
    let steep: Vec<DriftPoint> = [(0.2, 0.3), (0.4, 0.45), (0.6, 0.55), (0.8, 0.7)]
        .iter()
        .map(|&(alpha, pi)| DriftPoint {
            alpha,
            stick_fraction: Estimate::new(pi, 0.01),
            steps: 10_000,
        })
        .collect();
    let root = drift_zero_fit(&steep).unwrap().alpha_c.value;
    assert!((0.49..0.51).contains(&root), "{root}");
}
