//! Topology selection, spatial culling, neighbour tables (DESIGN.md §6, §7, §13).

pub mod grid;
pub mod neighbors;
pub mod topology;
