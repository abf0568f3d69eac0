//! Noise rules (docs/MODEL.md section 8): each rule's redraw frequencies match its
//! definition, the chain hands a rule the stuck configuration's own field, bad rules
//! and bad parameters get typed errors, and the paper's rule keeps its stream.

use arching::noise::{self, NoiseRule, Number, Stuck};
use arching::rand::SeedableRng;
use arching::{
    ConfigurationChain, DefaultRng, DepthNoise, Error, Lattice, LoadNoise, Params, Phase,
    Propagator, Side, Stepping, UniformNoise, WallNoise,
};

fn params(l: usize, p: f64, alpha: f64) -> Params {
    Params::builder()
        .with_half_width(l)
        .with_noise(p)
        .with_alpha(alpha)
        .build()
        .unwrap()
}

/// Every number of the lattice, in stream order.
fn numbers(params: &Params) -> Vec<Number> {
    let l = params.half_width() as isize;
    let mut out = Vec::new();
    for n in 0..=params.height() {
        out.extend((-l..=l).map(|i| Number::Grain { i, n }));
        out.push(Number::Wall {
            side: Side::Left,
            n,
        });
        out.push(Number::Wall {
            side: Side::Right,
            n,
        });
    }
    out
}

fn value(lattice: &Lattice, x: Number) -> f64 {
    match x {
        Number::Grain { i, n } => lattice.q(i, n).unwrap(),
        Number::Wall { side, n } => lattice.wall_number(side, n).unwrap(),
    }
}

/// Redraws one stuck configuration `trials` times by `rule` and checks, number by
/// number, that the count of redraws is Binomial(trials, p_x): exactly 0 or `trials`
/// for `p_x` = 0 or 1, otherwise within 5 sigma of `trials p_x` (sigma =
/// sqrt(trials p_x (1 - p_x))); and that the chi-square over all numbers is within
/// 5 sigma (sqrt(2 dof)) of its degrees of freedom. A redraw gives the same value
/// with probability about 2^-32, so a changed value counts a redraw.
fn check_frequencies<N: NoiseRule>(params: &Params, rule: &N, seed: u64) -> Vec<f64> {
    let mut rng = DefaultRng::seed_from_u64(seed);
    let lattice = Lattice::uniform(params, &mut rng).unwrap();
    let field = Propagator::new(params).field(&lattice, 1.0).unwrap();
    let mut scratch = Vec::new();
    let stuck = Stuck::new(params, Some(&field), &mut scratch);
    let all = numbers(params);
    let expected: Vec<f64> = all.iter().map(|&x| rule.probability(x, &stuck)).collect();
    let trials = 4000u32;
    let mut counts = vec![0u32; all.len()];
    for _ in 0..trials {
        let mut l = lattice.clone();
        let sum = noise::redraw(&mut l, rule, &stuck, &mut rng).unwrap();
        assert!((sum - expected.iter().sum::<f64>()).abs() < 1e-9);
        for (c, &x) in counts.iter_mut().zip(&all) {
            *c += u32::from(value(&l, x) != value(&lattice, x));
        }
    }
    let (mut chi2, mut dof) = (0.0, 0usize);
    let m = f64::from(trials);
    for ((&c, &p), x) in counts.iter().zip(&expected).zip(&all) {
        if p == 0.0 || p == 1.0 {
            assert_eq!(f64::from(c), m * p, "{x}: p_x = {p}");
            continue;
        }
        let sigma = (m * p * (1.0 - p)).sqrt();
        let z = (f64::from(c) - m * p) / sigma;
        assert!(
            z.abs() < 5.0,
            "{x}: {c} redraws in {trials}, p_x = {p} (z = {z:.2})"
        );
        chi2 += z * z;
        dof += 1;
    }
    if dof > 0 {
        let d = dof as f64;
        assert!(
            (chi2 - d).abs() < 5.0 * (2.0 * d).sqrt(),
            "chi2 {chi2:.1} on {dof} dof"
        );
    }
    expected
}

#[test]
fn the_uniform_rule_redraws_every_number_with_p() {
    let p = params(4, 0.3, 0.8);
    let expected = check_frequencies(&p, &UniformNoise, 1);
    assert!(expected.iter().all(|&x| x == 0.3));
    assert_eq!(UniformNoise.uniform(&p), Some(0.3));
}

