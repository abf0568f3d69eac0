//! Redrawing the configuration at L = 30, b = 1 (3,843 numbers): the full redraw of a
//! slip (eager, and the O(1) lazy mark), and the fraction-p redraw of a stick by
//! geometric skipping (p = 0.01 and 0.1). Throughput is in random numbers of the lattice.
//!
//! Run with `cargo bench -p arching-benches --bench redraw`.

use std::hint::black_box;

use arching::{DefaultRng, Lattice, Params};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;

fn redraw(c: &mut Criterion) {
    let mut group = c.benchmark_group("redraw");
    for l in [30usize, 100] {
        let params = Params::builder()
            .with_half_width(l)
            .with_aspect_ratio(1.0)
            .build()
            .expect("valid parameters");
        let mut rng = DefaultRng::seed_from_u64(1);
        let mut lattice = Lattice::uniform(&params, &mut rng).expect("uniform law");
        group.throughput(Throughput::Elements(params.random_numbers() as u64));
        group.bench_function(BenchmarkId::new("all_eager", l), |b| {
            b.iter(|| {
                lattice
                    .redraw_all(black_box(&mut rng))
                    .expect("uniform law")
            });
        });
        group.bench_function(BenchmarkId::new("all_lazy_mark", l), |b| {
            b.iter(|| black_box(&mut lattice).redraw_all_lazy());
        });
        lattice.redraw_all(&mut rng).expect("uniform law");
        for p in [0.01, 0.1] {
            group.bench_function(BenchmarkId::new(format!("fraction_{p}"), l), |b| {
                b.iter(|| {
                    lattice
                        .redraw_fraction(black_box(p), &mut rng)
                        .expect("valid p")
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, redraw);
criterion_main!(benches);
