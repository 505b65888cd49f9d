//! TODO

pub mod maneuver;
