//! # arching
//!
//! The stick-slip **Scalar Arching Model** of granular media (P. Claudin and
//! J.-P. Bouchaud, *Stick-slip transition in the Scalar Arching Model*, 1998).
//!
//! Grains of a 2D silo pass the piston's upward force to their two upper neighbours
//! with random weights `q` and `1 - q`; a strongly sheared grain sends everything
//! straight on (the arching rule, threshold `R_c`); wall grains are anchored at random
//! with probability `alpha`. When no load reaches the free surface the column
//! *sticks* and the force grows by `dF`; when some does, it *slips*, the force drops
//! by `dF` and the packing is redrawn. Depending on `alpha` and the noise `p` the
//! column jams or slides, with a critical point between.
//!
//! The data flow one way:
//! [`Params`] -> [`Lattice`] -> [`Propagator`] -> [`StickSlipProcess`] ->
//! [`Observer`]s ([`Observables`]).
//!
//! # Quick start
//!
//! ```
//! use arching::{Observables, Params, StickSlipProcess};
//!
//! // The paper's figure 2 parameters, on the sliding side of the transition.
//! let params = Params::builder()
//!     .with_half_width(30) // L: columns -30..=30
//!     .with_aspect_ratio(1.0) // b: H = 60
//!     .with_threshold(0.5) // R_c
//!     .with_alpha(0.83)
//!     .with_noise(0.01) // p
//!     .build()?;
//! let mut process = StickSlipProcess::new(params, 2026)?; // seeded, reproducible
//! let mut obs = Observables::new();
//! process.run_until_time(20_000, &mut obs)?;
//! println!(
//!     "F = {}, {} returns to zero, <tau> = {:.1}, p_s = {:.3}",
//!     process.force(),
//!     obs.returns.count(),
//!     obs.returns.mean(),
//!     obs.transitions.p_s(),
//! );
//! assert!(obs.returns.count() > 0);
//! # Ok::<(), arching::Error>(())
//! ```
//!
//! # Conventions
//!
//! The specification, with every convention pinned down, the observables and
//! estimators, and the exact results the tests check, is [docs/MODEL.md](model) (it
//! ships with the crate as the [`model`] page). Every rule is also stated in
//! the docs of the type that implements it: the geometry and the configuration in
//! [`Lattice`], the propagation rules in [`Propagator`], the wall rules in [`wall`],
//! the dynamics in [`StickSlipProcess`], the observables in [`observables`].
//!
//! For the critical point of your own parameters in one call, see
//! [`analysis::alpha_c()`]; to save and resume long runs, the `checkpoint` module
//! (feature `serde`).
//!
//! Large lattices step sparsely ([`Stepping::Sparse`], the default from `L = 150`): a
//! number is drawn only when propagation reads it ([`SparseLattice`], whose docs hold
//! the exactness argument), so a step costs what the grains carrying load cost, not
//! what the whole lattice holds.
//!
//! Randomness always comes in explicitly: a `u64` seed for the default generator
//! [`DefaultRng`] (Xoshiro256++, a stable stream), or any [`rand::Rng`].
//!
//! The same seed gives the same numbers on every CPU: the hot loops have copies for
//! AVX2, AVX-512 and NEON, chosen once per process ([`Kernel::detected`]), and every
//! copy gives the bits of the plain-Rust one ([`Propagator::with_kernel`] picks a path).

// `deny`, not `forbid`: the one audited exception is `simd`, the CPU detection, the
// calls of the copies compiled for an instruction set, and vector loads and stores of
// fixed-size arrays.
#![deny(unsafe_code)]
#![deny(missing_docs)]
#![deny(missing_debug_implementations)]

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

#[macro_use]
mod macros;

pub mod analysis;
#[cfg(feature = "serde")]
pub mod checkpoint;
/// docs/MODEL.md: the model's specification.
pub mod model {
    #![doc = include_str!("../docs/MODEL.md")]
}
pub mod coefficients;
pub mod error;
pub mod events;
mod geometry;
pub mod lattice;
pub mod noise;
pub mod observables;
pub mod params;
pub mod precursors;
pub mod process;
pub mod propagator;
pub mod rng;
#[cfg(feature = "serde")]
pub mod serde_f64;
pub mod simd;
pub mod stats;
pub mod wall;

/// The `rand` this crate is built against (0.10): use it for generators and seeds, so
/// that your `Rng` and `SeedableRng` are the ones `arching` accepts.
pub use rand;
/// The `rand_distr` this crate is built against: its laws on `[0, 1]` (`Beta`, ...) are
/// q laws ([`QLaw`]), and any of its `Distribution<f64>` is one through [`AnyLaw`].
pub use rand_distr;

pub use coefficients::{AnyLaw, BetaQ, ConstantQ, PertQ, QLaw, TriangularQ, UniformQ};
pub use error::{Error, Result};
pub use geometry::Geometry;
pub use lattice::{Drawing, Lattice, Side, SparseLattice};
pub use noise::{DepthNoise, LoadNoise, NoiseRule, UniformNoise, WallNoise};
pub use observables::{
    Estimate, ForceTrace, Histogram, Moments, Observables, Observer, ReturnTimes, SlipStats, Slope,
    StickCycles, StickFraction, Transitions,
};
pub use params::{Params, ParamsBuilder};
pub use process::{
    ConfigurationChain, DefaultRng, Phase, Return, SlipEvent, Step, Stepping, StickSlipProcess,
};
pub use propagator::{Configuration, ForceBalance, LoadField, Propagator};
pub use rng::Xoshiro256PlusPlusX8;
pub use simd::Kernel;
pub use stats::Reliability;
pub use wall::{
    AnchoringWall, Boundary, FrictionWall, PeriodicSides, ReflectingWall, WallGrain, WallRule,
};
