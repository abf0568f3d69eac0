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

/// A law with a fast fill takes its single draws from the values its fill drew ahead
/// (`Pool`): one million single draws of Beta(2, 3) through `read_q` follow its law
/// (chi-square on 100 equal bins against `F(x) = P(Binomial(4, x) >= 2)`, failing at 5
/// sigma of 99 degrees of freedom: 99 + 5 sqrt(198)), the pool serves its values in
/// order and refills 64 at a time, and a default law (whose fill is one `sample` each)
/// still draws from the buffered outputs, not the pool.
#[test]
fn single_draws_of_a_fast_law_come_from_its_fill_and_follow_its_law() {
    use crate::BetaQ;
    let params = Params::builder()
        .with_half_width(100)
        .with_height(200)
        .build()
        .unwrap();
    let law = BetaQ::new(2.0, 3.0).unwrap();
    let mut rng = DefaultRng::seed_from_u64(11);
    let mut lattice = SparseLattice::unknown(&params, law).unwrap();
    let (w, rows) = (params.width(), params.rows());
    let mut counts = [0u64; 100];
    let mut values = Vec::new();
    for _ in 0..25 {
        for n in 0..rows {
            for j in 0..w {
                let q = lattice.read_q(n, j, &mut rng).unwrap();
                counts[((q * 100.0) as usize).min(99)] += 1;
                if values.len() < 200 {
                    values.push(q);
                }
            }
        }
        lattice.forget_all();
    }
    let total: u64 = counts.iter().sum();
    assert!(total >= 1_000_000, "{total}");
    let cdf = |x: f64| {
        let y = 1.0 - x;
        1.0 - y.powi(4) - 4.0 * x * y.powi(3)
    };
    let chi2: f64 = (0..100)
        .map(|k| {
            let e = total as f64 * (cdf((k + 1) as f64 / 100.0) - cdf(k as f64 / 100.0));
            (counts[k] as f64 - e).powi(2) / e
        })
        .sum();
    assert!(
        chi2 < 99.0 + 5.0 * 198f64.sqrt(),
        "chi2 = {chi2:.1} on 99 dof"
    );

    // The first values are the law's fill of 64 from the generator, in order.
    let mut rng = DefaultRng::seed_from_u64(11);
    let mut ahead = [0.0; Pool::LEN];
    let mut again = [0.0; Pool::LEN];
    law.fill(&mut ahead, &mut rng).unwrap();
    law.fill(&mut again, &mut rng).unwrap();
    assert_eq!(values[..Pool::LEN], ahead);
    assert_eq!(values[Pool::LEN..2 * Pool::LEN], again);

    // The default law's single draws: one `sample` on the buffered outputs.
    let mut rng = DefaultRng::seed_from_u64(11);
    let mut lattice = SparseLattice::unknown(&params, UniformQ).unwrap();
    let q = lattice.read_q(0, 0, &mut rng).unwrap();
    let mut rng = DefaultRng::seed_from_u64(11);
    let mut bytes = [0u8; 8 * 32];
    rand::Rng::fill_bytes(&mut rng, &mut bytes);
    let first = u64::from_le_bytes(bytes[..8].try_into().unwrap());
    assert_eq!(q, crate::coefficients::open01_u32((first >> 32) as u32));
}
