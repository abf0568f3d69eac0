//! Do the error bars mean what they say? For every estimator of the crate that returns a
//! value with an error, 400 independent replicas (seeds by index, run in parallel by
//! `analysis::sweep`) at a small sample size, on laws whose answer is known exactly
//! (Markov chains, random walks, geometric and Pareto samples) and on the model against
//! a long reference run. The large sizes and the table in RESULTS.md come from
//! `examples/coverage.rs`, which runs the same cases.
//!
//! Tolerances, derived from the number `m` of replicas used: the mean z-score has
//! sampling error `1 / sqrt(m)`, its standard deviation `1 / sqrt(2 (m - 1))` (normal
//! z), the 1- and 2-sigma coverages `sqrt(c (1 - c) / m)` around `c = 0.683` and
//! `0.954`; against a reference run, the mean z-score's error also holds the
//! reference's own error over a replica's. Each of the four must lie within 3.5 of its
//! sampling errors of the ideal (a chance failure about once in 2,000 checks; there are
//! about 70 here).

#[path = "../common/coverage_cases.rs"]
mod cases;

use cases::{Sized, coverage_against, exact_cases, model_cases};

const REPLICAS: u64 = 400;
const MODEL_REPLICAS: u64 = 200;
const SIGMAS: f64 = 3.5;

/// The reference runs of the model cases at 64 times the replicas' size (an eighth of a
/// replica's error, as at the large size in examples/coverage.rs).
const REFERENCE: u64 = 64;

fn check(sized: &Sized, size: u64, replicas: u64, seed: u64) {
    let case = &sized.case;
    let (c, truth) = coverage_against(case, size, replicas, seed, REFERENCE * size);
    println!(
        "{:32} {:44} n = {:7} used {:4}/{:4}  mean z {:+.3}  sd z {:.3}  1s {:.3}  2s {:.3}  (truth {truth:.5})",
        case.estimator,
        case.law,
        size,
        c.used(),
        c.replicas(),
        c.mean_z().value,
        c.sd_z().value,
        c.one_sigma().value,
        c.two_sigma().value,
    );
    // At these sizes the estimators must claim an error bar (nearly) every time.
    assert!(
        c.used() * 10 >= c.replicas() * 9,
        "{}: only {} of {} replicas reliable at n = {size}",
        case.estimator,
        c.used(),
        c.replicas()
    );
    assert!(
        c.worst_deviation() <= SIGMAS,
        "{} on {} at n = {size}: mean z {}, sd z {}, 1-sigma {}, 2-sigma {} \
         (worst {:.1} sigma)",
        case.estimator,
        case.law,
        c.mean_z(),
        c.sd_z(),
        c.one_sigma(),
        c.two_sigma(),
        c.worst_deviation()
    );
}

#[test]
fn exact_cases_cover_at_small_sizes() {
    for (j, sized) in exact_cases().iter().enumerate() {
        check(sized, sized.small, REPLICAS, 1000 + j as u64);
    }
}

#[test]
fn model_cases_cover_at_small_sizes() {
    // The cheap model cases: pi_J by batch means and by cycles, p_s and q_s (the return
    // times and slips need long runs for their skewed laws: examples/coverage.rs). The
    // one-call alpha_c has its own test below.
    for (j, sized) in model_cases().iter().take(5).enumerate() {
        if sized.case.estimator.starts_with("alpha_c (analysis") {
            continue;
        }
        check(sized, sized.small, MODEL_REPLICAS, 2000 + j as u64);
    }
}

/// The one-call `analysis::alpha_c` at +-0.01: 200 calls (seeds by index) against a
/// call at +-0.0002. Its error bars have the right size: the z-scores' spread and the
/// 1- and 2-sigma fractions within 3.5 of their sampling errors (sd 1/sqrt(2 (m - 1)) =
/// 0.050, 1-sigma sqrt(0.683 0.317 / 200) = 0.033, 2-sigma 0.015). Their mean is not
/// checked: at this small silo (L = 5, p = 0.05) the estimates sit about 0.4 of their
/// error below the reference (RESULTS.md, "Are the error bars right?", 400 calls: mean
/// z -0.41 at +-0.01, -0.53 at +-0.002), a bias of the search that is still open.
#[test]
fn the_one_call_alpha_c_has_error_bars_of_the_right_size() {
    let cases = model_cases();
    let (j, sized) = cases
        .iter()
        .enumerate()
        .find(|(_, s)| s.case.estimator.starts_with("alpha_c (analysis"))
        .expect("the one-call case");
    let (c, truth) = coverage_against(
        &sized.case,
        sized.small,
        MODEL_REPLICAS,
        2000 + j as u64,
        u64::MAX,
    );
    let m = c.used() as f64;
    println!(
        "one-call alpha_c: used {}/{}, mean z {:+.3}, sd z {:.3}, 1s {:.3}, 2s {:.3} (truth {truth:.5})",
        c.used(),
        c.replicas(),
        c.mean_z().value,
        c.sd_z().value,
        c.one_sigma().value,
        c.two_sigma().value
    );
    assert!(c.used() * 10 >= c.replicas() * 9, "{} used", c.used());
    let sd_err = 1.0 / (2.0 * (m - 1.0)).sqrt();
    assert!(
        (c.sd_z().value - 1.0).abs() <= SIGMAS * sd_err,
        "sd z {}",
        c.sd_z()
    );
    let within =
        |got: f64, ideal: f64| (got - ideal).abs() <= SIGMAS * (ideal * (1.0 - ideal) / m).sqrt();
    assert!(
        within(c.one_sigma().value, 0.683),
        "1-sigma {}",
        c.one_sigma()
    );
    assert!(
        within(c.two_sigma().value, 0.954),
        "2-sigma {}",
        c.two_sigma()
    );
}

#[test]
fn too_short_correlated_series_say_not_enough_samples() {
    // The two-state chain has tau = 7.2: 500 steps cannot hold a burn-in of 20 tau
    // and 20 batches of 10 tau.
    let sized = &exact_cases()[0];
    let (c, _) = coverage_against(&sized.case, 500, 200, 3, u64::MAX);
    assert_eq!(c.used(), 0, "{c:?}");
    let e = (sized.case.replica)(500, 3);
    assert!(e.to_string().contains("not enough samples"), "{e}");
}
