//! The stepping choice of the analysis (`ChainRun::stepping`,
//! `AlphaCSearch::with_stepping`): a forced mode reaches every chain of an estimate,
//! `None` is the default mode, and the two modes agree in distribution.
//!
//! The statistical tolerance is four standard errors of the difference,
//! `sigma = sqrt(se_dense^2 + se_sparse^2)` with each `se` the batch-means error of its
//! chain (a test fails about once in 16,000 seeds by chance if the errors are right).

use arching::analysis::alpha_c;
use arching::analysis::critical::{
    ChainRun, DriftPoint, DriftZeroSearch, find_drift_zero, stick_fraction,
};
use arching::analysis::sweep::point_seed;
use arching::{Params, Stepping};

/// A small point: `alpha_c` is about 0.87 here, and `pi_J` is well inside `(0, 1)` at
/// `alpha` from 0.75 to 0.85.
fn small(alpha: f64) -> Params {
    Params::builder()
        .with_half_width(10)
        .with_alpha(alpha)
        .with_noise(0.1)
        .build()
        .unwrap()
}

#[test]
fn forced_modes_give_other_bits_and_the_same_stick_fraction() {
    // 100,000 steps a chain: sigma 0.003 to 0.004 on the difference, so the 4-sigma
    // check sees a sparse bias of 0.015.
    let run = ChainRun::for_noise(0.1, 100_000);
    for (alpha, seed) in [(0.75, 1), (0.8, 2), (0.85, 3)] {
        let p = small(alpha);
        let dense = stick_fraction(&p, &run.with_stepping(Stepping::Dense), seed).unwrap();
        let sparse = stick_fraction(&p, &run.with_stepping(Stepping::Sparse), seed).unwrap();
        let (d, s) = (dense.stick_fraction, sparse.stick_fraction);
        eprintln!("alpha {alpha}: dense {d:?}, sparse {s:?}");
        assert_ne!(
            d, s,
            "alpha = {alpha}: the two modes are two random streams"
        );
        assert!(
            d.value > 0.05 && d.value < 0.95,
            "alpha = {alpha}: pi_J = {d:?}"
        );
        let sigma = d.std_error.hypot(s.std_error);
        assert!(
            sigma > 0.0 && sigma < 0.02,
            "alpha = {alpha}: sigma = {sigma}"
        );
        assert!(
            (d.value - s.value).abs() <= 4.0 * sigma,
            "alpha = {alpha}: dense {d:?}, sparse {s:?}, 4 sigma = {}",
            4.0 * sigma
        );
    }
}

#[test]
fn no_stepping_is_the_default_mode_forced() {
    let run = ChainRun::for_noise(0.1, 20_000);
    assert_eq!(run.stepping, None);
    let p = small(0.8);
    assert_eq!(Stepping::for_params(&p), Stepping::Dense);
    let auto = stick_fraction(&p, &run, 5).unwrap();
    assert_eq!(
        auto,
        stick_fraction(&p, &run.with_stepping(Stepping::Dense), 5).unwrap()
    );
    assert_ne!(
        auto,
        stick_fraction(&p, &run.with_stepping(Stepping::Sparse), 5).unwrap()
    );

    // From the sparse threshold up the default is sparse: forcing dense changes the bits.
    let big = Params::builder()
        .with_half_width(Stepping::SPARSE_FROM_HALF_WIDTH)
        .with_alpha(0.88)
        .with_noise(0.1)
        .build()
        .unwrap();
    assert_eq!(Stepping::for_params(&big), Stepping::Sparse);
    let short = ChainRun {
        burn_in: 0,
        steps: 400,
        batch: 20,
        stepping: None,
    };
    let auto = stick_fraction(&big, &short, 6).unwrap();
    eprintln!("L = 150: {auto:?}");
    assert_eq!(
        auto,
        stick_fraction(&big, &short.with_stepping(Stepping::Sparse), 6).unwrap()
    );
    assert_ne!(
        auto,
        stick_fraction(&big, &short.with_stepping(Stepping::Dense), 6).unwrap()
    );
}

/// The index `j` of the sweep seed `point_seed(base, j)`, `j < n`, with which a forced
/// `stick_fraction` reproduces `point` bit for bit.
fn reproduced_by(point: &DriftPoint, run: &ChainRun, base: u64, n: u64) -> Option<u64> {
    let p = small(point.alpha);
    (0..n).find(|&j| stick_fraction(&p, run, point_seed(base, j)).unwrap() == *point)
}

