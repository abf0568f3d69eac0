//! Bad input, thrown at every public constructor and entry point: the answer is a typed
//! error or a valid result, never a panic, a hang or an unbounded allocation.
//!
//! 12,800 proptest cases in all (3,000 + 4 x 1,500 + 3 x 1,000 + 800 with `serde`), with raw `f64` values
//! that include NaN, infinities, zeros, subnormals and huge magnitudes, raw sizes up to
//! `usize::MAX`, q laws and wall rules that misbehave at a random moment, and corrupted
//! checkpoints.

use arching::analysis::fit::{self, Point};
use arching::analysis::shard::Shard;
use arching::analysis::tails::{self, TailRange};
use arching::{
    ConstantQ, DefaultRng, Error, ForceTrace, FrictionWall, Histogram, Lattice, Observables,
    Params, Propagator, Side, StickFraction, StickSlipProcess, WallGrain, WallRule,
};
use proptest::prelude::*;

use crate::common::inputs::raw_f64;
use rand::{Rng, SeedableRng};
use rand_distr::Distribution;

fn raw_size() -> impl Strategy<Value = usize> {
    prop_oneof![
        4 => 0usize..50,
        1 => Just(usize::MAX),
        1 => Just(usize::MAX / 2),
        1 => Just(1usize << 27),
        1 => any::<usize>(),
    ]
}

fn small_params() -> Params {
    Params::builder()
        .with_half_width(3)
        .with_height(5)
        .build()
        .unwrap()
}

/// A q law that gives `bad` at its `when`-th draw and uniform values before.
#[derive(Debug)]
struct Misbehaving {
    bad: f64,
    when: u64,
    count: std::cell::Cell<u64>,
}

impl Distribution<f64> for Misbehaving {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let c = self.count.get();
        self.count.set(c + 1);
        if c == self.when {
            self.bad
        } else {
            arching::coefficients::open01(rng.next_u64())
        }
    }
}

impl arching::QLaw for Misbehaving {}

/// A wall rule answering an arbitrary fraction for one side.
#[derive(Debug)]
struct Arbitrary(f64);

impl WallRule for Arbitrary {
    fn wall_fraction(&self, grain: &WallGrain) -> f64 {
        if grain.side == Side::Left {
            self.0
        } else {
            0.5
        }
    }
}

