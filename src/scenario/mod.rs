//! Scenario and sweep files (RON), validation and `--set` overrides.

pub mod rontree;
mod source;

pub use source::Source;
