//! Full propagation of fresh configurations, optimised against the literal reference.
//!
//! `alpha = 0` (no wall grain is ever anchored) so that the load reaches the top row of
//! every configuration and every grain is visited: the throughput in elements is then
//! grains per second, and ns/grain is read off directly. The reference propagator of
//! the tests runs in the same group, so the speed-up is a ratio of one run.
//! `optimised` is the path dispatched on this CPU (`Kernel::detected()`); each path the
//! CPU has is also timed on its own (`scalar`, `avx2`, `avx512`, `neon`).
//!
//! Run with `cargo bench -p arching-benches --bench propagate`.

use std::hint::black_box;

use arching::{DefaultRng, Kernel, Lattice, Params, Propagator};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;

#[path = "../tests/common/reference.rs"]
mod reference;

/// Configurations per size: propagation cycles through them so that every call sees a
/// configuration it did not see just before (no branch-predictor replay).
const POOL: usize = 8;

fn pool(params: &Params, seed: u64) -> Vec<Lattice> {
    let mut rng = DefaultRng::seed_from_u64(seed);
    (0..POOL)
        .map(|_| Lattice::uniform(params, &mut rng).expect("uniform law"))
        .collect()
}

fn propagate(c: &mut Criterion) {
    let mut group = c.benchmark_group("propagate");
    for l in [10usize, 30, 100, 300] {
        let params = Params::builder()
            .with_half_width(l)
            .with_aspect_ratio(1.0)
            .with_threshold(0.5)
            .with_alpha(0.0)
            .build()
            .expect("valid parameters");
        let lattices = pool(&params, 17 + l as u64);
        group.throughput(Throughput::Elements(params.grains() as u64));
        let mut propagator = Propagator::new(&params);
        let mut k = 0usize;
        group.bench_with_input(BenchmarkId::new("optimised", l), &l, |b, _| {
            b.iter(|| {
                k = (k + 1) % POOL;
                propagator
                    .propagate(black_box(&lattices[k]), black_box(1.0))
                    .expect("valid force")
            });
        });
        for kernel in Kernel::available() {
            let mut propagator = Propagator::new(&params)
                .with_kernel(kernel)
                .expect("available kernel");
            group.bench_with_input(BenchmarkId::new(kernel.name(), l), &l, |b, _| {
                b.iter(|| {
                    k = (k + 1) % POOL;
                    propagator
                        .propagate(black_box(&lattices[k]), black_box(1.0))
                        .expect("valid force")
                });
            });
        }
        if l <= 100 {
            let wall = reference::RefWall::Anchoring { alpha: 0.0 };
            group.bench_with_input(BenchmarkId::new("reference", l), &l, |b, _| {
                b.iter(|| {
                    k = (k + 1) % POOL;
                    reference::propagate(black_box(&lattices[k]), black_box(1.0), 0.5, wall)
                        .free_surface
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, propagate);
criterion_main!(benches);
