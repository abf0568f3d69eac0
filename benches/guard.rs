//! The bench guard: fails unless the optimised propagator, on the path dispatched on
//! this CPU (`Kernel::detected()`), is at least 3x faster than the literal reference
//! propagator, both timed in the same run.
//!
//! A ratio survives a noisy, shared machine where an absolute time does not; each side
//! is timed as the minimum over many short rounds, interleaved, so that a burst of load
//! from other processes hits both. Then, for the record and without a check, every
//! path the CPU has (`Kernel::available()`) is timed the same way, the paths
//! interleaved in each round, so that BENCHMARKS.md can give their ratios from one run.
//! Runs in well under a second once compiled: `cargo bench --bench guard`
//! (`.ci/bench-guard` wraps it).

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use arching::{DefaultRng, Kernel, Lattice, Params, Propagator};
use rand::SeedableRng;

#[path = "../tests/common/reference.rs"]
mod reference;

/// The required speed-up of the optimised propagator over the reference.
const REQUIRED: f64 = 3.0;
const ROUNDS: usize = 300;
/// Rounds of the record of every path.
const PATH_ROUNDS: usize = 100;

fn main() -> ExitCode {
    // `cargo bench` passes `--bench`; nothing else is expected.
    let params = Params::builder()
        .with_half_width(30)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_alpha(0.0)
        .build()
        .expect("valid parameters");
    let mut rng = DefaultRng::seed_from_u64(3);
    let lattices: Vec<Lattice> = (0..8)
        .map(|_| Lattice::uniform(&params, &mut rng).expect("uniform law"))
        .collect();
    let wall = reference::RefWall::Anchoring { alpha: 0.0 };
    let mut propagator = Propagator::new(&params);

    // Agreement first: a fast wrong answer is no speed-up.
    for lat in &lattices {
        let fast = propagator.propagate(lat, 1.0).expect("valid force");
        let slow = reference::propagate(lat, 1.0, 0.5, wall);
        let diff = (fast.free_surface() - slow.free_surface).abs();
        if diff > 1e-12 || fast.transmits() != (slow.free_surface > 0.0) {
            eprintln!("bench guard: optimised and reference disagree by {diff:e}");
            return ExitCode::FAILURE;
        }
    }

    let (fast_calls, slow_calls) = (64, 8);
    let (mut fast_best, mut slow_best) = (f64::INFINITY, f64::INFINITY);
    let start = Instant::now();
    for round in 0..ROUNDS {
        let t = Instant::now();
        for k in 0..fast_calls {
            let lat = &lattices[(round + k) % lattices.len()];
            black_box(
                propagator
                    .propagate(black_box(lat), 1.0)
                    .expect("valid force"),
            );
        }
        fast_best = fast_best.min(t.elapsed().as_secs_f64() / fast_calls as f64);
        let t = Instant::now();
        for k in 0..slow_calls {
            let lat = &lattices[(round + k) % lattices.len()];
            black_box(reference::propagate(black_box(lat), 1.0, 0.5, wall).free_surface);
        }
        slow_best = slow_best.min(t.elapsed().as_secs_f64() / slow_calls as f64);
    }
    let grains = params.grains() as f64;
    let ratio = slow_best / fast_best;
    println!(
        "bench guard (L = 30, b = 1, {} grains, best of {ROUNDS} rounds, {:.2} s): \
         optimised ({}) {:.3} ns/grain, reference {:.3} ns/grain, speed-up {ratio:.1}x \
         (required >= {REQUIRED}x)",
        params.grains(),
        start.elapsed().as_secs_f64(),
        propagator.kernel(),
        fast_best * 1e9 / grains,
        slow_best * 1e9 / grains,
    );
    every_path(&params, &lattices, slow_best);
    if ratio >= REQUIRED {
        ExitCode::SUCCESS
    } else {
        eprintln!("bench guard: FAILED, the optimised propagator is only {ratio:.2}x faster");
        ExitCode::FAILURE
    }
}

/// Prints every available path's best time, the paths interleaved in each round, with
/// its ratio to the reference's best time `reference` (seconds per propagation).
fn every_path(params: &Params, lattices: &[Lattice], reference: f64) {
    let mut paths: Vec<(Kernel, Propagator, f64)> = Kernel::available()
        .map(|kernel| {
            let propagator = Propagator::new(params)
                .with_kernel(kernel)
                .expect("available kernel");
            (kernel, propagator, f64::INFINITY)
        })
        .collect();
    let calls = 16;
    for round in 0..PATH_ROUNDS {
        for (_, propagator, best) in &mut paths {
            let t = Instant::now();
            for k in 0..calls {
                let lat = &lattices[(round + k) % lattices.len()];
                black_box(
                    propagator
                        .propagate(black_box(lat), 1.0)
                        .expect("valid force"),
                );
            }
            *best = best.min(t.elapsed().as_secs_f64() / calls as f64);
        }
    }
    let grains = params.grains() as f64;
    let figures: Vec<String> = paths
        .iter()
        .map(|(kernel, _, best)| {
            format!(
                "{kernel} {:.3} ns/grain ({:.2} us, {:.1}x)",
                best * 1e9 / grains,
                best * 1e6,
                reference / best
            )
        })
        .collect();
    println!(
        "every path (best of {PATH_ROUNDS} interleaved rounds, ratio to the reference): {}",
        figures.join(", ")
    );
}
