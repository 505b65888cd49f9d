//! The event queue (DESIGN.md §2).
//!
//! Events are ordered by `(time, sequence)`; the sequence number is taken
//! when an event is scheduled, so simultaneous events run in the order they
//! were scheduled (FIFO). There is no other tie-breaker.
//!
//! One-shot events (arrivals, ticks) live in a binary heap. Timers that are
//! re-armed and cancelled all the time (one per node and timer kind) live in
//! the `priority-queue` crate's keyed queue: re-arming is
//! `change_priority`, cancelling is `remove`. `pop` takes whichever head is
//! earlier; both share one sequence counter, so ties across the two
//! structures are FIFO as well.

use std::cmp::{Ordering, Reverse};
use std::collections::hash_map::DefaultHasher;
use std::collections::BinaryHeap;
use std::hash::{BuildHasherDefault, Hash};

use priority_queue::PriorityQueue;

use super::SimTime;

/// Fixed-key hasher: the keyed queue only looks keys up, it is never
/// iterated for results, and a fixed hasher keeps even its internal layout
/// identical from run to run.
type FixedHasher = BuildHasherDefault<DefaultHasher>;

/// A heap entry. `(time, seq)` is packed into one `u128` (time in the
/// high half), so ordering is a single wide comparison: measured about 1.5x
/// faster than comparing the tuple (see `benches/kernel.rs`).
struct Entry<E> {
    key: u128,
    event: E,
}

#[inline]
fn pack(time: SimTime, seq: u64) -> u128 {
    ((time.as_nanos() as u128) << 64) | seq as u128
}

#[inline]
fn unpack_time(key: u128) -> SimTime {
    SimTime((key >> 64) as u64)
}

impl<E> PartialEq for Entry<E> {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}
impl<E> Eq for Entry<E> {}
impl<E> PartialOrd for Entry<E> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<E> Ord for Entry<E> {
    /// Reversed, so that `BinaryHeap` (a max-heap) pops the earliest.
    #[inline]
    fn cmp(&self, other: &Self) -> Ordering {
        other.key.cmp(&self.key)
    }
}

/// What [`EventQueue::pop`] returns.
#[derive(Debug, PartialEq, Eq)]
pub enum Popped<E, K> {
    /// A one-shot event.
    Event(E),
    /// A keyed timer fired (it is no longer armed).
    Timer(K),
}

/// Event queue of one-shot events `E` and keyed timers `K`.
pub struct EventQueue<E, K: Hash + Eq> {
    heap: BinaryHeap<Entry<E>>,
    timers: PriorityQueue<K, Reverse<u128>, FixedHasher>,
    seq: u64,
    now: SimTime,
    popped: u64,
}

impl<E, K: Hash + Eq> Default for EventQueue<E, K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<E, K: Hash + Eq> EventQueue<E, K> {
    /// An empty queue at time zero.
    pub fn new() -> Self {
        EventQueue {
            heap: BinaryHeap::new(),
            timers: PriorityQueue::with_default_hasher(),
            seq: 0,
            now: SimTime::ZERO,
            popped: 0,
        }
    }

    /// An empty queue with room for `events` one-shot events.
    pub fn with_capacity(events: usize) -> Self {
        let mut q = Self::new();
        q.heap.reserve(events);
        q
    }

    /// The time of the last popped item.
    pub fn now(&self) -> SimTime {
        self.now
    }

    /// Number of items popped so far.
    pub fn popped(&self) -> u64 {
        self.popped
    }

    /// Pending one-shot events plus armed timers.
    pub fn len(&self) -> usize {
        self.heap.len() + self.timers.len()
    }

