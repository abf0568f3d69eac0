//! An 8-lane Xoshiro256++ generator for bulk random numbers.
//!
//! [`Xoshiro256PlusPlusX8`] runs eight Xoshiro256++ generators ("lanes") in lock step,
//! so that one step of all eight is a handful of vector instructions. It is meant for
//! drawing many numbers at once (a whole configuration of the lattice, say) through
//! [`Xoshiro256PlusPlusX8::fill_u64`] or [`rand::Rng::fill_bytes`]; it also serves one
//! number at a time through [`rand::Rng::next_u64`].
//!
//! # The stream
//!
//! The lanes are eight non-overlapping stretches of **one** Xoshiro256++ stream: lane 0
//! starts where [`rand_xoshiro::Xoshiro256PlusPlus::from_seed`] starts, and lane `j + 1`
//! starts `2^128` outputs after lane `j` (Xoshiro256++'s standard `jump`). Step `t` of
//! the generator produces the `t`-th output of each lane, and the generator hands them
//! out in lane order: lane 0, lane 1, ..., lane 7, then the next step. Eight
//! independent [`rand_xoshiro::Xoshiro256PlusPlus`] generators, the `j`-th jumped `j`
//! times, give the same numbers (tested).
//!
//! # Why eight lanes are as good as one generator
//!
//! Each lane is a stretch of a single Xoshiro256++ stream (period `2^256 - 1`), and the
//! stretches cannot overlap before `2^128` outputs have been drawn from one lane. The
//! jump exists, in the words of Xoshiro's authors, to generate such non-overlapping
//! subsequences for parallel computations; the eight lanes are eight of them, consumed
//! in turn. No statistical property is claimed beyond that justification and the
//! quality of Xoshiro256++ itself.
//!
//! # Speed, and the same bits on every CPU
//!
//! The bulk fill runs on AVX-512 or AVX2 when an x86-64 CPU has them (detected once, at
//! run time), on NEON on aarch64, and on plain Rust elsewhere. Every copy does the same
//! 64-bit integer operations, so they give bit-identical numbers, identical to eight jumped
//! Xoshiro256++ generators (tested): a seed reproduces its numbers on any machine.

use core::convert::Infallible;

use rand::{SeedableRng, TryRng};
use rand_xoshiro::SplitMix64;

#[cfg(feature = "serde")]
use crate::error::Error;

pub(crate) use lanes::{LANES, State};

/// Xoshiro256++'s `jump` polynomial: `2^128` steps.
const JUMP: [u64; 4] = [
    0x180e_c6d3_3cfd_0aba,
    0xd5a6_1266_f0c9_392c,
    0xa958_2618_e03f_c9aa,
    0x39ab_dc45_29b1_661c,
];