#[test]
fn a_forced_mode_runs_every_chain_of_a_drift_zero_search() {
    let search = DriftZeroSearch {
        lower: 0.5,
        upper: 1.0,
        points_per_round: 4,
        rounds: 3,
        tolerance: 0.01,
        min_half_width: 0.03,
        run: ChainRun::for_noise(0.1, 4_000),
    };
    let p = small(0.8);
    let auto = find_drift_zero(&p, &search, 7).unwrap();
    let forced = |mode| DriftZeroSearch {
        run: search.run.with_stepping(mode),
        ..search
    };
    // Dense is the default at L = 10: the same search, bit for bit.
    assert_eq!(
        auto,
        find_drift_zero(&p, &forced(Stepping::Dense), 7).unwrap()
    );
    let sparse = find_drift_zero(&p, &forced(Stepping::Sparse), 7).unwrap();
    assert_ne!(auto.estimate, sparse.estimate);
    let n = sparse.points.len() as u64;
    assert!(n >= 8, "{n} points");
    // Every point is a sparse chain with one of the search's seeds, and not a dense one
    // (unless it has no spread: at alpha = 1 every step sticks in either mode).
    let sparse_run = search.run.with_stepping(Stepping::Sparse);
    let dense_run = search.run.with_stepping(Stepping::Dense);
    let mut spread = 0u64;
    let mut seeds = Vec::new();
    for d in &sparse.points {
        let j = reproduced_by(d, &sparse_run, 7, n).unwrap_or_else(|| panic!("{d:?}"));
        if d.stick_fraction.std_error > 0.0 {
            spread += 1;
            assert_eq!(reproduced_by(d, &dense_run, 7, n), None, "{d:?}");
            seeds.push(j);
        }
    }
    assert!(spread + 2 >= n, "{spread} of {n} points have spread");
    // ... each with its own seed.
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len() as u64, spread);
    // The two searches find compatible roots (4 sigma of the difference).
    let (a, b) = (auto.estimate.alpha_c, sparse.estimate.alpha_c);
    eprintln!("alpha_c: dense {a:?}, sparse {b:?}");
    assert!((a.value - b.value).abs() <= 4.0 * a.std_error.hypot(b.std_error));
}

#[test]
fn a_forced_mode_runs_every_chain_of_alpha_c() {
    let p = small(0.8);
    let search = || alpha_c(&p).with_target_error(0.01).with_seed(4);
    let auto = search().run().unwrap();
    let dense = search().with_stepping(Stepping::Dense).run().unwrap();
    assert_eq!(
        (auto.alpha_c, &auto.points, &auto.bracket),
        (dense.alpha_c, &dense.points, &dense.bracket)
    );
    let sparse = search().with_stepping(Stepping::Sparse).run().unwrap();
    assert!(sparse.target_met);
    // The refine stage: point j has seed point_seed(point_seed(seed, 1), j), no burn-in
    // (a fresh chain is at a regeneration point).
    let refine = point_seed(4, 1);
    for (j, d) in sparse.points.iter().enumerate() {
        let run = ChainRun {
            burn_in: 0,
            steps: d.steps,
            batch: 1,
            stepping: Some(Stepping::Sparse),
        };
        let again = stick_fraction(&small(d.alpha), &run, point_seed(refine, j as u64)).unwrap();
        assert_eq!(again, *d, "refine point {j}");
        let dense = ChainRun {
            stepping: Some(Stepping::Dense),
            ..run
        };
        let other = stick_fraction(&small(d.alpha), &dense, point_seed(refine, j as u64)).unwrap();
        assert_ne!(other, *d, "refine point {j}");
    }
    // The bracket stage: every point is a sparse chain of the bracket's seeds.
    // Probes of max(2000, 20 / p) = 2000 steps, no burn-in.
    let bracket_run = ChainRun {
        burn_in: 0,
        steps: 2000,
        batch: 1,
        stepping: Some(Stepping::Sparse),
    };
    let n = sparse.bracket.points.len() as u64;
    for d in &sparse.bracket.points {
        assert!(
            reproduced_by(d, &bracket_run, point_seed(4, 0), n).is_some(),
            "{d:?}"
        );
    }
    let (a, b) = (auto.alpha_c, sparse.alpha_c);
    eprintln!("alpha_c: dense {a:?}, sparse {b:?}");
    assert!((a.value - b.value).abs() <= 4.0 * a.std_error.hypot(b.std_error));
}