    /// True when nothing is pending.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn next_seq(&mut self) -> u64 {
        let s = self.seq;
        self.seq += 1;
        s
    }

    /// Schedule a one-shot event at `time`. Panics if `time` is in the
    /// past: causality violations are bugs, never silently reordered.
    pub fn schedule(&mut self, time: SimTime, event: E) {
        assert!(time >= self.now, "event scheduled in the past: {time:?} < {:?}", self.now);
        let seq = self.next_seq();
        self.heap.push(Entry { key: pack(time, seq), event });
    }

    /// Arm (or re-arm) timer `key` to fire at `time`.
    pub fn set_timer(&mut self, key: K, time: SimTime) {
        assert!(time >= self.now, "timer set in the past: {time:?} < {:?}", self.now);
        let seq = self.next_seq();
        self.timers.push(key, Reverse(pack(time, seq)));
    }

    /// Disarm timer `key`; returns whether it was armed.
    pub fn cancel_timer(&mut self, key: &K) -> bool {
        self.timers.remove(key).is_some()
    }

    /// When timer `key` fires, if armed.
    pub fn timer_deadline(&self, key: &K) -> Option<SimTime> {
        self.timers.get_priority(key).map(|Reverse(k)| unpack_time(*k))
    }

    /// Time of the earliest pending item.
    pub fn peek_time(&self) -> Option<SimTime> {
        let h = self.heap.peek().map(|e| e.key);
        let t = self.timers.peek().map(|(_, Reverse(k))| *k);
        match (h, t) {
            (Some(a), Some(b)) => Some(unpack_time(a.min(b))),
            (Some(a), None) => Some(unpack_time(a)),
            (None, Some(b)) => Some(unpack_time(b)),
            (None, None) => None,
        }
    }

    /// Remove and return the earliest item, advancing `now`.
    pub fn pop(&mut self) -> Option<(SimTime, Popped<E, K>)> {
        if self.timers.is_empty() {
            // No timer armed: the heap alone decides (the common case of
            // network-only runs without handshakes, and of the benches).
            let e = self.heap.pop()?;
            self.popped += 1;
            let time = unpack_time(e.key);
            self.now = time;
            return Some((time, Popped::Event(e.event)));
        }
        let h = self.heap.peek().map(|e| e.key);
        let t = self.timers.peek().map(|(_, Reverse(k))| *k);
        let take_heap = match (h, t) {
            (Some(a), Some(b)) => a < b,
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (None, None) => return None,
        };
        self.popped += 1;
        if take_heap {
            let e = self.heap.pop().expect("peeked");
            let time = unpack_time(e.key);
            self.now = time;
            Some((time, Popped::Event(e.event)))
        } else {
            let (k, Reverse(key)) = self.timers.pop().expect("peeked");
            let time = unpack_time(key);
            self.now = time;
            Some((time, Popped::Timer(k)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simultaneous_events_are_fifo() {
        let mut q: EventQueue<u32, u8> = EventQueue::new();
        for i in 0..100 {
            q.schedule(SimTime(5), i);
        }
        q.schedule(SimTime(1), 1000);
        let order: Vec<_> = std::iter::from_fn(|| q.pop()).collect();
        assert_eq!(order[0], (SimTime(1), Popped::Event(1000)));
        for (i, item) in order[1..].iter().enumerate() {
            assert_eq!(*item, (SimTime(5), Popped::Event(i as u32)));
        }
    }

    #[test]
    fn timers_and_events_tie_by_scheduling_order() {
        let mut q: EventQueue<u32, u8> = EventQueue::new();
        q.set_timer(7, SimTime(10));
        q.schedule(SimTime(10), 1);
        q.set_timer(8, SimTime(10));
        assert_eq!(q.pop(), Some((SimTime(10), Popped::Timer(7))));
        assert_eq!(q.pop(), Some((SimTime(10), Popped::Event(1))));
        assert_eq!(q.pop(), Some((SimTime(10), Popped::Timer(8))));
        assert_eq!(q.pop(), None);
    }

    #[test]
    fn rearm_and_cancel() {
        let mut q: EventQueue<u32, u8> = EventQueue::new();
        q.set_timer(1, SimTime(100));
        q.set_timer(2, SimTime(50));
        q.set_timer(1, SimTime(20)); // re-arm earlier
        assert_eq!(q.timer_deadline(&1), Some(SimTime(20)));
        assert!(q.cancel_timer(&2));
        assert!(!q.cancel_timer(&2));
        q.schedule(SimTime(30), 9);
        assert_eq!(q.len(), 2);
        assert_eq!(q.pop(), Some((SimTime(20), Popped::Timer(1))));
        assert_eq!(q.pop(), Some((SimTime(30), Popped::Event(9))));
        assert!(q.is_empty());
        assert_eq!(q.now(), SimTime(30));
        assert_eq!(q.popped(), 2);
    }

    #[test]
    fn rearming_moves_a_timer_behind_an_equal_time_event() {
        // Re-arming takes a new sequence number: it is a new scheduling.
        let mut q: EventQueue<u32, u8> = EventQueue::new();
        q.set_timer(1, SimTime(10));
        q.schedule(SimTime(10), 5);
        q.set_timer(1, SimTime(10));
        assert_eq!(q.pop(), Some((SimTime(10), Popped::Event(5))));
        assert_eq!(q.pop(), Some((SimTime(10), Popped::Timer(1))));
    }

    #[test]
    #[should_panic(expected = "past")]
    fn scheduling_in_the_past_is_a_bug() {
        let mut q: EventQueue<u32, u8> = EventQueue::new();
        q.schedule(SimTime(10), 1);
        q.pop();
        q.schedule(SimTime(5), 2);
    }

    #[test]
    fn matches_a_sorted_reference_under_random_operations() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut q: EventQueue<u64, u8> = EventQueue::new();
        // Reference: (time, seq, id) list; timers as a small array.
        let mut reference: Vec<(u64, u64, u64)> = Vec::new();
        let mut armed: [Option<(u64, u64)>; 8] = [None; 8];
        let mut seq = 0u64;
        let mut now = 0u64;
        for step in 0..5000u64 {
            match rng.random_range(0..4u32) {
                0 | 1 => {
                    let t = now + rng.random_range(0..50u64);
                    q.schedule(SimTime(t), step);
                    reference.push((t, seq, step));
                    seq += 1;
                }
                2 => {
                    let k = rng.random_range(0..8u8);
                    let t = now + rng.random_range(0..50u64);
                    q.set_timer(k, SimTime(t));
                    armed[k as usize] = Some((t, seq));
                    seq += 1;
                }
                _ => {
                    let k = rng.random_range(0..8u8);
                    assert_eq!(q.cancel_timer(&k), armed[k as usize].is_some());
                    armed[k as usize] = None;
                }
            }
            if step % 3 == 0 {
                // Reference head: smallest (time, seq) among events and timers.
                let ev = reference.iter().enumerate().min_by_key(|(_, e)| (e.0, e.1));
                let tm = armed.iter().enumerate().filter_map(|(k, a)| a.map(|a| (k, a))).min_by_key(|(_, a)| *a);
                let expect = match (ev, tm) {
                    (None, None) => None,
                    (Some((i, e)), Some((_, a))) if (e.0, e.1) < a => Some((e.0, Popped::Event(e.2), Some(i), None)),
                    (Some((i, e)), None) => Some((e.0, Popped::Event(e.2), Some(i), None)),
                    (_, Some((k, a))) => Some((a.0, Popped::Timer(k as u8), None, Some(k))),
                };
                let got = q.pop();
                match expect {
                    None => assert!(got.is_none()),
                    Some((t, p, i, k)) => {
                        assert_eq!(got, Some((SimTime(t), p)));
                        now = t;
                        if let Some(i) = i {
                            reference.swap_remove(i);
                        }
                        if let Some(k) = k {
                            armed[k] = None;
                        }
                    }
                }
            }
        }
    }
}
