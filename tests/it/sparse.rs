//! Sparse stepping (`Stepping::Sparse`, `SparseLattice`) is exact:
//! - on a configuration whose numbers are all known, the sparse pass gives the dense
//!   pass's bits (every balance, every load of the field), on every kernel;
//! - the numbers it never read do not matter: a dense lattice holding the known numbers
//!   and anything at all elsewhere gives the same bits;
//! - forgetting has the law of the redraw it stands for (each known number with
//!   probability `p`, all at a slip);
//! - dense and sparse processes agree, within 4 standard errors, on `pi_J`, `p_s`,
//!   `q_s`, the mean return time and the slip-height distribution at points across
//!   the parameter space, custom q laws and wall rules included;
//! - a sparse process is reproducible (the same seed gives the same numbers on every
//!   kernel) and resumes exactly from a checkpoint.

use arching::{
    AnchoringWall, ConfigurationChain, DefaultRng, Error, FrictionWall, Kernel, Lattice,
    Observables, Params, PeriodicSides, Phase, Propagator, QLaw, ReflectingWall, Side,
    SparseLattice, Stepping, StickSlipProcess, UniformQ, WallRule,
};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::common::inputs::lattice_params as params;

/// Every bit of a balance and a field.
fn field_bits(field: &arching::LoadField, rows: usize) -> Vec<u64> {
    let b = field.balance();
    let mut bits = vec![
        b.applied().to_bits(),
        b.walls().to_bits(),
        b.free_surface().to_bits(),
        u64::from(b.transmits()),
    ];
    for n in 0..rows {
        bits.extend(field.row(n).map(f64::to_bits));
        for side in [Side::Left, Side::Right] {
            bits.push(field.wall_load(side, n).to_bits());
        }
    }
    bits
}

/// Thresholds and coefficients from the rule's edge cases: `R_c = 0` (ties), tiny
/// `R_c` (the constant rounds to 1), `R_c = 1`, the rule off; exact ties (`q = 1/2`
/// everywhere), `q` in `{0, 1/2, 1}`, tiny `q` (subnormal loads).
fn edge_lattice(rng: &mut Xoshiro256PlusPlus, trial: usize) -> (Params, Lattice) {
    let rc = [0.0, 2f64.powi(-54), 1e-300, 0.5, 1.0, 1.5, 0.3][trial % 7];
    let l = [3, 10, 30, 45, 70][trial % 5];
    let h = [2 * l, 6 * l, 7, 300][trial % 4];
    let alpha = [0.85, 0.95, 1.0, 0.5][trial % 4];
    let p = params(l, h, rc, alpha);
    let w = 2 * l + 1;
    let kind = trial % 4;
    let q: Vec<f64> = (0..w * (h + 1))
        .map(|_| match kind {
            0 => rng.random(),
            1 => 0.5,
            2 => [0.0, 0.5, 1.0][rng.random_range(0..3usize)],
            _ => [f64::from_bits(1), 2f64.powi(-1000), 0.5, rng.random()]
                [rng.random_range(0..4usize)],
        })
        .collect();
    let walls = (0..=h).map(|_| [rng.random(), rng.random()]).collect();
    let lattice = Lattice::from_parts(&p, UniformQ, q, walls).expect("valid lattice");
    (p, lattice)
}

fn check_known_lattice<W: WallRule + Clone>(p: &Params, wall: &W, lattice: &Lattice, what: &str) {
    let rows = lattice.rows();
    for kernel in Kernel::available() {
        let mut prop = Propagator::with_wall(p, wall.clone())
            .with_kernel(kernel)
            .expect("available kernel");
        for force in [1.0, 61.0, arching::propagator::MIN_FORCE, 0.0] {
            let dense = prop.field(lattice, force).expect("valid force");
            let mut sparse = SparseLattice::from_lattice(lattice.clone());
            let mut rng = DefaultRng::seed_from_u64(0);
            let got = prop
                .field((&mut sparse, &mut rng), force)
                .expect("valid force");
            assert_eq!(
                field_bits(&got, rows),
                field_bits(&dense, rows),
                "{kernel}, F = {force}: {what}"
            );
            let b = prop
                .propagate((&mut sparse, &mut rng), force)
                .expect("valid force");
            assert_eq!(b, dense.balance(), "{kernel}: {what}");
            assert_eq!(
                prop.transmits((&mut sparse, &mut rng)).unwrap(),
                prop.transmits(lattice).unwrap(),
                "{kernel}: {what}"
            );
            // Nothing was drawn: every number was known.
            assert_eq!(sparse.known_numbers(), lattice.random_numbers(), "{what}");
        }
    }
}

