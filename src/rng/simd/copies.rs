//! The vector copies of the generator's step loop, one per instruction set (called
//! through the tokens of [`crate::simd`]).

use crate::rng::lanes::{Block, LANES, State};

/// AVX-512: one 512-bit register per state word (all eight lanes).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub(crate) fn fill_avx512<O: Block>(s: &mut State, out: &mut [O]) {
    use crate::simd::x86::mem::{load_u64x8, store_bytes64, store_u64x8};
    use core::arch::x86_64::{
        _mm512_add_epi64, _mm512_rol_epi64, _mm512_slli_epi64, _mm512_xor_si512,
    };
    let (mut s0, mut s1, mut s2, mut s3) = (
        load_u64x8(&s[0]),
        load_u64x8(&s[1]),
        load_u64x8(&s[2]),
        load_u64x8(&s[3]),
    );
    for chunk in out {
        let r = _mm512_add_epi64(_mm512_rol_epi64::<23>(_mm512_add_epi64(s0, s3)), s0);
        // x86 stores the lanes little-endian, as `Block` asks.
        store_bytes64(chunk.bytes(), r);
        let t = _mm512_slli_epi64::<17>(s1);
        s2 = _mm512_xor_si512(s2, s0);
        s3 = _mm512_xor_si512(s3, s1);
        s1 = _mm512_xor_si512(s1, s2);
        s0 = _mm512_xor_si512(s0, s3);
        s2 = _mm512_xor_si512(s2, t);
        s3 = _mm512_rol_epi64::<45>(s3);
    }
    for (word, v) in s.iter_mut().zip([s0, s1, s2, s3]) {
        store_u64x8(word, v);
    }
}

/// AVX2: two 256-bit registers per state word (lanes 0-3 and 4-7), rotations by two
/// shifts and an or.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) fn fill_avx2<O: Block>(s: &mut State, out: &mut [O]) {
    use crate::simd::x86::mem::{load_u64x4, store_bytes32, store_u64x4};
    use core::arch::x86_64::{
        _mm256_add_epi64, _mm256_or_si256, _mm256_slli_epi64, _mm256_srli_epi64, _mm256_xor_si256,
    };
    // Lanes 0-3 and 4-7 of a state word.
    let load2 = |w: &[u64; LANES]| {
        let (lo, hi) = w.as_chunks::<4>().0.split_at(1);
        [load_u64x4(&lo[0]), load_u64x4(&hi[0])]
    };
    let [mut s0, mut s1, mut s2, mut s3] = [load2(&s[0]), load2(&s[1]), load2(&s[2]), load2(&s[3])];
    for chunk in out {
        let halves = chunk.bytes().as_chunks_mut::<32>().0;
        for (h, half) in halves.iter_mut().enumerate() {
            let x = _mm256_add_epi64(s0[h], s3[h]);
            let x = _mm256_or_si256(_mm256_slli_epi64::<23>(x), _mm256_srli_epi64::<41>(x));
            // x86 stores the lanes little-endian, as `Block` asks.
            store_bytes32(half, _mm256_add_epi64(x, s0[h]));
            let t = _mm256_slli_epi64::<17>(s1[h]);
            s2[h] = _mm256_xor_si256(s2[h], s0[h]);
            s3[h] = _mm256_xor_si256(s3[h], s1[h]);
            s1[h] = _mm256_xor_si256(s1[h], s2[h]);
            s0[h] = _mm256_xor_si256(s0[h], s3[h]);
            s2[h] = _mm256_xor_si256(s2[h], t);
            s3[h] = _mm256_or_si256(
                _mm256_slli_epi64::<45>(s3[h]),
                _mm256_srli_epi64::<19>(s3[h]),
            );
        }
    }
    for (word, v) in s.iter_mut().zip([s0, s1, s2, s3]) {
        for (half, x) in word.as_chunks_mut::<4>().0.iter_mut().zip(v) {
            store_u64x4(half, x);
        }
    }
}

/// NEON: four 128-bit registers per state word (two lanes each), rotations by a shift
/// and a shift-insert.
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
pub(crate) fn fill_neon<O: Block>(s: &mut State, out: &mut [O]) {
    use crate::simd::aarch64::mem::{load_u64x2, store_bytes16, store_u64x2};
    use core::arch::aarch64::{uint64x2_t, vaddq_u64, veorq_u64, vshlq_n_u64, vsriq_n_u64};
    const Q: usize = 4;
    let load4 = |w: &[u64; LANES]| -> [uint64x2_t; Q] {
        let c = w.as_chunks::<2>().0;
        [
            load_u64x2(&c[0]),
            load_u64x2(&c[1]),
            load_u64x2(&c[2]),
            load_u64x2(&c[3]),
        ]
    };
    let [mut s0, mut s1, mut s2, mut s3] = [load4(&s[0]), load4(&s[1]), load4(&s[2]), load4(&s[3])];
    for chunk in out {
        let quarters = chunk.bytes().as_chunks_mut::<16>().0;
        for (h, quarter) in quarters.iter_mut().enumerate() {
            let x = vaddq_u64(s0[h], s3[h]);
            let x = vsriq_n_u64::<41>(vshlq_n_u64::<23>(x), x);
            // aarch64 Linux is little-endian, as `Block` asks.
            store_bytes16(quarter, vaddq_u64(x, s0[h]));
            let t = vshlq_n_u64::<17>(s1[h]);
            s2[h] = veorq_u64(s2[h], s0[h]);
            s3[h] = veorq_u64(s3[h], s1[h]);
            s1[h] = veorq_u64(s1[h], s2[h]);
            s0[h] = veorq_u64(s0[h], s3[h]);
            s2[h] = veorq_u64(s2[h], t);
            s3[h] = vsriq_n_u64::<19>(vshlq_n_u64::<45>(s3[h]), s3[h]);
        }
    }
    for (word, v) in s.iter_mut().zip([s0, s1, s2, s3]) {
        for (pair, x) in word.as_chunks_mut::<2>().0.iter_mut().zip(v) {
            store_u64x2(pair, x);
        }
    }
}
