//! A radix heap of `(u128 key, value)` pairs: the event queue's store for
//! one-shot events and for timers (DESIGN.md §2 fixes the order; this file
//! only makes it fast).
//!
//! A discrete-event simulation is monotone: nothing is scheduled before
//! the item that ran last. A radix heap exploits that. It keeps `base`,
//! the key popped last, and files every key `k ≥ base` in bucket
//! `128 − leading_zeros(k ^ base)`: bucket 0 holds `base` itself, bucket
//! `b ≥ 1` the keys whose highest bit that differs from `base` is bit
//! `b − 1`. Every key of bucket `b` is smaller than every key of a higher
//! bucket, so the smallest key is in the lowest non-empty bucket. A pop
//! takes it, makes it the new `base` and refiles the rest of its bucket,
//! each of which lands in a strictly lower bucket (they now share one more
//! leading bit with `base`). A key is therefore moved at most 128 times
//! over its life and in practice two or three times; a push is one
//! XOR, one leading-zero count and one `Vec::push`.
//!
//! Keys are `(time << 64) | sequence`, so the order is exactly the kernel's
//! `(time, sequence)` order, ties included: two keys are never equal (the
//! sequence number is unique), and a wide comparison is all it takes.
//!
//! Keys below `base` are allowed (an event with a sequence number reserved
//! earlier and scheduled late at the current time, or a timer set before a
//! cancelled one that was discarded ahead of it): they go to a small 4-ary
//! heap, `early`, all of whose keys are below every bucketed key, and which
//! is therefore emptied first. In a simulation it is almost always empty.
//!
//! The smallest key is kept located (`head`): pushes only append to a
//! bucket, so the location stays valid until the next pop, which finds the
//! next one while it refiles (or, if nothing was refiled, by one pass over
//! the next non-empty bucket).

use super::heap::QuadHeap;

/// Buckets: bucket 0 for `base` itself, 1..=128 by the highest differing bit.
const BUCKETS: usize = 129;

/// Bucket of `key` relative to `base` (`key ≥ base`).
#[inline]
fn bucket_of(key: u128, base: u128) -> usize {
    128 - (key ^ base).leading_zeros() as usize
}

/// Radix min-heap on unique `u128` keys.
#[derive(Debug)]
pub(crate) struct RadixHeap<E> {
    buckets: Vec<Vec<(u128, E)>>,
    /// Bit `b` of word `b / 64` is set when bucket `b` is non-empty.
    occupied: [u64; 3],
    /// The last key popped from the buckets; every bucketed key is ≥ it.
    base: u128,
    /// Bucket and index of the smallest bucketed key (when `bucketed > 0`).
    head: (usize, usize),
    /// Keys below `base`.
    early: QuadHeap<E>,
    bucketed: usize,
}

impl<E: Copy> RadixHeap<E> {
    /// An empty heap; its first `base` is key 0.
    pub(crate) fn new() -> Self {
        RadixHeap {
            buckets: (0..BUCKETS).map(|_| Vec::new()).collect(),
            occupied: [0; 3],
            base: 0,
            head: (0, 0),
            early: QuadHeap::new(),
            bucketed: 0,
        }
    }

