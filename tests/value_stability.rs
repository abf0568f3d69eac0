//! Value stability: a fixed seed gives the same numbers on every platform and in every
//! version that keeps the stream (STYLE.md, "value stability").
//!
//! What is pinned, and how:
//! - the raw stream of [`DefaultRng`], against an independent implementation of
//!   SplitMix64 seeding and Xoshiro256++ written here from their published definitions;
//! - `open01` on fixed bits, bit for bit (two exact operations);
//! - `q` and wall numbers of seeded lattices and of a process after many steps, bit for
//!   bit (they are `open01` of the stream);
//! - `k`, `t` and the number of returns of a seeded process after 5000 steps, exactly.
//!   The fraction-p redraw draws its gaps through `ln`, which a platform's libm may
//!   round differently by an ulp; that changes a gap only if the exact value lies within
//!   an ulp of an integer, with probability about 1e-16 per gap, so exact pins are safe;
//! - loads of a seeded lattice's field to 1e-13 relative: they are sums and products of
//!   the pinned q, deterministic in IEEE arithmetic, but their last bits depend on how
//!   the propagator orders its operations, which is not part of the promise. A change of
//!   the stream changes them at order 1.
//!
//! To re-pin, run `cargo test --test value_stability -- --nocapture` and copy the values
//! it prints into the block below.

use arching::{
    DefaultRng, Lattice, Observables, Params, Propagator, Side, StickSlipProcess,
    coefficients::open01,
};
use rand::{Rng, SeedableRng};

// =======================================================================================
// PINNED VALUES.
//
// Another engineer is optimising the random stream (lazy drawing of the rows of a
// configuration) and will re-pin these values deliberately if the stream changes. Any
// change of these numbers changes what a published seed reproduces: it must be made on
// purpose and announced in CHANGELOG.md, never by editing the constants until the test
// passes.

/// The seed of the process.
const SEED: u64 = 12345;
/// Steps of `StickSlipProcess::new(Params::default(), SEED)`.
const STEPS: u64 = 5000;
/// `k`, `t` and the number of returns to zero after `STEPS` steps.
const PROCESS_K: u64 = 392;
const PROCESS_T: u64 = 2696;
const PROCESS_RETURNS: u64 = 24;
/// `q(i, n)` of the process's lattice after `STEPS` steps, as bits.
const PROCESS_Q: [(isize, usize, u64); 4] = [
    (-30, 0, 0x3fe9_ccb4_4c16_2c47), // 0.8062383161608374
    (0, 0, 0x3fbe_51f1_7e23_d648),   // 0.11843785600270806
    (30, 0, 0x3fe0_1c5c_a3cc_6333),  // 0.5034621428668288
    (7, 1, 0x3fe2_c0d9_aa00_255d),   // 0.5860412903140674
];
/// Wall numbers of the process's lattice after `STEPS` steps, as bits.
const PROCESS_WALLS: [(Side, usize, u64); 2] = [
    (Side::Left, 0, 0x3fe3_721b_9e7b_952b),  // 0.6076791854253875
    (Side::Right, 0, 0x3fdc_3460_9ae3_cf3e), // 0.4406968605610365
];

/// The first outputs of `DefaultRng::seed_from_u64(SEED)`.
const RNG_FIRST: [u64; 4] = [
    0x8d94_8a82_def8_a568,
    0x3477_f953_7967_02a0,
    0x15ca_a2fc_e6db_8d69,
    0x2cef_8853_c20c_6dd0,
];

/// `open01(bits)` as bits. Only bits whose top bit is clear: see
/// `open01_is_inside_the_open_interval_and_symmetric` for the upper half.
const OPEN01: [(u64, u64); 5] = [
    (0, 0x3ca0_0000_0000_0000),       // 1.1102230246251565e-16 (2^-53)
    (1 << 12, 0x3cb8_0000_0000_0000), // 3.3306690738754696e-16 (3 * 2^-53)
    (0x0123_4567_89ab_cdef, 0x3f72_3456_789a_bc80), // 0.004444444444444362
    (0x3fff_ffff_ffff_ffff, 0x3fcf_ffff_ffff_fffc), // 0.2499999999999999
    (0x7fff_ffff_ffff_ffff, 0x3fdf_ffff_ffff_fffe), // 0.4999999999999999
];

