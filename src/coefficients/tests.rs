//! Unit tests of `coefficients`.

use super::*;

#[test]
fn open01_is_open_and_symmetric() {
    assert!(open01(0) > 0.0);
    assert!(open01(u64::MAX) < 1.0);
    assert_eq!(open01(0), 1.0 - open01(u64::MAX));
    assert_eq!(open01(u64::MAX), 1.0 - 0.5 / (1u64 << 52) as f64);
    assert_eq!(open01(1 << 63), 0.5 + 0.5 / (1u64 << 52) as f64);
    // Every value is of the form (m + 1/2) 2^-52 and its mirror is exact.
    for bits in [
        1u64 << 63,
        u64::MAX - 12345,
        0x9E37_79B9_7F4A_7C15,
        4096 * 7,
    ] {
        let u = open01(bits);
        assert_eq!(1.0 - (1.0 - u), u);
        assert_eq!((u * (1u64 << 52) as f64).fract(), 0.5);
    }
}

#[test]
fn open01_u32_is_open_symmetric_and_exact() {
    let scale = 2f64.powi(-32);
    assert_eq!(open01_u32(0), 0.5 * scale);
    assert_eq!(open01_u32(u32::MAX), 1.0 - 0.5 * scale);
    for m in [
        0u32,
        1,
        12345,
        1 << 31,
        (1 << 31) - 1,
        u32::MAX - 7,
        u32::MAX,
    ] {
        let u = open01_u32(m);
        assert_eq!(1.0 - u, open01_u32(u32::MAX - m), "mirror of {m}");
        assert_eq!(u / scale, f64::from(m) + 0.5);
    }
}

/// The row fill is `open01_u32` of the little-endian words, two per output, then
/// `open01` of the next two outputs, row after row, for narrow rows (several rows per
/// call of the generator) and wide ones (several calls per row).
#[test]
fn fill_rows_uses_both_halves_of_each_output() {
    use rand::SeedableRng;
    for width in [
        1usize, 2, 3, 61, 127, 128, 129, 2047, 2048, 2049, 4001, 9001,
    ] {
        let stride = width.div_ceil(8) * 8;
        for rows in [1usize, 2, 5, 40] {
            let mut a = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(width as u64);
            let mut b = a.clone();
            let mut q = vec![-1.0; rows * stride];
            let mut walls = vec![[-1.0; 2]; rows];
            UniformQ::fill_rows(&mut q, stride, width, &mut walls, &mut a);
            for r in 0..rows {
                let mut expect = Vec::new();
                while expect.len() < width {
                    let x = b.next_u64();
                    expect.push(open01_u32(x as u32));
                    expect.push(open01_u32((x >> 32) as u32));
                }
                expect.truncate(width);
                let row = &q[r * stride..r * stride + width];
                assert_eq!(row, &expect[..], "width {width}, row {r}");
                assert!(
                    q[r * stride + width..(r + 1) * stride]
                        .iter()
                        .all(|&v| v == -1.0)
                );
                let pair = [open01(b.next_u64()), open01(b.next_u64())];
                assert_eq!(walls[r], pair, "width {width}, row {r}");
            }
            // Both generators used the same number of outputs.
            assert_eq!(a.next_u64(), b.next_u64(), "width {width}, {rows} rows");
        }
    }
}

#[test]
fn check_rejects_outside() {
    assert!(check(0.0).is_ok() && check(1.0).is_ok());
    assert!(matches!(check(-1e-300), Err(Error::Coefficient { .. })));
    assert!(matches!(
        check(1.0 + f64::EPSILON),
        Err(Error::Coefficient { .. })
    ));
    assert!(check(f64::NAN).is_err());
    assert!(ConstantQ::new(2.0).is_err());
}

use crate::lattice::{Lattice, Side};
use crate::params::Params;
use crate::process::StickSlipProcess;
use crate::wall::AnchoringWall;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::cell::Cell;

fn small() -> Params {
    Params::builder()
        .with_half_width(3)
        .with_height(5)
        .build()
        .expect("valid")
}

