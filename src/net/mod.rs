//! Topology selection, traffic, neighbour tables (DESIGN.md §6, §7).

pub mod topology;
