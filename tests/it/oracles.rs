//! Exact results of docs/MODEL.md section 7 used as oracles, and statistical checks of the
//! configuration's random numbers.
//!
//! - (a) the pure q-model limit (periodic sides, slip rule off, uniform q): row totals
//!   are conserved, and deep in the pile one grain's normalised load follows the
//!   finite-ring law `W * Beta(2, 2W - 2)`;
//! - (b) `alpha = 0` with the slip rule off: every configuration transmits, so the
//!   dynamics is stick, slip, stick, ... and every return time is 1;
//! - (c) the slip rule off and `alpha = 1`: every configuration still transmits; with
//!   `R_c = 0.5` and `alpha = 1` practically none does;
//! - (d) the reflected random-walk law of return times at the critical point belongs to
//!   the critical-point work and is not tested here.
//!
//! Every tolerance is a number of standard errors derived from the sample size (stated
//! where it is used); every seed is fixed, so a run is reproducible.

use arching::{
    DefaultRng, Lattice, Observables, Observer, Params, PeriodicSides, Phase, Propagator, QLaw,
    Return, Side, SlipEvent, Step, StickSlipProcess, UniformQ,
};
use rand::{RngExt, SeedableRng};
use rand_distr::Distribution;

// ---------------------------------------------------------------------------------------
// Small statistics helpers.

/// Mean and unbiased variance.
fn mean_var(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

/// `C(n, k)` as a float (exact for the small arguments used here).
fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |c, j| c * f64::from(n - j) / f64::from(j + 1))
}

/// The regularised incomplete beta function `I_x(a, b)` for integer `a, b`: the binomial
/// sum `sum_{j=a}^{a+b-1} C(a+b-1, j) x^j (1-x)^(a+b-1-j)`.
fn beta_cdf_int(x: f64, a: u32, b: u32) -> f64 {
    let m = a + b - 1;
    let x = x.clamp(0.0, 1.0);
    (a..=m)
        .map(|j| binomial(m, j) * x.powi(j as i32) * (1.0 - x).powi((m - j) as i32))
        .sum()
}

/// The one-sample Kolmogorov-Smirnov statistic `D_n = sup |F_n - F|`.
fn ks_statistic(samples: &mut [f64], cdf: impl Fn(f64) -> f64) -> f64 {
    samples.sort_by(f64::total_cmp);
    let n = samples.len() as f64;
    samples
        .iter()
        .enumerate()
        .map(|(j, &x)| {
            let f = cdf(x);
            (f - j as f64 / n).max((j + 1) as f64 / n - f)
        })
        .fold(0.0, f64::max)
}

/// The asymptotic p-value of `D_n`: `P(K > sqrt(n) D_n)` with Kolmogorov's
/// `P(K > x) = 2 sum_{k>=1} (-1)^(k-1) exp(-2 k^2 x^2)` and Stephens' finite-n correction
/// `x = (sqrt(n) + 0.12 + 0.11 / sqrt(n)) D_n`.
fn ks_p_value(d: f64, n: usize) -> f64 {
    let sn = (n as f64).sqrt();
    let x = (sn + 0.12 + 0.11 / sn) * d;
    if x < 0.2 {
        return 1.0;
    }
    let p: f64 = (1..=100)
        .map(|k| {
            let k = f64::from(k);
            let sign = if k as u32 % 2 == 1 { 1.0 } else { -1.0 };
            sign * 2.0 * (-2.0 * k * k * x * x).exp()
        })
        .sum();
    p.clamp(0.0, 1.0)
}

/// `P(chi^2_k > x)` for an even number of degrees of freedom `k = 2m`:
/// `exp(-x/2) sum_{j<m} (x/2)^j / j!`.
fn chi2_sf_even(x: f64, k: u32) -> f64 {
    assert!(k.is_multiple_of(2));
    let h = x / 2.0;
    let mut term = 1.0;
    let mut sum = 1.0;
    for j in 1..k / 2 {
        term *= h / f64::from(j);
        sum += term;
    }
    (-h).exp() * sum
}

