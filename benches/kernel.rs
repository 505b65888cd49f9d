//! Kernel throughput (DESIGN.md §13): schedule + pop of 10⁶
//! events with about 10⁴ pending, through the one-shot heap and through the
//! keyed timer queue, and with 10 % of the timers cancelled before firing.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mauv::kernel::{EventQueue, Popped, SimTime};
use rand::{RngExt, SeedableRng};

const PENDING: usize = 10_000;
const OPS: u64 = 1_000_000;

fn delays(n: usize) -> Vec<u64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    (0..n).map(|_| rng.random_range(1..1_000_000u64)).collect()
}

/// Keep ~PENDING one-shot events: each pop schedules a replacement.
fn heap_steady_state(d: &[u64]) -> u64 {
    let mut q: EventQueue<u32, u64> = EventQueue::with_capacity(PENDING + 1);
    for (i, &x) in d.iter().take(PENDING).enumerate() {
        q.schedule(SimTime(x), i as u32);
    }
    let mut sum = 0u64;
    for k in 0..OPS {
        let (t, item) = q.pop().unwrap();
        if let Popped::Event(e) = item {
            sum = sum.wrapping_add(e as u64);
        }
        q.schedule(SimTime(t.as_nanos() + d[(k as usize) % d.len()]), k as u32);
    }
    sum
}

/// The same through keyed timers: PENDING keys, each re-armed when it fires.
fn timers_steady_state(d: &[u64], cancel_every: u64) -> u64 {
    let mut q: EventQueue<u32, u64> = EventQueue::new();
    for (i, &x) in d.iter().take(PENDING).enumerate() {
        q.set_timer(i as u64, SimTime(x));
    }
    let mut sum = 0u64;
    for k in 0..OPS {
        let (t, item) = q.pop().unwrap();
        let Popped::Timer(key) = item else { unreachable!() };
        sum = sum.wrapping_add(key);
        q.set_timer(key, SimTime(t.as_nanos() + d[(k as usize) % d.len()]));
        if cancel_every > 0 && k % cancel_every == 0 {
            // Cancel another timer and re-arm it later (a protocol timeout
            // that is disarmed by a reply, then armed again).
            let other = (key + 1) % PENDING as u64;
            if q.cancel_timer(&other) {
                q.set_timer(other, SimTime(t.as_nanos() + d[(k as usize * 7) % d.len()]));
            }
        }
    }
    sum
}

fn kernel(c: &mut Criterion) {
    let d = delays(1 << 16);
    let mut g = c.benchmark_group("kernel");
    g.sample_size(10);
    g.throughput(Throughput::Elements(OPS));
    g.bench_function("heap_schedule_pop_1e6_pending_1e4", |b| b.iter(|| black_box(heap_steady_state(&d))));
    g.bench_function("timers_rearm_pop_1e6_pending_1e4", |b| b.iter(|| black_box(timers_steady_state(&d, 0))));
    g.bench_function("timers_10pct_cancelled_1e6_pending_1e4", |b| b.iter(|| black_box(timers_steady_state(&d, 10))));
    g.finish();
}

criterion_group!(benches, kernel);
criterion_main!(benches);
