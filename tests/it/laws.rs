//! The fast samplers of `BetaQ`, `TriangularQ` and `PertQ` follow their laws: a
//! chi-square goodness-of-fit test at ten million draws each, on 100 equal bins of
//! `[0, 1]`, against the exact distribution function (closed form, or a quadrature
//! accurate to far below the sampling noise). Both ways of drawing are tested: the
//! batch `QLaw::fill` and single `sample` calls.

use arching::coefficients::{BetaQ, PertQ, QLaw, TriangularQ};
use arching::{DefaultRng, Error};
use rand::SeedableRng;

const DRAWS: usize = 10_000_000;
const BINS: usize = 100;

/// The Beta(a, b) distribution function for `b >= 1`, by Simpson's rule on
/// `F(x) = (1 / a) int_0^{x^a} (1 - t^(1/a))^(b - 1) dt / B(a, b)` (the substitution
/// `x = t^(1/a)` removes the singularity of the density at 0).
fn beta_cdf(a: f64, b: f64) -> impl Fn(f64) -> f64 {
    let integral = move |x: f64| {
        let top = x.powf(a);
        let n = 20_000;
        let h = top / n as f64;
        let f = |t: f64| (1.0 - t.powf(1.0 / a)).max(0.0).powf(b - 1.0);
        let mut s = f(0.0) + f(top);
        for i in 1..n {
            s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0 / a
    };
    let total = integral(1.0);
    move |x| integral(x) / total
}

/// Chi-square of `counts` against the bin probabilities of `cdf`, and its mean and sigma
/// under the null (99 degrees of freedom: 99 and sqrt(198) = 14.1).
fn chi_square(counts: &[u64], cdf: impl Fn(f64) -> f64) -> f64 {
    let n: u64 = counts.iter().sum();
    let mut chi2 = 0.0;
    let mut below = 0.0;
    for (k, &c) in counts.iter().enumerate() {
        let above = cdf((k + 1) as f64 / BINS as f64);
        let expected = n as f64 * (above - below);
        chi2 += (c as f64 - expected).powi(2) / expected;
        below = above;
    }
    chi2
}

fn histogram(values: impl Iterator<Item = f64>) -> Vec<u64> {
    let mut counts = vec![0u64; BINS];
    for q in values {
        assert!((0.0..=1.0).contains(&q), "q = {q}");
        counts[((q * BINS as f64) as usize).min(BINS - 1)] += 1;
    }
    counts
}

/// Fails at 5 sigma of the chi-square law with 99 degrees of freedom (mean 99, sigma
/// 14.07): a false alarm about once in three million runs, and a bin probability off by
/// 1% of its value shows as a chi-square excess of about 10^7 / 100 * 1e-4 * 100 = 1000.
fn check<L: QLaw>(name: &str, law: &L, cdf: impl Fn(f64) -> f64 + Copy) {
    let limit = 99.0 + 5.0 * 198f64.sqrt();
    let mut rng = DefaultRng::seed_from_u64(2027);
    let mut out = vec![0.0; DRAWS];
    law.fill(&mut out, &mut rng).expect("in [0, 1]");
    let c = chi_square(&histogram(out.iter().copied()), cdf);
    assert!(c < limit, "{name} (fill): chi2 = {c:.1} on 99 dof");
    let c = chi_square(
        &histogram((0..DRAWS / 4).map(|_| law.sample(&mut rng))),
        cdf,
    );
    assert!(c < limit, "{name} (sample): chi2 = {c:.1} on 99 dof");
}

#[test]
fn beta_with_whole_shapes_follows_its_law() {
    // Beta(2, 3): F(x) = P(Binomial(4, x) >= 2), exact.
    let cdf = |x: f64| {
        let y = 1.0 - x;
        1.0 - y.powi(4) - 4.0 * x * y.powi(3)
    };
    check("Beta(2, 3)", &BetaQ::new(2.0, 3.0).unwrap(), cdf);
}

#[test]
fn beta_with_real_shapes_follows_its_law() {
    // Marsaglia-Tsang for both shapes (2.5 and 1.7), and the k < 1 boost (0.6).
    let cdf = beta_cdf(2.5, 1.7);
    check("Beta(2.5, 1.7)", &BetaQ::new(2.5, 1.7).unwrap(), &cdf);
    let cdf = beta_cdf(0.6, 3.0);
    check("Beta(0.6, 3)", &BetaQ::new(0.6, 3.0).unwrap(), &cdf);
}

#[test]
fn triangular_and_pert_follow_their_laws() {
    let c = 0.3;
    let cdf = move |x: f64| {
        if x < c {
            x * x / c
        } else {
            1.0 - (1.0 - x).powi(2) / (1.0 - c)
        }
    };
    check("Triangular(0.3)", &TriangularQ::new(c).unwrap(), cdf);
    // PERT(0.3, 4) = Beta(2.2, 3.8).
    let cdf = beta_cdf(2.2, 3.8);
    check("PERT(0.3, 4)", &PertQ::new(0.3, 4.0).unwrap(), &cdf);
}

/// The fraction-p redraw of the fast laws (the walk's picks drawn 64 at a time by the
/// law's `fill`) gives the redrawn numbers the law: the `q` that changed under repeated
/// redraws of a small lattice (35 coefficients, p = 0.5), about 2.5 million values of
/// Beta(2, 3) and of Triangular(0.3), by the chi-square test above (5 sigma). How many
/// change, number by number, is `tests/it/oracles.rs`.
#[test]
fn the_fraction_p_redraw_of_the_fast_laws_follows_their_laws() {
    fn redrawn<L: QLaw + Clone>(law: &L, values: usize) -> Vec<f64> {
        let params = arching::Params::builder()
            .with_half_width(3)
            .with_height(4)
            .build()
            .unwrap();
        let mut rng = DefaultRng::seed_from_u64(2028);
        let mut lattice = arching::Lattice::new(&params, law.clone(), &mut rng).unwrap();
        let q = |l: &arching::Lattice<L>| -> Vec<f64> {
            (0..l.rows())
                .flat_map(|n| (-3..=3).map(move |i| (i, n)))
                .map(|(i, n)| l.q(i, n).unwrap())
                .collect()
        };
        let mut out = Vec::with_capacity(values + 64);
        let mut before = q(&lattice);
        while out.len() < values {
            lattice.redraw_fraction(0.5, &mut rng).unwrap();
            let after = q(&lattice);
            out.extend(
                after
                    .iter()
                    .zip(&before)
                    .filter(|(a, b)| a != b)
                    .map(|(a, _)| *a),
            );
            before = after;
        }
        out
    }
    let limit = 99.0 + 5.0 * 198f64.sqrt();
    let beta = |x: f64| {
        let y = 1.0 - x;
        1.0 - y.powi(4) - 4.0 * x * y.powi(3)
    };
    let values = DRAWS / 4;
    let c = chi_square(
        &histogram(redrawn(&BetaQ::new(2.0, 3.0).unwrap(), values).into_iter()),
        beta,
    );
    assert!(
        c < limit,
        "Beta(2, 3) (redraw_fraction): chi2 = {c:.1} on 99 dof"
    );
    let t = 0.3;
    let triangular = move |x: f64| {
        if x < t {
            x * x / t
        } else {
            1.0 - (1.0 - x).powi(2) / (1.0 - t)
        }
    };
    let c = chi_square(
        &histogram(redrawn(&TriangularQ::new(t).unwrap(), values).into_iter()),
        triangular,
    );
    assert!(
        c < limit,
        "Triangular(0.3) (redraw_fraction): chi2 = {c:.1} on 99 dof"
    );
}

#[test]
fn parameters_out_of_range_are_named() {
    for (e, name) in [
        (BetaQ::new(0.0, 1.0).unwrap_err(), "a"),
        (BetaQ::new(1.0, f64::INFINITY).unwrap_err(), "b"),
        (BetaQ::new(f64::NAN, 1.0).unwrap_err(), "a"),
        (TriangularQ::new(1.5).unwrap_err(), "mode"),
        (PertQ::new(0.5, -1.0).unwrap_err(), "shape"),
        (PertQ::new(-0.1, 4.0).unwrap_err(), "mode"),
    ] {
        assert!(
            matches!(e, Error::LawParameter { name: n, .. } if n == name),
            "{e}"
        );
        assert!(e.to_string().contains(&format!("{name} = ")), "{e}");
    }
}