/// The inverse of an increasing CDF on `[lo, hi]`, by bisection.
fn inverse_cdf(p: f64, cdf: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let (mut lo, mut hi) = (lo, hi);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

// ---------------------------------------------------------------------------------------
// (a) The q-model limit.

/// A q-model propagator: periodic sides, the slip rule switched off.
fn q_model(
    half_width: usize,
    height: usize,
    threshold: f64,
) -> (Params, Propagator<PeriodicSides>) {
    let params = Params::builder()
        .with_half_width(half_width)
        .with_height(height)
        .with_threshold(threshold)
        .build()
        .unwrap();
    let propagator = Propagator::with_wall(&params, PeriodicSides);
    (params, propagator)
}

/// Every row of a ring carries the whole applied force, to rounding; nothing goes into
/// walls and everything reaches the free surface.
#[test]
fn q_model_row_totals_are_conserved() {
    let mut rng = DefaultRng::seed_from_u64(11);
    for (l, h, rc, force) in [
        (1, 500, 2.0, 1.0),
        (5, 2000, f64::INFINITY, 11.0),
        (5, 300, 1.0 + 1e-9, 0.3),
        (12, 1000, 2.0, 7.5),
        (40, 200, f64::INFINITY, 1e-3),
    ] {
        let (params, mut p) = q_model(l, h, rc);
        for _ in 0..5 {
            let lattice = Lattice::uniform(&params, &mut rng).unwrap();
            let f = p.field(&lattice, force).unwrap();
            for n in 0..=h {
                let row: Vec<f64> = f.row(n).collect();
                let total: f64 = row.iter().sum();
                // Each row's loads are sums of rounded products: a relative error of a
                // few ulps per row, accumulating like a random walk over the rows.
                assert!(
                    (total - force).abs() <= 1e-12 * force,
                    "L = {l}, row {n}: total {total:e}, applied {force:e}"
                );
                assert!(
                    row.iter().all(|&w| w > 0.0),
                    "L = {l}, row {n}: an empty grain"
                );
            }
            let b = f.balance();
            assert_eq!(b.walls(), 0.0);
            assert!((b.free_surface() - force).abs() <= 1e-12 * force);
            assert!(p.transmits(&lattice).unwrap());
        }
    }
}

/// The ring of `W = 11` grains (`L = 5`) of the q-model oracle.
const RING_L: usize = 5;
const RING_W: usize = 2 * RING_L + 1;
/// `W^2 = 121` rows: the scale on which the ring forgets its past.
const W2: usize = RING_W * RING_W;
/// Rows thrown away at the bottom of each lattice: 10 W^2. (Measured: from the uniform
/// injection the variance of a grain's load reaches its stationary value within about
/// 50 rows.)
const BURN_IN: usize = 10 * W2;
/// Rows between two samples: 4 W^2. (Measured: the autocorrelation of one grain's load
/// is below 0.01 beyond a lag of about 100 rows.)
const SPACING: usize = 4 * W2;
/// Samples per lattice and lattices: 100 x 120 = 12,000 nearly independent samples.
const SAMPLES_PER_LATTICE: usize = 100;
const LATTICES: usize = 120;

/// Normalised loads `v = w / (F / W)` of one grain per sampled row, deep in the pile.
fn q_model_samples() -> Vec<f64> {
    let height = BURN_IN + (SAMPLES_PER_LATTICE - 1) * SPACING;
    let (params, mut p) = q_model(RING_L, height, f64::INFINITY);
    let mut rng = DefaultRng::seed_from_u64(2026);
    let mut samples = Vec::with_capacity(LATTICES * SAMPLES_PER_LATTICE);
    for _ in 0..LATTICES {
        let lattice = Lattice::uniform(&params, &mut rng).unwrap();
        // F = W: the mean load per grain is 1, so v = w.
        let f = p.field(&lattice, RING_W as f64).unwrap();
        for s in 0..SAMPLES_PER_LATTICE {
            let n = BURN_IN + s * SPACING;
            // The column rotates from sample to sample (all columns are equivalent).
            let i = (s % RING_W) as isize - RING_L as isize;
            samples.push(f.load(i, n).unwrap());
        }
    }
    samples
}

/// The exact law of `v`: `W X` with `X ~ Beta(2, 2W - 2)`.
fn ring_law_cdf(v: f64) -> f64 {
    beta_cdf_int(v / RING_W as f64, 2, 2 * RING_W as u32 - 2)
}

/// The raw moments `E v^k`, k = 1..=4, of `v = W X`, `X ~ Beta(a, b)`:
/// `E X^k = prod_{r<k} (a + r) / (a + b + r)`.
fn ring_law_raw_moments() -> [f64; 4] {
    let (a, b, w) = (2.0, 2.0 * RING_W as f64 - 2.0, RING_W as f64);
    let mut m = [0.0; 4];
    let mut ex = 1.0;
    for (k, slot) in m.iter_mut().enumerate() {
        let r = k as f64;
        ex *= (a + r) / (a + b + r);
        *slot = ex * w.powi(k as i32 + 1);
    }
    m
}

/// docs/MODEL.md section 7: deep in the pile one grain's normalised load is `W * Beta(2, 2W - 2)`:
/// mean 1, variance `(W - 1) / (2W + 1)` = 10/23 = 0.4348 for W = 11, and its
/// distribution passes Kolmogorov-Smirnov and chi-square tests against that law.
#[test]
fn q_model_deep_load_follows_the_finite_ring_law() {
    let mut samples = q_model_samples();
    let n = samples.len() as f64;
    let (mean, var) = mean_var(&samples);

    // Exact moments of the law.
    let [m1, m2, m3, m4] = ring_law_raw_moments();
    let w = RING_W as f64;
    let exact_var = (w - 1.0) / (2.0 * w + 1.0);
    assert!((m1 - 1.0).abs() < 1e-14 && (m2 - m1 * m1 - exact_var).abs() < 1e-14);
    let mu4 = m4 - 4.0 * m3 * m1 + 6.0 * m2 * m1 * m1 - 3.0 * m1.powi(4);

    // sigma of the sample mean: sqrt(Var / n); of the sample variance:
    // sqrt((mu_4 - sigma^4) / n) with the law's exact central fourth moment.
    let se_mean = (exact_var / n).sqrt();
    let se_var = ((mu4 - exact_var * exact_var) / n).sqrt();
    println!(
        "q-model, W = {RING_W}, n = {n}: mean {mean:.5} (exact 1, SE {se_mean:.5}), \
         variance {var:.5} (exact {exact_var:.5}, SE {se_var:.5}; the infinite-pile 0.5 is \
         {:.1} SE away)",
        (0.5 - var) / se_var
    );
    assert!(
        (mean - 1.0).abs() < 4.0 * se_mean,
        "mean {mean} is more than 4 SE ({se_mean}) from 1"
    );
    assert!(
        (var - exact_var).abs() < 4.0 * se_var,
        "variance {var} is more than 4 SE ({se_var}) from {exact_var}"
    );
    // Power: the sample tells the finite ring from the infinite pile (variance 1/2).
    assert!((var - 0.5).abs() > 4.0 * se_var);

    // Kolmogorov-Smirnov against the exact CDF; the test fails if p < 0.001.
    let d = ks_statistic(&mut samples, ring_law_cdf);
    let p = ks_p_value(d, samples.len());
    // The same statistic against the infinite-pile law 4 v exp(-2 v), CDF
    // 1 - (1 + 2v) exp(-2v), for comparison.
    let d_limit = ks_statistic(&mut samples, |v| 1.0 - (1.0 + 2.0 * v) * (-2.0 * v).exp());
    let p_limit = ks_p_value(d_limit, samples.len());
    println!(
        "KS vs W Beta(2, 2W-2): D = {d:.5}, sqrt(n) D = {:.3}, p = {p:.3}; \
         vs 4v exp(-2v): D = {d_limit:.5}, p = {p_limit:.2e}",
        d * n.sqrt()
    );
    assert!(p > 1e-3, "KS rejects the finite-ring law: D = {d}, p = {p}");

    // Chi-square with 21 bins of equal probability under the exact law (20 degrees of
    // freedom, expected count n/21 = 571 per bin); the test fails if p < 0.001.
    let bins = 21;
    let edges: Vec<f64> = (1..bins)
        .map(|j| inverse_cdf(j as f64 / bins as f64, ring_law_cdf, 0.0, w))
        .collect();
    let mut counts = vec![0u64; bins];
    for &v in &samples {
        counts[edges.partition_point(|&e| e < v)] += 1;
    }
    let expected = n / bins as f64;
    let chi2: f64 = counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum();
    let p_chi2 = chi2_sf_even(chi2, bins as u32 - 1);
    println!("chi-square ({} dof) = {chi2:.2}, p = {p_chi2:.3}", bins - 1);
    assert!(
        p_chi2 > 1e-3,
        "chi-square rejects the finite-ring law: {chi2}, p = {p_chi2}"
    );
}

/// The helpers above are right: they reproduce known values.
#[test]
fn statistics_helpers_are_right() {
    // I_x(1, 1) = x; I_x(2, 2) = 3x^2 - 2x^3; I_x(2, 20) at the mean 1/11.
    assert!((beta_cdf_int(0.3, 1, 1) - 0.3).abs() < 1e-15);
    assert!((beta_cdf_int(0.3, 2, 2) - (3.0 * 0.09 - 2.0 * 0.027)).abs() < 1e-15);
    assert!((beta_cdf_int(1.0, 2, 20) - 1.0).abs() < 1e-13);
    assert_eq!(beta_cdf_int(0.0, 2, 20), 0.0);
    // Kolmogorov: P(K > 1.358) = 0.05, P(K > 1.949) = 0.001 (large n).
    assert!((ks_p_value(1.358 / 1e4, 100_000_000) - 0.05).abs() < 5e-4);
    assert!((ks_p_value(1.949 / 1e4, 100_000_000) - 0.001).abs() < 5e-5);
    // chi^2_2 survival is exp(-x/2); chi^2_20 exceeds 45.31 with probability 0.001.
    assert!((chi2_sf_even(3.0, 2) - (-1.5f64).exp()).abs() < 1e-15);
    assert!((chi2_sf_even(45.315, 20) - 0.001).abs() < 1e-5);
    // Beta(2, 20) variance times 121 is (W - 1) / (2W + 1) = 10/23.
    let [m1, m2, _, _] = ring_law_raw_moments();
    assert!((m2 - m1 * m1 - 10.0 / 23.0).abs() < 1e-14);
}

// ---------------------------------------------------------------------------------------
// (b) alpha = 0 with the slip rule off: stick, slip, stick, slip, ...

/// Records the sequence of phases and return times.
#[derive(Default)]
struct Recorder {
    phases: Vec<Phase>,
    returns: Vec<Return>,
    events: Vec<SlipEvent>,
}

impl Observer for Recorder {
    fn on_stick(&mut self, _step: &Step) {
        self.phases.push(Phase::Stick);
    }
    fn on_slip(&mut self, _step: &Step) {
        self.phases.push(Phase::Slip);
    }
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        self.events.push(*event);
    }
    fn on_return_to_zero(&mut self, ret: &Return) {
        self.returns.push(*ret);
    }
}