/// The default methods draw the documented stream (the generic path before the
/// trait): per row, one `sample` per coefficient from left to right, then the two
/// wall numbers from one output each; the fraction-p redraw one gap, then one value.
#[test]
fn the_defaults_draw_one_sample_per_coefficient_in_stream_order() {
    let params = small();
    let law = Beta::new(2.0, 3.0).expect("valid shapes");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut lattice = Lattice::new(&params, law, &mut rng).expect("in [0, 1]");
    let mut want = Xoshiro256PlusPlus::seed_from_u64(11);
    let l = params.half_width() as isize;
    for n in 0..params.rows() {
        for i in -l..=l {
            assert_eq!(lattice.q(i, n), Some(law.sample(&mut want)), "q({i}, {n})");
        }
        for side in [Side::Left, Side::Right] {
            let a = open01(want.next_u64());
            assert_eq!(lattice.wall_number(side, n), Some(a), "{side:?} {n}");
        }
    }
    assert_eq!(rng.next_u64(), want.next_u64(), "nothing else drawn");

    let before = lattice.clone();
    lattice.redraw_fraction(0.3, &mut rng).expect("in [0, 1]");
    let w = params.width();
    let mut skip = Skip::new(0.3, w + 2, params.rows());
    let mut expected = before.clone();
    let mut changed = 0;
    while let Some((n, k)) = skip.next(Exp1.sample(&mut want)) {
        changed += 1;
        if k < w {
            let q = law.sample(&mut want);
            expected.set_q(k as isize - l, n, q).expect("in [0, 1]");
        } else {
            let side = [Side::Left, Side::Right][k - w];
            let a = open01(want.next_u64());
            expected.set_wall_number(side, n, a).expect("in [0, 1]");
        }
    }
    assert!(changed > 5, "the redraw changed {changed} numbers");
    assert_eq!(lattice.to_parts(), expected.to_parts());
    assert_ne!(lattice.to_parts(), before.to_parts());
    assert_eq!(rng.next_u64(), want.next_u64(), "nothing else drawn");
}

/// A borrowed law draws as the law itself, the bulk fill of `UniformQ` included.
#[test]
fn a_borrowed_law_draws_as_the_law() {
    let params = small();
    fn both<L: QLaw + Clone>(params: &Params, law: L) {
        let mut a = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut b = a.clone();
        let mut owned = Lattice::new(params, law.clone(), &mut a).expect("in [0, 1]");
        let mut borrowed = Lattice::new(params, &law, &mut b).expect("in [0, 1]");
        owned.redraw_fraction(0.4, &mut a).expect("in [0, 1]");
        borrowed.redraw_fraction(0.4, &mut b).expect("in [0, 1]");
        assert_eq!(owned.to_parts(), borrowed.to_parts());
        assert_eq!(a.next_u64(), b.next_u64());
    }
    both(&params, UniformQ);
    both(&params, Beta::new(0.5, 0.5).expect("valid shapes"));
    both(
        &params,
        AnyLaw(Triangular::new(0.0, 1.0, 0.2).expect("valid")),
    );
}

/// A law that is 0.5, except for the sample numbered `bad` (counted from 0), which
/// is 2; it borrows its counters, so it is not `'static`.
struct Failing<'a> {
    count: &'a Cell<usize>,
    bad: &'a Cell<usize>,
}

impl Distribution<f64> for Failing<'_> {
    fn sample<R: Rng + ?Sized>(&self, _rng: &mut R) -> f64 {
        let c = self.count.get();
        self.count.set(c + 1);
        if c == self.bad.get() { 2.0 } else { 0.5 }
    }
}

impl QLaw for Failing<'_> {}

/// A law that borrows its data runs through the lattice and the process, and a
/// value outside [0, 1] stops the draw with the rows before it drawn.
#[test]
fn a_borrowed_law_runs_and_a_bad_value_keeps_the_rows_before() {
    let params = small();
    let (count, bad) = (Cell::new(0), Cell::new(usize::MAX));
    let law = Failing {
        count: &count,
        bad: &bad,
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut lattice = Lattice::new(&params, law, &mut rng).expect("in [0, 1]");
    assert_eq!(count.get(), params.grains());
    // The first coefficient of row 2 fails.
    bad.set(count.get() + 2 * params.width());
    let err = lattice
        .redraw_all(&mut rng)
        .expect_err("2 is outside [0, 1]");
    assert_eq!(err, Error::Coefficient { value: 2.0 });
    assert_eq!(lattice.drawn_rows(), 2);
    assert_eq!(lattice.q(0, 1), Some(0.5));
    assert_eq!(lattice.q(0, 2), None);

    let law = Failing {
        count: &count,
        bad: &bad,
    };
    bad.set(usize::MAX);
    let rng = crate::process::DefaultRng::seed_from_u64(1);
    let mut process = StickSlipProcess::with_rules(params, law, AnchoringWall, rng).expect("valid");
    process.run_steps(50, &mut ()).expect("in [0, 1]");
    assert!(count.get() > params.grains());
}