/// Eight Xoshiro256++ generators in lock step, served as one stream.
///
/// # Stream (value-stable)
///
/// The stream is part of the crate's promise: a seed gives the same numbers in every
/// version and on every CPU.
///
/// - **Lanes.** Lane 0 is [`rand_xoshiro::Xoshiro256PlusPlus::from_seed`] of the seed;
///   lane `j + 1` is lane `j` after Xoshiro256++'s standard `jump()` (`2^128` steps).
///   The lanes are therefore non-overlapping subsequences of one Xoshiro256++ stream.
/// - **Order.** Step `t` produces the `t`-th output of lanes 0, 1, ..., 7;
///   [`next_u64`](rand::Rng::next_u64) returns them in that order, then those of step
///   `t + 1`.
/// - **Other widths.** [`next_u32`](rand::Rng::next_u32) is `(next_u64() >> 32) as u32`
///   (one whole output, as for [`rand_xoshiro::Xoshiro256PlusPlus`]);
///   [`fill_u64`](Self::fill_u64) writes successive outputs;
///   [`fill_bytes`](rand::Rng::fill_bytes) writes successive outputs as little-endian
///   bytes, a trailing partial output consumed whole (its low bytes used). So any mix of
///   calls draws the same 64-bit outputs, in the same order, as the same number of
///   `next_u64` calls.
///
/// # Seeding
///
/// [`from_seed`](SeedableRng::from_seed) reads the 32 bytes as four little-endian words,
/// lane 0's state; an all-zero seed (which would give the all-zero state, a fixed point)
/// is replaced by the seed of `seed_from_u64(0)`, as [`rand_xoshiro`] does.
/// [`seed_from_u64`](SeedableRng::seed_from_u64) expands the `u64` with SplitMix64, as
/// [`rand_xoshiro`] does (not with `rand_core`'s default PCG32), so that lane 0 equals
/// `Xoshiro256PlusPlus::seed_from_u64` of the same number.
///
/// # State and checkpoints
///
/// The state is the eight lanes' four words, the outputs of the last step (the block)
/// and how many of them were served; with the `serde` feature all of it is serialized,
/// so a checkpoint resumes bit for bit. Deserialization refuses a lane whose four words
/// are all zero (a fixed point of Xoshiro) and a block position past the block's 8
/// outputs. Two generators are equal when all of this is equal, which for generators
/// from the same seed means the same number of outputs drawn, however they were drawn.
///
/// # Example
///
/// ```
/// use arching::rng::Xoshiro256PlusPlusX8;
/// use rand::{Rng, SeedableRng};
/// use rand_xoshiro::Xoshiro256PlusPlus;
///
/// let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(1998);
/// let mut numbers = vec![0u64; 3843];
/// rng.fill_u64(&mut numbers);
///
/// // The same numbers from eight jumped Xoshiro256++ generators, read in lane order.
/// let mut lane = Xoshiro256PlusPlus::seed_from_u64(1998);
/// let mut lanes = Vec::new();
/// for _ in 0..8 {
///     lanes.push(lane.clone());
///     lane.jump();
/// }
/// for (i, &x) in numbers.iter().enumerate() {
///     assert_eq!(x, lanes[i % 8].next_u64());
/// }
/// // One at a time, the stream goes on where the bulk fill stopped.
/// assert_eq!(rng.next_u64(), lanes[3843 % 8].next_u64());
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "serde_repr::X8Repr")
)]
pub struct Xoshiro256PlusPlusX8 {
    /// The lanes' states.
    s: State,
    /// The outputs of the last step (all zero before the first).
    block: [u64; LANES],
    /// `block[pos..]` are still to be served; `pos` is in `0..=LANES`.
    pos: usize,
}

impl Xoshiro256PlusPlusX8 {
    /// Fills `out` with the next `out.len()` outputs of the stream, as that many calls of
    /// [`next_u64`](rand::Rng::next_u64) would, but whole steps at a time, written
    /// straight into `out`, on the CPU's vector unit where it has one.
    pub fn fill_u64(&mut self, out: &mut [u64]) {
        self.fill_u64_with(simd::Fill::detected(), out);
    }

    /// [`fill_u64`](Self::fill_u64) with a given copy of the step loop.
    fn fill_u64_with(&mut self, fill: simd::Fill, out: &mut [u64]) {
        // The rest of the current block first.
        let served = out.len().min(LANES - self.pos);
        let (head, rest) = out.split_at_mut(served);
        head.copy_from_slice(&self.block[self.pos..self.pos + served]);
        self.pos += served;
        if rest.is_empty() {
            return;
        }
        // Whole steps straight into `out`, the last partial one through the block.
        let whole = rest.len() - rest.len() % LANES;
        let (steps, tail) = rest.split_at_mut(whole);
        fill.run(&mut self.s, simd::steps(steps));
        if tail.is_empty() {
            // Keep the block the last step's outputs (all of them served).
            let last = &steps[whole - LANES..];
            self.block.copy_from_slice(last);
        } else {
            fill.run(&mut self.s, core::slice::from_mut(&mut self.block));
            tail.copy_from_slice(&self.block[..tail.len()]);
            self.pos = tail.len();
        }
    }

    /// One step of all lanes into the block.
    #[inline]
    fn refill(&mut self) {
        simd::Fill::detected().run(&mut self.s, core::slice::from_mut(&mut self.block));
        self.pos = 0;
    }