/// docs/MODEL.md section 7: with `alpha = 0` and `R_c > 1` every grain passes load to both upper
/// neighbours, every configuration transmits, the dynamics alternates stick, slip, ...
/// and every return time is exactly 1.
#[test]
fn alpha_zero_without_arching_returns_after_every_stick() {
    for (l, b, rc, seed) in [
        (30, 1.0, 2.0, 1),
        (10, 3.0, f64::INFINITY, 2),
        (1, 1.0, 1.5, 3),
    ] {
        let params = Params::builder()
            .with_half_width(l)
            .with_aspect_ratio(b)
            .with_threshold(rc)
            .with_alpha(0.0)
            .build()
            .unwrap();
        let t_end = 5_000;
        let mut process = StickSlipProcess::new(params, seed).unwrap();
        let mut obs = (Observables::new(), Recorder::default());
        process.run_until_time(t_end, &mut obs).unwrap();
        let (obs, rec) = obs;

        // Stick, slip, stick, slip, ..., stick: the run ends on the stick reaching t_end.
        assert_eq!(rec.phases.len() as u64, 2 * t_end - 1, "L = {l}");
        for (s, phase) in rec.phases.iter().enumerate() {
            let expected = if s % 2 == 0 {
                Phase::Stick
            } else {
                Phase::Slip
            };
            assert_eq!(*phase, expected, "L = {l}, step {s}");
        }
        assert_eq!((process.k(), process.t()), (1, t_end));

        // Every return time is 1: one return per stick but the last.
        assert_eq!(obs.returns.count(), t_end - 1);
        let bins: Vec<_> = obs.returns.histogram().bins().collect();
        assert_eq!(bins.len(), 1, "L = {l}: {bins:?}");
        assert_eq!(
            (bins[0].lower, bins[0].upper, bins[0].count),
            (1, 1, t_end - 1)
        );
        assert_eq!(obs.returns.mean().value, 1.0);
        assert_eq!(obs.returns.mean().std_error, 0.0);
        assert!(rec.returns.iter().all(|r| r.tau == 1));
        assert!(
            rec.returns
                .iter()
                .enumerate()
                .all(|(j, r)| r.t == j as u64 + 1)
        );

        // Every slip event is one slip long and reaches zero; every tested step slips.
        assert_eq!(rec.events.len() as u64, t_end - 1);
        assert!(
            rec.events
                .iter()
                .all(|e| e.height == 1 && e.reached_zero && e.k_before == 1)
        );
        assert_eq!(obs.slips.mean_height().value, 1.0);
        assert_eq!(obs.stick_fraction.estimate().value, 0.0);
        assert_eq!(obs.slope.slope(), 1.0 / t_end as f64);
    }
}

