//! The bench guard: the hot paths users rely on, each timed as a ratio to a reference
//! measured in the same run, and checked against the figure BENCHMARKS.md records for
//! it on the processor it runs on ("The bench guard"). A guard fails when its ratio
//! falls more than 20% below the recorded figure: a real regression, not noise.
//!
//! | guard | what is timed | against |
//! |---|---|---|
//! | `propagate` | one propagation, L = 30, b = 1, on the dispatched path | the literal reference propagator |
//! | `chain` | one `ConfigurationChain` step at the paper's point (L = 30, alpha = 0.832) | the same dynamics on the reference propagator |
//! | `sparse` | one sparse step at L = 300, alpha = 0.909 | one dense step of the same parameters |
//! | `beta` | one step with q ~ Beta(2, 3) at L = 160, alpha = 0.86 | one step with the uniform law |
//!
//! A ratio survives a noisy, shared machine where an absolute time does not: the two
//! sides are timed alternately in short rounds, so that a burst of load from other
//! processes hits both, and the guard takes the median of the rounds' ratios. The
//! benches are compiled as a crate that depends on `arching`, like a user's, so the
//! generic hot loop is timed as users compile it. Then, for the record and without a
//! check, every path the CPU has (`Kernel::available()`) is timed on propagation.
//!
//! Run with `cargo bench -p arching-benches --bench guard` (`.ci/bench-guard` wraps
//! it); about half a minute once built. `cargo bench -p arching-benches --bench guard --
//! chain` runs the guards whose name contains `chain`.

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use arching::{
    AnchoringWall, ConfigurationChain, DefaultRng, Kernel, Lattice, Params, Phase, Propagator,
    Stepping,
};
use rand::SeedableRng;

#[path = "../tests/common/reference.rs"]
mod reference;

/// A guard fails below this share of its recorded figure.
const TOLERANCE: f64 = 0.8;

/// Measurements of a guard when the first is below its floor: it is measured again, and
/// the median of the measurements decides. On this shared host a neighbour's load
/// moves a ratio for seconds at a time (one binary's chain ratio spread from 8.9 to
/// 11.6 over four runs in a row, the low one in a CI run); a real regression is below
/// the floor most of the time, so the median of three fails it where the best of three
/// would let one lucky measurement pass it (a kernel made 1.3x slower gave the
/// `propagate` guard 9.9x, 10.3x, 11.1x and 10.6x, against 13.5x to 14.0x for the same
/// code without the slowdown).
const ATTEMPTS: usize = 3;

/// The pause before each further measurement. On the Ice Lake host the AVX-512 copy
/// has slow spells of a few seconds (4.4x slower, against 1.6x for the scalar
/// reference, in three of eighteen runs), which a guard measuring for a fraction of a
/// second can fall into whole; measurements a few seconds apart do not all fall into
/// one, and a real regression is below the floor in every one.
const PAUSE: std::time::Duration = std::time::Duration::from_secs(3);

