//! Unit tests of the statistics.

use super::*;

fn xorshift(mut u: u64) -> impl FnMut() -> f64 {
    move || {
        u ^= u << 13;
        u ^= u >> 7;
        u ^= u << 17;
        (u >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn sokal_window_finds_the_markov_time() {
    // Flip with probability 0.05: rho(t) = 0.9^t, tau = (1 + 0.9) / (2 * 0.1) = 9.5.
    let mut next = xorshift(7);
    let mut s = 0.0;
    let xs: Vec<f64> = (0..400_000)
        .map(|_| {
            if next() < 0.05 {
                s = 1.0 - s;
            }
            s
        })
        .collect();
    let t = integrated_time(&xs).unwrap();
    // Sokal's relative error sqrt(2 (2W + 1) / n) = 1.5% here; 5 sigma = 7.5%.
    assert!((t.tau - 9.5).abs() < 0.075 * 9.5, "{t:?}");
    let mut b = BatchMeans::new();
    xs.iter().for_each(|&x| b.add(x));
    let tau = b.autocorrelation_time();
    // Blocking at B >= 10 tau falls short by about tau / B <= 10%; its own relative
    // error sqrt(2 / batches) is about 3% with the ~1600 batches here.
    assert!(tau < 9.5 * 1.1 && tau > 9.5 * 0.8, "{tau}");
    assert!(b.estimate().is_reliable());
    assert!(b.burn_in() as f64 >= 20.0 * tau && (b.burn_in() as f64) < 40.0 * tau);
}

#[test]
fn short_series_say_so() {
    let mut next = xorshift(9);
    let mut s = 0.0;
    let mut b = BatchMeans::new();
    // tau = 9.5 needs 20 batches of >= 95 values, about 2,500 values and a burn-in.
    for _ in 0..1000 {
        if next() < 0.05 {
            s = 1.0 - s;
        }
        b.add(s);
    }
    let e = b.estimate();
    assert!(
        matches!(e.reliability, Reliability::TooFewBatches { .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("not enough samples"), "{e}");
}

#[test]
fn constant_and_empty_series() {
    let mut b = BatchMeans::new();
    assert!(b.estimate().value.is_nan());
    assert!(!b.estimate().is_reliable());
    for _ in 0..100 {
        b.add(1.0);
    }
    let e = b.estimate();
    assert_eq!(e.value, 1.0);
    assert_eq!(e.reliability, Reliability::NoSpread);
}

#[test]
fn base_batches_agree_with_single_values() {
    let mut next = xorshift(3);
    let (mut a, mut b) = (BatchMeans::new(), BatchMeans::with_base(4));
    let mut s = 0.0;
    for _ in 0..100_000 {
        if next() < 0.1 {
            s = 1.0 - s;
        }
        a.add(s);
        b.add(s);
    }
    assert_eq!(a.count(), b.count());
    // Same batch lengths from 4 on, so the same choice and the same numbers.
    assert_eq!(a.batch_len(), b.batch_len());
    assert!((a.estimate().std_error - b.estimate().std_error).abs() < 1e-12);
}

#[test]
fn fractions_and_means_say_when_too_few() {
    assert!(Reliability::of_fraction(50, 100).is_reliable());
    assert_eq!(
        Reliability::of_fraction(3, 100),
        Reliability::TooFewEvents {
            events: 3,
            needed: 10
        }
    );
    assert_eq!(Reliability::of_fraction(100, 100), Reliability::NoSpread);
    assert!(!Reliability::of_fraction(0, 0).is_reliable());
    assert!(!Reliability::of_mean(5, 1.0, 0.0).is_reliable());
    assert!(Reliability::of_mean(20, 1.0, 0.0).is_reliable());
    // Skewness 2 (exponential samples) needs about 300: 100 (2 - 2 sqrt(6 / n))^2.
    assert!(!Reliability::of_mean(250, 1.0, 2.0).is_reliable());
    assert!(Reliability::of_mean(320, 1.0, 2.0).is_reliable());
}

#[test]
fn coverage_of_exact_normal_z() {
    // z-scores at the quantiles of a normal law: coverage as ideal to O(1/m).
    let mut c = Coverage::new();
    let m = 2000;
    for j in 0..m {
        let p = (j as f64 + 0.5) / m as f64;
        // Inverse normal CDF by bisection on erf (Abramowitz-Stegun 7.1.26 is too
        // coarse for a test of itself): 60 halvings of [-10, 10].
        let (mut lo, mut hi) = (-10.0f64, 10.0f64);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if normal_cdf(mid) < p {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        c.add(&Estimate::new(0.5 * (lo + hi), 1.0), 0.0);
    }
    assert!(c.worst_deviation() < 0.5, "{c:?}");
    let mut bad = Coverage::new();
    for j in 0..m {
        // Error bars half the true spread: coverage far below ideal.
        let z = ((j % 7) as f64 - 3.0) / 2.0;
        bad.add(&Estimate::new(z, 0.5), 0.0);
    }
    assert!(bad.worst_deviation() > 10.0);
}

#[test]
fn truth_error_widens_the_mean_z_only() {
    let mut exact = Coverage::new();
    let mut rough = Coverage::new().with_truth_error(0.5);
    for z in [-1.0, 0.0, 1.0, 0.5] {
        exact.add(&Estimate::new(z, 1.0), 0.0);
        rough.add(&Estimate::new(z, 1.0), 0.0);
    }
    // 1/m = 0.25 and (0.5 * 1)^2 = 0.25: sqrt(0.5).
    assert!((exact.mean_z().std_error - 0.5).abs() < 1e-15);
    assert!((rough.mean_z().std_error - 0.5f64.sqrt()).abs() < 1e-15);
    assert_eq!(exact.sd_z().value, rough.sd_z().value);
    assert_eq!(exact.sd_z().std_error, rough.sd_z().std_error);
}

/// The normal CDF via a series of erf (enough for the test above).
fn normal_cdf(x: f64) -> f64 {
    // erf by its Taylor series for |x| <= 3, else by the asymptotic tail.
    let y = x / core::f64::consts::SQRT_2;
    let erf = if y.abs() < 3.0 {
        let (mut term, mut sum) = (y, y);
        for n in 1..200 {
            term *= -y * y / n as f64;
            sum += term / (2 * n + 1) as f64;
        }
        sum * 2.0 / core::f64::consts::PI.sqrt()
    } else {
        y.signum()
    };
    0.5 * (1.0 + erf)
}
