//! `StickSlipProcess` steps at the paper's critical point (L = 30, b = 1, R_c = 0.5,
//! p = 0.01, alpha = 0.838), in steps per second: lazy drawing, eager drawing (the
//! default), and the same dynamics driven by the literal reference propagator of the
//! tests (eager drawing), so the speed-up is a ratio of one run. `lazy` and `eager` run
//! on the path dispatched on this CPU; `eager-<kernel>` on each path the CPU has.
//!
//! Run with `cargo bench -p arching-benches --bench step`.

use std::hint::black_box;

use arching::{DefaultRng, Drawing, Kernel, Lattice, Params, StickSlipProcess};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;

#[path = "../tests/common/reference.rs"]
mod reference;

/// Steps per timed iteration.
const STEPS: u64 = 1000;
/// Steps run before timing, so that the state is typical of a long run.
const BURN_IN: u64 = 20_000;

fn critical() -> Params {
    Params::builder()
        .with_half_width(30)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_alpha(0.838)
        .with_noise(0.01)
        .build()
        .expect("valid parameters")
}

/// docs/MODEL.md section 4 driven by the reference propagator: the baseline of the speed-up.
struct ReferenceProcess {
    params: Params,
    lattice: Lattice,
    rng: DefaultRng,
    k: u64,
}

impl ReferenceProcess {
    fn step(&mut self) -> bool {
        let wall = reference::RefWall::Anchoring {
            alpha: self.params.alpha(),
        };
        let slips = self.k > 0
            && reference::propagate(&self.lattice, 1.0, self.params.threshold(), wall).free_surface
                > 0.0;
        if slips {
            self.lattice.redraw_all(&mut self.rng).expect("uniform law");
            self.k -= 1;
        } else {
            self.lattice
                .redraw_fraction(self.params.noise(), &mut self.rng)
                .expect("valid p");
            self.k += 1;
        }
        slips
    }
}

fn step(c: &mut Criterion) {
    let params = critical();
    let mut group = c.benchmark_group("step");
    group.throughput(Throughput::Elements(STEPS));
    for (name, drawing) in [("lazy", Drawing::Lazy), ("eager", Drawing::Eager)] {
        let mut process = StickSlipProcess::new(params, 7)
            .expect("valid process")
            .with_drawing(drawing);
        process.run_steps(BURN_IN, &mut ()).expect("steps");
        group.bench_function(BenchmarkId::new(name, 30), |b| {
            b.iter(|| {
                for _ in 0..STEPS {
                    black_box(process.step().expect("step"));
                }
            });
        });
    }
    for kernel in Kernel::available() {
        let mut process = StickSlipProcess::new(params, 7)
            .and_then(|p| p.with_kernel(kernel))
            .expect("valid process");
        process.run_steps(BURN_IN, &mut ()).expect("steps");
        let name = format!("eager-{kernel}");
        group.bench_function(BenchmarkId::new(name, 30), |b| {
            b.iter(|| {
                for _ in 0..STEPS {
                    black_box(process.step().expect("step"));
                }
            });
        });
    }
    let mut rng = DefaultRng::seed_from_u64(7);
    let lattice = Lattice::uniform(&params, &mut rng).expect("uniform law");
    let mut reference = ReferenceProcess {
        params,
        lattice,
        rng,
        k: 0,
    };
    for _ in 0..BURN_IN / 10 {
        reference.step();
    }
    group.bench_function(BenchmarkId::new("reference", 30), |b| {
        b.iter(|| {
            for _ in 0..STEPS {
                black_box(reference.step());
            }
        });
    });
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
