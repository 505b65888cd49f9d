//! Whole runs of shipped experiments (DESIGN.md §13), in memory, no files.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

fn run(name: &str, sets: &[&str]) -> u64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments").join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (scn, _) = mauv::scenario::load(&path, &sets, None).expect("loads");
    match mauv::sim::simulate(&scn, None, None) {
        Ok(o) => o.summary.events,
        Err((e, _)) => panic!("{e}"),
    }
}

fn scenarios(c: &mut Criterion) {
    let mut g = c.benchmark_group("scenarios");
    g.sample_size(10);
    g.bench_function("quickstart", |b| b.iter(|| black_box(run("quickstart.ron", &[]))));
    g.bench_function("aloha_validation_G1", |b| {
        b.iter(|| black_box(run("aloha_validation.ron", &["traffic.offered_load=1.0"])))
    });
    g.finish();
}

criterion_group!(benches, scenarios);
criterion_main!(benches);
