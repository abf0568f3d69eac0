//! Sparse against dense stepping (issue 13): configuration-chain steps (every step
//! tested, the work of an `alpha_c` estimate) at `alpha_c(L)`, `b = 1`, `R_c = 0.5`,
//! `p = 0.01`, in steps per second.
//!
//! - `chain/<mode>/<L>`: both modes at L = 30, 120, 300 and 1000 (ratios of one run);
//! - `scaling/sparse/<L>`: sparse stepping from L = 30 to 3000, for the growth exponent
//!   of the step's cost; the sparse configuration's memory and the loaded share of
//!   fresh configurations are printed for each size.
//!
//! `alpha_c(L)` is the drift zero measured by `examples/large_systems.rs` (RESULTS.md)
//! for L <= 1000, extrapolated above.
//!
//! Run with `cargo bench -p arching-benches --bench sparse`; `cargo bench -p arching-benches --bench sparse -- chain` for the
//! ratios alone.

use std::hint::black_box;

use arching::{
    ConfigurationChain, DefaultRng, Params, Propagator, SparseLattice, Stepping, UniformQ,
};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;

/// `alpha_c(L)` at b = 1, R_c = 0.5, p = 0.01 (RESULTS.md, "The transition in large
/// systems"; 2000 and 3000 extrapolated).
fn alpha_c(l: usize) -> f64 {
    const TABLE: [(usize, f64); 8] = [
        (30, 0.832),
        (60, 0.8625),
        (120, 0.884),
        (250, 0.8997),
        (300, 0.903),
        (500, 0.912),
        (1000, 0.923),
        (2000, 0.932),
    ];
    TABLE
        .iter()
        .find(|&&(size, _)| l <= size)
        .map_or(0.936, |&(_, a)| a)
}

fn params(l: usize) -> Params {
    Params::builder()
        .with_half_width(l)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_alpha(alpha_c(l))
        .with_noise(0.01)
        .build()
        .expect("valid parameters")
}

/// A chain of `stepping` at size `l`, past its burn-in.
fn chain(l: usize, stepping: Stepping) -> ConfigurationChain {
    let mut chain = ConfigurationChain::new(params(l), 11)
        .expect("valid chain")
        .with_stepping(stepping)
        .expect("uniform law");
    let burn_in = (600_000 / l).clamp(100, 20_000);
    for _ in 0..burn_in {
        chain.step().expect("step");
    }
    chain
}

/// Steps per timed iteration: about the same time per iteration at every size.
fn steps(l: usize) -> u64 {
    (30_000 / l as u64).clamp(1, 1000)
}

/// Times `steps(l)` chain steps of `stepping` at size `l`. The chain is built (and
/// `describe` runs) only when the benchmark runs, not when a filter skips it: the
/// burn-ins of large sizes take seconds.
fn run(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    l: usize,
    stepping: Stepping,
    describe_it: bool,
) {
    let mut state: Option<ConfigurationChain> = None;
    let n = steps(l);
    group.throughput(Throughput::Elements(n));
    group.bench_function(BenchmarkId::new(name, l), |b| {
        let chain = state.get_or_insert_with(|| {
            let chain = chain(l, stepping);
            if describe_it {
                describe(l, &chain);
            }
            chain
        });
        b.iter(|| {
            for _ in 0..n {
                black_box(chain.step().expect("step"));
            }
        });
    });
}

fn both(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain");
    group.sample_size(10);
    for l in [30, 120, 300, 1000] {
        run(&mut group, "dense", l, Stepping::Dense, false);
        run(&mut group, "sparse", l, Stepping::Sparse, false);
    }
    group.finish();
}

/// The share of grains that carry load in fresh configurations, and the memory of the
/// sparse configuration `chain` after its burn-in.
fn describe(l: usize, chain: &ConfigurationChain) {
    let p = params(l);
    let mut rng = DefaultRng::seed_from_u64(3);
    let mut prop = Propagator::new(&p);
    let (mut loaded, samples) = (0usize, 4);
    for _ in 0..samples {
        let mut s = SparseLattice::unknown(&p, UniformQ).expect("geometry");
        let field = prop.field((&mut s, &mut rng), 1.0).expect("field");
        loaded += (0..=p.height())
            .map(|n| field.row(n).filter(|&w| w > 0.0).count())
            .sum::<usize>();
    }
    let grains = (2 * l + 1) * (p.height() + 1);
    let memory = chain
        .sparse_lattice()
        .map_or(0, SparseLattice::memory_bytes);
    eprintln!(
        "L = {l}: {grains} grains, loaded {:.4}, sparse configuration {:.1} MB ({:.2} bytes per number)",
        loaded as f64 / (samples * grains) as f64,
        memory as f64 / 1e6,
        memory as f64 / ((2 * l + 3) * (p.height() + 1)) as f64
    );
}

fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling");
    group.sample_size(10);
    for l in [30, 60, 120, 250, 500, 1000, 2000, 3000] {
        run(&mut group, "sparse", l, Stepping::Sparse, true);
    }
    group.finish();
}

criterion_group!(benches, both, scaling);
criterion_main!(benches);
