//! The 8-lane Xoshiro256++ generator against one Xoshiro256++: `n` outputs written into
//! a buffer, for n = 3,843 (the random numbers of one L = 30, b = 1 configuration) and
//! n = 65,536. Throughput is in 64-bit outputs.
//!
//! Run with `cargo bench -p arching-benches --bench rng`.

use std::hint::black_box;

use arching::rng::Xoshiro256PlusPlusX8;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng(c: &mut Criterion) {
    let mut group = c.benchmark_group("rng");
    for n in [3_843usize, 65_536] {
        let mut buf = vec![0u64; n];
        group.throughput(Throughput::Elements(n as u64));

        let mut one = Xoshiro256PlusPlus::seed_from_u64(1);
        group.bench_function(BenchmarkId::new("xoshiro256pp_next_u64", n), |b| {
            b.iter(|| {
                for x in buf.iter_mut() {
                    *x = one.next_u64();
                }
                black_box(&mut buf);
            });
        });

        let mut x8 = Xoshiro256PlusPlusX8::seed_from_u64(1);
        group.bench_function(BenchmarkId::new("x8_fill_u64", n), |b| {
            b.iter(|| {
                x8.fill_u64(black_box(&mut buf));
            });
        });

        let mut x8 = Xoshiro256PlusPlusX8::seed_from_u64(1);
        group.bench_function(BenchmarkId::new("x8_next_u64", n), |b| {
            b.iter(|| {
                for x in buf.iter_mut() {
                    *x = x8.next_u64();
                }
                black_box(&mut buf);
            });
        });
    }
    group.finish();
}

criterion_group!(benches, rng);
criterion_main!(benches);