// ---------------------------------------------------------------------------------------
// (c) alpha = 1: the slip rule is what makes jamming possible.

/// docs/MODEL.md section 7: with the slip rule off, even walls that anchor every wall grain
/// (`alpha = 1`) let load through: the interior grains of every row carry load, so every
/// configuration transmits.
///
/// This needs `L >= 2`: with `L = 1` the only interior grain of a row is fed by the two
/// wall grains below it alone, which anchor everything, so from row 1 up no grain carries
/// load and no configuration transmits; that is asserted too.
#[test]
fn without_arching_every_configuration_transmits_even_at_alpha_one() {
    let mut rng = DefaultRng::seed_from_u64(7);
    let mut count = 0;
    for _ in 0..2000 {
        let l = rng.random_range(2..=40usize);
        let h = rng.random_range(1..=200usize);
        let rc = [1.0 + 1e-12, 1.5, 2.0, f64::INFINITY][rng.random_range(0..4usize)];
        let params = Params::builder()
            .with_half_width(l)
            .with_height(h)
            .with_threshold(rc)
            .with_alpha(1.0)
            .build()
            .unwrap();
        let lattice = Lattice::uniform(&params, &mut rng).unwrap();
        let mut p = Propagator::new(&params);
        assert!(
            p.transmits(&lattice).unwrap(),
            "L = {l}, H = {h}, R_c = {rc}"
        );
        let f = p.field(&lattice, 1.0).unwrap();
        assert!(f.balance().free_surface() > 0.0);
        for i in 1 - l as isize..l as isize {
            assert!(
                f.is_loaded(i, h),
                "L = {l}, H = {h}: grain ({i}, {h}) is empty"
            );
        }
        count += 1;
    }
    assert_eq!(count, 2000);

    // The L = 1 edge case.
    for h in [1, 2, 10] {
        let params = Params::builder()
            .with_half_width(1)
            .with_height(h)
            .with_threshold(2.0)
            .with_alpha(1.0)
            .build()
            .unwrap();
        for _ in 0..100 {
            let lattice = Lattice::uniform(&params, &mut rng).unwrap();
            assert!(!Propagator::new(&params).transmits(&lattice).unwrap());
        }
    }
}