    /// Lane 0's state for `seed`, as `rand_xoshiro` reads it.
    fn lane_zero(seed: &[u8; 32]) -> [u64; 4] {
        let seed = if seed.iter().all(|&b| b == 0) {
            splitmix_seed(0)
        } else {
            *seed
        };
        core::array::from_fn(|k| {
            let word: [u8; 8] = seed[8 * k..8 * k + 8].try_into().expect("8 bytes");
            u64::from_le_bytes(word)
        })
    }
}

/// The 32 seed bytes `rand_xoshiro` derives from a `u64`: SplitMix64's first four
/// outputs, little-endian.
fn splitmix_seed(x: u64) -> [u8; 32] {
    let mut seed = [0u8; 32];
    rand::Rng::fill_bytes(&mut SplitMix64::seed_from_u64(x), &mut seed);
    seed
}

/// One Xoshiro256++ step of a single lane, returning its output.
fn step_one(s: &mut [u64; 4]) -> u64 {
    let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
    let t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = s[3].rotate_left(45);
    out
}

/// Xoshiro256++'s `jump`: the state `2^128` steps on.
fn jump(s: &[u64; 4]) -> [u64; 4] {
    let mut s = *s;
    let mut acc = [0u64; 4];
    for word in JUMP {
        for b in 0..64 {
            if word >> b & 1 == 1 {
                for (a, x) in acc.iter_mut().zip(s) {
                    *a ^= x;
                }
            }
            step_one(&mut s);
        }
    }
    acc
}

impl SeedableRng for Xoshiro256PlusPlusX8 {
    type Seed = [u8; 32];

    /// Lane 0 from the seed's four little-endian words (an all-zero seed replaced by that
    /// of `seed_from_u64(0)`), lane `j + 1` = lane `j` jumped `2^128` steps.
    fn from_seed(seed: [u8; 32]) -> Self {
        let mut lanes = [Self::lane_zero(&seed); LANES];
        for l in 1..LANES {
            lanes[l] = jump(&lanes[l - 1]);
        }
        let s = core::array::from_fn(|k| core::array::from_fn(|l| lanes[l][k]));
        Xoshiro256PlusPlusX8 {
            s,
            block: [0; LANES],
            pos: LANES,
        }
    }

    /// The seed is SplitMix64's first 32 output bytes, as for
    /// [`rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64`].
    fn seed_from_u64(state: u64) -> Self {
        Self::from_seed(splitmix_seed(state))
    }
}

impl TryRng for Xoshiro256PlusPlusX8 {
    type Error = Infallible;

    #[inline]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        // The upper bits: Xoshiro's lowest bits have linear dependencies.
        Ok((self.try_next_u64()? >> 32) as u32)
    }

    #[inline]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        if self.pos >= LANES {
            self.refill();
        }
        let x = self.block[self.pos];
        self.pos += 1;
        Ok(x)
    }

    fn try_fill_bytes(&mut self, mut dst: &mut [u8]) -> Result<(), Infallible> {
        // The rest of the current block first, one output per 8 bytes (a partial one
        // consumed whole).
        while !dst.is_empty() && self.pos < LANES {
            let n = dst.len().min(8);
            dst[..n].copy_from_slice(&self.block[self.pos].to_le_bytes()[..n]);
            self.pos += 1;
            dst = &mut dst[n..];
        }
        if dst.is_empty() {
            return Ok(());
        }
        // Whole steps straight into `dst` (64 little-endian bytes each).
        let (steps, tail) = dst.as_chunks_mut::<64>();
        if !steps.is_empty() {
            simd::Fill::detected().run(&mut self.s, steps);
            // The block is kept the last step's outputs (all of them served).
            let last = steps.last().expect("at least one step");
            for (b, bytes) in self.block.iter_mut().zip(last.as_chunks::<8>().0) {
                *b = u64::from_le_bytes(*bytes);
            }
        }
        // The last partial step through the block.
        if !tail.is_empty() {
            self.refill();
            for bytes in tail.chunks_mut(8) {
                let n = bytes.len();
                bytes.copy_from_slice(&self.block[self.pos].to_le_bytes()[..n]);
                self.pos += 1;
            }
        }
        Ok(())
    }
}

