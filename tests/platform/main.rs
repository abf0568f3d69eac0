//! The integration tests that pin the numbers on every platform, for CI's aarch64 leg
//! (`.ci/aarch64`, under qemu-user): the modules of `tests/it` whose tests it runs there,
//! the same files, compiled without the other modules. `.ci/aarch64` picks its tests by
//! module; `layout::the_aarch64_leg_runs_modules_that_tests_platform_compiles` in
//! `tests/it` checks that each module it names is compiled here.
//!
//! `cargo test` does not build this crate (`test = false` in Cargo.toml): on the host
//! these tests run in `tests/it`, once. `cargo test --test platform` builds and runs it.
//! Cross-compiled at opt-level 3, all of `tests/it` took 54 of the leg's 180 unit-seconds
//! of compiling for 34 of its 183 tests; these six modules are a third of its code.

// The shared helpers are written for all of `tests/it`; these modules use some of them.
#![allow(dead_code)]

#[path = "../common/mod.rs"]
mod common;

#[path = "../it/kernels.rs"]
mod kernels;
#[path = "../it/laws.rs"]
mod laws;
#[path = "../it/properties.rs"]
mod properties;
#[path = "../it/sparse.rs"]
mod sparse;
#[path = "../it/tiny_threshold.rs"]
mod tiny_threshold;
#[path = "../it/value_stability.rs"]
mod value_stability;