#[test]
fn a_known_configuration_gives_the_dense_bits_on_the_edge_cases() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(13);
    for trial in 0..70 {
        let (p, lattice) = edge_lattice(&mut rng, trial);
        let what = format!(
            "trial {trial}, L = {}, H = {}, R_c = {:e}",
            lattice.half_width(),
            lattice.height(),
            p.threshold()
        );
        check_known_lattice(&p, &AnchoringWall, &lattice, &what);
        check_known_lattice(&p, &ReflectingWall, &lattice, &what);
        check_known_lattice(&p, &PeriodicSides, &lattice, &what);
        check_known_lattice(&p, &FrictionWall::new(0.4).unwrap(), &lattice, &what);
    }
}

/// A dense lattice holding the sparse lattice's known numbers and `fill` elsewhere.
fn completed(
    p: &Params,
    sparse: &SparseLattice<UniformQ>,
    fill: &mut Xoshiro256PlusPlus,
) -> Lattice {
    let (l, h) = (p.half_width() as isize, p.height());
    let mut q = Vec::new();
    for n in 0..=h {
        for i in -l..=l {
            q.push(sparse.q(i, n).unwrap_or_else(|| fill.random()));
        }
    }
    let walls = (0..=h)
        .map(|n| {
            [Side::Left, Side::Right]
                .map(|s| sparse.wall_number(s, n).unwrap_or_else(|| fill.random()))
        })
        .collect();
    Lattice::from_parts(p, UniformQ, q, walls).expect("valid lattice")
}

/// Propagation reads every number that matters: the numbers left unknown can be
/// anything, and some rows are read grain by grain (partly known).
#[test]
fn the_numbers_never_read_do_not_matter() {
    let mut partly_known_rows = 0;
    let mut known_share = (0, 0);
    let mut fill = Xoshiro256PlusPlus::seed_from_u64(99);
    for (trial, &(l, b, rc, alpha)) in [
        (40, 1.0, 0.5, 0.87),
        (60, 3.0, 0.5, 0.9),
        (80, 1.0, 0.0, 0.9),
        (50, 1.0, 2f64.powi(-54), 0.88),
        (70, 1.0, 1.0, 0.95),
        (30, 3.0, 0.5, 0.84),
    ]
    .iter()
    .enumerate()
    {
        let p = Params::builder()
            .with_half_width(l)
            .with_aspect_ratio(b)
            .with_threshold(rc)
            .with_alpha(alpha)
            .build()
            .unwrap();
        let mut rng = DefaultRng::seed_from_u64(trial as u64);
        let mut prop = Propagator::new(&p);
        for _ in 0..6 {
            let mut sparse = SparseLattice::unknown(&p, UniformQ).unwrap();
            let field = prop.field((&mut sparse, &mut rng), 1.0).unwrap();
            for _ in 0..2 {
                let dense = prop.field(&completed(&p, &sparse, &mut fill), 1.0).unwrap();
                assert_eq!(
                    field_bits(&dense, p.height() + 1),
                    field_bits(&field, p.height() + 1),
                    "L = {l}, b = {b}, R_c = {rc}"
                );
            }
            let w = 2 * l + 1;
            partly_known_rows += (0..=p.height())
                .filter(|&n| {
                    let known = (-(l as isize)..=l as isize)
                        .filter(|&i| sparse.is_known(i, n) == Some(true))
                        .count();
                    known > 0 && known < w
                })
                .count();
            known_share.0 += sparse.known_numbers();
            known_share.1 += (w + 2) * (p.height() + 1);
        }
    }
    assert!(
        10 * known_share.0 < 9 * known_share.1,
        "most numbers stay unknown: {known_share:?}"
    );
    assert!(
        partly_known_rows > 100,
        "the sparse rows ran ({partly_known_rows} partly known rows)"
    );
}

