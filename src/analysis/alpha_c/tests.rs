//! Unit tests of `alpha_c`.

use super::*;

fn small() -> Params {
    Params::builder()
        .with_half_width(5)
        .with_noise(0.1)
        .build()
        .unwrap()
}

#[test]
fn invalid_settings_name_themselves() {
    let p = small();
    let e = alpha_c(&p).with_target_error(0.0).run().unwrap_err();
    assert!(e.to_string().contains("target error"), "{e}");
    let e = alpha_c(&p).with_target_error(f64::NAN).run().unwrap_err();
    assert!(matches!(e, Error::AnalysisSetting { .. }));
    let e = alpha_c(&p).with_bracket(0.6, 0.4).run().unwrap_err();
    assert!(e.to_string().contains("lower end"), "{e}");
    let e = alpha_c(&p).with_bracket(0.1, 1.5).run().unwrap_err();
    assert!(e.to_string().contains("upper end"), "{e}");
    let e = alpha_c(&p).with_points_per_round(1).run().unwrap_err();
    assert!(e.to_string().contains("points per round"), "{e}");
    let e = alpha_c(&p).with_max_rounds(0).run().unwrap_err();
    assert!(e.to_string().contains("refine rounds"), "{e}");
    let e = alpha_c(&p)
        .with_time_budget(Duration::ZERO)
        .run()
        .unwrap_err();
    assert!(e.to_string().contains("time budget"), "{e}");
}

#[test]
fn no_crossing_is_a_typed_error() {
    // Arching off: every configuration transmits, pi_J = 0 for every alpha.
    let p = small().to_builder().with_threshold(2.0).build().unwrap();
    let e = alpha_c(&p).with_target_error(0.05).run().unwrap_err();
    assert!(matches!(e, Error::InsufficientData { .. }), "{e}");
}

#[test]
fn same_seed_same_answer_and_target_met() {
    let p = small();
    let a = alpha_c(&p)
        .with_target_error(0.01)
        .with_seed(3)
        .run()
        .unwrap();
    let b = alpha_c(&p)
        .with_target_error(0.01)
        .with_seed(3)
        .run()
        .unwrap();
    assert_eq!(a.alpha_c, b.alpha_c);
    assert_eq!(a.points, b.points);
    assert!(a.target_met && a.alpha_c.std_error <= 0.01);
    // The refine points sit around the root, and the fit uses only them.
    assert_eq!(a.fit.points.len(), a.points.len());
    for d in &a.points {
        assert!((d.alpha - a.alpha_c.value).abs() < 0.1, "{}", d.alpha);
    }
}

#[test]
fn budget_and_rounds_stop_the_search() {
    let p = small();
    let a = alpha_c(&p)
        .with_target_error(1e-5)
        .with_max_rounds(1)
        .run()
        .unwrap();
    assert!(!a.target_met);
    assert_eq!(a.rounds, 1);
    // One refine round of the shortest runs (80 / p = 800 -> 8000 steps a point),
    // after the bracket's probes (2000 steps each).
    assert_eq!(a.steps, a.bracket.points.len() as u64 * 2000 + 4 * 8000);
    let b = alpha_c(&p)
        .with_target_error(1e-5)
        .with_time_budget(Duration::from_millis(1))
        .run()
        .unwrap();
    assert!(!b.target_met);
    assert_eq!(b.rounds, 1);
}

#[test]
fn progress_is_reported_in_order() {
    let p = small();
    let mut seen = Vec::new();
    let a = alpha_c(&p)
        .with_target_error(0.01)
        .with_progress(|r| seen.push(*r))
        .run()
        .unwrap();
    assert_eq!(seen[0].stage, Stage::Bracket);
    assert_eq!(seen[0].steps, 0);
    assert!(seen.windows(2).all(|w| w[0].steps <= w[1].steps));
    assert_eq!(seen.last().unwrap().steps, a.steps);
    assert_eq!(seen.last().unwrap().estimate, Some(a.alpha_c));
}
