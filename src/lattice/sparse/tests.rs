//! Unit tests of `sparse`.

use super::*;
use crate::{DefaultRng, Params, Propagator, UniformQ};
use rand::SeedableRng;

/// The bits of every load of the field of `lattice` under unit force.
fn field_bits(
    prop: &mut Propagator,
    lattice: &mut SparseLattice<UniformQ>,
    rng: &mut DefaultRng,
    rows: usize,
) -> Vec<u64> {
    let field = prop.field((lattice, rng), 1.0).expect("field");
    (0..rows)
        .flat_map(|n| field.row(n).map(f64::to_bits).collect::<Vec<_>>())
        .collect()
}

/// `forget_all` once in 2^32 slips wraps the epoch counter: rows read at the old
/// epoch 1 must not look known when the counter comes back to 1, and the process
/// must go on exactly as one whose counter never wrapped.
#[test]
fn epoch_wrap_forgets_every_row() {
    let params = Params::builder()
        .with_half_width(40)
        .with_aspect_ratio(3.0)
        .with_alpha(0.3)
        .with_noise(0.3)
        .build()
        .expect("valid parameters");
    let rows = params.height() + 1;
    let mut prop = Propagator::new(&params);
    let mut rng = DefaultRng::seed_from_u64(7);
    let mut wrapped = SparseLattice::unknown(&params, UniformQ).expect("geometry");
    prop.transmits((&mut wrapped, &mut rng)).expect("pass");
    let read_at_epoch_1 = wrapped.row_epoch.iter().filter(|&&e| e == 1).count();
    assert!(
        read_at_epoch_1 > 20,
        "the pass read {read_at_epoch_1} rows singly"
    );
    wrapped.forget_all();
    let mut plain = wrapped.clone();
    // 2^32 - 4 further slips, none of them reaching the rows read at epoch 1.
    wrapped.epoch = u32::MAX - 1;
    for lattice in [&mut wrapped, &mut plain] {
        lattice.forget_all();
        lattice.forget_all();
    }
    assert_eq!((wrapped.epoch, plain.epoch), (1, 4));
    let half = params.half_width() as isize;
    for n in 0..rows {
        for i in -half..=half {
            assert_eq!(wrapped.is_known(i, n), Some(false), "q({i}, {n})");
        }
    }
    assert_eq!(wrapped.known_numbers(), 0);
    // The same future: sticks and slips, known numbers and every load's bits.
    let (mut rng_w, mut rng_p) = (rng.clone(), rng);
    for step in 0..40 {
        let slip_w = prop.transmits((&mut wrapped, &mut rng_w)).expect("pass");
        let slip_p = prop.transmits((&mut plain, &mut rng_p)).expect("pass");
        assert_eq!(slip_w, slip_p, "step {step}");
        assert_eq!(
            wrapped.known_numbers(),
            plain.known_numbers(),
            "step {step}"
        );
        assert_eq!(
            field_bits(&mut prop, &mut wrapped, &mut rng_w, rows),
            field_bits(&mut prop, &mut plain, &mut rng_p, rows),
            "step {step}"
        );
        if slip_w {
            wrapped.forget_all();
            plain.forget_all();
        } else {
            wrapped.forget_fraction(0.3, &mut rng_w).expect("forget");
            plain.forget_fraction(0.3, &mut rng_p).expect("forget");
        }
    }
}
