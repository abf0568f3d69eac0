//! Helpers shared by the integration tests.

pub mod extended;
pub mod reference;
