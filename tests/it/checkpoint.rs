//! Long runs lose nothing: checkpoint a process and its observables, resume, and get
//! exactly what one uninterrupted run gives (`serde` feature).
#![cfg(feature = "serde")]

use arching::{
    ConstantQ, DefaultRng, Error, FrictionWall, Lattice, Observables, Params, StickSlipProcess,
};
use rand::SeedableRng;

fn params(alpha: f64) -> Params {
    Params::builder()
        .with_half_width(12)
        .with_alpha(alpha)
        .with_noise(0.05)
        .build()
        .unwrap()
}

/// Runs `n` steps, checkpoints through JSON, resumes, runs `m` more; compares with
/// `n + m` steps straight, on every observable and on the final state.
fn check_resume(alpha: f64, n: u64, m: u64) {
    let mut straight = StickSlipProcess::new(params(alpha), 77).unwrap();
    let mut obs_straight = Observables::new().with_trace(3).unwrap();
    straight.run_steps(n + m, &mut obs_straight).unwrap();

    let mut first = StickSlipProcess::new(params(alpha), 77).unwrap();
    let mut obs_first = Observables::new().with_trace(3).unwrap();
    first.run_steps(n, &mut obs_first).unwrap();
    let saved_process = serde_json::to_string(&first).unwrap();
    let saved_obs = serde_json::to_string(&obs_first).unwrap();
    drop((first, obs_first));

    let mut resumed: StickSlipProcess = serde_json::from_str(&saved_process).unwrap();
    let mut obs_resumed: Observables = serde_json::from_str(&saved_obs).unwrap();
    resumed.run_steps(m, &mut obs_resumed).unwrap();

    assert_eq!(resumed.k(), straight.k());
    assert_eq!(resumed.t(), straight.t());
    assert_eq!(resumed.lattice(), straight.lattice());
    assert_eq!(obs_resumed, obs_straight);
    // The generators are in the same state: the next steps agree too.
    for _ in 0..100 {
        assert_eq!(resumed.step().unwrap(), straight.step().unwrap());
    }
}

#[test]
fn resume_equals_uninterrupted_sliding() {
    check_resume(0.5, 3_000, 4_000);
}

#[test]
fn resume_equals_uninterrupted_jammed() {
    check_resume(0.95, 2_500, 2_500);
}

#[test]
fn resume_mid_slip_event() {
    // Stop right after a slip that did not reach zero, inside a slip event.
    let mut straight = StickSlipProcess::new(params(0.85), 5).unwrap();
    let mut n = 0;
    loop {
        let s = straight.step().unwrap();
        n += 1;
        if s.phase == arching::Phase::Slip && s.k > 0 && n > 500 {
            break;
        }
    }
    let saved = serde_json::to_string(&straight).unwrap();
    let mut resumed: StickSlipProcess = serde_json::from_str(&saved).unwrap();
    for _ in 0..2_000 {
        assert_eq!(resumed.step().unwrap(), straight.step().unwrap());
    }
}

#[test]
fn custom_rules_round_trip() {
    let p = params(0.7);
    let rng = DefaultRng::seed_from_u64(3);
    let mut a = StickSlipProcess::with_rules(
        p,
        ConstantQ::new(0.3).unwrap(),
        FrictionWall::new(0.4).unwrap(),
        rng,
    )
    .unwrap();
    a.run_steps(200, &mut ()).unwrap();
    let saved = serde_json::to_string(&a).unwrap();
    let mut b: StickSlipProcess<ConstantQ, FrictionWall, DefaultRng> =
        serde_json::from_str(&saved).unwrap();
    for _ in 0..500 {
        assert_eq!(a.step().unwrap(), b.step().unwrap());
    }
}

#[test]
fn params_round_trip_including_infinite_threshold() {
    let p = Params::builder()
        .with_threshold(f64::INFINITY)
        .build()
        .unwrap();
    let s = serde_json::to_string(&p).unwrap();
    assert_eq!(serde_json::from_str::<Params>(&s).unwrap(), p);
}

#[test]
fn invalid_checkpoints_are_refused() {
    // Parameters are validated on the way in.
    let bad = r#"{"half_width":30,"height":60,"threshold":0.5,"alpha":1.5,"noise":0.01,"force_step":1.0,"time_step":1.0}"#;
    let err = serde_json::from_str::<Params>(bad).unwrap_err().to_string();
    assert!(err.contains("alpha"), "{err}");
    // A lattice with a q outside [0, 1].
    let p = Params::builder()
        .with_half_width(1)
        .with_height(1)
        .build()
        .unwrap();
    let mut rng = DefaultRng::seed_from_u64(1);
    let lattice = Lattice::uniform(&p, &mut rng).unwrap();
    let mut v = serde_json::to_value(&lattice).unwrap();
    v["q"][0] = serde_json::json!(2.0);
    let err = serde_json::from_value::<Lattice>(v)
        .unwrap_err()
        .to_string();
    // The grain is named (not "q law produced q = 2", as before).
    assert!(err.contains("q(i = -1, n = 0) = 2"), "{err}");
    // A lattice whose geometry and configuration disagree.
    let mut v = serde_json::to_value(&lattice).unwrap();
    v["height"] = serde_json::json!(5);
    assert!(serde_json::from_value::<Lattice>(v).is_err());
    // A friction wall with mu outside [0, 1].
    assert!(serde_json::from_str::<FrictionWall>(r#"{"mu":-0.1}"#).is_err());
    let _ = Error::Friction { value: -0.1 };
    // A process whose lattice does not fit its parameters.
    let process = StickSlipProcess::new(params(0.5), 1).unwrap();
    let mut v = serde_json::to_value(&process).unwrap();
    v["params"]["half_width"] = serde_json::json!(11);
    assert!(serde_json::from_value::<StickSlipProcess>(v).is_err());
}

/// A process checkpointed with another crate's generator whose state is all zeros (its
/// outputs are all 0, so every q would be frozen) is refused on loading; a working
/// state of the same generator loads.
#[test]
fn a_stuck_foreign_generator_is_refused() {
    use arching::{AnchoringWall, UniformQ};
    use rand_xoshiro::Xoshiro256PlusPlus;
    let rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let process = StickSlipProcess::with_rules(params(0.8), UniformQ, AnchoringWall, rng).unwrap();
    let json = serde_json::to_string(&process).unwrap();
    type Foreign = StickSlipProcess<UniformQ, AnchoringWall, Xoshiro256PlusPlus>;
    assert!(serde_json::from_str::<Foreign>(&json).is_ok());
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    fn zero(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Number(_) => *v = serde_json::json!(0),
            serde_json::Value::Array(a) => a.iter_mut().for_each(zero),
            serde_json::Value::Object(o) => o.values_mut().for_each(zero),
            _ => {}
        }
    }
    zero(&mut v["rng"]);
    let e = serde_json::from_value::<Foreign>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stuck"), "{e}");
}
