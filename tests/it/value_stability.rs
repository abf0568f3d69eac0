//! Value stability: a fixed seed gives the same numbers on every platform and in every
//! version that keeps the stream (STYLE.md, "value stability").
//!
//! What is pinned, and how:
//! - the raw stream of [`DefaultRng`], against an independent implementation of
//!   SplitMix64 seeding, Xoshiro256++ and its `jump` written here from their published
//!   definitions: eight lanes, lane `j + 1` lane `j` jumped, outputs lane by lane;
//! - `open01` on fixed bits, bit for bit (two exact operations);
//! - `q` and wall numbers of seeded lattices and of a process after many steps, bit for
//!   bit (they are `open01_u32` and `open01` of the stream);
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
const PROCESS_K: u64 = 78;
const PROCESS_T: u64 = 2539;
const PROCESS_RETURNS: u64 = 39;
/// `q(i, n)` of the process's lattice after `STEPS` steps, as bits.
const PROCESS_Q: [(isize, usize, u64); 4] = [
    (-30, 0, 0x3fdf_4f55_fca0_0000), // 0.48921727819833905
    (0, 0, 0x3fd5_67b6_a060_0000),   // 0.3344551626360044
    (30, 0, 0x3fe9_e05d_4650_0000),  // 0.80863822682295
    (7, 1, 0x3fd7_71c7_9420_0000),   // 0.3663195559056476
];
/// Wall numbers of the process's lattice after `STEPS` steps, as bits.
const PROCESS_WALLS: [(Side, usize, u64); 2] = [
    (Side::Left, 0, 0x3fe4_5eea_ddde_047b),  // 0.6365866025299874
    (Side::Right, 0, 0x3fda_4487_779e_462e), // 0.41043268853636306
];

/// The first outputs of `DefaultRng::seed_from_u64(SEED)`.
const RNG_FIRST: [u64; 4] = [
    0x8d94_8a82_def8_a568,
    0xe4eb_f8ba_2daf_15f0,
    0xe019_916d_8dae_231e,
    0xd419_faa5_52de_6c56,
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
    (-5, 0, 0x3fc5_5748_9ec0_0000), // 0.16672618628945202
    (0, 0, 0x3fe2_c491_ff70_0000),  // 0.5864953984273598
    (5, 0, 0x3fce_5c83_c440_0000),  // 0.2371983249904588
    (-2, 8, 0x3fed_71c0_5370_0000), // 0.9201356534613296
];
const LATTICE_WALLS: [(Side, usize, u64); 3] = [
    (Side::Left, 0, 0x3fbf_3360_399e_db78),  // 0.1218776837039125
    (Side::Right, 0, 0x3fe0_41bd_86c6_2f97), // 0.5080249435718426
    (Side::Right, 8, 0x3fe9_6291_6fbb_57a5), // 0.7932822401296461
];
/// Its field under `F = 11` (`R_c = 0.5`, `alpha = 0.5`, anchoring walls): loads,
/// wall loads, totals, as bits, compared to 1e-13 relative.
const FIELD_LOADS: [(isize, usize, u64); 6] = [
    (0, 1, 0x3fe5_1d27_52e0_0000),  // 0.6598087900783867
    (-4, 3, 0x3fe4_55c3_dde1_1005), // 0.6354693730904734
    (-3, 3, 0x3ff4_de17_2916_8ab3), // 1.3042213063242059
    (-2, 4, 0x3ff1_bc18_3667_a3ec), // 1.108421528357435
    (3, 8, 0),                      // an empty grain: exactly 0
    (-1, 4, 0x3fef_f474_565b_7483), // 0.998590630213258
];
const FIELD_WALL_LOADS: [(Side, usize, u64); 3] = [
    (Side::Left, 0, 0x3ff0_0000_0000_0000),  // 1.0
    (Side::Right, 1, 0x3fe1_827f_bcf0_0000), // 0.5471800508676097
    (Side::Left, 8, 0x3ff0_6543_7872_a108),  // 1.024722548007107
];
const FIELD_WALLS: u64 = 0x4023_d4b3_f984_a292; // 9.91543559784012
const FIELD_FREE_SURFACE: u64 = 0x3ff1_5a60_33da_eb6f; // 1.0845644021598806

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

    /// The published `jump`: the state 2^128 steps on.
    fn jump(&self) -> Self {
        const JUMP: [u64; 4] = [
            0x180e_c6d3_3cfd_0aba,
            0xd5a6_1266_f0c9_392c,
            0xa958_2618_e03f_c9aa,
            0x39ab_dc45_29b1_661c,
        ];
        let mut s = Self(self.0);
        let mut acc = [0u64; 4];
        for word in JUMP {
            for b in 0..64 {
                if (word >> b) & 1 == 1 {
                    for (a, x) in acc.iter_mut().zip(s.0) {
                        *a ^= x;
                    }
                }
                s.next();
            }
        }
        Self(acc)
    }
}

/// The default generator's definition: eight Xoshiro256++ lanes, lane 0 seeded by
/// SplitMix64, lane `j + 1` lane `j` jumped; each step gives lane 0's output, then lane
/// 1's, ..., then lane 7's.
struct EightLanes(Vec<Xoshiro256pp>, Vec<u64>);

