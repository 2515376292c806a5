//! Times W1 with the method of `bench/casadi/harness.c`, so that the two alternate in one
//! run (`bench/casadi/run.sh`): N evaluations per repetition, parameters varied as
//! `workloads::w1_params`, the minimum over R repetitions of (elapsed / N), in ns.

#[path = "../benches/workloads/mod.rs"]
mod workloads;

use std::hint::black_box;
use std::time::Instant;

use workloads::*;

fn time(label: &str, n: u64, reps: u32, mut f: impl FnMut(u64)) {
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let start = Instant::now();
        for i in 0..n {
            f(i);
        }
        best = best.min(start.elapsed().as_nanos() as f64 / n as f64);
    }
    println!("{label:<24} {best:.1} ns/eval (min of {reps} x {n})");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let reps = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(15);
    let mut out = w1_params(0).state_space();
    time("glimit state_space", n, reps, |i| {
        out = black_box(w1_params(i)).state_space();
        black_box(&out);
    });
    time("glimit update", n, reps, |i| {
        black_box(w1_params(i)).update_state_space(&mut out);
        black_box(&out);
    });
    let mut reference = ReferenceW1::new();
    time("reference", n / 10, reps, |i| {
        out = reference.state_space(&black_box(w1_params(i)));
        black_box(&out);
    });
}