#[test]
fn the_load_rule_follows_the_load_both_signs_of_gamma() {
    let p = params(4, 0.2, 0.8);
    for gamma in [1.5, -1.0] {
        let rule = LoadNoise::new(gamma, 0.05)
            .unwrap()
            .with_wall_probability(0.4)
            .unwrap();
        let expected = check_frequencies(&p, &rule, 2);
        // Loaded grains: min(1, p (w / w_mean)^gamma); unloaded: the floor; walls: 0.4.
        let mut rng = DefaultRng::seed_from_u64(2);
        let lattice = Lattice::uniform(&p, &mut rng).unwrap();
        let field = Propagator::new(&p).field(&lattice, 1.0).unwrap();
        let loaded: Vec<f64> = (0..=p.height())
            .flat_map(|n| field.row(n).collect::<Vec<_>>())
            .filter(|&w| w > 0.0)
            .collect();
        let mean = loaded.iter().sum::<f64>() / loaded.len() as f64;
        for (&x, &e) in numbers(&p).iter().zip(&expected) {
            let want = match x {
                Number::Wall { .. } => 0.4,
                Number::Grain { i, n } => {
                    let w = field.load(i, n).unwrap();
                    if w > 0.0 {
                        (0.2 * (w / mean).powf(gamma)).min(1.0)
                    } else {
                        0.05
                    }
                }
            };
            assert!(
                (e - want).abs() < 1e-12 * want.max(1.0),
                "{x}: {e} against {want}"
            );
        }
        // gamma > 0 sends the most loaded grain to p_x > p, gamma < 0 below.
        let top = (0..=p.height())
            .flat_map(|n| (-4..=4).map(move |i| (i, n)))
            .max_by(|a, b| {
                field
                    .load(a.0, a.1)
                    .unwrap()
                    .total_cmp(&field.load(b.0, b.1).unwrap())
            })
            .unwrap();
        let mut scratch = Vec::new();
        let stuck = Stuck::new(&p, Some(&field), &mut scratch);
        let px = rule.probability(Number::Grain { i: top.0, n: top.1 }, &stuck);
        assert_eq!(px > 0.2, gamma > 0.0);
    }
}

#[test]
fn the_walls_only_rule_moves_wall_numbers_only() {
    let p = params(4, 0.35, 0.8);
    let expected = check_frequencies(&p, &WallNoise, 3);
    for (x, e) in numbers(&p).into_iter().zip(expected) {
        assert_eq!(e, if x.is_wall_number() { 0.35 } else { 0.0 });
    }
}

#[test]
fn the_depth_rule_follows_its_profile() {
    let p = params(4, 0.01, 0.8);
    let rule = DepthNoise::linear(&p, 0.0, 1.0).unwrap();
    let expected = check_frequencies(&p, &rule, 4);
    let h = p.height() as f64;
    for (x, e) in numbers(&p).into_iter().zip(expected) {
        assert_eq!(e, x.row() as f64 / h);
    }
}

/// A user rule: the left half of the lattice shaken, the right half still.
#[derive(Debug, Clone)]
struct LeftHalf(f64);

impl NoiseRule for LeftHalf {
    fn probability(&self, number: Number, _stuck: &Stuck<'_>) -> f64 {
        match number {
            Number::Grain { i, .. } if i < 0 => self.0,
            Number::Wall {
                side: Side::Left, ..
            } => self.0,
            _ => 0.0,
        }
    }
}