pub(crate) mod buffer;
pub(crate) mod lanes;
pub(crate) mod simd;

#[cfg(feature = "serde")]
mod serde_repr {
    use super::{Error, LANES, State, Xoshiro256PlusPlusX8};

    /// The serialized fields, checked before they become a generator.
    #[derive(serde::Deserialize)]
    pub(super) struct X8Repr {
        s: State,
        block: [u64; LANES],
        pos: usize,
    }

    impl TryFrom<X8Repr> for Xoshiro256PlusPlusX8 {
        type Error = Error;
        fn try_from(r: X8Repr) -> Result<Self, Error> {
            if let Some(lane) = (0..LANES).find(|&l| r.s.iter().all(|word| word[l] == 0)) {
                return Err(Error::GeneratorState {
                    name: "generator lane with an all-zero state",
                    value: lane as u64,
                    allowed: "lanes with a nonzero state word (the zero state never leaves zero)",
                });
            }
            if r.pos > LANES {
                return Err(Error::GeneratorState {
                    name: "generator block position",
                    value: r.pos as u64,
                    allowed: "0..=8",
                });
            }
            Ok(Xoshiro256PlusPlusX8 {
                s: r.s,
                block: r.block,
                pos: r.pos,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::Rng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The independent model: eight `rand_xoshiro` generators, the `j`-th jumped `j` times.
    fn model(seed: u64) -> Vec<Xoshiro256PlusPlus> {
        let mut lane = Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..LANES)
            .map(|_| {
                let this = lane.clone();
                lane.jump();
                this
            })
            .collect()
    }

    /// The model's first `n` outputs, in stream order (lane order within a step).
    fn model_stream(seed: u64, n: usize) -> Vec<u64> {
        let mut lanes = model(seed);
        (0..n).map(|i| lanes[i % LANES].next_u64()).collect()
    }

    /// Every copy of the step loop this CPU can run, with its name.
    fn copies() -> Vec<(&'static str, simd::Fill)> {
        crate::simd::Kernel::available()
            .map(|k| {
                let simd = crate::simd::Simd::new(k).expect("available");
                (k.name(), simd::Fill(simd))
            })
            .collect()
    }

    #[test]
    fn each_lane_is_a_jumped_xoshiro256plusplus() {
        for seed in [0, 1, 1998, u64::MAX] {
            let mut lanes = model(seed);
            let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(seed);
            for t in 0..10_000 {
                for (l, lane) in lanes.iter_mut().enumerate() {
                    assert_eq!(
                        rng.next_u64(),
                        lane.next_u64(),
                        "seed {seed}, step {t}, lane {l}"
                    );
                }
            }
        }
    }

    #[test]
    fn lane_zero_matches_from_seed_and_zero_seed_fallback() {
        let mut seed = [0u8; 32];
        for (i, b) in seed.iter_mut().enumerate() {
            *b = (i as u8).wrapping_mul(37).wrapping_add(1);
        }
        for seed in [seed, [0; 32]] {
            let mut rng = Xoshiro256PlusPlusX8::from_seed(seed);
            let mut lane0 = Xoshiro256PlusPlus::from_seed(seed);
            for _ in 0..100 {
                assert_eq!(rng.next_u64(), lane0.next_u64());
                for _ in 1..LANES {
                    rng.next_u64();
                }
            }
        }
        // The all-zero seed does not give the all-zero state.
        let rng = Xoshiro256PlusPlusX8::from_seed([0; 32]);
        assert_eq!(rng, Xoshiro256PlusPlusX8::seed_from_u64(0));
        assert!((0..LANES).all(|l| rng.s.iter().any(|w| w[l] != 0)));
    }

    #[test]
    fn all_copies_give_the_same_bits() {
        let copies = copies();
        let seed = 77;
        let reference = model_stream(seed, 100_000 + 200);
        for (name, fill) in &copies {
            // Every length 0..=200 from a fresh generator, then from one mid-block.
            for len in 0..=200 {
                let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(seed);
                let mut out = vec![0u64; len];
                rng.fill_u64_with(*fill, &mut out);
                assert_eq!(out, reference[..len], "{name}, length {len}");
                let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(seed);
                rng.next_u64();
                rng.next_u64();
                rng.next_u64();
                rng.fill_u64_with(*fill, &mut out);
                assert_eq!(out, reference[3..3 + len], "{name}, length {len} after 3");
            }
            // The raw step loop on whole steps.
            for steps in 0..=25 {
                let mut a = Xoshiro256PlusPlusX8::seed_from_u64(seed).s;
                let mut b = a;
                let (mut x, mut y) = (vec![0; 8 * steps], vec![0; 8 * steps]);
                simd::fill_baseline(&mut a, simd::steps(&mut x));
                fill.run(&mut b, simd::steps(&mut y));
                assert_eq!((a, &x), (b, &y), "{name}, {steps} steps");
            }
            // A long run.
            let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(seed);
            let mut out = vec![0u64; 100_000];
            rng.fill_u64_with(*fill, &mut out);
            assert_eq!(out, reference[..100_000], "{name}, long run");
            assert_eq!(
                rng.next_u64(),
                reference[100_000],
                "{name}, after the long run"
            );
        }
    }

    /// The byte copies write the stream's outputs little-endian, and `fill_bytes` of any
    /// length after any offset gives the stream's bytes.
    #[test]
    fn byte_copies_write_the_stream_little_endian() {
        let reference = model_stream(7, 8 * 40 + 64);
        let bytes: Vec<u8> = reference.iter().flat_map(|x| x.to_le_bytes()).collect();
        for (name, fill) in copies() {
            for steps in [0usize, 1, 2, 39] {
                let mut s = Xoshiro256PlusPlusX8::seed_from_u64(7).s;
                let mut out = vec![[0u8; 64]; steps];
                fill.run(&mut s, &mut out);
                assert_eq!(
                    out.as_flattened(),
                    &bytes[..64 * steps],
                    "{name}, {steps} steps"
                );
            }
        }
        for skip in [0usize, 1, 5, 8, 13] {
            for len in [0usize, 1, 7, 8, 63, 64, 65, 200, 1000] {
                let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(7);
                for _ in 0..skip {
                    rng.next_u64();
                }
                let mut out = vec![0u8; len];
                rng.fill_bytes(&mut out);
                assert_eq!(
                    out,
                    bytes[8 * skip..8 * skip + len],
                    "skip {skip}, length {len}"
                );
                // A partial output is consumed whole.
                let used = skip + len.div_ceil(8);
                assert_eq!(rng.next_u64(), reference[used], "skip {skip}, length {len}");
            }
        }
    }

    #[test]
    fn pinned_first_outputs_of_seed_1998() {
        // The first 16 outputs of eight jumped `Xoshiro256PlusPlus::seed_from_u64(1998)`
        // in lane order (computed once from the model, `model_stream(1998, 16)`).
        const PINNED: [u64; 16] = [
            0x0f69_9645_6cf0_b0a1,
            0xbdf5_766a_9f13_30b3,
            0x1edb_c928_f06b_f33d,
            0xa0e3_ded8_b7fd_e7c8,
            0x0868_0949_b495_a27e,
            0x2770_c23e_9a6d_a9f5,
            0x03b9_13c9_e78b_1777,
            0xf5e0_3d05_59bc_13a0,
            0x50f7_a693_f272_d4a9,
            0x7694_e37c_d32e_d07c,
            0xa87e_95d5_bcbf_64a7,
            0x353e_57f4_afcb_96c5,
            0xc6de_0743_8041_1270,
            0xeba2_6445_42b2_f3e8,
            0x0477_a21d_695c_5001,
            0x6603_5d0a_efe2_ae12,
        ];
        assert_eq!(model_stream(1998, 16), PINNED, "the model");
        let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(1998);
        let got: Vec<u64> = (0..16).map(|_| rng.next_u64()).collect();
        assert_eq!(got, PINNED, "the generator");
    }

    #[test]
    fn next_u32_and_fill_bytes_take_whole_outputs() {
        let reference = model_stream(5, 64);
        let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(5);
        assert_eq!(rng.next_u32(), (reference[0] >> 32) as u32);
        let mut bytes = [0u8; 13];
        rng.fill_bytes(&mut bytes);
        assert_eq!(bytes[..8], reference[1].to_le_bytes());
        assert_eq!(bytes[8..], reference[2].to_le_bytes()[..5]);
        assert_eq!(rng.next_u64(), reference[3]);
    }

    /// One call on the generator.
    #[derive(Debug, Clone)]
    enum Call {
        U64,
        U32,
        Bytes(usize),
        Fill(usize),
    }

    fn call() -> impl Strategy<Value = Call> {
        prop_oneof![
            Just(Call::U64),
            Just(Call::U32),
            (0usize..300).prop_map(Call::Bytes),
            (0usize..300).prop_map(Call::Fill),
        ]
    }

    proptest! {
        #[test]
        fn any_mix_of_calls_draws_the_next_u64_stream(
            seed in any::<u64>(),
            calls in proptest::collection::vec(call(), 0..20),
        ) {
            let reference = model_stream(seed, 20 * 300);
            let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(seed);
            let mut at = 0;
            for c in &calls {
                match *c {
                    Call::U64 => {
                        prop_assert_eq!(rng.next_u64(), reference[at]);
                        at += 1;
                    }
                    Call::U32 => {
                        prop_assert_eq!(rng.next_u32(), (reference[at] >> 32) as u32);
                        at += 1;
                    }
                    Call::Bytes(n) => {
                        let mut bytes = vec![0u8; n];
                        rng.fill_bytes(&mut bytes);
                        let words = n.div_ceil(8);
                        let want: Vec<u8> = reference[at..at + words]
                            .iter()
                            .flat_map(|w| w.to_le_bytes())
                            .take(n)
                            .collect();
                        prop_assert_eq!(bytes, want);
                        at += words;
                    }
                    Call::Fill(n) => {
                        let mut out = vec![0u64; n];
                        rng.fill_u64(&mut out);
                        prop_assert_eq!(&out[..], &reference[at..at + n]);
                        at += n;
                    }
                }
            }
            // The same state as `at` calls of `next_u64`.
            let mut plain = Xoshiro256PlusPlusX8::seed_from_u64(seed);
            for _ in 0..at {
                plain.next_u64();
            }
            prop_assert_eq!(rng, plain);
        }
    }

    #[cfg(feature = "serde")]
    mod serde {
        use super::*;

        #[test]
        fn round_trip_resumes_bit_for_bit() {
            for drawn in [0, 1, 7, 8, 9, 1000] {
                let mut rng = Xoshiro256PlusPlusX8::seed_from_u64(42);
                let mut out = vec![0u64; drawn];
                rng.fill_u64(&mut out);
                let json = serde_json::to_string(&rng).expect("serializes");
                let mut back: Xoshiro256PlusPlusX8 =
                    serde_json::from_str(&json).expect("deserializes");
                assert_eq!(back, rng);
                let (mut a, mut b) = (vec![0u64; 100], vec![0u64; 100]);
                rng.fill_u64(&mut a);
                back.fill_u64(&mut b);
                assert_eq!(a, b, "after {drawn} outputs");
            }
        }

        #[test]
        fn invalid_states_are_refused() {
            let rng = Xoshiro256PlusPlusX8::seed_from_u64(42);
            let value = serde_json::to_value(&rng).expect("serializes");
            // Lane 3 all zero.
            let mut bad = value.clone();
            for k in 0..4 {
                bad["s"][k][3] = 0.into();
            }
            let err = serde_json::from_value::<Xoshiro256PlusPlusX8>(bad).unwrap_err();
            assert!(err.to_string().contains("all-zero"), "{err}");
            // Position past the block.
            let mut bad = value.clone();
            bad["pos"] = 9.into();
            let err = serde_json::from_value::<Xoshiro256PlusPlusX8>(bad).unwrap_err();
            assert!(err.to_string().contains("block position"), "{err}");
            // The edges are accepted.
            for pos in [0, 8] {
                let mut ok = value.clone();
                ok["pos"] = pos.into();
                serde_json::from_value::<Xoshiro256PlusPlusX8>(ok).expect("valid position");
            }
        }
    }
}