    /// Number of entries.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.bucketed + self.early.len()
    }

    /// True when empty.
    #[inline]
    pub(crate) fn is_empty(&self) -> bool {
        self.len() == 0
    }

    #[inline]
    fn mark(&mut self, b: usize) {
        self.occupied[b >> 6] |= 1 << (b & 63);
    }

    #[inline]
    fn unmark(&mut self, b: usize) {
        self.occupied[b >> 6] &= !(1 << (b & 63));
    }

    /// The lowest non-empty bucket.
    #[inline]
    fn lowest(&self) -> Option<usize> {
        let [a, b, c] = self.occupied;
        if a != 0 {
            Some(a.trailing_zeros() as usize)
        } else if b != 0 {
            Some(64 + b.trailing_zeros() as usize)
        } else if c != 0 {
            Some(128 + c.trailing_zeros() as usize)
        } else {
            None
        }
    }

    #[inline]
    fn head_key(&self) -> u128 {
        let (b, i) = self.head;
        self.buckets[b][i].0
    }

    /// The smallest key.
    #[inline]
    pub(crate) fn peek_key(&self) -> Option<u128> {
        if let Some(k) = self.early.peek_key() {
            Some(k)
        } else if self.bucketed > 0 {
            Some(self.head_key())
        } else {
            None
        }
    }

    /// The smallest key and its value.
    #[inline]
    pub(crate) fn peek(&self) -> Option<(u128, E)> {
        if let Some(e) = self.early.peek() {
            Some(e)
        } else if self.bucketed > 0 {
            let (b, i) = self.head;
            Some(self.buckets[b][i])
        } else {
            None
        }
    }

    /// Insert `val` under `key` (unique among the keys present).
    #[inline]
    pub(crate) fn push(&mut self, key: u128, val: E) {
        if key < self.base {
            self.early.push(key, val);
            return;
        }
        let b = bucket_of(key, self.base);
        let bucket = &mut self.buckets[b];
        let i = bucket.len();
        bucket.push((key, val));
        self.mark(b);
        if self.bucketed == 0 || key < self.head_key() {
            self.head = (b, i);
        }
        self.bucketed += 1;
    }

    /// Remove the entry with the smallest key.
    #[inline]
    pub(crate) fn pop(&mut self) -> Option<(u128, E)> {
        if !self.early.is_empty() {
            return self.early.pop();
        }
        if self.bucketed == 0 {
            return None;
        }
        let (b, i) = self.head;
        self.bucketed -= 1;
        let top = if self.buckets[b].len() == 1 {
            // A lone key: nothing to refile.
            self.unmark(b);
            let top = self.buckets[b].pop().expect("head bucket is non-empty");
            self.base = top.0;
            if self.bucketed > 0 {
                self.find_head();
            }
            return Some(top);
        } else {
            self.buckets[b][i]
        };
        self.base = top.0;
        // Refile the rest of bucket b relative to the new base: each key
        // lands in a lower bucket (all of which are empty, b was the
        // lowest), and the smallest of them is the next head.
        self.unmark(b);
        let mut from = std::mem::take(&mut self.buckets[b]);
        let mut best = u128::MAX;
        for (j, &(k, v)) in from.iter().enumerate() {
            if j == i {
                continue;
            }
            let nb = bucket_of(k, self.base);
            let to = &mut self.buckets[nb];
            if k < best {
                best = k;
                self.head = (nb, to.len());
            }
            to.push((k, v));
            self.occupied[nb >> 6] |= 1 << (nb & 63);
        }
        from.clear();
        self.buckets[b] = from;
        Some(top)
    }

    /// Locate the smallest key: one pass over the lowest non-empty bucket.
    fn find_head(&mut self) {
        let b = self.lowest().expect("a non-empty heap has a non-empty bucket");
        let bucket = &self.buckets[b];
        let mut i = 0;
        for (j, e) in bucket.iter().enumerate().skip(1) {
            if e.0 < bucket[i].0 {
                i = j;
            }
        }
        self.head = (b, i);
    }

    /// Keep only the entries for which `keep` holds (compaction of stale
    /// entries). The order of the rest is unchanged.
    pub(crate) fn retain(&mut self, mut keep: impl FnMut(u128, &E) -> bool) {
        let mut early = Vec::with_capacity(self.early.len());
        while let Some(e) = self.early.pop() {
            if keep(e.0, &e.1) {
                early.push(e);
            }
        }
        for (k, v) in early {
            self.early.push(k, v);
        }
        self.bucketed = 0;
        for b in 0..BUCKETS {
            self.buckets[b].retain(|e| keep(e.0, &e.1));
            if self.buckets[b].is_empty() {
                self.unmark(b);
            }
            self.bucketed += self.buckets[b].len();
        }
        if self.bucketed > 0 {
            self.find_head();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn key(time: u64, seq: u64) -> u128 {
        ((time as u128) << 64) | seq as u128
    }

    /// Drain `h`, checking each pop against the reference and that
    /// `peek_key` announced it.
    fn drain_against(h: &mut RadixHeap<u64>, reference: &mut BTreeMap<u128, u64>) {
        while let Some((&k, &v)) = reference.iter().next() {
            assert_eq!(h.peek_key(), Some(k));
            assert_eq!(h.pop(), Some((k, v)));
            reference.remove(&k);
            assert_eq!(h.len(), reference.len());
        }
        assert!(h.is_empty());
        assert_eq!(h.peek_key(), None);
        assert_eq!(h.pop(), None);
    }

    #[test]
    fn empty_heap_has_nothing() {
        let mut h: RadixHeap<u64> = RadixHeap::new();
        assert!(h.is_empty());
        assert_eq!(h.peek_key(), None);
        assert_eq!(h.pop(), None);
        // Still usable after popping from empty.
        h.push(key(3, 0), 1);
        assert_eq!(h.pop(), Some((key(3, 0), 1)));
        assert_eq!(h.pop(), None);
    }

    #[test]
    fn the_first_key_may_equal_the_initial_base() {
        // Key 0 is time 0, sequence 0: bucket 0.
        let mut h: RadixHeap<u64> = RadixHeap::new();
        h.push(key(0, 1), 1);
        h.push(0, 0);
        assert_eq!(h.pop(), Some((0, 0)));
        assert_eq!(h.pop(), Some((key(0, 1), 1)));
    }

    #[test]
    fn keys_on_every_bucket_boundary_pop_in_order() {
        // 2^j and 2^j ± 1 for every bit, time half and sequence half,
        // pushed in a scrambled order.
        let mut h: RadixHeap<u64> = RadixHeap::new();
        let mut reference = BTreeMap::new();
        let mut keys = Vec::new();
        for j in 0..128u32 {
            let p = 1u128 << j;
            keys.extend([p - 1, p, p + 1]);
        }
        keys.push(u128::MAX - 1);
        keys.sort_unstable();
        keys.dedup();
        // Interleave from both ends so that late pushes land under early ones.
        let mut order = Vec::new();
        let (mut lo, mut hi) = (0, keys.len());
        while lo < hi {
            hi -= 1;
            order.push(keys[hi]);
            if lo < hi {
                order.push(keys[lo]);
                lo += 1;
            }
        }
        for (n, &k) in order.iter().enumerate() {
            h.push(k, n as u64);
            reference.insert(k, n as u64);
        }
        drain_against(&mut h, &mut reference);
    }

    #[test]
    fn times_near_the_end_of_time() {
        // SimTime::MAX is u64::MAX ns: bucket 128 relative to base 0.
        let mut h: RadixHeap<u64> = RadixHeap::new();
        let mut reference = BTreeMap::new();
        for (n, k) in [key(u64::MAX, 5), key(u64::MAX, 2), key(u64::MAX - 1, 9), key(1, 0), key(u64::MAX, 3)]
            .into_iter()
            .enumerate()
        {
            h.push(k, n as u64);
            reference.insert(k, n as u64);
        }
        // Pop one, push more at the end of time, then drain.
        let (&k, &v) = reference.iter().next().unwrap();
        assert_eq!(h.pop(), Some((k, v)));
        reference.remove(&k);
        for (n, k) in [key(u64::MAX, 7), key(u64::MAX, 4)].into_iter().enumerate() {
            h.push(k, 10 + n as u64);
            reference.insert(k, 10 + n as u64);
        }
        drain_against(&mut h, &mut reference);
    }

    #[test]
    fn keys_below_base_go_first() {
        // After popping (10, 5), a key (10, 2) is below base: it is still
        // popped in key order, ahead of everything bucketed.
        let mut h: RadixHeap<u64> = RadixHeap::new();
        h.push(key(10, 5), 0);
        h.push(key(10, 7), 1);
        h.push(key(20, 0), 2);
        assert_eq!(h.pop(), Some((key(10, 5), 0)));
        h.push(key(10, 2), 3);
        h.push(key(10, 3), 4);
        assert_eq!(h.peek_key(), Some(key(10, 2)));
        assert_eq!(h.len(), 4);
        let got: Vec<_> = std::iter::from_fn(|| h.pop()).collect();
        assert_eq!(got, [(key(10, 2), 3), (key(10, 3), 4), (key(10, 7), 1), (key(20, 0), 2)]);
    }

    #[test]
    fn retain_keeps_order_and_head() {
        let mut h: RadixHeap<u64> = RadixHeap::new();
        let mut reference = BTreeMap::new();
        for n in 0..200u64 {
            let k = key((n * 7919) % 101, n);
            h.push(k, n);
            reference.insert(k, n);
        }
        for _ in 0..30 {
            let (&k, _) = reference.iter().next().unwrap();
            h.pop();
            reference.remove(&k);
        }
        h.push(key(0, 1000), 1000); // below base: early
        reference.insert(key(0, 1000), 1000);
        h.retain(|_, v| v % 3 != 0);
        reference.retain(|_, v| *v % 3 != 0);
        assert_eq!(h.len(), reference.len());
        drain_against(&mut h, &mut reference);
    }
}