#[test]
fn a_user_rule_is_redrawn_as_it_says_and_a_bad_one_is_refused_naming_the_number() {
    let p = params(4, 0.1, 0.8);
    check_frequencies(&p, &LeftHalf(0.45), 5);

    let mut chain = ConfigurationChain::new(p, 6)
        .unwrap()
        .with_noise(LeftHalf(1.5))
        .unwrap();
    // Step until the first stick: its redraw fails on the first number, q(-4, 0).
    let err = loop {
        let before = chain.lattice().clone();
        match chain.step() {
            Ok(Phase::Slip) => continue,
            Ok(Phase::Stick) => panic!("a stick redrew with p_x = 1.5"),
            Err(e) => {
                assert_eq!(chain.lattice(), &before, "a refused redraw changes nothing");
                break e;
            }
        }
    };
    assert_eq!(
        err,
        Error::NoiseProbability {
            number: Number::Grain { i: -4, n: 0 },
            value: 1.5
        }
    );
    assert!(err.to_string().contains("q(i = -4, n = 0) = 1.5"), "{err}");
    let nan = LeftHalf(f64::NAN);
    let mut chain = ConfigurationChain::new(p, 6)
        .unwrap()
        .with_noise(nan)
        .unwrap();
    let err = (0..100).find_map(|_| chain.step().err()).unwrap();
    assert!(matches!(err, Error::NoiseProbability { value, .. } if value.is_nan()));
}

#[test]
fn bad_rule_parameters_get_typed_errors() {
    let p = params(4, 0.1, 0.8);
    assert!(matches!(
        LoadNoise::new(f64::NAN, 0.1),
        Err(Error::NoiseParameter { name: "gamma", .. })
    ));
    assert!(matches!(
        LoadNoise::new(1.0, 1.5),
        Err(Error::NoiseParameter { name: "floor p_0", value, .. }) if value == 1.5
    ));
    assert!(matches!(
        LoadNoise::new(1.0, 0.0)
            .unwrap()
            .with_wall_probability(-0.1),
        Err(Error::NoiseParameter {
            name: "wall probability",
            ..
        })
    ));
    assert_eq!(
        DepthNoise::new(vec![0.1, 0.2, 1.2]).unwrap_err(),
        Error::NoiseRow { row: 2, value: 1.2 }
    );
    assert_eq!(
        DepthNoise::new(Vec::new()).unwrap_err(),
        Error::NoiseProfile {
            rows: 0,
            expected: 1
        }
    );
    // A profile of the wrong length is refused when attached.
    let short = DepthNoise::new(vec![0.1; 3]).unwrap();
    let err = ConfigurationChain::new(p, 1)
        .unwrap()
        .with_noise(short)
        .unwrap_err();
    assert_eq!(
        err,
        Error::NoiseProfile {
            rows: 3,
            expected: p.rows()
        }
    );
    assert!(err.to_string().contains("H + 1 = 9"), "{err}");
}

#[test]
fn rules_that_are_not_uniform_step_densely_and_refuse_sparse_stepping() {
    let p = params(4, 0.1, 0.8);
    let chain = ConfigurationChain::new(p, 1)
        .unwrap()
        .with_stepping(Stepping::Sparse)
        .unwrap();
    let chain = chain.with_noise(WallNoise).unwrap();
    assert_eq!(chain.stepping(), Stepping::Dense);
    let err = chain.with_stepping(Stepping::Sparse).unwrap_err();
    assert_eq!(err, Error::SparseNoise { rule: "walls only" });
    // The paper's rule keeps sparse stepping.
    let chain = ConfigurationChain::new(p, 1)
        .unwrap()
        .with_stepping(Stepping::Sparse)
        .unwrap()
        .with_noise(UniformNoise)
        .unwrap();
    assert_eq!(chain.stepping(), Stepping::Sparse);
}

#[test]
fn the_chain_hands_the_rule_the_field_of_the_configuration_that_stuck() {
    // p = 1, gamma = 0, floor 0, walls 0: a stick redraws exactly the loaded grains of
    // the configuration that stuck.
    let p = params(5, 1.0, 0.82);
    let rule = LoadNoise::new(0.0, 0.0).unwrap();
    let mut chain = ConfigurationChain::new(p, 11)
        .unwrap()
        .with_noise(rule)
        .unwrap();
    let mut propagator = Propagator::new(&p);
    let mut sticks = 0;
    for _ in 0..400 {
        let before = chain.lattice().clone();
        let field = propagator.field(&before, 1.0).unwrap();
        if chain.step().unwrap() == Phase::Stick {
            sticks += 1;
            let after = chain.lattice();
            for x in numbers(&p) {
                let moved = value(after, x) != value(&before, x);
                let want = match x {
                    Number::Grain { i, n } => field.is_loaded(i, n),
                    Number::Wall { .. } => false,
                };
                assert_eq!(moved, want, "{x}");
            }
        }
    }
    assert!(sticks > 20, "{sticks} sticks");
    // The mean share redrawn: the loaded grains' share, between 0 and 1.
    let share = chain.redraw_share();
    assert!(
        share.value > 0.0 && share.value < 1.0 && share.std_error > 0.0,
        "{share:?}"
    );
}