/// docs/MODEL.md section 7: with the slip rule on (`R_c = 0.5`) and `alpha = 1`, arches carry the load
/// into the walls and fresh configurations practically always stick (`L = 30, b = 1`).
#[test]
fn with_arching_and_alpha_one_configurations_stick() {
    let params = Params::builder()
        .with_half_width(30)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_alpha(1.0)
        .build()
        .unwrap();
    let mut rng = DefaultRng::seed_from_u64(8);
    let mut p = Propagator::new(&params);
    let mut lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let trials = 20_000;
    let mut sticks = 0u32;
    for _ in 0..trials {
        lattice.redraw_all(&mut rng).unwrap();
        if !p.transmits(&lattice).unwrap() {
            sticks += 1;
        }
    }
    let fraction = f64::from(sticks) / f64::from(trials);
    println!(
        "R_c = 0.5, alpha = 1, L = 30, b = 1: {sticks} of {trials} fresh configurations stick ({fraction:.5})"
    );
    assert!(
        fraction >= 0.99,
        "only {fraction} of fresh configurations stick"
    );

    // The same walls without the slip rule let everything through.
    let off = params.to_builder().with_threshold(2.0).build().unwrap();
    let mut p_off = Propagator::new(&off);
    assert!(p_off.transmits(&lattice).unwrap());
}

