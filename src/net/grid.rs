//! A uniform grid over space for culling receivers beyond range
//! (DESIGN.md §13): with cells at least as wide as the range, every node
//! within range of a point lies in the 3×3×3 block of cells around it, so
//! a transmission visits only its neighbourhood, not the whole population.
//!
//! Cells are addressed by integer coordinates and stored in a `BTreeMap`;
//! candidates are returned sorted by node id, so results never depend on
//! the order nodes entered their cells.

use std::collections::BTreeMap;

use crate::kernel::NodeId;

/// Nodes bucketed by cell.
#[derive(Clone, Debug)]
pub struct SpatialGrid {
    cell_m: f64,
    cells: BTreeMap<(i64, i64, i64), Vec<NodeId>>,
    node_cell: Vec<(i64, i64, i64)>,
}

impl SpatialGrid {
    /// A grid of cells `cell_m` wide holding `positions` (node i at index i).
    pub fn new(cell_m: f64, positions: &[[f64; 3]]) -> SpatialGrid {
        assert!(cell_m > 0.0, "cell width must be positive");
        let mut g = SpatialGrid { cell_m, cells: BTreeMap::new(), node_cell: Vec::with_capacity(positions.len()) };
        for (i, p) in positions.iter().enumerate() {
            let c = g.cell_of(*p);
            g.node_cell.push(c);
            g.cells.entry(c).or_default().push(i as NodeId);
        }
        g
    }

    fn cell_of(&self, p: [f64; 3]) -> (i64, i64, i64) {
        let f = |x: f64| libm::floor(x / self.cell_m) as i64;
        (f(p[0]), f(p[1]), f(p[2]))
    }

    /// Node `n` moved to `p`.
    pub fn update(&mut self, n: NodeId, p: [f64; 3]) {
        let c = self.cell_of(p);
        let old = self.node_cell[n as usize];
        if c == old {
            return;
        }
        if let Some(v) = self.cells.get_mut(&old) {
            v.retain(|&x| x != n);
            if v.is_empty() {
                self.cells.remove(&old);
            }
        }
        self.cells.entry(c).or_default().push(n);
        self.node_cell[n as usize] = c;
    }

    /// Every node in the 27 cells around `p`, sorted by id, into `out`.
    pub fn candidates(&self, p: [f64; 3], out: &mut Vec<NodeId>) {
        out.clear();
        let (cx, cy, cz) = self.cell_of(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(v) = self.cells.get(&(cx + dx, cy + dy, cz + dz)) {
                        out.extend_from_slice(v);
                    }
                }
            }
        }
        out.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn candidates_contain_everyone_in_range() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut pos: Vec<[f64; 3]> = (0..500)
            .map(|_| [rng.random_range(-20e3..20e3), rng.random_range(-20e3..20e3), rng.random_range(0.0..500.0)])
            .collect();
        let range = 3000.0;
        let mut g = SpatialGrid::new(range, &pos);
        let mut out = Vec::new();
        for step in 0..3 {
            for (i, p) in pos.iter().enumerate() {
                g.candidates(*p, &mut out);
                let truth: Vec<NodeId> = (0..pos.len())
                    .filter(|&j| {
                        let q = pos[j];
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt() <= range
                    })
                    .map(|j| j as NodeId)
                    .collect();
                for t in &truth {
                    assert!(out.binary_search(t).is_ok(), "step {step}: node {t} within range of {i} not a candidate");
                }
                assert!(out.windows(2).all(|w| w[0] < w[1]));
            }
            // Move everyone and update.
            for (i, p) in pos.iter_mut().enumerate() {
                p[0] += rng.random_range(-4000.0..4000.0);
                p[1] += rng.random_range(-4000.0..4000.0);
                g.update(i as NodeId, *p);
            }
        }
    }
}