#[test]
fn a_slip_still_redraws_everything_under_every_rule() {
    let p = params(4, 0.0, 0.3);
    let mut chain = ConfigurationChain::new(p, 8)
        .unwrap()
        .with_noise(WallNoise)
        .unwrap()
        .with_drawing(arching::Drawing::Eager);
    let mut slips = 0;
    for _ in 0..50 {
        let before = chain.lattice().clone();
        let phase = chain.step().unwrap();
        let changed = numbers(&p)
            .into_iter()
            .filter(|&x| value(chain.lattice(), x) != value(&before, x))
            .count();
        match phase {
            Phase::Slip => {
                slips += 1;
                assert_eq!(changed, p.random_numbers());
            }
            // p = 0: a stick moves nothing.
            Phase::Stick => assert_eq!(changed, 0),
        }
    }
    assert!(slips > 10);
}

#[test]
fn the_uniform_rule_drawn_number_by_number_has_the_papers_law() {
    // The load rule with gamma = 0 and floor = wall = p is the paper's rule asked
    // number by number: the stick fraction of its chain agrees with the paper's chain
    // (two independent regenerative estimates, 5 sigma of their combined error).
    let p = params(5, 0.1, 0.75);
    let same = LoadNoise::new(0.0, 0.1).unwrap();
    let run = |chain: &mut dyn FnMut() -> Phase| {
        let mut pi = arching::StickCycles::new();
        for _ in 0..20_000 {
            pi.record(chain());
        }
        pi.estimate()
    };
    let mut a = ConfigurationChain::new(p, 21).unwrap();
    let mut b = ConfigurationChain::new(p, 22)
        .unwrap()
        .with_noise(same)
        .unwrap();
    let ea = run(&mut || a.step().unwrap());
    let eb = run(&mut || b.step().unwrap());
    let sigma = (ea.std_error.powi(2) + eb.std_error.powi(2)).sqrt();
    assert!(
        (ea.value - eb.value).abs() < 5.0 * sigma,
        "{ea:?} against {eb:?}"
    );
    assert!((b.redraw_share().value - 0.1).abs() < 1e-12);
}

#[cfg(feature = "serde")]
#[test]
fn a_process_with_a_noise_rule_resumes_bit_for_bit_and_old_checkpoints_read_as_the_papers_rule() {
    use arching::{AnchoringWall, StickSlipProcess, UniformQ, checkpoint};
    type LoadProcess = StickSlipProcess<UniformQ, AnchoringWall, DefaultRng, LoadNoise>;

    let p = params(5, 0.05, 0.8);
    let rule = LoadNoise::new(1.0, 0.02).unwrap();
    let mut a = StickSlipProcess::new(p, 3)
        .unwrap()
        .with_noise(rule)
        .unwrap();
    a.run_steps(300, &mut ()).unwrap();
    let saved = a.to_checkpoint().unwrap();
    let mut b: LoadProcess = checkpoint::from_json(&saved).unwrap();
    assert_eq!(b.noise(), &rule);
    a.run_steps(300, &mut ()).unwrap();
    b.run_steps(300, &mut ()).unwrap();
    assert_eq!((a.k(), a.t()), (b.k(), b.t()));
    assert_eq!(a.lattice(), b.lattice());

    // A checkpoint from before noise rules (no `noise` field): the paper's rule reads
    // it, a process with another rule refuses it.
    let fresh = StickSlipProcess::new(p, 4)
        .unwrap()
        .to_checkpoint()
        .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&fresh).unwrap();
    assert!(v["noise"].is_null());
    v.as_object_mut().unwrap().remove("noise");
    let old = v.to_string();
    assert!(StickSlipProcess::from_checkpoint(&old).is_ok());
    let err = checkpoint::from_json::<LoadProcess>(&old).unwrap_err();
    assert!(err.to_string().contains("no noise rule saved"), "{err}");
}