/// Each known number is forgotten with probability `p`, independently: over `T` trials
/// a number's forget count is Binomial(`T`, `p`) (mean `T p`, sd `sqrt(T p (1 - p))`);
/// every number's count lies within 4.5 sd (50 numbers: a false alarm below 1e-3), and
/// the block's numbers are redrawn with probability `p` as well.
#[test]
fn forgetting_has_the_law_of_the_redraw() {
    let p = params(3, 4, 0.5, 0.9);
    let trials = 4000u32;
    let prob = 0.3;
    let mut rng = DefaultRng::seed_from_u64(5);
    let mut single = [0u32; 7 * 5];
    let mut block_changed = 0u32;
    for _ in 0..trials {
        // Rows 0 and 1 in the block, rows 2.. known singly after a pass at alpha = 0
        // (where every grain carries load).
        let lattice = Lattice::uniform(&p, &mut rng).unwrap();
        let mut sparse = SparseLattice::unknown(&p, UniformQ).unwrap();
        let mut prop = Propagator::new(&params(3, 4, 1.5, 0.0));
        prop.transmits((&mut sparse, &mut rng)).unwrap();
        let before: Vec<Option<f64>> = (0..=4)
            .flat_map(|n| (-3..=3).map(move |i| (i, n)))
            .map(|(i, n)| sparse.q(i, n))
            .collect();
        assert!(
            before.iter().all(Option::is_some),
            "every q read at alpha = 0"
        );
        sparse.forget_fraction(prob, &mut rng).unwrap();
        for (k, b) in before.iter().enumerate() {
            let (i, n) = ((k % 7) as isize - 3, k / 7);
            let after = sparse.q(i, n);
            if n < sparse.dense_rows() {
                block_changed += u32::from(after != *b);
            } else if after.is_none() {
                single[k] += 1;
            }
        }
        drop(lattice);
    }
    let mean = f64::from(trials) * prob;
    let sd = (mean * (1.0 - prob)).sqrt();
    let dense_rows = {
        let mut s = SparseLattice::unknown(&p, UniformQ).unwrap();
        Propagator::new(&params(3, 4, 1.5, 0.0))
            .transmits((&mut s, &mut rng))
            .unwrap();
        s.dense_rows()
    };
    for (k, &c) in single.iter().enumerate().skip(7 * dense_rows) {
        assert!(
            (f64::from(c) - mean).abs() < 4.5 * sd,
            "number {k} forgotten {c} times in {trials}, expected {mean} +- {sd}"
        );
    }
    // The block: 7 q per row redrawn with probability p each.
    let n_block = f64::from(trials) * (7 * dense_rows) as f64;
    let (m, s) = (n_block * prob, (n_block * prob * (1.0 - prob)).sqrt());
    assert!(dense_rows > 0);
    assert!(
        (f64::from(block_changed) - m).abs() < 4.0 * s,
        "block redraws {block_changed}, expected {m} +- {s}"
    );
}

#[test]
fn forgetting_edge_values() {
    let p = params(20, 40, 0.5, 0.9);
    let mut rng = DefaultRng::seed_from_u64(3);
    let mut s = SparseLattice::unknown(&p, UniformQ).unwrap();
    Propagator::new(&p).transmits((&mut s, &mut rng)).unwrap();
    let known = s.known_numbers();
    assert!(known > 0);
    s.forget_fraction(0.0, &mut rng).unwrap();
    assert_eq!(s.known_numbers(), known);
    for bad in [-0.1, 1.5, f64::NAN] {
        assert!(matches!(
            s.forget_fraction(bad, &mut rng),
            Err(Error::Noise { .. })
        ));
    }
    assert_eq!(s.known_numbers(), known);
    s.forget_fraction(1.0, &mut rng).unwrap();
    assert_eq!((s.known_numbers(), s.dense_rows()), (0, 0));
    Propagator::new(&p).transmits((&mut s, &mut rng)).unwrap();
    assert!(s.known_numbers() > 0);
    s.forget_all();
    assert_eq!(s.known_numbers(), 0);
    assert_eq!(s.q(0, 0), None);
    assert_eq!(s.wall_number(Side::Left, 3), None);
    assert_eq!(s.is_known(21, 0), None);
    assert_eq!(s.is_known(0, 41), None);
}

/// Per-replica sums for a ratio estimator with a replica-level (cluster) standard error:
/// `sum(a) / sum(b)`, its variance `sum((a - r b)^2) / sum(b)^2 * R / (R - 1)`.
#[derive(Default)]
struct Ratio {
    a: Vec<f64>,
    b: Vec<f64>,
}

