//! Precursor observables (docs/MODEL.md section 8): the hazard's counts and error bars,
//! the epochs, the ROC area and the slip-size correlation, on sequences whose answer is
//! known exactly and on chains where regeneration fixes it.

use arching::precursors::{self, Epochs, Hazard, Signal};
use arching::{Observer, Params, Phase, SlipEvent, Step, StickSlipProcess};

fn step(phase: Phase, tested: bool) -> Step {
    Step {
        phase,
        tested,
        previous: None,
        k: 1,
        t: 0,
        force: 0.0,
        time: 0.0,
        returned_to_zero: false,
        ended_slip_event: None,
        return_time: None,
    }
}

#[test]
fn the_hazard_counts_configurations_at_risk_by_sticks_since_the_last_slip() {
    let mut h = Hazard::new(3).unwrap();
    // An untested stick (k = 0), then tested: stick, slip; slip; stick, stick, stick,
    // stick, slip.
    h.on_stick(&step(Phase::Stick, false));
    for phase in [
        Phase::Stick,
        Phase::Slip,
        Phase::Slip,
        Phase::Stick,
        Phase::Stick,
        Phase::Stick,
        Phase::Stick,
        Phase::Slip,
    ] {
        match phase {
            Phase::Stick => h.on_stick(&step(phase, true)),
            Phase::Slip => h.on_slip(&step(phase, true)),
        }
    }
    // The untested stick is not at risk and leaves the age at 0 (its configuration is
    // still fresh). Age 0: the first test (stick) and the test after each slip (slip,
    // stick): 3 at risk, 1 slip.
    assert_eq!(h.at_risk(0), 3);
    assert!((h.hazard(0).value - 1.0 / 3.0).abs() < 1e-15);
    // Age 1: a slip and a stick; age 2: a stick.
    assert_eq!((h.at_risk(1), h.hazard(1).value), (2, 0.5));
    assert_eq!((h.at_risk(2), h.hazard(2).value), (1, 0.0));
    // Ages 3 and 4 share the last bin.
    assert_eq!((h.at_risk(3), h.at_risk(7)), (2, 2));
    assert_eq!(h.hazard(3).value, 0.5);
    // The binomial error, flagged: far too few events.
    let e = h.hazard(1);
    assert!((e.std_error - (0.25f64 / 2.0).sqrt()).abs() < 1e-15);
    assert!(!e.is_reliable());
    assert!(h.flatness().is_err());
    assert!(Hazard::new(0).is_err());
}

#[test]
fn with_a_full_redraw_at_every_stick_the_hazard_is_flat() {
    // p = 1: every configuration tested is fresh, so h(j) = p_s for every j (the
    // exact memoryless case). The flatness test must find it flat: the pooled hazard
    // within 5 sigma of h(0), the chi-square within 5 sigma (sqrt(2 dof)) of dof, the
    // slope within 5 sigma of 0.
    let params = Params::builder()
        .with_half_width(5)
        .with_noise(1.0)
        .with_alpha(0.93)
        .build()
        .unwrap();
    let mut chain = arching::ConfigurationChain::new(params, 4).unwrap();
    let mut h = Hazard::new(30).unwrap();
    for _ in 0..100_000 {
        h.record(chain.step().unwrap(), true);
    }
    let flat = h.flatness().unwrap();
    let h0 = h.hazard(0);
    let sigma = (h0.std_error.powi(2) + flat.pooled.std_error.powi(2)).sqrt();
    assert!(
        (flat.pooled.value - h0.value).abs() < 5.0 * sigma,
        "{flat:?} {h0:?}"
    );
    let dof = flat.dof as f64;
    assert!(flat.dof >= 3);
    assert!(
        (flat.chi2 - dof).abs() < 5.0 * (2.0 * dof).sqrt(),
        "{flat:?}"
    );
    assert!(
        flat.slope.value.abs() < 5.0 * flat.slope.std_error,
        "{flat:?}"
    );
}

/// Feeds `epochs` a tested step whose configuration had signal `x`.
fn tested(epochs: &mut Epochs, x: f64, phase: Phase) {
    epochs.before_test_values(&[x]).unwrap();
    match phase {
        Phase::Stick => epochs.on_stick(&step(phase, true)),
        Phase::Slip => epochs.on_slip(&step(phase, true)),
    }
}

#[test]
fn epochs_and_roc_area_on_a_sequence_with_a_perfect_precursor() {
    let params = Params::builder().with_half_width(4).build().unwrap();
    let mut e = Epochs::new(&params, &[Signal::LoadFront], 2).unwrap();
    // Cycles of three sticks: signals 0.125, 0.25, then 0.5 just before the slip (whose
    // own configuration reads 1). The stuck configuration before a slip always reads
    // 0.5, the others less: a perfect predictor, ROC area 1.
    for c in 0..400u64 {
        tested(&mut e, 0.125, Phase::Stick);
        tested(&mut e, 0.25, Phase::Stick);
        tested(&mut e, 0.5, Phase::Stick);
        tested(&mut e, 1.0, Phase::Slip);
        e.on_slip_event_end(&SlipEvent {
            height: 1 + c % 3,
            t: 0,
            k_before: 5,
            reached_zero: false,
        });
    }
    assert_eq!(e.cycles(), 400);
    assert_eq!(e.epoch(0, 1).value, 0.5);
    assert_eq!(e.epoch(0, 2).value, 0.25);
    assert!((e.baseline(0).value - 0.875 / 3.0).abs() < 1e-12);
    let auc = e.roc_area(0);
    assert_eq!(auc.value, 1.0);
    assert_eq!(auc.std_error, 0.0);
    // The signal before every event is 0.5: no correlation with the size can be formed.
    assert!(e.size_correlation(0).value.is_nan());
    assert!(e.epoch(0, 3).value.is_nan() && e.epoch(1, 1).value.is_nan());
}

#[test]
fn with_a_full_redraw_at_every_stick_no_signal_predicts_the_next_slip() {
    // p = 1: the next configuration is fresh whatever this one is, so every ROC area
    // is 1/2, every epoch mean equals the baseline and no signal correlates with the
    // slip size (each within 5 sigma of its error).
    let params = Params::builder()
        .with_half_width(5)
        .with_noise(1.0)
        .with_alpha(0.9)
        .build()
        .unwrap();
    let mut process = StickSlipProcess::new(params, 9).unwrap();
    let mut h = Hazard::new(10).unwrap();
    let mut e = Epochs::new(&params, &Signal::ALL, 3).unwrap();
    precursors::run(&mut process, 40_000, &mut e, &mut h).unwrap();
    for k in 0..Signal::ALL.len() {
        let auc = e.roc_area(k);
        assert!(auc.is_reliable(), "{auc:?}");
        assert!(
            (auc.value - 0.5).abs() < 5.0 * auc.std_error,
            "{:?}: {auc:?}",
            Signal::ALL[k]
        );
        let (m, b) = (e.epoch(k, 1), e.baseline(k));
        let sigma = (m.std_error.powi(2) + b.std_error.powi(2)).sqrt();
        assert!(
            (m.value - b.value).abs() < 5.0 * sigma,
            "{:?}: {m:?} {b:?}",
            Signal::ALL[k]
        );
        let r = e.size_correlation(k);
        assert!(
            r.value.abs() < 5.0 * r.std_error,
            "{:?}: {r:?}",
            Signal::ALL[k]
        );
    }
}
