//! Helpers shared by the integration tests.

pub mod extended;
pub mod inputs;
pub mod reference;
