//! Lazy drawing is exact in distribution: the stick fraction `pi_J`, the fresh-slip
//! probability `p_s` and the mean return time `<tau>` agree between `Drawing::Lazy` and
//! `Drawing::Eager` within their error bars.
//!
//! Why it must hold (the argument of `Lattice`'s `# Lazy drawing`): a row's numbers that
//! propagation has not reached were read by nobody, so drawing them later, from the
//! same law and independently of everything else, leaves the joint law of everything
//! observed unchanged; and a fraction-p redraw of a fresh independent number leaves it
//! fresh and independent, so it may skip the rows not drawn yet.
//!
//! The two runs use different seeds (and lazy drawing consumes the stream differently
//! anyway), so they are independent samples of the same law. Each comparison passes
//! when `|lazy - eager| <= 4 sigma`, `sigma^2` the sum of the two squared standard
//! errors: batch means for `pi_J` (batches of 2000 steps, much longer than the
//! correlation time `~1/p = 10` steps), binomial for `p_s` (after a slip the tested
//! configuration is fresh, so those trials are independent), and the sample standard
//! error of the mean for `<tau>` (a return is a slip, so the process renews there).
//! With three comparisons a false failure has probability below 2e-4; the seeds are
//! fixed, so the test is deterministic. The test also checks that lazy drawing did
//! skip rows, so that it tests something.

use arching::{Drawing, Estimate, Observables, Params, StickSlipProcess};

const STEPS: u64 = 400_000;

fn run(drawing: Drawing, seed: u64) -> (Estimate, Estimate, Estimate) {
    // Sliding (pi_J about 0.4), with many returns, sticks and slips alike.
    let params = Params::builder()
        .with_half_width(10)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_alpha(0.85)
        .with_noise(0.1)
        .build()
        .unwrap();
    let mut process = StickSlipProcess::new(params, seed)
        .unwrap()
        .with_drawing(drawing);
    assert_eq!(process.drawing(), drawing);
    let mut obs = Observables::new().with_batch(2000).unwrap();
    process.run_steps(STEPS, &mut obs).unwrap();
    (
        obs.stick_fraction.estimate(),
        obs.transitions.p_s(),
        obs.returns.mean(),
    )
}

fn agree(what: &str, lazy: Estimate, eager: Estimate) {
    let sigma = lazy.std_error.hypot(eager.std_error);
    assert!(sigma.is_finite() && sigma > 0.0, "{what}: no error bar");
    let z = (lazy.value - eager.value) / sigma;
    println!(
        "{what}: lazy {:.5} +- {:.5}, eager {:.5} +- {:.5}, z = {z:.2}",
        lazy.value, lazy.std_error, eager.value, eager.std_error
    );
    assert!(
        z.abs() <= 4.0,
        "{what}: lazy and eager differ by {z:.2} sigma"
    );
}

#[test]
fn lazy_and_eager_drawing_agree_within_error_bars() {
    let (pi_l, ps_l, tau_l) = run(Drawing::Lazy, 101);
    let (pi_e, ps_e, tau_e) = run(Drawing::Eager, 202);
    agree("pi_J", pi_l, pi_e);
    agree("p_s", ps_l, ps_e);
    agree("<tau>", tau_l, tau_e);
}

#[test]
fn lazy_drawing_skips_rows_and_eager_is_the_default() {
    // A tall lattice (H = 60 at L = 10), sliding at alpha = 0.8 so that slips redraw it
    // lazily: loads that die out leave whole blocks of eight rows undrawn.
    let params = Params::builder()
        .with_half_width(10)
        .with_aspect_ratio(3.0)
        .with_alpha(0.8)
        .build()
        .unwrap();
    assert_eq!(
        StickSlipProcess::new(params, 3).unwrap().drawing(),
        Drawing::Eager
    );
    let mut process = StickSlipProcess::new(params, 3)
        .unwrap()
        .with_drawing(Drawing::Lazy);
    let mut partly_drawn = 0;
    for _ in 0..2000 {
        process.step().unwrap();
        partly_drawn += usize::from(!process.lattice().is_drawn());
    }
    println!("{partly_drawn} of 2000 steps left rows undrawn");
    assert!(partly_drawn > 100, "lazy drawing never skipped a row");
}
