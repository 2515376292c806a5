//! Checks the firmware's output (qemu's semihosting text) against the host, step by step:
//!
//! 1. **The firmware against the host**, bit for bit: the host runs the same scenario with
//!    the same `glimit-firmware-compute` code, in f64 and f32, and every step's digest of
//!    all 36 loop states and every printed state must be bit-identical. The bound is exact
//!    because the arithmetic is: IEEE-754 binary64/binary32 add, multiply, divide and
//!    compare, correctly rounded on both sides (the M4F's FPU in f32, compiler-builtins'
//!    soft-float in f64; SSE2 on x86-64), in the same order (Rust never contracts `a * b + c`
//!    to an FMA, and the generated code's `fma()` is unfused unless the build enables
//!    hardware FMA, which is checked below); no libm function is on the path.
//! 2. **The firmware's loop against the library's**: `glimit::analysis::sampled::DiscreteLoop`
//!    (the loop `glimit report` analyses) built from the reference evaluator (not the
//!    generated code) at the two masses, around the same continuous controller, simulated
//!    over the same scenario by `compute/build.rs`; every state within 1e-9 of its largest magnitude
//!    over the run. Not bit-identical: the reference evaluator and the generated code round
//!    differently (about 1e-15), and the library's dynamic ZOH sums the 18 x 18 series where
//!    the firmware's holds the plant by blocks (part 4); the closed loop carries those
//!    differences, so the bound leaves a margin of several orders of magnitude over them.
//! 3. **f32 against f64**, for information, with a sanity bound: every state within 1e-3 of
//!    its largest magnitude (24-bit significands through 400 steps of a loop whose poles lie
//!    within 1e-5 of the unit circle).
//! 4. **The zero-order hold by blocks** (`glimit::analysis::discrete::lagged_hold`, what the
//!    firmware computes) against the same hold as one 18 x 18 matrix
//!    (`glimit::analysis::discrete::zoh`, the firmware's method before it), at both masses:
//!    f64 within 1e-12 and f32 within 1e-5 of f64, relative to each matrix's largest entry.
//!
//! Exit code 1 on any failure. Usage: glimit-firmware-host QEMU_OUTPUT

use std::collections::BTreeMap;
use std::process::ExitCode;

use glimit::nalgebra::SMatrix;
use glimit_firmware_compute::{
    INITIAL, LIBRARY_TRAJECTORY, MASS_AFTER, MASS_BEFORE, MASS_CHANGE_AT, NA, NB, NZ, STEPS,
    Scalar, controller, discretized, discretized_whole, run,
};

/// What the firmware printed for one scalar.
#[derive(Default)]
struct Printed {
    digests: BTreeMap<usize, u64>,
    states: BTreeMap<usize, Vec<u64>>,
}

fn parse(text: &str) -> BTreeMap<String, Printed> {
    let mut out: BTreeMap<String, Printed> = BTreeMap::new();
    for line in text.lines() {
        let parts: Vec<&str> = line.split_whitespace().collect();
        let (Some(kind), Some(what), Some(k)) = (parts.first(), parts.get(1), parts.get(2)) else {
            continue;
        };
        if !matches!(*kind, "f64" | "f32") {
            continue;
        }
        let Ok(k) = k.parse::<usize>() else { continue };
        let hex: Option<Vec<u64>> = parts[3..]
            .iter()
            .map(|h| u64::from_str_radix(h, 16).ok())
            .collect();
        let Some(hex) = hex else { continue };
        let p = out.entry(kind.to_string()).or_default();
        match (*what, hex.len()) {
            ("step", 1) => {
                p.digests.insert(k, hex[0]);
            }
            ("state", NZ) => {
                p.states.insert(k, hex);
            }
            _ => {}
        }
    }
    out
}

/// The host's run: every step's digest and state.
fn host<T: Scalar>() -> (Vec<u64>, Vec<Vec<f64>>, Vec<Vec<u64>>) {
    let mut digests = Vec::new();
    let mut states = Vec::new();
    let mut bits = Vec::new();
    let done = run::<T>(|_, l| {
        digests.push(l.digest());
        let z = l.state();
        states.push(
            z.iter()
                .map(|v| v.to_subset().unwrap_or(f64::NAN))
                .collect(),
        );
        bits.push(z.iter().map(|v| v.bits()).collect());
    });
    assert!(done.is_some(), "the host's plant cannot be discretized");
    (digests, states, bits)
}

/// Part 1 for one scalar: true if bit-identical at every step.
fn bit_identical<T: Scalar>(kind: &str, printed: Option<&Printed>) -> bool {
    let Some(p) = printed else {
        println!("{kind}: the firmware printed nothing");
        return false;
    };
    let (digests, _, bits) = host::<T>();
    let same = (0..STEPS)
        .filter(|k| p.digests.get(k) == Some(&digests[*k]))
        .count();
    let first = (0..STEPS).find(|k| p.digests.get(k) != Some(&digests[*k]));
    let mut states = 0;
    let mut states_same = 0;
    for (k, words) in &p.states {
        if *k < STEPS {
            states += 1;
            states_same += usize::from(*words == bits[*k]);
        }
    }
    println!(
        "{kind}: firmware vs host: {same} of {STEPS} steps bit-identical (digest of all {NZ} states), {states_same} of {states} printed states bit-identical{}",
        first.map_or(String::new(), |k| format!("; first difference at step {k}"))
    );
    same == STEPS && states > 0 && states_same == states
}

