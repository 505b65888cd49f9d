//! A 4-ary min-heap of `(u128 key, value)` pairs: the radix heap's store
//! for keys below its base (`super::radix`).
//!
//! Against `std::collections::BinaryHeap` it halves the depth (log₄ n
//! levels), keeps the keys apart from the values so that the four keys a
//! level compares lie side by side, and moves entries into a hole instead
//! of swapping them (values are `Copy`). Keys are unique (the queue's
//! sequence number sees to it), so no tie rule is needed.

/// Children per node.
const D: usize = 4;

/// Min-heap on `u128` keys.
#[derive(Debug)]
pub(crate) struct QuadHeap<E> {
    keys: Vec<u128>,
    vals: Vec<E>,
}

impl<E: Copy> QuadHeap<E> {
    /// An empty heap.
    pub(crate) fn new() -> Self {
        QuadHeap { keys: Vec::new(), vals: Vec::new() }
    }

    /// Number of entries.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.keys.len()
    }

    /// True when empty.
    #[inline]
    pub(crate) fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The smallest key.
    #[inline]
    pub(crate) fn peek_key(&self) -> Option<u128> {
        self.keys.first().copied()
    }

    /// The smallest key and its value.
    #[inline]
    pub(crate) fn peek(&self) -> Option<(u128, E)> {
        Some((*self.keys.first()?, self.vals[0]))
    }

    /// Insert `val` under `key`.
    #[inline]
    pub(crate) fn push(&mut self, key: u128, val: E) {
        let i = self.keys.len();
        self.keys.push(key);
        self.vals.push(val);
        self.rise(i, key, val);
    }

    /// Put `(key, val)` into the hole at `i` or above it: parents move
    /// down into the hole while they are larger.
    #[inline]
    fn rise(&mut self, mut i: usize, key: u128, val: E) {
        while i > 0 {
            let p = (i - 1) / D;
            if self.keys[p] <= key {
                break;
            }
            self.keys[i] = self.keys[p];
            self.vals[i] = self.vals[p];
            i = p;
        }
        self.keys[i] = key;
        self.vals[i] = val;
    }

    /// Remove the entry with the smallest key.
    #[inline]
    pub(crate) fn pop(&mut self) -> Option<(u128, E)> {
        let last_key = self.keys.pop()?;
        let last_val = self.vals.pop().expect("keys and values pair up");
        let n = self.keys.len();
        if n == 0 {
            return Some((last_key, last_val));
        }
        let top = (self.keys[0], self.vals[0]);
        // Bottom-up: the hole left by the root goes down to a leaf along
        // the smallest children, then the last entry rises from there. In
        // an event queue the last entry is usually a late one that belongs
        // near the bottom, so this saves a comparison per level.
        let mut i = 0;
        loop {
            let c = D * i + 1;
            let m = if c + D <= n {
                let k = &self.keys[c..c + D];
                let a = if k[1] < k[0] { 1 } else { 0 };
                let b = if k[3] < k[2] { 3 } else { 2 };
                c + if k[b] < k[a] { b } else { a }
            } else if c < n {
                (c + 1..n).fold(c, |m, j| if self.keys[j] < self.keys[m] { j } else { m })
            } else {
                break;
            };
            self.keys[i] = self.keys[m];
            self.vals[i] = self.vals[m];
            i = m;
        }
        self.rise(i, last_key, last_val);
        Some(top)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn pops_in_key_order_against_a_sorted_reference() {
        // Random interleavings of pushes and pops, checked against a
        // sorted vector (the independent reference).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut h: QuadHeap<u32> = QuadHeap::new();
        let mut reference: Vec<(u128, u32)> = Vec::new();
        let mut next = 0u32;
        for _ in 0..20_000 {
            if rng.random::<f64>() < 0.55 {
                // Unique keys: a random time in the high half, a counter below.
                let key = ((rng.random_range(0..500u64) as u128) << 64) | next as u128;
                h.push(key, next);
                reference.push((key, next));
                next += 1;
            } else {
                reference.sort_unstable();
                let want = if reference.is_empty() { None } else { Some(reference.remove(0)) };
                assert_eq!(h.pop(), want);
            }
            assert_eq!(h.len(), reference.len());
            assert_eq!(h.peek_key(), reference.iter().map(|e| e.0).min());
        }
        reference.sort_unstable();
        for want in reference {
            assert_eq!(h.pop(), Some(want));
        }
        assert!(h.is_empty());
        assert_eq!(h.pop(), None);
    }
}