impl Ratio {
    fn push(&mut self, a: f64, b: f64) {
        self.a.push(a);
        self.b.push(b);
    }

    fn estimate(&self) -> (f64, f64) {
        let (sa, sb): (f64, f64) = (self.a.iter().sum(), self.b.iter().sum());
        let r = sa / sb;
        let n = self.a.len() as f64;
        let v: f64 = self
            .a
            .iter()
            .zip(&self.b)
            .map(|(a, b)| (a - r * b).powi(2))
            .sum::<f64>()
            / (sb * sb)
            * n
            / (n - 1.0);
        (r, v.sqrt())
    }
}

/// The statistics of one stepping mode at one point, from `replicas` independent runs
/// of `steps` steps from a fresh configuration: the law of everything at a fixed time
/// is the same for both modes, so the replica means agree in law.
fn statistics<D, W>(
    p: &Params,
    law: &D,
    wall: &W,
    stepping: Stepping,
    replicas: u64,
    steps: u64,
    seed: u64,
) -> Vec<(&'static str, (f64, f64))>
where
    D: QLaw + Clone,
    W: WallRule + Clone,
{
    let names = [
        "pi_J",
        "p_s",
        "q_s",
        "mean return time",
        "mean slip height",
        "P(height >= 2)",
        "P(height >= 4)",
    ];
    let mut ratios: Vec<Ratio> = names.iter().map(|_| Ratio::default()).collect();
    for r in 0..replicas {
        let rng = DefaultRng::seed_from_u64(seed * 1_000_003 + r);
        let mut process = StickSlipProcess::with_rules(*p, law.clone(), wall.clone(), rng)
            .unwrap()
            .with_stepping(stepping)
            .unwrap();
        assert_eq!(process.stepping(), stepping);
        let mut obs = Observables::new();
        process.run_steps(steps, &mut obs).unwrap();
        let t = &obs.transitions;
        let tested = (t.count(Phase::Stick, Phase::Stick)
            + t.count(Phase::Stick, Phase::Slip)
            + t.count(Phase::Slip, Phase::Stick)
            + t.count(Phase::Slip, Phase::Slip)) as f64;
        let sticks_tested =
            (t.count(Phase::Stick, Phase::Stick) + t.count(Phase::Slip, Phase::Stick)) as f64;
        ratios[0].push(sticks_tested, tested);
        ratios[1].push(
            t.count(Phase::Slip, Phase::Slip) as f64,
            (t.count(Phase::Slip, Phase::Slip) + t.count(Phase::Slip, Phase::Stick)) as f64,
        );
        ratios[2].push(
            t.count(Phase::Stick, Phase::Slip) as f64,
            (t.count(Phase::Stick, Phase::Slip) + t.count(Phase::Stick, Phase::Stick)) as f64,
        );
        let returns = obs.returns.count() as f64;
        let total = |mean: f64, count: f64| if count > 0.0 { mean * count } else { 0.0 };
        ratios[3].push(total(obs.returns.mean().value, returns), returns);
        let events = obs.slips.events() as f64;
        let heights = obs.slips.heights();
        ratios[4].push(total(obs.slips.mean_height().value, events), events);
        let at_least = |k: u64| heights.count_at_least(k) as f64;
        ratios[5].push(at_least(2), events);
        ratios[6].push(at_least(4), events);
    }
    // A statistic without data (no return, no slip event) is NaN.
    names
        .iter()
        .zip(&ratios)
        .map(|(&n, r)| (n, r.estimate()))
        .collect()
}

fn agree<D: QLaw + Clone, W: WallRule + Clone>(
    what: &str,
    p: &Params,
    law: D,
    wall: W,
    replicas: u64,
    steps: u64,
) {
    let dense = statistics(p, &law, &wall, Stepping::Dense, replicas, steps, 1);
    let sparse = statistics(p, &law, &wall, Stepping::Sparse, replicas, steps, 2);
    let mut compared = 0;
    for ((name, (a, sa)), (_, (b, sb))) in dense.iter().zip(&sparse) {
        if a.is_nan() || b.is_nan() {
            // Too rare at this point to be seen in one of the two runs.
            continue;
        }
        compared += 1;
        let sigma = (sa * sa + sb * sb).sqrt();
        if sigma == 0.0 {
            assert_eq!(a, b, "{what}: {name} (no spread)");
            continue;
        }
        assert!(
            (a - b).abs() <= 4.0 * sigma,
            "{what}: {name} dense {a:.5} +- {sa:.5}, sparse {b:.5} +- {sb:.5} ({:.1} sigma)",
            (a - b).abs() / sigma
        );
    }
    assert!(compared >= 3, "{what}: only {compared} statistics had data");
}

fn point(l: usize, b: f64, rc: f64, alpha: f64, noise: f64) -> Params {
    Params::builder()
        .with_half_width(l)
        .with_aspect_ratio(b)
        .with_threshold(rc)
        .with_alpha(alpha)
        .with_noise(noise)
        .build()
        .unwrap()
}

#[test]
fn dense_and_sparse_processes_agree_near_the_paper() {
    agree(
        "L = 30, b = 1, p = 0.01",
        &point(30, 1.0, 0.5, 0.838, 0.01),
        UniformQ,
        AnchoringWall,
        150,
        400,
    );
    agree(
        "L = 30, b = 3, p = 0.01",
        &point(30, 3.0, 0.5, 0.86, 0.01),
        UniformQ,
        AnchoringWall,
        60,
        400,
    );
    agree(
        "L = 120, b = 1, p = 0.01",
        &point(120, 1.0, 0.5, 0.883, 0.01),
        UniformQ,
        AnchoringWall,
        20,
        400,
    );
}

#[test]
fn dense_and_sparse_processes_agree_across_the_parameters() {
    agree(
        "L = 5, R_c = 0, p = 0.1",
        &point(5, 1.0, 0.0, 0.7, 0.1),
        UniformQ,
        AnchoringWall,
        200,
        300,
    );
    agree(
        "L = 12, R_c = 1.5 (rule off), p = 1",
        &point(12, 1.0, 1.5, 0.9, 1.0),
        UniformQ,
        ReflectingWall,
        100,
        300,
    );
    agree(
        "L = 20, b = 3, p = 0.001, Beta(2, 2)",
        &point(20, 3.0, 0.5, 0.85, 0.001),
        arching::rand_distr::Beta::new(2.0, 2.0).unwrap(),
        AnchoringWall,
        100,
        300,
    );
    // A dear law with the fast sampler: lazy dense drawing, and the sparse pass from
    // the first row with fewer than half its grains loaded.
    agree(
        "L = 30, b = 1, p = 0.01, BetaQ(2, 3)",
        &point(30, 1.0, 0.5, 0.86, 0.01),
        arching::BetaQ::new(2.0, 3.0).unwrap(),
        AnchoringWall,
        100,
        300,
    );
    agree(
        "L = 40, p = 0.3, friction",
        &point(40, 1.0, 0.5, 0.6, 0.3),
        UniformQ,
        FrictionWall::new(0.5).unwrap(),
        80,
        300,
    );
    agree(
        "L = 25, R_c = 1, periodic",
        &point(25, 1.0, 1.0, 0.5, 0.05),
        UniformQ,
        PeriodicSides,
        80,
        300,
    );
    agree(
        "L = 60, b = 1, R_c = 2^-54",
        &point(60, 1.0, 2f64.powi(-54), 0.9, 0.02),
        UniformQ,
        AnchoringWall,
        40,
        300,
    );
}

/// The default depends on the geometry alone.
#[test]
fn the_default_stepping_follows_the_half_width() {
    for l in [
        1,
        30,
        Stepping::SPARSE_FROM_HALF_WIDTH - 1,
        Stepping::SPARSE_FROM_HALF_WIDTH,
        400,
    ] {
        let p = Params::builder().with_half_width(l).build().unwrap();
        let want = if l >= Stepping::SPARSE_FROM_HALF_WIDTH {
            Stepping::Sparse
        } else {
            Stepping::Dense
        };
        assert_eq!(Stepping::for_params(&p), want);
        assert_eq!(ConfigurationChain::new(p, 1).unwrap().stepping(), want);
    }
}

/// The same seed gives the same numbers, on every kernel.
#[test]
fn a_sparse_run_is_the_same_on_every_kernel() {
    let p = point(50, 1.0, 0.5, 0.86, 0.02);
    let run = |kernel: Kernel| {
        let mut process = StickSlipProcess::new(p, 8)
            .unwrap()
            .with_stepping(Stepping::Sparse)
            .unwrap()
            .with_kernel(kernel)
            .unwrap();
        let mut path = Vec::new();
        for _ in 0..1500 {
            let s = process.step().unwrap();
            path.push((s.k, s.t));
        }
        (path, process.sparse_lattice().unwrap().known_numbers())
    };
    let want = run(Kernel::Scalar);
    assert!(want.0.iter().any(|&(k, _)| k > 3), "the run leaves zero");
    for kernel in Kernel::available() {
        assert_eq!(run(kernel), want, "{kernel}");
    }
}

/// Switching modes keeps the configuration: to sparse every number stays known, to
/// dense every known number keeps its value (the unknown ones are drawn).
#[test]
fn switching_modes_keeps_the_configuration() {
    let p = point(20, 1.0, 0.5, 0.85, 0.05);
    let mut process = StickSlipProcess::new(p, 4).unwrap();
    process.run_steps(100, &mut ()).unwrap();
    let before = process.field(1.0).unwrap();
    let mut process = process.with_stepping(Stepping::Sparse).unwrap();
    assert_eq!(process.field(1.0).unwrap(), before);
    let s = process.sparse_lattice().unwrap();
    assert_eq!(s.known_numbers(), process.lattice().random_numbers());
    process.run_steps(300, &mut ()).unwrap();
    let s = process.sparse_lattice().unwrap().clone();
    assert!(s.known_numbers() < process.lattice().random_numbers());
    let process = process.with_stepping(Stepping::Dense).unwrap();
    assert!(process.sparse_lattice().is_none());
    for n in 0..=20usize * 2 {
        for i in -20..=20 {
            if let Some(q) = s.q(i, n) {
                assert_eq!(process.lattice().q(i, n), Some(q), "q({i}, {n})");
            }
        }
        for side in [Side::Left, Side::Right] {
            if let Some(a) = s.wall_number(side, n) {
                assert_eq!(process.lattice().wall_number(side, n), Some(a));
            }
        }
    }
}

/// The numbers known singly (above the dense block) are forgotten with probability `p`
/// each: over all trials the count forgotten is Binomial(`K`, `p`) for the `K` singles
/// seen; within 4 sd.
#[test]
fn single_known_numbers_are_forgotten_with_probability_p() {
    let p = point(40, 1.0, 0.5, 0.9, 0.3);
    let mut rng = DefaultRng::seed_from_u64(17);
    let mut prop = Propagator::new(&p);
    let (mut seen, mut forgotten) = (0u64, 0u64);
    for _ in 0..300 {
        let mut s = SparseLattice::unknown(&p, UniformQ).unwrap();
        prop.transmits((&mut s, &mut rng)).unwrap();
        let singles: Vec<(isize, usize)> = (s.dense_rows()..=p.height())
            .flat_map(|n| (-40..=40).map(move |i| (i, n)))
            .filter(|&(i, n)| s.is_known(i, n) == Some(true))
            .collect();
        s.forget_fraction(0.3, &mut rng).unwrap();
        seen += singles.len() as u64;
        forgotten += singles
            .iter()
            .filter(|&&(i, n)| s.q(i, n).is_none())
            .count() as u64;
    }
    assert!(seen > 10_000, "{seen} singles");
    let (m, sd) = (seen as f64 * 0.3, (seen as f64 * 0.3 * 0.7).sqrt());
    assert!(
        (forgotten as f64 - m).abs() < 4.0 * sd,
        "{forgotten} of {seen} forgotten, expected {m} +- {sd}"
    );
}

#[cfg(feature = "serde")]
mod checkpoints {
    use super::*;

    #[test]
    fn a_sparse_process_resumes_exactly() {
        let p = point(40, 1.0, 0.5, 0.86, 0.02);
        let mut process = StickSlipProcess::new(p, 21)
            .unwrap()
            .with_stepping(Stepping::Sparse)
            .unwrap();
        for stop in [0u64, 1, 37, 500] {
            process.run_steps(stop, &mut ()).unwrap();
            let saved = process.to_checkpoint().unwrap();
            let mut resumed = StickSlipProcess::from_checkpoint(&saved).unwrap();
            assert_eq!(resumed.stepping(), Stepping::Sparse);
            assert_eq!(
                resumed.to_checkpoint().unwrap(),
                saved,
                "a checkpoint reads back as itself"
            );
            let mut a = process.clone();
            for _ in 0..400 {
                assert_eq!(
                    a.step().unwrap(),
                    resumed.step().unwrap(),
                    "after {stop} steps"
                );
            }
        }
    }

    /// A law with a fast fill keeps values drawn ahead for its single draws: the
    /// checkpoint carries them (`drawn_ahead`), so that the resumed process draws what
    /// the uninterrupted one draws; one outside `[0, 1]`, or more than the pool holds,
    /// is refused.
    #[test]
    fn a_sparse_process_with_a_fast_law_resumes_exactly() {
        type Beta = StickSlipProcess<arching::BetaQ, AnchoringWall, DefaultRng>;
        let p = point(40, 1.0, 0.5, 0.86, 0.02);
        let law = arching::BetaQ::new(2.0, 3.0).unwrap();
        let mut process: Beta =
            StickSlipProcess::with_rules(p, law, AnchoringWall, DefaultRng::seed_from_u64(22))
                .unwrap()
                .with_stepping(Stepping::Sparse)
                .unwrap();
        let mut pending = 0;
        for stop in [0u64, 1, 37, 500] {
            process.run_steps(stop, &mut ()).unwrap();
            let saved = process.to_checkpoint().unwrap();
            let value: serde_json::Value = serde_json::from_str(&saved).unwrap();
            pending += value["known"]["drawn_ahead"].as_array().map_or(0, Vec::len);
            let mut resumed: Beta = arching::checkpoint::from_json(&saved).unwrap();
            assert_eq!(resumed.to_checkpoint().unwrap(), saved);
            let mut a = process.clone();
            for _ in 0..400 {
                assert_eq!(
                    a.step().unwrap(),
                    resumed.step().unwrap(),
                    "after {stop} steps"
                );
            }
            assert_eq!(a.to_checkpoint().unwrap(), resumed.to_checkpoint().unwrap());
            let refuse = |edit: &dyn Fn(&mut serde_json::Value), why: &str| {
                let mut v = value.clone();
                edit(&mut v);
                let err = arching::checkpoint::from_json::<Beta>(&v.to_string()).unwrap_err();
                assert!(matches!(err, Error::Checkpoint { .. }), "{why}: {err}");
                assert!(err.to_string().contains(why), "{why}: {err}");
            };
            refuse(
                &|v| v["known"]["drawn_ahead"] = vec![1.5].into(),
                "outside [0, 1]",
            );
            refuse(
                &|v| v["known"]["drawn_ahead"] = vec![0.5; 65].into(),
                "at most 64",
            );
        }
        assert!(pending > 0, "no checkpoint held values drawn ahead");
    }

    #[test]
    fn a_corrupt_sparse_checkpoint_is_refused() {
        let p = point(10, 1.0, 0.5, 0.9, 0.02);
        let mut process = StickSlipProcess::new(p, 2)
            .unwrap()
            .with_stepping(Stepping::Sparse)
            .unwrap();
        process.run_steps(50, &mut ()).unwrap();
        let saved: serde_json::Value =
            serde_json::from_str(&process.to_checkpoint().unwrap()).unwrap();
        let refuse = |edit: &dyn Fn(&mut serde_json::Value), why: &str| {
            let mut v = saved.clone();
            edit(&mut v);
            let err = StickSlipProcess::from_checkpoint(&v.to_string()).unwrap_err();
            assert!(matches!(err, Error::Checkpoint { .. }), "{why}: {err}");
            assert!(err.to_string().contains(why), "{why}: {err}");
        };
        refuse(&|v| v["known"]["dense_rows"] = 1000.into(), "dense block");
        refuse(&|v| v["known"]["list"][0] = (1u32 << 30).into(), "beyond");
        refuse(
            &|v| {
                let list = v["known"]["list"].as_array().unwrap().clone();
                let mut twice = list.clone();
                twice.push(list[list.len() - 1].clone());
                v["known"]["list"] = twice.into();
                let mut values = v["known"]["values"].as_array().unwrap().clone();
                values.push(0.5.into());
                v["known"]["values"] = values.into();
            },
            "twice",
        );
        refuse(&|v| v["known"]["values"] = vec![0.5].into(), "values");
        refuse(
            &|v| v["known"]["pending"] = vec![1u64; 40].into(),
            "buffered",
        );
        refuse(
            &|v| {
                v["known"] = serde_json::Value::Null;
            },
            "without a list",
        );
        refuse(
            &|v| {
                v["stepping"] = "Dense".into();
            },
            "with a list",
        );
    }
}