// ---------------------------------------------------------------------------------------
// The configuration's random numbers.

/// All q of a lattice, row by row, then all wall numbers (left, right per row).
fn numbers<D>(lattice: &Lattice<D>) -> Vec<f64> {
    let l = lattice.half_width() as isize;
    let mut out = Vec::with_capacity(lattice.random_numbers());
    for n in 0..lattice.rows() {
        out.extend((-l..=l).map(|i| lattice.q(i, n).unwrap()));
    }
    for n in 0..lattice.rows() {
        out.push(lattice.wall_number(Side::Left, n).unwrap());
        out.push(lattice.wall_number(Side::Right, n).unwrap());
    }
    out
}

/// Mean 1/2 and variance 1/12 within 4 SE, and a Kolmogorov-Smirnov test against the
/// uniform law (fails if p < 0.001).
fn assert_uniform(what: &str, xs: &mut [f64]) {
    let n = xs.len() as f64;
    let (mean, var) = mean_var(xs);
    // sigma of the sample mean sqrt(1/12 / n); of the sample variance
    // sqrt((mu_4 - sigma^4) / n) with mu_4 = 1/80 for the uniform law.
    let se_mean = (1.0 / 12.0 / n).sqrt();
    let se_var = ((1.0 / 80.0 - 1.0 / 144.0) / n).sqrt();
    let d = ks_statistic(xs, |x| x.clamp(0.0, 1.0));
    let p = ks_p_value(d, xs.len());
    println!(
        "{what}: n = {n}, mean {mean:.6} (SE {se_mean:.6}), variance {var:.6} \
         (1/12 = {:.6}, SE {se_var:.6}), KS D = {d:.6}, p = {p:.3}",
        1.0 / 12.0
    );
    assert!((mean - 0.5).abs() < 4.0 * se_mean, "{what}: mean {mean}");
    assert!(
        (var - 1.0 / 12.0).abs() < 4.0 * se_var,
        "{what}: variance {var}"
    );
    assert!(p > 1e-3, "{what}: KS D = {d}, p = {p}");
    assert!(
        xs.iter().all(|&x| x > 0.0 && x < 1.0),
        "{what}: a value outside (0, 1)"
    );
}