/// The worst over states of `max_k |a_k,i - b_k,i| / max_k |b_k,i|`.
fn worst(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    (0..NZ)
        .map(|i| {
            let scale = b.iter().map(|z| z[i].abs()).fold(0.0, f64::max);
            let diff = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x[i] - y[i]).abs())
                .fold(0.0, f64::max);
            if scale > 0.0 {
                diff / scale
            } else if diff > 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

/// `max |a - b| / max |b|` over the hold's two matrices, `phi` and `gamma` each.
fn hold_difference(ours: &Hold<f64>, theirs: &Hold<f64>) -> f64 {
    let phi = (ours.0 - theirs.0).amax() / theirs.0.amax();
    let gamma = (ours.1 - theirs.1).amax() / theirs.1.amax();
    phi.max(gamma)
}

/// `(phi, gamma)` of the plant with its actuators.
type Hold<T> = (SMatrix<T, NA, NA>, SMatrix<T, NA, NB>);

/// Part 4: the firmware's zero-order hold, by blocks ([`discretized`]), against the same
/// hold as one 18 x 18 matrix ([`discretized_whole`], the firmware's method before the
/// blocks) at both payload masses: f64 within 1e-12, f32 within 1e-5 of f64 (relative to
/// each matrix's largest entry).
fn hold_ok() -> bool {
    let mut ok = true;
    for mass in [MASS_BEFORE, MASS_AFTER] {
        let mut m64 = f64::model();
        f64::set_mass(&mut m64, mass);
        let mut m32 = f32::model();
        f32::set_mass(&mut m32, mass as f32);
        let (p64, p32) = (m64.state_space(), m32.state_space());
        let (Some(blocks), Some(whole), Some(single)) = (
            discretized(&p64),
            discretized_whole(&p64),
            discretized(&p32),
        ) else {
            println!("zoh at {mass} kg: the plant cannot be discretized: FAILS");
            return false;
        };
        let f64_err = hold_difference(&blocks, &whole);
        let f32_err = hold_difference(&(single.0.cast(), single.1.cast()), &blocks);
        let pass = f64_err <= 1e-12 && f32_err <= 1e-5;
        println!(
            "zoh at {mass} kg, by blocks vs the 18 x 18 hold: f64 {f64_err:.1e} (bound 1e-12), f32 vs f64 {f32_err:.1e} (bound 1e-5){}",
            if pass { "" } else { ": FAILS" }
        );
        ok &= pass;
    }
    ok
}

fn main() -> ExitCode {
    let path = std::env::args()
        .nth(1)
        .expect("usage: glimit-firmware-host QEMU_OUTPUT");
    let text = std::fs::read_to_string(&path).expect("readable qemu output");
    let printed = parse(&text);
    let mut ok = true;
    if glimit::fused::FUSED {
        println!(
            "this host build fuses the generated code's fma() (hardware FMA): not the firmware's arithmetic; build without target-cpu/target-feature fma"
        );
        ok = false;
    }
    ok &= bit_identical::<f64>("f64", printed.get("f64"));
    ok &= bit_identical::<f32>("f32", printed.get("f32"));

    // Part 2: the library's sampled-data loop over the same scenario (simulated by
    // compute/build.rs, which designed the controller).
    let lib: Vec<Vec<f64>> = LIBRARY_TRAJECTORY
        .chunks_exact(8 * NZ)
        .map(|z| {
            z.chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                .collect()
        })
        .collect();
    assert_eq!(lib.len(), STEPS, "the library's trajectory");
    let (_, f64s, _) = host::<f64>();
    let (_, f32s, _) = host::<f32>();
    let lib_err = worst(&f64s, &lib);
    let lib_ok = lib_err <= 1e-10;
    println!(
        "f64 vs glimit::analysis::sampled::DiscreteLoop (reference evaluator, {STEPS} steps): worst state difference {lib_err:.1e} of its largest magnitude (bound 1e-10){}",
        if lib_ok { "" } else { ": FAILS" }
    );
    let f32_err = worst(&f32s, &f64s);
    let f32_ok = f32_err <= 1e-3;
    println!(
        "f32 vs f64 (same code, {STEPS} steps): worst state difference {f32_err:.1e} of its largest magnitude (bound 1e-3){}",
        if f32_ok { "" } else { ": FAILS" }
    );
    let peak = f64s.iter().map(|z| z[0].abs()).fold(0.0, f64::max);
    println!(
        "loop: {STEPS} steps at {} Hz, x from {:.1} mm (peak {:.3} mm, last {:.4} mm), payload {MASS_BEFORE} -> {MASS_AFTER} kg at step {MASS_CHANGE_AT}",
        controller::SAMPLE_HZ,
        INITIAL[0].1 * 1e3,
        peak * 1e3,
        f64s[STEPS - 1][0] * 1e3
    );
    ok &= lib_ok && f32_ok && hold_ok();
    if ok {
        println!("host check: passed");
        ExitCode::SUCCESS
    } else {
        println!("host check: MISMATCH");
        ExitCode::FAILURE
    }
}