/// A seeded lattice: `Lattice::uniform` with `L = 5, H = 8` from `DefaultRng` seed 7.
const LATTICE_SEED: u64 = 7;
const LATTICE_Q: [(isize, usize, u64); 4] = [
    (-5, 0, 0x3fac_5834_0055_5d30), // 0.05536043647833322
    (0, 0, 0x3fdd_ce16_d89f_08b2),  // 0.46570368914047855
    (5, 0, 0x3fbd_3ee9_ebb9_5718),  // 0.11424123768787486
    (-2, 8, 0x3fe3_a565_eb93_d8eb), // 0.6139402009128195
];
const LATTICE_WALLS: [(Side, usize, u64); 3] = [
    (Side::Left, 0, 0x3fc6_030d_520c_b4d4),  // 0.17196814066247745
    (Side::Right, 0, 0x3fe7_7b7b_e0c5_c219), // 0.7338237180793526
    (Side::Right, 8, 0x3fe1_8e9a_e679_c979), // 0.5486578465918647
];
/// Its field under `F = 11` (`R_c = 0.5`, `alpha = 0.5`, anchoring walls): loads,
/// wall loads, totals, as bits, compared to 1e-13 relative.
const FIELD_LOADS: [(isize, usize, u64); 6] = [
    (0, 1, 0x3fe8_53f2_b80d_94b4),  // 0.7602475733553065
    (-4, 3, 0x3fff_5b39_43d9_844a), // 1.9597714090707705
    (-3, 3, 0x3fce_ed7c_c31d_2cb5), // 0.24162253882454868
    (1, 5, 0x3ff7_39bb_eadf_9b51),  // 1.4515952276940036
    (3, 8, 0),                      // an empty grain: exactly 0
    (4, 8, 0x3ffe_7381_2706_5447),  // 1.9031993412402401
];
const FIELD_WALL_LOADS: [(Side, usize, u64); 3] = [
    (Side::Left, 0, 0x3ff0_0000_0000_0000),  // 1.0
    (Side::Right, 7, 0x3fd4_cd48_d999_99f8), // 0.3250295758247428
    (Side::Left, 8, 0x4007_b21f_00a8_05e4),  // 2.9619731951977304
];
const FIELD_WALLS: u64 = 0x401b_8b11_cc42_a566; // 6.885810081069712
const FIELD_FREE_SURFACE: u64 = 0x4010_74ee_33bd_5a9a; // 4.114189918930288

// End of the pinned values.
// =======================================================================================

/// SplitMix64 (Steele, Lea and Flood 2014), as published.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Xoshiro256++ (Blackman and Vigna 2019), as published, seeded by four SplitMix64
/// outputs.
struct Xoshiro256pp([u64; 4]);

impl Xoshiro256pp {
    fn seed_from_u64(seed: u64) -> Self {
        let mut sm = seed;
        Self([(); 4].map(|()| splitmix64(&mut sm)))
    }

    fn next(&mut self) -> u64 {
        let s = &mut self.0;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }
}

/// Compares values with their pins, prints every value that differs (in the form of the
/// pinned block, for a deliberate re-pin), and fails at the end if any did.
#[derive(Default)]
struct Pins(Vec<String>);

impl Pins {
    /// Exact comparison of bit patterns.
    fn bits(&mut self, what: &str, got: f64, pinned: u64) {
        if got.to_bits() != pinned {
            self.0.push(format!(
                "{what}: got 0x{:016x} ({got:e}), pinned 0x{pinned:016x} ({:e})",
                got.to_bits(),
                f64::from_bits(pinned)
            ));
        }
    }

    /// Comparison to 1e-13 relative.
    fn close(&mut self, what: &str, got: f64, pinned: u64) {
        let want = f64::from_bits(pinned);
        if (got - want).abs() > 1e-13 * want.abs() || got.is_nan() {
            self.0.push(format!(
                "{what}: got 0x{:016x} ({got:e}), pinned 0x{pinned:016x} ({want:e})",
                got.to_bits()
            ));
        }
    }

    /// Exact comparison of integers.
    fn int(&mut self, what: &str, got: u64, pinned: u64) {
        if got != pinned {
            self.0.push(format!("{what}: got {got}, pinned {pinned}"));
        }
    }

    #[track_caller]
    fn finish(self) {
        for line in &self.0 {
            println!("re-pin {line}");
        }
        assert!(
            self.0.is_empty(),
            "{} values differ from their pins:\n{}",
            self.0.len(),
            self.0.join("\n")
        );
    }
}

#[test]
fn default_rng_is_splitmix_seeded_xoshiro256plusplus() {
    for seed in [0, 1, SEED, u64::MAX] {
        let mut ours = Xoshiro256pp::seed_from_u64(seed);
        let mut theirs = DefaultRng::seed_from_u64(seed);
        for j in 0..1000 {
            assert_eq!(theirs.next_u64(), ours.next(), "seed {seed}, output {j}");
        }
    }
    let mut rng = DefaultRng::seed_from_u64(SEED);
    let mut pins = Pins::default();
    for (j, pinned) in RNG_FIRST.into_iter().enumerate() {
        pins.int(
            &format!("RNG_FIRST[{j}] (0x{:016x})", pinned),
            rng.next_u64(),
            pinned,
        );
    }
    pins.finish();
}

