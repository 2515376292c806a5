//! Times W1 with the method of `bench/casadi/harness.c`, so that the two alternate in one
//! run (`bench/casadi/run.sh`): parameters varied as `workloads::w1_params`, each
//! evaluator timed as the minimum over R repetitions of (elapsed / N), in ns. Then W2's
//! constant plant against a copy of it, the same way.
//!
//! Placement matters on this kind of machine: a plant is 4.6 KB, more than a 4 KiB page, so
//! some of its stores always share their low 12 address bits with the loads around them
//! (parameters, spilled temporaries, literals), and where those meet in the pipeline a load
//! waits ("4K aliasing"). Moving the stack by a few hundred bytes changed one evaluator's
//! time by 30 % here. So every evaluator runs at 16 stack offsets (0, 256, ..., 3840 bytes;
//! the C harness moves its stack and its output buffers by the same amounts), and what is
//! reported is the median over offsets of the per-offset minimum, with the range.
//!
//! Usage: `time_w1 [N [R]]` (defaults 100 000 and 5).

#[path = "../benches/workloads/mod.rs"]
mod workloads;

use std::hint::black_box;
use std::time::Instant;

use workloads::*;

/// Stack offsets tried, `STEP` bytes apart.
const OFFSETS: usize = 16;
const STEP: usize = 256;

/// Runs `f` with the stack moved down by `P` bytes.
#[inline(never)]
fn shifted<const P: usize>(f: &mut dyn FnMut()) {
    let pad = [0u8; P];
    black_box(&pad);
    f();
}

/// Runs `f` at stack offset `k * STEP`.
fn at_offset(k: usize, f: &mut dyn FnMut()) {
    macro_rules! offsets {
        ($($k:literal)*) => {
            match k {
                $($k => shifted::<{ $k * STEP }>(f),)*
                _ => unreachable!("offset index {k} out of range"),
            }
        };
    }
    offsets!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15)
}

/// The median over offsets of the per-offset minimum, and the range, in ns per evaluation.
fn time(label: &str, n: u64, reps: u32, mut eval: impl FnMut(u64)) -> f64 {
    // Repetitions go round all offsets, so that a noisy moment spoils one repetition of
    // several offsets rather than every repetition of one.
    let mut per_offset = [f64::INFINITY; OFFSETS];
    for _ in 0..reps {
        for (k, best) in per_offset.iter_mut().enumerate() {
            let mut elapsed = 0.0;
            at_offset(k, &mut || {
                let start = Instant::now();
                for i in 0..n {
                    eval(i);
                }
                elapsed = start.elapsed().as_nanos() as f64;
            });
            *best = best.min(elapsed / n as f64);
        }
    }
    per_offset.sort_by(f64::total_cmp);
    let median = (per_offset[OFFSETS / 2 - 1] + per_offset[OFFSETS / 2]) / 2.0;
    println!(
        "{label:<24} {median:.1} ns/eval (median of {OFFSETS} stack offsets, range {:.1}-{:.1}; \
         min of {reps} x {n} each)",
        per_offset[0],
        per_offset[OFFSETS - 1]
    );
    median
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let reps = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    // A fresh plant is built where it lives (as CasADi's C writes into the caller's
    // buffers); assigning it to a variable outside the loop would time a 4.6 KB copy too.
    let fresh = time("glimit state_space", n, reps, |i| {
        let ss = black_box(w1_params(i)).state_space();
        black_box(&ss);
    });
    let mut out = w1_params(0).state_space();
    let update = time("glimit update", n, reps, |i| {
        black_box(w1_params(i)).update_state_space(&mut out);
        black_box(&out);
    });
    let mut reference = ReferenceW1::new();
    let slow = time("reference", n / 10, reps, |i| {
        let ss = reference.state_space(&black_box(w1_params(i)));
        black_box(&ss);
    });
    println!(
        "reference / glimit: {:.1}x fresh, {:.1}x in place",
        slow / fresh,
        slow / update
    );
    // W2: the constant plant against a plain copy of it, placed the same way.
    let w2 = time("glimit W2 state_space", n, reps, |_| {
        let ss = black_box(&W2).state_space();
        black_box(&ss);
    });
    let copy = time("copy of the W2 plant", n, reps, |_| {
        let ss = *black_box(&W2_PLANT);
        black_box(&ss);
    });
    println!("W2 / copy: {:.2}", w2 / copy);
}