/// The figures recorded in BENCHMARKS.md ("The bench guard"), each "how many times
/// faster than its reference", for the processors the project has been measured on. A
/// ratio is a property of the processor as much as of the code (the AVX-512 copy is
/// 12.5x the scalar reference on one machine and 20x on another), so a figure set on
/// one would let a real regression pass on the other: the guard uses the figures of
/// the processor it runs on, and the lowest figure of each guard on any other.
mod recorded {
    /// A processor as `/proc/cpuinfo` names it: `vendor_id`, `cpu family` and `model`
    /// (`None`: any model of the family).
    type Cpu = (&'static str, u32, Option<u32>);

    /// One processor's figures: propagate, chain, sparse, Beta.
    #[derive(Clone, Copy)]
    pub struct Figures {
        /// Which processor (as BENCHMARKS.md names it).
        pub name: &'static str,
        /// Optimised propagation over the reference propagator (best rounds).
        pub propagate: f64,
        /// The chain step over the reference chain step.
        pub chain: f64,
        /// The sparse step over the dense step at L = 300.
        pub sparse: f64,
        /// The Beta(2, 3) step over the uniform step at L = 160 (below 1: Beta is
        /// slower).
        pub beta: f64,
    }

    /// The machines measured.
    const MACHINES: [(Cpu, Figures); 2] = [
        // 2-vCPU AMD EPYC (Zen 5 class), 2026-12-24 (second stop), after row 0 of the
        // pass lost its scalar loops: about the lowest of six runs (chain 14.62x to
        // 14.90x, Beta 0.475x to 0.513x). Sparse since the count of loaded grains has
        // a copy per instruction set: 0.919x to 0.963x in six runs (0.852x to 0.888x
        // before). Propagate since
        // the guard times fresh configurations each round: 32.49x to 32.88x in six
        // runs (13.59x to 13.74x on eight configurations the branch predictor had
        // learnt).
        (
            ("AuthenticAMD", 26, None),
            Figures {
                name: "AMD EPYC (Zen 5 class)",
                propagate: 32.5,
                chain: 14.5,
                sparse: 0.92,
                beta: 0.475,
            },
        ),
        // 2-vCPU Intel Xeon (Ice Lake-SP, 2.6 GHz), 2026-12-22: the medians of eight
        // runs, one of them the clean-clone CI run (propagate 18.8x to 22.4x, chain
        // 13.0x to 13.9x, sparse 1.05x to 1.32x, Beta 0.491x to 0.545x). A kernel made
        // 1.5x slower failed here every time, one 1.13x to 1.28x slower 2 times in 12
        // (BENCHMARKS.md "The bench guard"). The sparse figure, 1.18x then, is 0.8x
        // since the AVX-512 row kernel's plain chunks made the dense step faster: the
        // Zen 5 ratio scaled by what that change did to it there (1.28x to 0.89x), not
        // measured on this processor. Its propagate figure was measured on eight
        // configurations timed again and again. On fresh ones the reference has nothing
        // for the branch predictor to learn, so it is as fast or slower, and the ratio
        // there is expected as high or higher: 20.5x is now a looser floor (not
        // re-measured, the host was not available).
        (
            ("GenuineIntel", 6, Some(106)),
            Figures {
                name: "Intel Xeon (Ice Lake-SP)",
                propagate: 20.5,
                chain: 13.5,
                sparse: 0.8,
                beta: 0.50,
            },
        ),
    ];

    /// The figures for processor `cpu` (as [`this_cpu`] reads it), or, for one not
    /// measured or not read, the lowest figure of each guard over the machines measured.
    pub fn for_cpu(cpu: Option<&(String, u32, u32)>) -> Figures {
        if let Some((vendor, family, model)) = cpu
            && let Some((_, figures)) = MACHINES
                .iter()
                .find(|((v, f, m), _)| v == vendor && f == family && m.is_none_or(|m| m == *model))
        {
            return *figures;
        }
        let low = |f: fn(&Figures) -> f64| {
            MACHINES
                .iter()
                .map(|(_, m)| f(m))
                .fold(f64::INFINITY, f64::min)
        };
        Figures {
            name: "a processor not measured (the lowest figures)",
            propagate: low(|m| m.propagate),
            chain: low(|m| m.chain),
            sparse: low(|m| m.sparse),
            beta: low(|m| m.beta),
        }
    }

    /// `vendor_id`, `cpu family` and `model` of the first processor in
    /// `/proc/cpuinfo`, where there is one.
    pub fn this_cpu() -> Option<(String, u32, u32)> {
        let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
        let field = |key: &str| {
            info.lines()
                .filter_map(|l| l.split_once(':'))
                .find(|(k, _)| k.trim() == key)
                .map(|(_, v)| v.trim().to_owned())
        };
        Some((
            field("vendor_id")?,
            field("cpu family")?.parse().ok()?,
            field("model")?.parse().ok()?,
        ))
    }
}

/// A guard: its name, the recorded ratio, and the function measuring it now.
type Guard = (&'static str, f64, fn() -> f64);

fn main() -> ExitCode {
    // `cargo bench` passes `--bench`; a further argument filters the guards by name.
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    let cpu = recorded::this_cpu();
    let figures = recorded::for_cpu(cpu.as_ref());
    // The processor as the table of figures keys it, so that a new machine's line can
    // be added.
    let cpu = cpu.map_or_else(
        || "not read".to_owned(),
        |(vendor, family, model)| format!("{vendor}, family {family}, model {model}"),
    );
    println!(
        "bench guard: the figures of {} (this processor: {cpu})",
        figures.name
    );
    let guards: [Guard; 4] = [
        ("propagate", figures.propagate, propagate_guard),
        ("chain", figures.chain, chain_guard),
        ("sparse", figures.sparse, sparse_guard),
        ("beta", figures.beta, beta_guard),
    ];
    let start = Instant::now();
    let mut failed = Vec::new();
    for (name, figure, guard) in guards {
        if filter.as_deref().is_some_and(|f| !name.contains(f)) {
            continue;
        }
        let t = Instant::now();
        let floor = TOLERANCE * figure;
        let mut ratio = guard();
        let mut attempts = 1;
        if ratio < floor {
            // Measured again: the median of all the measurements decides.
            let mut all = vec![ratio];
            all.extend((1..ATTEMPTS).map(|_| {
                std::thread::sleep(PAUSE);
                guard()
            }));
            all.sort_by(f64::total_cmp);
            (ratio, attempts) = (all[ATTEMPTS / 2], ATTEMPTS);
        }
        let verdict = if ratio >= floor { "ok" } else { "FAILED" };
        println!(
            "guard {name}: {ratio:.3}x (recorded {figure}x, fails below {floor:.3}x) {verdict} \
             [{:.1} s, {attempts} measurement{}]",
            t.elapsed().as_secs_f64(),
            if attempts == 1 { "" } else { "s" }
        );
        if ratio < floor {
            failed.push(name);
        }
    }
    if filter.as_deref().is_none_or(|f| "paths".contains(f)) {
        every_path();
    }
    println!("bench guard: {:.1} s in all", start.elapsed().as_secs_f64());
    if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        eprintln!("bench guard: FAILED: {}", failed.join(", "));
        ExitCode::FAILURE
    }
}

/// The median of the per-round ratios `reference time / timed time`, over `rounds`
/// rounds that run `reference` then `timed` (each returns the seconds of one unit of
/// work of its side).
fn median_ratio(
    rounds: usize,
    mut reference: impl FnMut() -> f64,
    mut timed: impl FnMut() -> f64,
) -> f64 {
    let mut ratios: Vec<f64> = (0..rounds)
        .map(|round| {
            // Alternate which side goes first, so that neither always runs warm.
            if round % 2 == 0 {
                let r = reference();
                r / timed()
            } else {
                let t = timed();
                reference() / t
            }
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    ratios[rounds / 2]
}

/// The ratio of the two sides' best rounds, `min reference / min timed`, over `rounds`
/// rounds that run `reference` then `timed` (alternating which goes first) on the
/// configurations of `fresh`, redrawn before each round. Propagating eight fresh
/// configurations is nearly the same work every round, and the best round is the one
/// the host's load touched least, on each side: the ratio of the minima spreads far less
/// than the median of the rounds' ratios, where the optimised path suffers more from a
/// neighbour's load than the scalar reference does.
///
/// Fresh configurations, because the literal reference branches on every grain's loads:
/// on the same eight configurations, round after round, a processor's branch predictor
/// learns their branches, and the reference ran 2.4x faster than on fresh ones on the
/// AMD EPYC (Zen 5 class) host (11.2 against 27.4 us a propagation), which made it a
/// yardstick whose length depends on what the predictor remembered. The optimised
/// paths have no such branches (0.81 against 0.82 us).
fn best_ratio(
    rounds: usize,
    fresh: &mut Fresh,
    mut reference: impl FnMut(&[Lattice]) -> f64,
    mut timed: impl FnMut(&[Lattice]) -> f64,
) -> f64 {
    let (mut best_reference, mut best_timed) = (f64::INFINITY, f64::INFINITY);
    for round in 0..rounds {
        let lattices = fresh.redraw();
        let (r, t) = if round % 2 == 0 {
            let r = reference(lattices);
            (r, timed(lattices))
        } else {
            let t = timed(lattices);
            (reference(lattices), t)
        };
        best_reference = best_reference.min(r);
        best_timed = best_timed.min(t);
    }
    best_reference / best_timed
}

/// Eight configurations of the propagation guards (L = 30, b = 1, `alpha = 0`: every
/// row carries load), redrawn whole between rounds.
struct Fresh {
    rng: DefaultRng,
    lattices: Vec<Lattice>,
}

impl Fresh {
    fn new(params: &Params) -> Self {
        let mut rng = DefaultRng::seed_from_u64(3);
        let lattices = (0..8)
            .map(|_| Lattice::uniform(params, &mut rng).expect("uniform law"))
            .collect();
        Self { rng, lattices }
    }

    /// Every number of every configuration redrawn (the work of a slip, not timed).
    fn redraw(&mut self) -> &[Lattice] {
        for lattice in &mut self.lattices {
            lattice.redraw_all(&mut self.rng).expect("uniform law");
        }
        &self.lattices
    }
}

/// Seconds per call of `f`, over `calls` calls.
fn per_call(calls: usize, mut f: impl FnMut(usize)) -> f64 {
    let t = Instant::now();
    for k in 0..calls {
        f(k);
    }
    t.elapsed().as_secs_f64() / calls as f64
}

fn paper(alpha: f64, half_width: usize) -> Params {
    Params::builder()
        .with_half_width(half_width)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_alpha(alpha)
        .with_noise(0.01)
        .build()
        .expect("valid parameters")
}

/// Optimised propagation (dispatched path) over the reference propagator, L = 30: the
/// ratio of the best of 401 short rounds of each ([`best_ratio`]).
fn propagate_guard() -> f64 {
    let params = paper(0.0, 30);
    let mut fresh = Fresh::new(&params);
    let wall = reference::RefWall::Anchoring { alpha: 0.0 };
    let mut propagator = Propagator::new(&params);
    // Agreement first: a fast wrong answer is no speed-up.
    for lat in fresh.redraw() {
        let fast = propagator.propagate(lat, 1.0).expect("valid force");
        let slow = reference::propagate(lat, 1.0, 0.5, wall);
        let diff = (fast.free_surface() - slow.free_surface).abs();
        assert!(
            diff <= 1e-12 && fast.transmits() == (slow.free_surface > 0.0),
            "optimised and reference disagree by {diff:e}"
        );
    }
    // Short rounds (8 and 16 propagations, a few hundred microseconds): the best of
    // many catches the moments the host leaves both sides alone.
    best_ratio(
        401,
        &mut fresh,
        |lattices| {
            per_call(8, |k| {
                black_box(
                    reference::propagate(black_box(&lattices[k % lattices.len()]), 1.0, 0.5, wall)
                        .free_surface,
                );
            })
        },
        |lattices| {
            per_call(16, |k| {
                black_box(
                    propagator
                        .propagate(black_box(&lattices[k % lattices.len()]), 1.0)
                        .expect("valid force"),
                );
            })
        },
    )
}

/// The unreflected chain of docs/MODEL.md section 4 on the reference propagator: the
/// baseline of the chain guard (the same rules, the same generator, the same redraws).
struct ReferenceChain {
    params: Params,
    lattice: Lattice,
    rng: DefaultRng,
}

impl ReferenceChain {
    fn step(&mut self) -> Phase {
        let wall = reference::RefWall::Anchoring {
            alpha: self.params.alpha(),
        };
        let f = reference::propagate(&self.lattice, 1.0, self.params.threshold(), wall);
        if f.free_surface > 0.0 {
            self.lattice.redraw_all(&mut self.rng).expect("uniform law");
            Phase::Slip
        } else {
            self.lattice
                .redraw_fraction(self.params.noise(), &mut self.rng)
                .expect("valid p");
            Phase::Stick
        }
    }
}

/// The default chain step at the paper's point over the reference chain step.
fn chain_guard() -> f64 {
    let params = paper(0.832, 30);
    let mut chain = ConfigurationChain::new(params, 1).expect("valid");
    let mut rng = DefaultRng::seed_from_u64(1);
    let mut slow = ReferenceChain {
        params,
        lattice: Lattice::uniform(&params, &mut rng).expect("uniform law"),
        rng,
    };
    for _ in 0..20_000 {
        chain.step().expect("valid");
    }
    for _ in 0..500 {
        slow.step();
    }
    median_ratio(
        21,
        || {
            per_call(400, |_| {
                black_box(slow.step());
            })
        },
        || {
            per_call(8000, |_| {
                black_box(chain.step().expect("valid"));
            })
        },
    )
}

/// The sparse step over the dense step at L = 300 (near alpha_c).
fn sparse_guard() -> f64 {
    let params = paper(0.909, 300);
    let chain = |stepping| {
        let mut c = ConfigurationChain::new(params, 2)
            .expect("valid")
            .with_stepping(stepping)
            .expect("valid");
        for _ in 0..300 {
            c.step().expect("valid");
        }
        c
    };
    let (mut dense, mut sparse) = (chain(Stepping::Dense), chain(Stepping::Sparse));
    median_ratio(
        15,
        || {
            per_call(200, |_| {
                black_box(dense.step().expect("valid"));
            })
        },
        || {
            per_call(200, |_| {
                black_box(sparse.step().expect("valid"));
            })
        },
    )
}

/// The Beta(2, 3) step over the uniform step at L = 160, both with the default stepping.
fn beta_guard() -> f64 {
    let params = paper(0.86, 160);
    let mut uniform = ConfigurationChain::new(params, 4).expect("valid");
    let law = arching::BetaQ::new(2.0, 3.0).expect("valid law");
    let mut beta =
        ConfigurationChain::with_rules(params, law, AnchoringWall, DefaultRng::seed_from_u64(4))
            .expect("valid");
    for _ in 0..500 {
        uniform.step().expect("valid");
        beta.step().expect("valid");
    }
    median_ratio(
        15,
        || {
            per_call(400, |_| {
                black_box(uniform.step().expect("valid"));
            })
        },
        || {
            per_call(400, |_| {
                black_box(beta.step().expect("valid"));
            })
        },
    )
}

/// Prints every available path's propagation time (the paths interleaved in each round,
/// best of the rounds) with its ratio to the reference propagator, for BENCHMARKS.md.
fn every_path() {
    let params = paper(0.0, 30);
    // Fresh configurations every round, as for the guard ([`best_ratio`]).
    let mut fresh = Fresh::new(&params);
    let wall = reference::RefWall::Anchoring { alpha: 0.0 };
    let mut reference_best = f64::INFINITY;
    let mut paths: Vec<(Kernel, Propagator, f64)> = Kernel::available()
        .map(|kernel| {
            let propagator = Propagator::new(&params)
                .with_kernel(kernel)
                .expect("available kernel");
            (kernel, propagator, f64::INFINITY)
        })
        .collect();
    for _ in 0..60 {
        let lattices = fresh.redraw();
        reference_best = reference_best.min(per_call(8, |k| {
            black_box(
                reference::propagate(black_box(&lattices[k % lattices.len()]), 1.0, 0.5, wall)
                    .free_surface,
            );
        }));
        for (_, propagator, best) in &mut paths {
            *best = best.min(per_call(16, |k| {
                black_box(
                    propagator
                        .propagate(black_box(&lattices[k % lattices.len()]), 1.0)
                        .expect("valid force"),
                );
            }));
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
                reference_best / best
            )
        })
        .collect();
    println!(
        "every path, propagation at L = 30 (best of 60 interleaved rounds; reference {:.3} \
         ns/grain): {}",
        reference_best * 1e9 / grains,
        figures.join(", ")
    );
}
