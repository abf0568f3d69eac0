//! Regression tests for thresholds `0 < R_c <= 2^-54` (docs/MODEL.md section 3).
//!
//! For two doubles `m > p >= 0` the ratio `(m - p) / (m + p)` is above `2^-54`, so for
//! such a threshold the exact rule sends everything upper-right when `m > p`,
//! upper-left when `p > m`, and splits a tie with q: the decisions of `R_c = 0`. The
//! rule's constant `c = (1 + R_c) / (1 - R_c)` rounds to 1 there, and a copy that took
//! "both conditions hold" to mean "no load" used to send tied loads upper-left.

use arching::{
    AnchoringWall, ConstantQ, DefaultRng, Lattice, Observables, Params, Propagator, ReflectingWall,
    StickSlipProcess,
};
use rand::SeedableRng;

/// The lattice: L = 3, H = 4, q = 0.5 everywhere, wall numbers 0.5.
fn tied_lattice(rc: f64) -> (Params, Lattice<ConstantQ>) {
    let params = Params::builder()
        .with_half_width(3)
        .with_height(4)
        .with_threshold(rc)
        .build()
        .expect("valid parameters");
    let law = ConstantQ::new(0.5).expect("valid q");
    let q = vec![0.5; 7 * 5];
    let walls = vec![[0.5, 0.5]; 5];
    let lattice = Lattice::from_parts(&params, law, q, walls).expect("valid lattice");
    (params, lattice)
}

/// Every grain of row 1 receives equal loads from both sides (or one side at the
/// walls' neighbours), so row 2 is mirror-symmetric: `[0, 1, 2, 1, 2, 1, 0]` for an
/// applied force of 7, on every kernel and for every tiny threshold.
#[test]
fn tied_row_is_mirror_symmetric_for_tiny_thresholds() {
    for rc in [
        0.0,
        f64::from_bits(1),
        1e-300,
        2f64.powi(-60),
        2f64.powi(-54),
    ] {
        let (params, lattice) = tied_lattice(rc);
        let mut propagator = Propagator::with_wall(&params, ReflectingWall);
        let field = propagator.field(&lattice, 7.0).expect("valid force");
        assert_eq!(
            field.row(2).collect::<Vec<_>>(),
            vec![0.0, 1.0, 2.0, 1.0, 2.0, 1.0, 0.0],
            "R_c = {rc:e}"
        );
    }
}

/// Just above `2^-54` a tie still splits: the ratio of equal inputs is 0, below R_c.
#[test]
fn tied_row_splits_just_above_the_tiny_range() {
    let rc = f64::from_bits(2f64.powi(-54).to_bits() + 1);
    let (params, lattice) = tied_lattice(rc);
    let mut propagator = Propagator::with_wall(&params, ReflectingWall);
    let field = propagator.field(&lattice, 7.0).expect("valid force");
    assert_eq!(
        field.row(2).collect::<Vec<_>>(),
        vec![0.0, 1.0, 2.0, 1.0, 2.0, 1.0, 0.0]
    );
}

/// The process: L = 8, alpha = 0.6, R_c = 1e-300, `ConstantQ(0.5)`, anchoring
/// walls, seed 5, 20,000 steps. It must run exactly as at R_c = 0, whatever the kernel
/// (before the fix an AVX-512 CPU ended elsewhere, with no return): on the current
/// random stream, k = 15,340 after 12 returns.
#[test]
fn tiny_threshold_process_is_the_zero_threshold_process() {
    let run = |rc: f64| {
        let params = Params::builder()
            .with_half_width(8)
            .with_alpha(0.6)
            .with_threshold(rc)
            .build()
            .expect("valid parameters");
        let mut process = StickSlipProcess::with_rules(
            params,
            ConstantQ::new(0.5).expect("valid q"),
            AnchoringWall,
            DefaultRng::seed_from_u64(5),
        )
        .expect("valid process");
        let mut obs = Observables::new();
        process.run_steps(20_000, &mut obs).expect("runs");
        (process.k(), process.t(), obs.returns.count())
    };
    let tiny = run(1e-300);
    assert_eq!(tiny, run(0.0));
    assert_eq!((tiny.0, tiny.2), (15_340, 12));
}
