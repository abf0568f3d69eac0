//! The early-exit path `Propagator::transmits` on jammed (alpha = 0.95, most load goes
//! into the walls low down) and sliding (alpha = 0.5) fresh configurations at L = 30,
//! b = 1, R_c = 0.5, against the reference propagator (which has no early exit), and
//! the lazy path `transmits((&mut lattice, &mut rng))` on a freshly (lazily) redrawn lattice, which pays
//! for drawing exactly the rows the load reaches.
//!
//! Run with `cargo bench -p arching-benches --bench transmits`.

use std::hint::black_box;

use arching::{DefaultRng, Lattice, Params, Propagator};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;

#[path = "../tests/common/reference.rs"]
mod reference;

const POOL: usize = 8;

fn transmits(c: &mut Criterion) {
    let mut group = c.benchmark_group("transmits");
    for (regime, alpha) in [("jammed", 0.95), ("sliding", 0.5)] {
        let params = Params::builder()
            .with_half_width(30)
            .with_aspect_ratio(1.0)
            .with_threshold(0.5)
            .with_alpha(alpha)
            .build()
            .expect("valid parameters");
        group.throughput(Throughput::Elements(params.grains() as u64));
        let mut rng = DefaultRng::seed_from_u64(5);
        let lattices: Vec<Lattice> = (0..POOL)
            .map(|_| Lattice::uniform(&params, &mut rng).expect("uniform law"))
            .collect();
        let mut propagator = Propagator::new(&params);
        let mut k = 0;
        group.bench_function(BenchmarkId::new("optimised", regime), |b| {
            b.iter(|| {
                k = (k + 1) % POOL;
                propagator
                    .transmits(black_box(&lattices[k]))
                    .expect("valid rule")
            });
        });
        let wall = reference::RefWall::Anchoring { alpha };
        group.bench_function(BenchmarkId::new("reference", regime), |b| {
            b.iter(|| {
                k = (k + 1) % POOL;
                reference::propagate(black_box(&lattices[k]), 1.0, 0.5, wall).free_surface > 0.0
            });
        });
        let mut lattice = lattices[0].clone();
        group.bench_function(BenchmarkId::new("lazy_redraw_and_transmits", regime), |b| {
            b.iter(|| {
                lattice.redraw_all_lazy();
                propagator
                    .transmits((black_box(&mut lattice), &mut rng))
                    .expect("valid rule")
            });
        });
        let mut lattice = lattices[0].clone();
        group.bench_function(
            BenchmarkId::new("eager_redraw_and_transmits", regime),
            |b| {
                b.iter(|| {
                    lattice.redraw_all(&mut rng).expect("uniform law");
                    propagator
                        .transmits(black_box(&lattice))
                        .expect("valid rule")
                });
            },
        );
    }
    group.finish();
}

criterion_group!(benches, transmits);
criterion_main!(benches);