fn valid_unit(x: f64) -> bool {
    (0.0..=1.0).contains(&x)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn params_builder_never_panics(
        l in raw_size(), h in raw_size(), use_h in any::<bool>(), b in raw_f64(),
        rc in raw_f64(), alpha in raw_f64(), p in raw_f64(), df in raw_f64(), dt in raw_f64(),
    ) {
        let mut builder = Params::builder().with_half_width(l);
        builder = if use_h { builder.with_height(h) } else { builder.with_aspect_ratio(b) };
        let result = builder
            .with_threshold(rc).with_alpha(alpha).with_noise(p)
            .with_force_step(df).with_time_step(dt)
            .build();
        match result {
            Ok(params) => {
                prop_assert!(params.half_width() >= 1 && params.height() >= 1);
                prop_assert!(params.grains() <= arching::params::MAX_GRAINS);
                prop_assert!(params.threshold() >= 0.0);
                prop_assert!(valid_unit(params.alpha()) && valid_unit(params.noise()));
                prop_assert!(df.is_finite() && df > 0.0 && dt.is_finite() && dt > 0.0);
            }
            Err(e) => {
                // Every message names a value and a range.
                let msg = e.to_string();
                prop_assert!(msg.contains("allowed"), "{}", msg);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    #[test]
    fn misbehaving_q_law_is_an_error(bad in raw_f64(), when in 0u64..150, seed in any::<u64>()) {
        let params = small_params();
        let law = Misbehaving { bad, when, count: Default::default() };
        let mut rng = DefaultRng::seed_from_u64(seed);
        // 7 x 6 = 42 q per full draw: `when` falls in the first draw or in a redraw.
        match Lattice::new(&params, law, &mut rng) {
            Ok(mut lattice) => {
                prop_assert!(when >= 42 || valid_unit(bad));
                let mut failed = false;
                for _ in 0..3 {
                    match lattice.redraw_all(&mut rng) {
                        Ok(()) => {}
                        Err(Error::Coefficient { value }) => {
                            prop_assert!(!valid_unit(value));
                            failed = true;
                            break;
                        }
                        Err(e) => prop_assert!(false, "unexpected {e}"),
                    }
                }
                prop_assert_eq!(failed, when < 42 * 4 && !valid_unit(bad));
            }
            Err(e) => {
                prop_assert!(when < 42 && !valid_unit(bad));
                let is_coefficient = matches!(e, Error::Coefficient { .. });
                prop_assert!(is_coefficient);
            }
        }
    }

    #[test]
    fn process_with_misbehaving_law_fails_cleanly(bad in raw_f64(), when in 40u64..2000, seed in any::<u64>()) {
        let params = small_params().to_builder().with_noise(0.3).with_alpha(0.6).build().unwrap();
        let law = Misbehaving { bad, when, count: Default::default() };
        let rng = DefaultRng::seed_from_u64(seed);
        let wall = arching::AnchoringWall;
        if let Ok(mut process) = StickSlipProcess::with_rules(params, law, wall, rng) {
            let mut obs = Observables::new();
            let r = process.run_steps(300, &mut obs);
            if let Err(e) = r {
                let is_coefficient = matches!(e, Error::Coefficient { .. });
                prop_assert!(is_coefficient && !valid_unit(bad));
            }
        }
    }

    #[test]
    fn lattice_parts_and_accessors(
        len_q in raw_size(), len_w in raw_size(), v in raw_f64(), i in any::<isize>(),
        n in raw_size(), x in raw_f64(), p in raw_f64(),
    ) {
        let params = small_params();
        // Lengths are capped here only to keep the test's own allocation small.
        let q = vec![0.5; len_q.min(100)];
        let walls = vec![[v, 0.5]; len_w.min(100)];
        let made = Lattice::from_parts(&params, ConstantQ::new(0.5).unwrap(), q.clone(), walls.clone());
        prop_assert_eq!(made.is_ok(), q.len() == 42 && walls.len() == 6 && valid_unit(v));
        let mut rng = DefaultRng::seed_from_u64(1);
        let mut lattice = Lattice::uniform(&params, &mut rng).unwrap();
        let inside = (-3..=3).contains(&i) && n <= 5;
        prop_assert_eq!(lattice.q(i, n).is_some(), inside);
        prop_assert_eq!(lattice.set_q(i, n, x).is_ok(), inside && valid_unit(x));
        prop_assert_eq!(lattice.set_wall_number(Side::Left, n, x).is_ok(), n <= 5 && valid_unit(x));
        prop_assert_eq!(lattice.wall_number(Side::Right, n).is_some(), n <= 5);
        let redraw = lattice.redraw_fraction(p, &mut rng);
        prop_assert_eq!(redraw.is_ok(), valid_unit(p));
    }

    #[test]
    fn propagator_inputs(force in raw_f64(), fraction in raw_f64(), seed in any::<u64>()) {
        let params = small_params();
        let mut rng = DefaultRng::seed_from_u64(seed);
        let lattice = Lattice::uniform(&params, &mut rng).unwrap();
        let mut good = Propagator::new(&params);
        let r = good.propagate(&lattice, force);
        // 0 or 1e-300 ..= 1e300 (positive subnormal forces are refused).
        let valid = force == 0.0 || (1e-300..=1e300).contains(&force);
        prop_assert_eq!(r.is_ok(), valid);
        if let Ok(b) = r {
            prop_assert!(b.walls().is_finite() && b.free_surface().is_finite());
            prop_assert!(b.conservation_error() <= 1e-12);
        }
        prop_assert_eq!(good.field(&lattice, force).is_ok(), valid);
        let mut bad = Propagator::with_wall(&params, Arbitrary(fraction));
        let r = bad.propagate(&lattice, 1.0);
        prop_assert_eq!(r.is_ok(), valid_unit(fraction));
        if let Err(e) = r {
            let is_wall = matches!(e, Error::WallFraction { .. });
            prop_assert!(is_wall);
        }
        prop_assert_eq!(bad.transmits(&lattice).is_ok(), valid_unit(fraction));
        prop_assert_eq!(good.set_alpha(fraction).is_ok(), valid_unit(fraction));
        prop_assert_eq!(FrictionWall::new(fraction).is_ok(), valid_unit(fraction));
        prop_assert_eq!(ConstantQ::new(fraction).is_ok(), valid_unit(fraction));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn accumulators(every in any::<u64>(), batch in any::<u64>(), limit in 0usize..4, values in proptest::collection::vec(any::<u64>(), 0..50)) {
        prop_assert_eq!(ForceTrace::new(every).is_ok(), every > 0);
        prop_assert_eq!(StickFraction::new(batch).is_ok(), batch > 0);
        prop_assert_eq!(Observables::new().with_trace(every).is_ok(), every > 0);
        // A capped trace stops recording and says so.
        if every > 0 && every < 4 {
            let params = small_params().to_builder().with_alpha(1.0).build().unwrap();
            let mut trace = ForceTrace::new(every).unwrap().with_limit(limit);
            let mut process = StickSlipProcess::new(params, 3).unwrap();
            process.run_until_time(20, &mut trace).unwrap();
            prop_assert!(trace.samples().len() <= limit);
            prop_assert_eq!(trace.is_truncated(), (20 / every) as usize > limit);
        }
        let mut h = Histogram::new();
        for &v in &values {
            h.add(v);
        }
        prop_assert_eq!(h.total(), values.len() as u64);
        prop_assert!(h.bins().count() <= 4480);
        let s = h.survival();
        prop_assert!(s.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 >= w[1].1));
        for &v in &values {
            let exact = values.iter().filter(|&&w| w >= v).count() as u64;
            let own_bin = h.bins().find(|b| b.lower <= v && v <= b.upper).unwrap();
            let got = h.count_at_least(v);
            prop_assert!(got <= exact && exact - got <= own_bin.count);
            prop_assert_eq!(h.count_at_least(own_bin.lower), values.iter().filter(|&&w| w >= own_bin.lower).count() as u64);
            if v < 1024 {
                prop_assert_eq!(got, exact);
            }
        }
        let lo = values.first().copied().unwrap_or(0);
        let hi = values.last().copied();
        let range = TailRange { min: lo, max: hi };
        let _ = tails::power_law_tail(&h, range);
        let _ = tails::exponential_tail(&h, range);
        let _ = tails::random_walk_survival(lo);
    }

    #[test]
    fn fits_on_garbage(xs in proptest::collection::vec(raw_f64(), 0..12), ys in proptest::collection::vec(raw_f64(), 0..12), sigma in raw_f64()) {
        let points: Vec<Point> = xs.iter().zip(&ys).map(|(&x, &y)| Point { x, y, sigma }).collect();
        for line in [fit::fit_line(&points), fit::fit_power_law(&points), fit::fit_line_unweighted(&xs, &ys)].into_iter().flatten() {
            let _ = line.root();
            let _ = line.crossing(1.0);
            let _ = line.reduced_chi2();
        }
    }

    #[test]
    fn shard_specs(s in ".{0,12}", i in any::<u64>(), n in any::<u64>()) {
        if let Ok(shard) = s.parse::<Shard>() {
            prop_assert!(shard.index() < shard.count());
        }
        let made = Shard::new(i, n);
        prop_assert_eq!(made.is_ok(), n > 0 && i < n);
        if let Ok(shard) = made {
            prop_assert!(shard.indices(100).all(|x| shard.contains(x)));
        }
    }
}

#[cfg(feature = "serde")]
proptest! {
    #![proptest_config(ProptestConfig::with_cases(800))]

    /// A checkpoint with one number replaced by anything: refused, or a process that
    /// then runs without panicking.
    #[test]
    fn corrupted_checkpoints(field in 0usize..12, value in raw_f64(), int in any::<u64>()) {
        let params = small_params();
        let mut process = StickSlipProcess::new(params, 4).unwrap();
        process.run_steps(20, &mut ()).unwrap();
        let mut v = serde_json::to_value(&process).unwrap();
        let number = serde_json::Number::from_f64(value).map_or(serde_json::Value::Null, serde_json::Value::Number);
        match field {
            0 => v["params"]["alpha"] = number,
            1 => v["params"]["noise"] = number,
            2 => v["params"]["threshold"] = number,
            3 => v["params"]["half_width"] = serde_json::json!(int),
            4 => v["params"]["height"] = serde_json::json!(int % 100),
            5 => v["lattice"]["q"][3] = number,
            6 => v["lattice"]["walls"][1][0] = number,
            7 => v["k"] = serde_json::json!(int),
            8 => v["t"] = serde_json::json!(int),
            9 => v["slip_height"] = serde_json::json!(int),
            10 => v["lattice"]["drawn"] = serde_json::json!(int),
            _ => v["lattice"]["stride"] = serde_json::json!(int % 64),
        }
        if let Ok(mut p) = serde_json::from_value::<StickSlipProcess>(v) {
            for _ in 0..50 {
                if p.step().is_err() {
                    break;
                }
            }
        }
    }
}
