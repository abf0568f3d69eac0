//! The integration tests, one crate with a module per theme, so that `cargo test`
//! links the library into one test binary (the counting allocator of `tests/memory.rs`
//! is the one exception: it must own its process).

#[path = "../common/mod.rs"]
mod common;

mod analysis;
mod analysis_stepping;
mod bad_input;
mod checkpoint;
mod coverage;
mod kernels;
mod laws;
mod layout;
mod lazy_drawing;
mod noise;
mod oracles;
mod phases;
mod precursors;
mod properties;
mod resolution;
mod saved_state;
mod shards;
mod sparse;
mod stability;
mod tiny_threshold;
mod usability;
mod value_stability;