impl EightLanes {
    fn seed_from_u64(seed: u64) -> Self {
        let mut lanes = vec![Xoshiro256pp::seed_from_u64(seed)];
        for j in 1..8 {
            let next = lanes[j - 1].jump();
            lanes.push(next);
        }
        Self(lanes, Vec::new())
    }

    fn next(&mut self) -> u64 {
        if self.1.is_empty() {
            self.1 = self.0.iter_mut().map(Xoshiro256pp::next).collect();
        }
        self.1.remove(0)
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
fn default_rng_is_eight_jumped_splitmix_seeded_xoshiro256plusplus() {
    for seed in [0, 1, SEED, u64::MAX] {
        let mut ours = EightLanes::seed_from_u64(seed);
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

/// Sparse stepping's stream ([`arching::Stepping::Sparse`], the default from
/// `Stepping::SPARSE_FROM_HALF_WIDTH` up): a process at L = 160 after 3,000 steps, and
/// the numbers it knows.
const SPARSE_K: u64 = 10;
const SPARSE_T: u64 = 1505;
const SPARSE_KNOWN: u64 = 36_995;
const SPARSE_FORCE_FIELD: u64 = 0x3fed_f9e0_a116_9dab;

#[test]
fn sparse_process_after_many_steps() {
    let params = Params::builder()
        .with_half_width(160)
        .with_alpha(0.89)
        .build()
        .unwrap();
    assert_eq!(
        arching::Stepping::for_params(&params),
        arching::Stepping::Sparse
    );
    let mut process = StickSlipProcess::new(params, SEED).unwrap();
    process.run_steps(3000, &mut ()).unwrap();
    let mut pins = Pins::default();
    pins.int("SPARSE_K", process.k(), SPARSE_K);
    pins.int("SPARSE_T", process.t(), SPARSE_T);
    let known = process.sparse_lattice().expect("sparse").known_numbers();
    pins.int("SPARSE_KNOWN", known as u64, SPARSE_KNOWN);
    let field = process.field(1.0).unwrap();
    pins.bits(
        "SPARSE_FORCE_FIELD",
        field.balance().walls(),
        SPARSE_FORCE_FIELD,
    );
    pins.finish();
}

/// The stream of a law with a fast fill (`BetaQ`, `QLaw::FAST_FILL`, stream 3): the
/// paper's point at L = 160 (sparse stepping, the default) with Beta(2, 3) coefficients
/// after 300 steps and on to the next stick, the numbers it knows, a `q` of its dense block and one of its
/// single known numbers (values the law's fill drew ahead), and a seeded dense lattice's
/// first `q` (the order-statistic fill) and one after a fraction-p redraw (its picks
/// drawn by the fill).
const BETA_K: u64 = 5;
const BETA_T: u64 = 153;
const BETA_KNOWN: u64 = 97_122;
const BETA_BLOCK_Q: u64 = 0x3fdc_584c_ba1d_9c72;
const BETA_SINGLE_Q: u64 = 0x3fe3_dcc1_8afe_15ed;
const BETA_LATTICE_Q: u64 = 0x3fd2_6a08_8965_ba2e;
const BETA_REDRAWN_Q: u64 = 0x405d_500d_09d1_3816;

#[test]
fn fast_law_streams_after_many_steps() {
    let law = arching::BetaQ::new(2.0, 3.0).unwrap();
    let params = Params::builder()
        .with_half_width(160)
        .with_alpha(0.86)
        .build()
        .unwrap();
    let mut process = StickSlipProcess::with_rules(
        params,
        law,
        arching::AnchoringWall,
        DefaultRng::seed_from_u64(SEED),
    )
    .unwrap();
    process.run_steps(300, &mut ()).unwrap();
    // On to the next stick, which keeps the dense block (a slip forgets everything).
    loop {
        let step = process.step().unwrap();
        if step.tested && step.phase == arching::Phase::Stick {
            break;
        }
    }
    let mut pins = Pins::default();
    pins.int("BETA_K", process.k(), BETA_K);
    pins.int("BETA_T", process.t(), BETA_T);
    let sparse = process.sparse_lattice().expect("sparse");
    pins.int("BETA_KNOWN", sparse.known_numbers() as u64, BETA_KNOWN);
    assert!(sparse.dense_rows() > 0, "a dense block");
    pins.bits("BETA_BLOCK_Q", sparse.q(0, 0).unwrap(), BETA_BLOCK_Q);
    let rows = sparse.lattice().rows();
    let single = (sparse.dense_rows()..rows)
        .flat_map(|n| (-160..=160).map(move |i| (i, n)))
        .find_map(|(i, n)| sparse.q(i, n))
        .expect("a single known q");
    pins.bits("BETA_SINGLE_Q", single, BETA_SINGLE_Q);

    let small = Params::builder().with_half_width(8).build().unwrap();
    let mut rng = DefaultRng::seed_from_u64(SEED);
    let mut lattice = Lattice::new(&small, law, &mut rng).unwrap();
    pins.bits("BETA_LATTICE_Q", lattice.q(-8, 0).unwrap(), BETA_LATTICE_Q);
    lattice.redraw_fraction(0.5, &mut rng).unwrap();
    let changed = (0..lattice.rows())
        .flat_map(|n| (-8..=8).map(move |i| (i, n)))
        .map(|(i, n)| lattice.q(i, n).unwrap())
        .sum::<f64>();
    pins.close("BETA_REDRAWN_Q", changed, BETA_REDRAWN_Q);
    pins.finish();
}