/// The uniform q law and the wall numbers are uniform on (0, 1), both as drawn by a new
/// lattice and as redrawn by a fraction-p redraw.
#[test]
fn q_and_wall_numbers_are_uniform() {
    let mut rng = DefaultRng::seed_from_u64(5);
    // q: 300 lattices of 61 x 61 grains, about 1.1e6 values.
    let params = Params::builder().with_half_width(30).build().unwrap();
    let mut qs = Vec::new();
    for _ in 0..300 {
        let lattice = Lattice::uniform(&params, &mut rng).unwrap();
        for n in 0..lattice.rows() {
            qs.extend_from_slice(lattice.q_row(n).unwrap());
        }
    }
    assert_uniform("q of a new lattice", &mut qs);

    // Wall numbers: one tall lattice, 2 x 100,001 of them.
    let tall = Params::builder()
        .with_half_width(1)
        .with_height(100_000)
        .build()
        .unwrap();
    let lattice = Lattice::uniform(&tall, &mut rng).unwrap();
    let mut walls: Vec<f64> = (0..lattice.rows())
        .flat_map(|n| [Side::Left, Side::Right].map(|s| lattice.wall_number(s, n).unwrap()))
        .collect();
    assert_uniform("wall numbers of a new lattice", &mut walls);

    // Numbers redrawn by redraw_fraction: those that changed.
    let small = Params::builder()
        .with_half_width(3)
        .with_height(4)
        .build()
        .unwrap();
    let mut lattice = Lattice::uniform(&small, &mut rng).unwrap();
    let grains = lattice.grains();
    let (mut new_q, mut new_walls) = (Vec::new(), Vec::new());
    let mut before = numbers(&lattice);
    for _ in 0..100_000 {
        lattice.redraw_fraction(0.3, &mut rng).unwrap();
        let after = numbers(&lattice);
        for (j, (&a, &b)) in before.iter().zip(&after).enumerate() {
            if a != b {
                if j < grains {
                    new_q.push(b);
                } else {
                    new_walls.push(b);
                }
            }
        }
        before = after;
    }
    assert_uniform("q redrawn by redraw_fraction", &mut new_q);
    assert_uniform("wall numbers redrawn by redraw_fraction", &mut new_walls);

    // The law's own sampler, for completeness.
    let mut direct: Vec<f64> = (0..200_000).map(|_| UniformQ.sample(&mut rng)).collect();
    assert_uniform("UniformQ.sample", &mut direct);
}

/// `redraw_fraction(p)` redraws each of the `N` numbers independently with probability
/// `p`: the total number of changes, each index's number of changes (the first and last
/// q, the first and last wall number, and all indices at once by a chi-square), and the
/// per-call count's binomial variance `N p (1 - p)`. For the default law's own redraw
/// and for the batched one of the laws with a fast fill (`BetaQ`: the walk's picks
/// drawn 64 at a time by the law's fill).
#[test]
fn redraw_fraction_redraws_each_number_with_probability_p() {
    redraws_each_number_with_probability_p(UniformQ, 6);
    redraws_each_number_with_probability_p(arching::BetaQ::new(2.0, 3.0).unwrap(), 7);
}

