//! A per-link cache: one slot per ordered node pair, dense for small
//! populations and hashed for large ones (only links that carry frames
//! take memory). It is only ever looked up by key, never iterated, so the
//! hash map's order cannot reach a result.

use std::collections::HashMap;

use crate::kernel::{FastBuild, NodeId};

/// Populations up to this size use a dense n² table.
const DENSE_MAX_NODES: usize = 256;

/// One slot of type `T` per ordered pair `(a, b)`.
pub struct PairCache<T: Copy> {
    n: usize,
    empty: T,
    dense: Vec<T>,
    sparse: HashMap<u64, T, FastBuild>,
}

impl<T: Copy> PairCache<T> {
    /// A cache for `n` nodes whose slots start as `empty`.
    pub fn new(n: usize, empty: T) -> PairCache<T> {
        let dense = if n <= DENSE_MAX_NODES { vec![empty; n * n] } else { Vec::new() };
        PairCache { n, empty, dense, sparse: HashMap::default() }
    }

    /// The slot of `(a, b)`, created `empty` on first use.
    pub fn slot(&mut self, a: NodeId, b: NodeId) -> &mut T {
        if !self.dense.is_empty() {
            &mut self.dense[a as usize * self.n + b as usize]
        } else {
            self.sparse.entry(((a as u64) << 32) | b as u64).or_insert(self.empty)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_and_sparse_behave_alike() {
        for n in [10usize, 1000] {
            let mut c = PairCache::new(n, 0u32);
            *c.slot(3, 7) = 5;
            *c.slot(7, 3) = 9;
            assert_eq!(*c.slot(3, 7), 5);
            assert_eq!(*c.slot(7, 3), 9);
            assert_eq!(*c.slot(4, 4), 0);
        }
    }
}