#[test]
fn open01_on_pinned_bits() {
    let mut pins = Pins::default();
    for (bits, pinned) in OPEN01 {
        let got = open01(bits);
        pins.bits(&format!("open01(0x{bits:016x})"), got, pinned);
        // (m + 1/2) / 2^52 with m the top 52 bits, exactly, in the lower half.
        assert_eq!(got, ((bits >> 12) as f64 + 0.5) / 2f64.powi(52));
        assert!(got > 0.0 && got < 0.5);
    }
    pins.finish();
}

/// `open01`'s documentation promises values in the open interval (0, 1), symmetric about
/// 1/2 (`u -> 1 - u` maps the set of values onto itself, which the mirror symmetry of
/// `Lattice::mirrored` relies on). This test found that the first definition, with 53
/// bits, rounded in the upper half (`open01(u64::MAX)` was exactly 1); the 52-bit
/// definition is exact everywhere.
#[test]
fn open01_is_inside_the_open_interval_and_symmetric() {
    assert!(
        open01(u64::MAX) < 1.0,
        "open01(u64::MAX) = {}",
        open01(u64::MAX)
    );
    for bits in [0u64, 1 << 12, 0x0123_4567_89ab_cdef, 0x3fff_ffff_ffff_ffff] {
        assert_eq!(open01(!bits), 1.0 - open01(bits), "bits 0x{bits:016x}");
    }
    assert_eq!(open01(1 << 63), 0.5 + 0.5 / 2f64.powi(52));
}

#[test]
fn seeded_lattice_and_field() {
    let params = Params::builder()
        .with_half_width(5)
        .with_height(8)
        .with_threshold(0.5)
        .with_alpha(0.5)
        .build()
        .unwrap();
    let mut rng = DefaultRng::seed_from_u64(LATTICE_SEED);
    let lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let mut pins = Pins::default();
    for (i, n, pinned) in LATTICE_Q {
        pins.bits(
            &format!("lattice q({i}, {n})"),
            lattice.q(i, n).unwrap(),
            pinned,
        );
    }
    for (side, n, pinned) in LATTICE_WALLS {
        let a = lattice.wall_number(side, n).unwrap();
        pins.bits(&format!("lattice a({side:?}, {n})"), a, pinned);
    }

    let field = Propagator::new(&params).field(&lattice, 11.0).unwrap();
    for (i, n, pinned) in FIELD_LOADS {
        pins.close(
            &format!("load ({i}, {n})"),
            field.load(i, n).unwrap(),
            pinned,
        );
    }
    for (side, n, pinned) in FIELD_WALL_LOADS {
        pins.close(
            &format!("wall load ({side:?}, {n})"),
            field.wall_load(side, n),
            pinned,
        );
    }
    let b = field.balance();
    pins.close("walls", b.walls(), FIELD_WALLS);
    pins.close("free surface", b.free_surface(), FIELD_FREE_SURFACE);
    pins.finish();
}

#[test]
fn process_after_many_steps() {
    let mut process = StickSlipProcess::new(Params::default(), SEED).unwrap();
    let mut obs = Observables::new();
    process.run_steps(STEPS, &mut obs).unwrap();
    let (k, t, returns) = (process.k(), process.t(), obs.returns.count());
    let mut pins = Pins::default();
    pins.int("PROCESS_K", k, PROCESS_K);
    pins.int("PROCESS_T", t, PROCESS_T);
    pins.int("PROCESS_RETURNS", returns, PROCESS_RETURNS);
    let lattice = process.lattice();
    for (i, n, pinned) in PROCESS_Q {
        let q = lattice.q(i, n).expect("row drawn");
        pins.bits(&format!("process q({i}, {n})"), q, pinned);
    }
    for (side, n, pinned) in PROCESS_WALLS {
        let a = lattice.wall_number(side, n).expect("row drawn");
        pins.bits(&format!("process a({side:?}, {n})"), a, pinned);
    }
    pins.finish();

    // The same seed again gives the same run (no hidden state anywhere).
    let mut again = StickSlipProcess::new(Params::default(), SEED).unwrap();
    again.run_steps(STEPS, &mut ()).unwrap();
    assert_eq!((again.k(), again.t()), (k, t));
    assert_eq!(again.lattice(), process.lattice());
}
