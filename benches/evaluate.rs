//! Criterion: the generated evaluator against the reference evaluator and a dynamic
//! nalgebra transcription, on W1 (14 runtime symbols) and W2 (all numeric). See
//! BENCHMARKS.md; `bench/table.py` turns criterion's estimates into the ratio table.

mod workloads;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glimit::IsolatorModel;
use workloads::*;

fn check_agreement() {
    // The three W1 evaluators compute the same plant (guards the benchmark itself).
    let p = w1_params(7);
    let g = generated_w1(&p);
    let r = ReferenceW1::new().state_space(&p);
    let d = dynamic::Tm::new().state_space(Some(&p));
    let scale = r.a.amax();
    assert!((g.a - r.a).amax() <= 1e-12 * scale);
    assert!(
        d.a.iter()
            .zip(r.a.iter())
            .all(|(x, y)| (x - y).abs() <= 1e-12 * scale)
    );
    assert!(
        d.b2.iter()
            .zip(r.b2.iter())
            .all(|(x, y)| (x - y).abs() <= 1e-12 * r.b2.amax())
    );
}

// Every plant is built in a local and `black_box`ed by reference, as the counted-instruction
// harness and `examples/time_w1.rs` do: returning it from the closure would add a copy of
// its 4.6 KB to every evaluator's time.
fn w1(c: &mut Criterion) {
    check_agreement();
    let mut group = c.benchmark_group("W1 symbolic");
    let mut i = 0u64;
    group.bench_function("generated state_space", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            let ss = black_box(w1_params(i)).state_space();
            black_box(&ss);
        })
    });
    let mut ss = w1_params(0).state_space();
    group.bench_function("generated state_space_to", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            black_box(w1_params(i)).state_space_to(&mut ss);
            black_box(&ss);
        })
    });
    group.bench_function("generated update_state_space", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            black_box(w1_params(i)).update_state_space(&mut ss);
            black_box(&ss);
        })
    });
    let mut reference = ReferenceW1::new();
    group.bench_function("reference (fixed-size nalgebra)", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            let ss = reference.state_space(&black_box(w1_params(i)));
            black_box(&ss);
        })
    });
    let tm = dynamic::Tm::new();
    group.bench_function("dynamic nalgebra transcription", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            black_box(tm.state_space(Some(&black_box(w1_params(i)))))
        })
    });
    group.bench_function("parameters only (baseline)", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            black_box(w1_params(i))
        })
    });
    group.finish();
}

fn w2(c: &mut Criterion) {
    let mut group = c.benchmark_group("W2 numeric");
    group.bench_function("generated state_space", |b| {
        b.iter(|| {
            let ss = black_box(&W2).state_space();
            black_box(&ss);
        })
    });
    group.bench_function("copy of the plant (baseline)", |b| {
        b.iter(|| {
            let ss = *black_box(&W2_PLANT);
            black_box(&ss);
        })
    });
    let reference = reference_w2();
    group.bench_function("reference (fixed-size nalgebra)", |b| {
        b.iter(|| {
            let ss = black_box(&reference).state_space();
            black_box(&ss);
        })
    });
    let tm = dynamic::Tm::new();
    group.bench_function("dynamic nalgebra transcription", |b| {
        b.iter(|| black_box(black_box(&tm).state_space(None)))
    });
    group.finish();
}

criterion_group!(benches, w1, w2);
criterion_main!(benches);