fn redraws_each_number_with_probability_p<D: QLaw + Clone>(law: D, seed: u64) {
    let params = Params::builder()
        .with_half_width(3)
        .with_height(4)
        .build()
        .unwrap();
    let mut rng = DefaultRng::seed_from_u64(seed);
    for &p in &[0.01, 0.1, 0.5, 0.9] {
        let mut lattice = Lattice::new(&params, law.clone(), &mut rng).unwrap();
        let big_n = lattice.random_numbers(); // 7 x 5 + 2 x 5 = 45
        assert_eq!(big_n, 45);
        let grains = lattice.grains();
        let calls: u64 = 200_000;
        let mut per_index = vec![0u64; big_n];
        let mut per_call = Vec::with_capacity(calls as usize);
        let mut before = numbers(&lattice);
        for _ in 0..calls {
            lattice.redraw_fraction(p, &mut rng).unwrap();
            let after = numbers(&lattice);
            let mut changed = 0u32;
            for (j, (a, b)) in before.iter().zip(&after).enumerate() {
                // A redrawn number equals the old one with probability 2^-53: a change is
                // a redraw.
                if a != b {
                    per_index[j] += 1;
                    changed += 1;
                }
            }
            per_call.push(f64::from(changed));
            before = after;
        }
        let m = calls as f64;
        let nf = big_n as f64;

        // Total: Binomial(calls N, p); sigma = sqrt(calls N p (1 - p)).
        let total: u64 = per_index.iter().sum();
        let sigma_total = (m * nf * p * (1.0 - p)).sqrt();
        let z_total = (total as f64 - m * nf * p) / sigma_total;

        // Each index: Binomial(calls, p); sigma = sqrt(calls p (1 - p)).
        let sigma_index = (m * p * (1.0 - p)).sqrt();
        let z = |j: usize| (per_index[j] as f64 - m * p) / sigma_index;
        let (first_q, last_q, first_wall, last_wall) = (0, grains - 1, grains, big_n - 1);

        // All indices: sum of z^2 is chi-square with N = 45 degrees of freedom, mean 45,
        // sigma sqrt(2 N) = 9.5.
        let chi2: f64 = (0..big_n).map(|j| z(j).powi(2)).sum();
        let z_chi2 = (chi2 - nf) / (2.0 * nf).sqrt();

        // Per call: Binomial(N, p), variance N p (1 - p); the sample variance has
        // sigma sqrt((mu_4 - sigma^4) / calls), mu_4 = N p q (1 + 3 (N - 2) p q).
        let (mean_call, var_call) = mean_var(&per_call);
        let pq = p * (1.0 - p);
        let var_exact = nf * pq;
        let mu4 = nf * pq * (1.0 + 3.0 * (nf - 2.0) * pq);
        let se_var = ((mu4 - var_exact * var_exact) / m).sqrt();
        let z_var = (var_call - var_exact) / se_var;

        println!(
            "p = {p}: total z = {z_total:.2}; index z: first q {:.2}, last q {:.2}, \
             first wall {:.2}, last wall {:.2}; chi2 = {chi2:.1} (z = {z_chi2:.2}); per call \
             mean {mean_call:.4} (N p = {:.4}), variance {var_call:.4} (N p q = {var_exact:.4}, z = {z_var:.2})",
            z(first_q),
            z(last_q),
            z(first_wall),
            z(last_wall),
            nf * p
        );
        assert!(z_total.abs() < 4.0, "p = {p}: total z = {z_total}");
        for (name, j) in [
            ("first q", first_q),
            ("last q", last_q),
            ("first wall number", first_wall),
            ("last wall number", last_wall),
        ] {
            assert!(
                z(j).abs() < 4.0,
                "p = {p}: {name} changed {} times, z = {}",
                per_index[j],
                z(j)
            );
        }
        assert!(z_chi2.abs() < 4.0, "p = {p}: per-index chi-square {chi2}");
        assert!(
            z_var.abs() < 4.0,
            "p = {p}: per-call variance {var_call} vs {var_exact}"
        );
    }

    // The two ends: p = 0 changes nothing, p = 1 changes everything.
    let mut lattice = Lattice::new(&params, law, &mut rng).unwrap();
    let before = numbers(&lattice);
    lattice.redraw_fraction(0.0, &mut rng).unwrap();
    assert_eq!(numbers(&lattice), before);
    lattice.redraw_fraction(1.0, &mut rng).unwrap();
    assert!(numbers(&lattice).iter().zip(&before).all(|(a, b)| a != b));
}
